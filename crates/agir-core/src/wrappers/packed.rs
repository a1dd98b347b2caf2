use crate::space::Element;
use crate::{ActionSpace, Env, ObservationSpace, SpaceError, Step};

/// The inner environment's observation as little-endian bytes: the space is
/// [`ObservationSpace::packed`] of the inner one, each named part keeping its element type at a
/// byte offset (token ids stay `u32`, voice prints `f32`). Byte stores such as the replay
/// buffers hold any environment's observations through it; readers decode a part with
/// [`crate::ObsPart::value`]. Over a byte environment it is a plain copy.
#[derive(Clone, Debug)]
pub struct Packed<E: Env>
where
    E::Obs: Element,
{
    inner: E,
    values: Vec<E::Obs>,
}

impl<E: Env> Packed<E>
where
    E::Obs: Element,
{
    /// Packs the observations of `inner`.
    pub fn new(inner: E) -> Packed<E> {
        let values = vec![E::Obs::default(); inner.observation_space().len()];
        Packed { inner, values }
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The wrapped environment, mutably.
    pub fn inner_mut(&mut self) -> &mut E {
        &mut self.inner
    }

    fn write(&self, obs: &mut [u8]) {
        let n = <E::Obs as Element>::DTYPE.size();
        for (dst, &v) in obs.chunks_exact_mut(n).zip(&self.values) {
            v.put_le(dst);
        }
    }
}

impl<E: Env> Env for Packed<E>
where
    E::Obs: Element,
{
    type Obs = u8;
    type Action = E::Action;

    fn action_space(&self) -> ActionSpace {
        self.inner.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        self.inner.observation_space().packed()
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.inner.reset(seed, &mut self.values);
        self.write(obs);
    }

    fn check_action(&self, action: &E::Action) -> Result<(), SpaceError> {
        self.inner.check_action(action)
    }

    fn step(&mut self, action: &E::Action, obs: &mut [u8]) -> Result<Step, SpaceError> {
        let step = self.inner.step(action, &mut self.values)?;
        self.write(obs);
        Ok(step)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.inner.action_mask(mask)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DType, EnvExt, Feedback};

    /// Token ids counting the steps: `[t, t + 70_000]`.
    struct Counter(u32);

    impl Env for Counter {
        type Obs = u32;
        type Action = u32;
        fn action_space(&self) -> ActionSpace {
            ActionSpace::Discrete { n: 2 }
        }
        fn observation_space(&self) -> ObservationSpace {
            ObservationSpace::categorical(vec![2], DType::U32, 80_000)
        }
        fn reset(&mut self, seed: u64, obs: &mut [u32]) {
            self.0 = seed as u32;
            obs.copy_from_slice(&[self.0, self.0 + 70_000]);
        }
        fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
            self.action_space().check(&crate::Action::Discrete(*action))
        }
        fn step(&mut self, action: &u32, obs: &mut [u32]) -> Result<Step, SpaceError> {
            self.check_action(action)?;
            self.0 += 1;
            obs.copy_from_slice(&[self.0, self.0 + 70_000]);
            Ok(Step {
                reward: 0.0,
                terminated: false,
                truncated: false,
                feedback: Feedback::default(),
            })
        }
    }

    #[test]
    fn packed_observations_decode_to_the_inner_values() {
        let mut env = Packed::new(Counter(0));
        let space = env.observation_space();
        assert_eq!((space.dtype, space.len()), (DType::U8, 8));
        let part = &space.parts[0];
        assert_eq!((part.dtype, part.categories), (DType::U32, Some(80_000)));
        let obs = env.reset_owned(3);
        assert_eq!(
            (part.value::<u32>(&obs, 0), part.value::<u32>(&obs, 1)),
            (3, 70_003)
        );
        let mut obs = vec![0u8; 8];
        env.step(&1, &mut obs).unwrap();
        assert_eq!(part.value::<u32>(&obs, 1), 70_004);
        // A bad action is refused and writes nothing.
        assert!(env.step(&5, &mut obs).is_err());
        assert_eq!(part.value::<u32>(&obs, 0), 4);
    }
}
