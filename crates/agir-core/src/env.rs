//! The environment contract.

use crate::{ActionSpace, Feedback, ObservationSpace, SpaceError};

/// What one step returned, besides the observation (written into the caller's buffer).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Step {
    /// The reward of the step, as the environment computed it (f64, so that MiniGrid's rewards
    /// compare bit for bit).
    pub reward: f64,
    /// The episode ended inside the MDP (goal reached, lava, target picked up...).
    pub terminated: bool,
    /// The episode was cut by a time limit. Both flags can be true on the same step.
    pub truncated: bool,
    /// Whether the action was rejected and whether it changed the state.
    pub feedback: Feedback,
}

impl Step {
    /// The episode is over, for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// An environment of agir.
///
/// Observations are written into a buffer the caller owns, of exactly
/// `observation_space().len()` elements, so that stepping never allocates and a vector of
/// environments can write straight into one contiguous batch.
///
/// Action availability (thesis ch. 2.2) comes in three regimes, all expressible here: known before
/// acting ([`Env::action_mask`] returns `true` and fills the mask), known after acting
/// ([`Feedback::rejected`] on the step), or not known (neither).
pub trait Env {
    /// The element type of observations.
    type Obs: Copy + Default + Send + Sync + 'static;
    /// The action type the environment takes.
    type Action: Clone + Send + Sync;

    /// The space actions are drawn from.
    fn action_space(&self) -> ActionSpace;

    /// The shape and type of observations.
    fn observation_space(&self) -> ObservationSpace;

    /// Starts a new episode whose randomness comes only from `seed`, writing the first
    /// observation into `obs`. The same seed always gives the same episode.
    fn reset(&mut self, seed: u64, obs: &mut [Self::Obs]);

    /// Says whether `action` belongs to the action space, and what is wrong if it does not.
    fn check_action(&self, action: &Self::Action) -> Result<(), SpaceError>;

    /// Applies `action`, writes the next observation into `obs` and returns reward, flags and
    /// feedback. An action outside the space is an error and leaves the state untouched.
    fn step(&mut self, action: &Self::Action, obs: &mut [Self::Obs]) -> Result<Step, SpaceError>;

    /// For environments that know which actions are available before acting: fills `mask`
    /// (one entry per discrete action, `true` = available) and returns `true`. The default knows
    /// nothing and returns `false`.
    fn action_mask(&self, _mask: &mut [bool]) -> bool {
        false
    }
}

/// Conveniences over [`Env`] that allocate the observation, for scripts and tests.
pub trait EnvExt: Env {
    /// [`Env::reset`] into a new vector.
    fn reset_owned(&mut self, seed: u64) -> Vec<Self::Obs> {
        let mut obs = vec![Self::Obs::default(); self.observation_space().len()];
        self.reset(seed, &mut obs);
        obs
    }

    /// [`Env::step`] into a new vector.
    fn step_owned(&mut self, action: &Self::Action) -> Result<(Vec<Self::Obs>, Step), SpaceError> {
        let mut obs = vec![Self::Obs::default(); self.observation_space().len()];
        let step = self.step(action, &mut obs)?;
        Ok((obs, step))
    }
}

impl<E: Env + ?Sized> EnvExt for E {}

/// Checks a discrete action index against `n` actions.
pub fn check_discrete(action: u32, n: u32) -> Result<(), SpaceError> {
    if action < n {
        Ok(())
    } else {
        Err(SpaceError::OutOfRange {
            index: u64::from(action),
            n: u64::from(n),
        })
    }
}
