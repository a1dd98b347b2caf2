//! The grid world's answers to [`agir_core::inspect`]: the full-state key the state counts use,
//! MiniGrid's success condition, the agent's cell and the level as a goal teacher sees it.

use std::hash::{Hash, Hasher};

use agir_core::{FullState, LevelView};

use crate::envs::{GridEnv, Rewardless};
use crate::object::Kind;
use crate::world::{GridWorld, Success};

/// An environment whose grid world can be looked at (goal teachers, scripted paths).
pub trait GridAccess {
    /// The current level.
    fn world(&self) -> &GridWorld;
}

impl GridAccess for GridEnv {
    fn world(&self) -> &GridWorld {
        GridEnv::world(self)
    }
}

impl GridAccess for Rewardless {
    fn world(&self) -> &GridWorld {
        Rewardless::world(self)
    }
}

/// The key of a grid world's full state: the grid cells, the agent's position and direction and
/// what it carries (the DoWhaM code's `FullyObsWrapper` view; the step counter is left out).
pub fn state_key(world: &GridWorld) -> u64 {
    // FxHash: no random state, so a key is the same in every run on a 64-bit platform (it was
    // SipHash, 10% of an IMPALA run's time); a key only names a state, so a collision (odds
    // about n^2 / 2^65 for n states) merges two counts.
    let mut h = rustc_hash::FxHasher::default();
    world.grid.width().hash(&mut h);
    world.grid.cells().hash(&mut h);
    world.agent_pos.hash(&mut h);
    world.agent_dir.hash(&mut h);
    world.carrying.hash(&mut h);
    h.finish()
}

/// MiniGrid's success condition in `world`: the agent stands on a goal cell
/// ([`Success::ReachGoal`]) or carries the target ([`Success::PickupTarget`]).
pub fn task_solved(world: &GridWorld) -> bool {
    match world.success {
        Success::ReachGoal => world
            .grid
            .get(world.agent_pos)
            .is_some_and(|c| c.kind == Kind::Goal),
        Success::PickupTarget => world.carrying.is_some_and(|c| c.target),
    }
}

/// The agent's cell, when it lies on the grid's side of the origin.
pub fn agent_cell(world: &GridWorld) -> Option<(u32, u32)> {
    let p = world.agent_pos;
    (p.x >= 0 && p.y >= 0).then_some((p.x as u32, p.y as u32))
}

/// The level as a goal teacher sees it: the full grid encoded and the agent's cell.
pub fn level_view(world: &GridWorld) -> LevelView {
    let (width, height) = (world.grid.width(), world.grid.height());
    let mut cells = vec![0u8; width * height * 3];
    world.grid.encode_into(&mut cells);
    LevelView {
        width,
        height,
        cells,
        agent: (world.agent_pos.x, world.agent_pos.y),
    }
}

/// [`FullState`] of any environment with a grid world.
macro_rules! full_state_of_world {
    ($t:ty) => {
        impl FullState for $t {
            fn state_key(&self) -> u64 {
                state_key(GridAccess::world(self))
            }

            fn task_solved(&self) -> bool {
                task_solved(GridAccess::world(self))
            }

            fn agent_cell(&self) -> Option<(u32, u32)> {
                agent_cell(GridAccess::world(self))
            }

            fn grid_size(&self) -> Option<(u32, u32)> {
                let g = &GridAccess::world(self).grid;
                Some((g.width() as u32, g.height() as u32))
            }
        }
    };
}

full_state_of_world!(GridEnv);
full_state_of_world!(Rewardless);

#[cfg(test)]
mod tests {
    use super::*;
    use agir_core::Env;

    #[test]
    fn state_key_tells_states_apart() {
        let mut env = crate::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        let mut obs = vec![0; 147];
        env.reset(0, &mut obs);
        let k0 = env.state_key();
        env.step(&1, &mut obs).unwrap(); // turn right
        assert_ne!(env.state_key(), k0);
        env.step(&0, &mut obs).unwrap(); // turn left: back
        assert_eq!(env.state_key(), k0);
    }

    #[test]
    fn rewardless_episodes_still_say_when_the_task_was_solved() {
        // Empty-5x5: start (1, 1) facing right, goal at (3, 3).
        let mut env = crate::envs::make("MiniGrid-Empty-5x5-v0")
            .unwrap()
            .rewardless();
        let mut obs = vec![0; 147];
        env.reset(0, &mut obs);
        assert!(!env.task_solved());
        // forward, forward, right, forward, forward: onto the goal.
        for a in [2, 2, 1, 2, 2] {
            let st = env.step(&a, &mut obs).unwrap();
            assert_eq!(st.reward, 0.0);
        }
        assert!(env.task_solved());
        assert_eq!(env.agent_cell(), Some((3, 3)));
        assert_eq!(env.grid_size(), Some((5, 5)));
    }

    #[test]
    fn the_level_view_is_the_grid_encoding_with_the_agent() {
        let mut env = crate::envs::make("MiniGrid-Empty-5x5-v0").unwrap();
        env.reset(0, &mut [0; 147]);
        let v = level_view(env.world());
        assert_eq!((v.width, v.height, v.agent), (5, 5, (1, 1)));
        // Cell (0, 0) is a wall (object 2, grey 5), cell (3, 3) the goal (object 8, green 1).
        assert_eq!(&v.cells[..3], &[2, 5, 0]);
        let g = (3 * 5 + 3) * 3;
        assert_eq!(&v.cells[g..g + 2], &[8, 1]);
    }
}
