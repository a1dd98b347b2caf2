//! `MiniGrid-ObstructedMaze-*`: find the blue ball behind locked doors whose keys may be hidden in
//! boxes, with doors blocked by balls.

use crate::envs::roomgrid::RoomGrid;
use crate::envs::Level;
use crate::generate::{GenError, GenRng};
use crate::object::{Color, Kind, Object, COLOR_NAMES};
use crate::world::{GridWorld, Success};

/// MiniGrid ships two versions of the multi-room mazes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObstructedMazeVersion {
    /// `obstructedmaze.py`: each locked door's blocking ball is put with a plain `set`, so the
    /// second door's ball can overwrite the first door's key or box (some levels lose a key).
    V0,
    /// `obstructedmaze_v1.py`: both doors and balls first, then both keys, so keys never land on a
    /// ball's cell.
    V1,
}

#[derive(Clone, Copy, Debug)]
enum Layout {
    /// `ObstructedMaze_1Dlhb` and friends: two rooms, one locked door.
    OneDoor,
    /// `ObstructedMaze_Full` and friends: 3 x 3 rooms, `quarters` side rooms opened from the
    /// centre, each with two locked doors to the corners.
    Quarters {
        agent_room: (usize, usize),
        quarters: usize,
    },
}

/// MiniGrid's `ObstructedMazeEnv` family (room size 6).
#[derive(Clone, Debug)]
pub struct ObstructedMaze {
    rooms: RoomGrid,
    layout: Layout,
    key_in_box: bool,
    blocked: bool,
    version: ObstructedMazeVersion,
    max_steps: u32,
}

/// The fixed colours of the family: `COLOR_NAMES[0..3]`.
const BALL_TO_FIND: Color = COLOR_NAMES[0];
const BLOCKING_BALL: Color = COLOR_NAMES[1];
const BOX_COLOR: Color = COLOR_NAMES[2];
const ROOM_SIZE: usize = 6;

impl ObstructedMaze {
    /// `ObstructedMaze_1Dl*`: two rooms, a locked door between them, its key (in a box if
    /// `key_in_box`) in the agent's room, the door blocked by a ball if `blocked`.
    pub fn one_door(key_in_box: bool, blocked: bool) -> ObstructedMaze {
        ObstructedMaze {
            rooms: RoomGrid::new(ROOM_SIZE, 1, 2).expect("valid fixed room grid"),
            layout: Layout::OneDoor,
            key_in_box,
            blocked,
            version: ObstructedMazeVersion::V0,
            max_steps: max_steps(2),
        }
    }

    /// `ObstructedMaze_Full(agent_room, key_in_box, blocked, num_quarters, num_rooms_visited)`:
    /// `quarters` (1 to 4) side rooms; `num_rooms_visited` sets `max_steps = 4 * n * 36`.
    pub fn quarters(
        agent_room: (usize, usize),
        key_in_box: bool,
        blocked: bool,
        quarters: usize,
        num_rooms_visited: u32,
        version: ObstructedMazeVersion,
    ) -> Result<ObstructedMaze, GenError> {
        if !(1..=4).contains(&quarters) {
            return Err(GenError::Invalid(format!(
                "num_quarters must be 1..=4, got {quarters}"
            )));
        }
        if agent_room.0 > 2 || agent_room.1 > 2 {
            return Err(GenError::Invalid(format!(
                "agent_room must be inside the 3 x 3 rooms, got {agent_room:?}"
            )));
        }
        Ok(ObstructedMaze {
            rooms: RoomGrid::new(ROOM_SIZE, 3, 3)?,
            layout: Layout::Quarters {
                agent_room,
                quarters,
            },
            key_in_box,
            blocked,
            version,
            max_steps: max_steps(num_rooms_visited),
        })
    }

    /// A locked door on wall `k` of room (i, j), with its blocking ball if `blocked`.
    #[allow(clippy::too_many_arguments)]
    fn add_locked_door(
        &mut self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        (i, j): (usize, usize),
        k: usize,
        color: Color,
    ) -> Result<(), GenError> {
        self.rooms
            .add_door(world, rng, i, j, Some(k), Some(color), Some(true))?;
        if self.blocked {
            if let Some(p) = self.rooms.inside_door(i, j, k) {
                world.grid.set(p, Object::new(Kind::Ball, BLOCKING_BALL));
            }
        }
        Ok(())
    }

    /// The key of a `color` door, in a grey box if `key_in_box`, placed in room (i, j).
    fn add_key(
        &self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        (i, j): (usize, usize),
        color: Color,
    ) -> Result<(), GenError> {
        let key = Object::new(Kind::Key, color);
        let obj = if self.key_in_box {
            Object::boxed(BOX_COLOR, Some(key.as_contents()))
        } else {
            key
        };
        self.rooms.place_in_room(world, rng, i, j, obj).map(|_| ())
    }

    /// The blue ball, marked as the target, in room (i, j).
    fn add_target(
        &self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        (i, j): (usize, usize),
    ) -> Result<(), GenError> {
        let (_, pos) =
            self.rooms
                .add_object(world, rng, i, j, Some(Kind::Ball), Some(BALL_TO_FIND))?;
        if let Some(t) = world.grid.get_mut(pos) {
            t.target = true;
        }
        Ok(())
    }
}

fn max_steps(num_rooms_visited: u32) -> u32 {
    4 * num_rooms_visited * (ROOM_SIZE * ROOM_SIZE) as u32
}

impl Level for ObstructedMaze {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        self.rooms.generate(world, rng);
        let door_colors = rng.permutation(COLOR_NAMES);
        match self.layout {
            Layout::OneDoor => {
                self.add_locked_door(world, rng, (0, 0), 0, door_colors[0])?;
                self.add_key(world, rng, (0, 0), door_colors[0])?;
                self.add_target(world, rng, (1, 0))?;
                self.rooms.place_agent(world, rng, Some(0), Some(0))?;
            }
            Layout::Quarters {
                agent_room,
                quarters,
            } => {
                let sides = [(2, 1), (1, 2), (0, 1), (1, 0)];
                for (i, &side) in sides.iter().enumerate().take(quarters) {
                    self.rooms.add_door(
                        world,
                        rng,
                        1,
                        1,
                        Some(i),
                        Some(door_colors[i]),
                        Some(false),
                    )?;
                    let doors = [
                        ((i + 3) % 4, door_colors[(i + 5) % 6]),
                        ((i + 1) % 4, door_colors[(i + 1) % 6]),
                    ];
                    match self.version {
                        ObstructedMazeVersion::V0 => {
                            for (k, color) in doors {
                                self.add_locked_door(world, rng, side, k, color)?;
                                self.add_key(world, rng, side, color)?;
                            }
                        }
                        ObstructedMazeVersion::V1 => {
                            for (k, color) in doors {
                                self.add_locked_door(world, rng, side, k, color)?;
                            }
                            for (_, color) in doors {
                                self.add_key(world, rng, side, color)?;
                            }
                        }
                    }
                }
                let corners = [(2, 0), (2, 2), (0, 2), (0, 0)];
                let ball_room = rng.elem(&corners[..quarters]);
                self.add_target(world, rng, ball_room)?;
                self.rooms
                    .place_agent(world, rng, Some(agent_room.0), Some(agent_room.1))?;
            }
        }
        world.max_steps = self.max_steps;
        world.success = Success::PickupTarget;
        world.mission.clear();
        world.mission.push_str("pick up the blue ball");
        Ok(())
    }
}
