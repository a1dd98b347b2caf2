//! Text observations as the replay's bytes: an adapter from an environment with token-id
//! observations (`u32`, `[fields, tokens]`) to one with the byte layout of
//! [`ObsLayout::Text`](super::ObsLayout::Text) (`u16` little-endian per token), so that the
//! replay buffer stores text observations as it stores grid frames.

use agir_core::{ActionSpace, DType, Env, ObservationSpace, SpaceError, Step};

use super::network::ObsLayout;

/// Wraps an environment with `[fields, tokens]` u32 token-id observations.
#[derive(Clone, Debug)]
pub struct TokenBytes<E> {
    env: E,
    ids: Vec<u32>,
}

impl<E: Env<Obs = u32>> TokenBytes<E> {
    /// Wraps `env`; its observations must be `[fields, tokens]` u32 ids.
    pub fn new(env: E) -> Result<TokenBytes<E>, crate::TrainError> {
        let space = env.observation_space();
        if space.shape.len() != 2 || space.dtype != DType::U32 {
            return Err(crate::TrainError::Env(format!(
                "TokenBytes needs [fields, tokens] u32 token ids, got {:?} {}",
                space.shape, space.dtype
            )));
        }
        Ok(TokenBytes {
            ids: vec![0; space.len()],
            env,
        })
    }

    /// The replay layout of these observations for a vocabulary of `vocab` ids.
    pub fn layout(&self, vocab: usize) -> ObsLayout {
        let shape = self.env.observation_space().shape;
        ObsLayout::Text {
            fields: shape[0],
            tokens: shape[1],
            vocab,
        }
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.env
    }

    fn write(&self, obs: &mut [u8]) {
        for (dst, &id) in obs.chunks_exact_mut(2).zip(&self.ids) {
            // Ids beyond 16 bits cannot come from a `Vocabulary`; they read as unknown (1).
            let id = u16::try_from(id).unwrap_or(1);
            dst.copy_from_slice(&id.to_le_bytes());
        }
    }
}

impl<E: Env<Obs = u32>> Env for TokenBytes<E> {
    type Obs = u8;
    type Action = E::Action;

    fn action_space(&self) -> ActionSpace {
        self.env.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        let mut shape = self.env.observation_space().shape;
        shape.push(2);
        ObservationSpace::new(shape, DType::U8)
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.env.reset(seed, &mut self.ids);
        self.write(obs);
    }

    fn check_action(&self, action: &E::Action) -> Result<(), SpaceError> {
        self.env.check_action(action)
    }

    fn step(&mut self, action: &E::Action, obs: &mut [u8]) -> Result<Step, SpaceError> {
        let st = self.env.step(action, &mut self.ids)?;
        self.write(obs);
        Ok(st)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.env.action_mask(mask)
    }
}
