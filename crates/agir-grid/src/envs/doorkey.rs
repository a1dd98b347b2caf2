//! `MiniGrid-DoorKey-*`: a wall splits the room; the key on the agent's side opens the locked door.

use crate::envs::Level;
use crate::generate::{
    accept_all, place_agent, place_obj, Area, GenError, GenRng, UNBOUNDED_TRIES,
};
use crate::grid::Pos;
use crate::object::{Color, DoorState, Kind, Object};
use crate::world::{GridWorld, Success};

/// MiniGrid's `DoorKeyEnv(size)`.
#[derive(Clone, Debug)]
pub struct DoorKey {
    size: usize,
}

impl DoorKey {
    /// A `size x size` room (walls included, size >= 5).
    pub fn new(size: usize) -> Result<DoorKey, GenError> {
        if size < 5 {
            return Err(GenError::Invalid(format!(
                "DoorKey needs size >= 5, got {size}"
            )));
        }
        Ok(DoorKey { size })
    }
}

impl Level for DoorKey {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let s = self.size as i32;
        world.grid.reset(self.size, self.size);
        world.grid.wall_rect(0, 0, s, s);
        world.grid.set(Pos::new(s - 2, s - 2), Object::GOAL);
        let split = rng.int(2, s - 2);
        world.grid.vert_wall(split, 0, s, Object::WALL);
        let left = Area {
            top: Pos::new(0, 0),
            size: (split, s),
        };
        place_agent(world, rng, left, true, UNBOUNDED_TRIES)?;
        // MiniGrid draws the door row with `_rand_int(1, width - 2)`: never the last inner row.
        let door_y = rng.int(1, s - 2);
        world.grid.set(
            Pos::new(split, door_y),
            Object::door(Color::Yellow, DoorState::Locked),
        );
        let key = Object::new(Kind::Key, Color::Yellow);
        place_obj(world, rng, Some(key), left, &accept_all, UNBOUNDED_TRIES)?;
        world.max_steps = 10 * (self.size * self.size) as u32;
        world.see_through_walls = false;
        world.success = Success::ReachGoal;
        world.mission.clear();
        world
            .mission
            .push_str("use the key to open the door and then get to the goal");
        Ok(())
    }
}
