//! `MiniGrid-LavaGapS*`: a column of lava with one gap between the agent and the goal.

use crate::envs::Level;
use crate::generate::{GenError, GenRng};
use crate::grid::Pos;
use crate::object::Object;
use crate::world::{GridWorld, Success};

/// MiniGrid's `LavaGapEnv(size, obstacle_type=Lava)`.
#[derive(Clone, Debug)]
pub struct LavaGap {
    size: usize,
}

impl LavaGap {
    /// A `size x size` room (walls included, size >= 5).
    pub fn new(size: usize) -> Result<LavaGap, GenError> {
        if size < 5 {
            return Err(GenError::Invalid(format!(
                "LavaGap needs size >= 5, got {size}"
            )));
        }
        Ok(LavaGap { size })
    }
}

impl Level for LavaGap {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let s = self.size as i32;
        world.grid.reset(self.size, self.size);
        world.grid.wall_rect(0, 0, s, s);
        world.agent_pos = Pos::new(1, 1);
        world.agent_dir = 0;
        world.grid.set(Pos::new(s - 2, s - 2), Object::GOAL);
        let gap = Pos::new(rng.int(2, s - 2), rng.int(1, s - 1));
        world.grid.vert_wall(gap.x, 1, s - 2, Object::LAVA);
        world.grid.set(gap, Object::EMPTY);
        world.max_steps = 4 * (self.size * self.size) as u32;
        world.see_through_walls = false;
        world.success = Success::ReachGoal;
        world.mission.clear();
        world
            .mission
            .push_str("avoid the lava and get to the green goal square");
        Ok(())
    }
}
