//! `MiniGrid-Playground-v0` (agir; thesis ch. 3.6.2.1, "Rewardless Playground"): a 14 x 14
//! sandbox with keys, balls and boxes in its corners and no goal at all.
//!
//! The thesis fixes the size (14 x 14, walls included), the episode length (200 steps), the
//! absence of reward, the agent's start (the centre, facing a random direction), objects "always
//! spawned at the same location" in the corners and colours that change from episode to episode.
//! It gives no code, so agir fixes the layout as follows (`x` the column, `y` the row, the inner
//! area being `1..=12` on both axes):
//!
//! ```text
//!   0 1 2 3 4 5 6 7 8 9 0 1 2 3
//! 0 W W W W W W W W W W W W W W
//! 1 W K . A . . . . . . A . K W      K key  (on the corner cell)
//! 2 W . . . . . . . . . . . . W      A ball (two cells along the horizontal wall)
//! 3 W B . . . . . . . . . . B W      B box  (two cells along the vertical wall)
//! 4 W . . . . . . . . . . . . W
//! 5 W . . . . . . . . . . . . W
//! 6 W . . . . . . . . . . . . W
//! 7 W . . . . . . > . . . . . W      > the agent at (7, 7) = (width / 2, height / 2),
//! 8 W . . . . . . . . . . . . W        facing a random direction
//! 9 W . . . . . . . . . . . . W
//! 0 W B . . . . . . . . . . B W
//! 1 W . . . . . . . . . . . . W
//! 2 W K . A . . . . . . A . K W
//! 3 W W W W W W W W W W W W W W
//! ```
//!
//! In each corner of the inner area: a key on the corner cell, a ball two cells away along the
//! horizontal wall, a box two cells away along the vertical wall, so that the three objects can
//! each be reached without moving another. That is 4 keys, 4 balls and 4 empty boxes (toggling a
//! box makes it vanish). Each object's colour is drawn uniformly per episode ([`GenRng::color`]),
//! in [`OBJECTS`] order, then the agent's direction.
//!
//! There is no goal tile and no target, so the reward is always 0 and an episode never
//! terminates: it is truncated after 200 steps.

use crate::envs::Level;
use crate::generate::{GenError, GenRng};
use crate::grid::Pos;
use crate::object::{Kind, Object};
use crate::world::{GridWorld, Success};

/// The side of the playground, walls included.
pub const PLAYGROUND_SIZE: usize = 14;

/// The episode length.
pub const PLAYGROUND_MAX_STEPS: u32 = 200;

/// The agent's start cell: the centre, `(width / 2, height / 2)`.
pub const PLAYGROUND_START: Pos = Pos::new(7, 7);

/// The fixed objects, in colour-drawing order: the kind and the cell of each (corners in the
/// order top-left, top-right, bottom-left, bottom-right; key, ball, box in each).
pub const OBJECTS: [(Kind, Pos); 12] = [
    (Kind::Key, Pos::new(1, 1)),
    (Kind::Ball, Pos::new(3, 1)),
    (Kind::Box, Pos::new(1, 3)),
    (Kind::Key, Pos::new(12, 1)),
    (Kind::Ball, Pos::new(10, 1)),
    (Kind::Box, Pos::new(12, 3)),
    (Kind::Key, Pos::new(1, 12)),
    (Kind::Ball, Pos::new(3, 12)),
    (Kind::Box, Pos::new(1, 10)),
    (Kind::Key, Pos::new(12, 12)),
    (Kind::Ball, Pos::new(10, 12)),
    (Kind::Box, Pos::new(12, 10)),
];

/// The Playground level: see the module documentation for the layout.
#[derive(Clone, Copy, Debug, Default)]
pub struct Playground;

impl Playground {
    /// The thesis' playground.
    pub fn new() -> Playground {
        Playground
    }
}

impl Level for Playground {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let s = PLAYGROUND_SIZE as i32;
        world.grid.reset(PLAYGROUND_SIZE, PLAYGROUND_SIZE);
        world.grid.wall_rect(0, 0, s, s);
        for (kind, pos) in OBJECTS {
            let color = rng.color();
            let obj = if kind == Kind::Box {
                Object::boxed(color, None)
            } else {
                Object::new(kind, color)
            };
            world.grid.set(pos, obj);
        }
        world.agent_pos = PLAYGROUND_START;
        world.agent_dir = rng.int(0, 4) as u8;
        world.max_steps = PLAYGROUND_MAX_STEPS;
        world.see_through_walls = false;
        // No goal tile exists, so this success condition never fires.
        world.success = Success::ReachGoal;
        world.mission.clear();
        world.mission.push_str("explore the playground");
        Ok(())
    }
}
