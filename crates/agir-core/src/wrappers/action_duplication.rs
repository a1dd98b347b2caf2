use crate::env::check_discrete;
use crate::{ActionSpace, Env, Feedback, ObservationSpace, SpaceError, Step};

/// `k` copies of each of `n` base actions; in each state a context function says which copy is
/// the valid one. A wrong copy is rejected: the inner environment is not stepped (state
/// unchanged), the reward is 0, the observation is the previous one and the feedback says
/// `rejected`. This is the construction of the DQN-F maze (thesis ch. 2.5.1).
///
/// Action `a` in `0..n*k` is copy `a / n` of base action `a % n`; base action `b` is the inner
/// action `base_actions[b]`.
///
/// Since the context is known before acting, [`Env::action_mask`] reports it; agents meant to
/// learn availability from feedback simply do not read it.
pub struct ActionDuplication<E: Env<Action = u32>, F> {
    inner: E,
    base_actions: Vec<u32>,
    copies: u32,
    context: F,
    last_obs: Vec<E::Obs>,
}

impl<E, F> ActionDuplication<E, F>
where
    E: Env<Action = u32>,
    F: Fn(&E) -> u32,
{
    /// Duplicates `base_actions` (inner action indices) `copies` times; `context(&inner)` returns
    /// the valid copy, in `0..copies`.
    pub fn new(
        inner: E,
        base_actions: Vec<u32>,
        copies: u32,
        context: F,
    ) -> Result<Self, SpaceError> {
        if base_actions.is_empty() || copies == 0 {
            return Err(SpaceError::Invalid(
                "action duplication needs at least one base action and one copy".into(),
            ));
        }
        for &a in &base_actions {
            inner.check_action(&a)?;
        }
        let len = inner.observation_space().len();
        Ok(ActionDuplication {
            inner,
            base_actions,
            copies,
            context,
            last_obs: vec![E::Obs::default(); len],
        })
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// The copy that is valid in the current state.
    pub fn valid_copy(&self) -> u32 {
        (self.context)(&self.inner)
    }

    fn n_actions(&self) -> u32 {
        self.base_actions.len() as u32 * self.copies
    }
}

impl<E, F> Env for ActionDuplication<E, F>
where
    E: Env<Action = u32>,
    F: Fn(&E) -> u32,
{
    type Obs = E::Obs;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete {
            n: self.n_actions(),
        }
    }

    fn observation_space(&self) -> ObservationSpace {
        self.inner.observation_space()
    }

    fn reset(&mut self, seed: u64, obs: &mut [E::Obs]) {
        self.inner.reset(seed, obs);
        self.last_obs.copy_from_slice(obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        check_discrete(*action, self.n_actions())
    }

    fn step(&mut self, action: &u32, obs: &mut [E::Obs]) -> Result<Step, SpaceError> {
        self.check_action(action)?;
        let n = self.base_actions.len() as u32;
        let (copy, base) = (action / n, action % n);
        if copy != self.valid_copy() {
            obs.copy_from_slice(&self.last_obs);
            return Ok(Step {
                reward: 0.0,
                terminated: false,
                truncated: false,
                feedback: Feedback::REJECTED,
            });
        }
        let step = self.inner.step(&self.base_actions[base as usize], obs)?;
        self.last_obs.copy_from_slice(obs);
        Ok(step)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        let n = self.base_actions.len();
        let valid = self.valid_copy() as usize;
        for (a, m) in mask.iter_mut().enumerate() {
            *m = a / n == valid;
        }
        true
    }
}
