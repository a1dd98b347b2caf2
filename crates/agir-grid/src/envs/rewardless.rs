//! The rewardless option of every grid environment (thesis ch. 3.6.2: "experiments without
//! external reward", e.g. rewardless KeyCorridorS4R3): [`GridEnv::rewardless`].
//!
//! A rewardless episode has the same levels, dynamics, observations and `effective` feedback as
//! the environment it wraps; only the step's reward and termination change:
//!
//! - the reward is always 0 (MiniGrid only ever rewards success);
//! - success no longer ends the episode: stepping onto the goal, or picking up the target, leaves
//!   `terminated` false and the episode goes on (the agent stands on the goal, or keeps the
//!   target, and can move on);
//! - stepping onto **lava still terminates** (with reward 0, as in MiniGrid): lava is a failure,
//!   not a success, so there is nothing to remove; a level without lava (Playground,
//!   KeyCorridor...) never terminates;
//! - truncation at `max_steps` is unchanged, so every rewardless episode ends.
//!
//! The step result carries nothing else. The plain [`GridEnv`] keeps MiniGrid's behaviour
//! (conformance replay is untouched).

use agir_core::{ActionSpace, Env, ObservationSpace, SpaceError, Step};

use crate::envs::GridEnv;
use crate::object::Kind;
use crate::world::{GridAction, GridWorld};

impl GridEnv {
    /// This environment without external reward: reward always 0, success never terminates,
    /// lava still does, truncation unchanged (see [`Rewardless`]).
    pub fn rewardless(self) -> Rewardless {
        Rewardless { env: self }
    }
}

/// A [`GridEnv`] whose successes give no reward and do not end the episode (see the module
/// documentation). Built by [`GridEnv::rewardless`].
pub struct Rewardless {
    env: GridEnv,
}

impl Rewardless {
    /// The wrapped environment.
    pub fn inner(&self) -> &GridEnv {
        &self.env
    }

    /// The wrapped environment, mutably (for scripted scenarios and tests).
    pub fn inner_mut(&mut self) -> &mut GridEnv {
        &mut self.env
    }

    /// The wrapped environment, with MiniGrid's rewards again.
    pub fn into_inner(self) -> GridEnv {
        self.env
    }

    /// The state of the current episode.
    pub fn world(&self) -> &GridWorld {
        self.env.world()
    }

    /// Applies a typed action, writing the next observation into `obs`.
    pub fn step_action(&mut self, action: GridAction, obs: &mut [u8]) -> Step {
        let step = self.env.step_action(action, obs);
        without_reward(self.env.world(), action, step)
    }
}

/// `step`, the result of `action` that led to `world`, without its reward and its success
/// termination. A step terminates in MiniGrid on the goal, on the target's pickup or on lava;
/// only the last moves the agent onto lava with a forward.
fn without_reward(world: &GridWorld, action: GridAction, step: Step) -> Step {
    let on_lava = action == GridAction::Forward
        && world
            .grid
            .get(world.agent_pos)
            .is_some_and(|c| c.kind == Kind::Lava);
    Step {
        reward: 0.0,
        terminated: step.terminated && on_lava,
        ..step
    }
}

impl Env for Rewardless {
    type Obs = u8;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        self.env.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        self.env.observation_space()
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.env.reset(seed, obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        self.env.check_action(action)
    }

    fn step(&mut self, action: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        let step = self.env.step(action, obs)?;
        // `step` succeeded, so the action is a valid index.
        let a = GridAction::from_index(*action).unwrap_or(GridAction::Done);
        Ok(without_reward(self.env.world(), a, step))
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.env.action_mask(mask)
    }
}
