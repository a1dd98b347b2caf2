//! `MiniGrid-Empty-*`: an empty walled room with the goal in the bottom-right corner.

use crate::envs::Level;
use crate::generate::{place_agent, Area, GenError, GenRng, UNBOUNDED_TRIES};
use crate::grid::Pos;
use crate::object::Object;
use crate::world::{GridWorld, Success};

/// MiniGrid's `EmptyEnv(size, agent_start_pos, agent_start_dir)`.
#[derive(Clone, Debug)]
pub struct Empty {
    size: usize,
    /// `None`: a random free cell and direction (the `Empty-Random-*` ids).
    start: Option<(Pos, u8)>,
}

impl Empty {
    /// A `size x size` room (walls included, size >= 3); the agent starts at `start` (position
    /// and direction) or, with `None`, anywhere free facing anywhere.
    pub fn new(size: usize, start: Option<(Pos, u8)>) -> Result<Empty, GenError> {
        if size < 3 {
            return Err(GenError::Invalid(format!(
                "Empty needs size >= 3, got {size}"
            )));
        }
        if let Some((p, d)) = start {
            let inside = |c: i32| c >= 1 && c <= size as i32 - 2;
            if !inside(p.x)
                || !inside(p.y)
                || d > 3
                || (p.x, p.y) == (size as i32 - 2, size as i32 - 2)
            {
                return Err(GenError::Invalid(format!(
                    "the start ({}, {}) facing {d} must be a free inner cell and a direction 0..4",
                    p.x, p.y
                )));
            }
        }
        Ok(Empty { size, start })
    }
}

impl Level for Empty {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let s = self.size as i32;
        world.grid.reset(self.size, self.size);
        world.grid.wall_rect(0, 0, s, s);
        world.grid.set(Pos::new(s - 2, s - 2), Object::GOAL);
        match self.start {
            Some((p, d)) => {
                world.agent_pos = p;
                world.agent_dir = d;
            }
            None => {
                let area = Area::all(world);
                place_agent(world, rng, area, true, UNBOUNDED_TRIES)?;
            }
        }
        world.max_steps = 4 * (self.size * self.size) as u32;
        world.see_through_walls = true;
        world.success = Success::ReachGoal;
        world.mission.clear();
        world.mission.push_str("get to the green goal square");
        Ok(())
    }
}
