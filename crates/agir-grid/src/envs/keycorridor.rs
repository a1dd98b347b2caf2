//! `MiniGrid-KeyCorridorS*R*`: a corridor of rooms; the ball is behind a locked door whose key
//! lies in another room.

use std::fmt::Write;

use crate::envs::roomgrid::{RoomGrid, ALL_COLORS};
use crate::envs::Level;
use crate::generate::{GenError, GenRng};
use crate::object::Kind;
use crate::world::{GridWorld, Success};

/// MiniGrid's `KeyCorridorEnv(num_rows, obj_type="ball", room_size)`: three columns of
/// `room_size` rooms, `num_rows` rows.
#[derive(Clone, Debug)]
pub struct KeyCorridor {
    rooms: RoomGrid,
    obj_kind: Kind,
    max_steps: u32,
}

impl KeyCorridor {
    /// `num_rows` rows of three rooms of side `room_size` (walls included, >= 3); the target is
    /// a ball; `max_steps` defaults to `30 * room_size^2`.
    pub fn new(
        room_size: usize,
        num_rows: usize,
        max_steps: Option<u32>,
    ) -> Result<KeyCorridor, GenError> {
        Ok(KeyCorridor {
            rooms: RoomGrid::new(room_size, num_rows, 3)?,
            obj_kind: Kind::Ball,
            max_steps: max_steps.unwrap_or(30 * (room_size * room_size) as u32),
        })
    }
}

impl Level for KeyCorridor {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let rg = &mut self.rooms;
        rg.generate(world, rng);
        for j in 1..rg.rows {
            rg.remove_wall(world, 1, j, 3);
        }
        let room_idx = rng.int(0, rg.rows as i32) as usize;
        let (door, _) = rg.add_door(world, rng, 2, room_idx, Some(2), None, Some(true))?;
        let (target, target_pos) =
            rg.add_object(world, rng, 2, room_idx, Some(self.obj_kind), None)?;
        if let Some(t) = world.grid.get_mut(target_pos) {
            t.target = true;
        }
        let key_row = rng.int(0, rg.rows as i32) as usize;
        rg.add_object(world, rng, 0, key_row, Some(Kind::Key), Some(door.color))?;
        rg.place_agent(world, rng, Some(1), Some(rg.rows / 2))?;
        rg.connect_all(world, rng, &ALL_COLORS)?;
        world.max_steps = self.max_steps;
        world.success = Success::PickupTarget;
        world.mission.clear();
        let _ = write!(
            world.mission,
            "pick up the {} {}",
            target.color.name(),
            target.kind.name()
        );
        Ok(())
    }
}
