use crate::{ActionSpace, Env, ObservationSpace, SpaceError, Step};

/// Truncates episodes after `max_steps` steps of the wrapper, rejected steps included.
///
/// The inner environment's own truncation is kept: the step is truncated if either says so.
#[derive(Clone, Debug)]
pub struct TimeLimit<E> {
    inner: E,
    max_steps: u64,
    elapsed: u64,
}

impl<E: Env> TimeLimit<E> {
    /// Wraps `inner` with a limit of `max_steps` steps per episode (at least one).
    pub fn new(inner: E, max_steps: u64) -> Result<Self, SpaceError> {
        if max_steps == 0 {
            return Err(SpaceError::Invalid(
                "a time limit needs max_steps >= 1".into(),
            ));
        }
        Ok(TimeLimit {
            inner,
            max_steps,
            elapsed: 0,
        })
    }

    /// Steps taken in the current episode.
    pub fn elapsed(&self) -> u64 {
        self.elapsed
    }

    /// The wrapped environment.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

impl<E: Env> Env for TimeLimit<E> {
    type Obs = E::Obs;
    type Action = E::Action;

    fn action_space(&self) -> ActionSpace {
        self.inner.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        self.inner.observation_space()
    }

    fn reset(&mut self, seed: u64, obs: &mut [E::Obs]) {
        self.elapsed = 0;
        self.inner.reset(seed, obs);
    }

    fn check_action(&self, action: &E::Action) -> Result<(), SpaceError> {
        self.inner.check_action(action)
    }

    fn step(&mut self, action: &E::Action, obs: &mut [E::Obs]) -> Result<Step, SpaceError> {
        let mut step = self.inner.step(action, obs)?;
        self.elapsed += 1;
        step.truncated |= self.elapsed >= self.max_steps;
        Ok(step)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.inner.action_mask(mask)
    }
}
