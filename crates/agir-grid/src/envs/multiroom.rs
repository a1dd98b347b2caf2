//! `MiniGrid-MultiRoom-*`: a chain of rooms joined by closed doors; the goal is in the last room.
//!
//! The exploration literature's N7-S4, N12-S10 and N4-S6 (RIDE, NovelD, AGAC) are not registered
//! by MiniGrid; they are `MultiRoomEnv(minNumRooms=N, maxNumRooms=N, maxRoomSize=S)` on the
//! default 25 x 25 grid, which is how agir builds them.

use crate::envs::Level;
use crate::generate::{
    accept_all, place_agent, place_obj, Area, GenError, GenRng, UNBOUNDED_TRIES,
};
use crate::grid::Pos;
use crate::object::{Color, DoorState, Object, COLOR_NAMES};
use crate::world::{GridWorld, Success};

/// Whole-layout draws after which the parameters are declared impossible (MiniGrid loops
/// forever); N12-S10, the hardest registered case, needs a few hundred on average.
const MAX_LAYOUT_TRIES: u32 = 200_000;

#[derive(Clone, Copy, Debug)]
struct Room {
    top: Pos,
    size: (i32, i32),
    entry_door: Pos,
}

/// MiniGrid's `MultiRoomEnv(minNumRooms, maxNumRooms, maxRoomSize, width=25, height=25)`.
#[derive(Clone, Debug)]
pub struct MultiRoom {
    min_rooms: usize,
    max_rooms: usize,
    max_room_size: i32,
    width: usize,
    height: usize,
    max_steps: u32,
    best: Vec<Room>,
    current: Vec<Room>,
}

impl MultiRoom {
    /// Between `min_rooms` and `max_rooms` rooms of 4 to `max_room_size` cells a side (walls
    /// included) on a `width x height` grid; `max_steps` defaults to `20 * max_rooms`.
    pub fn new(
        min_rooms: usize,
        max_rooms: usize,
        max_room_size: usize,
        width: usize,
        height: usize,
        max_steps: Option<u32>,
    ) -> Result<MultiRoom, GenError> {
        if min_rooms == 0 || min_rooms > max_rooms {
            return Err(GenError::Invalid(format!(
                "MultiRoom needs 1 <= min_rooms <= max_rooms, got {min_rooms}..={max_rooms}"
            )));
        }
        if max_room_size < 4 {
            return Err(GenError::Invalid(format!(
                "MultiRoom rooms are at least 4 cells wide: max_room_size {max_room_size} < 4"
            )));
        }
        if width < 6 || height < 6 {
            return Err(GenError::Invalid(format!(
                "MultiRoom needs a grid of at least 6 x 6, got {width} x {height}"
            )));
        }
        Ok(MultiRoom {
            min_rooms,
            max_rooms,
            max_room_size: max_room_size as i32,
            width,
            height,
            max_steps: max_steps.unwrap_or(20 * max_rooms as u32),
            best: Vec::with_capacity(max_rooms),
            current: Vec::with_capacity(max_rooms),
        })
    }

    /// The rooms of the last generated level, in chain order (the agent's first, the goal's
    /// last): each room's top-left corner and size, walls included.
    pub(crate) fn rooms(&self) -> impl Iterator<Item = (Pos, (i32, i32))> + '_ {
        self.best.iter().map(|r| (r.top, r.size))
    }

    /// MiniGrid's `_placeRoom`: tries to add a room whose entry door is `entry` on wall
    /// `entry_wall`, then the rest of the chain. Returns false only if this room did not fit.
    #[allow(clippy::too_many_arguments)]
    fn place_room(
        rooms: &mut Vec<Room>,
        rng: &mut GenRng,
        (w, h): (i32, i32),
        num_left: usize,
        max_size: i32,
        entry_wall: i32,
        entry: Pos,
    ) -> bool {
        let size_x = rng.int(4, max_size + 1);
        let size_y = rng.int(4, max_size + 1);
        let (top_x, top_y) = if rooms.is_empty() {
            (entry.x, entry.y)
        } else {
            match entry_wall {
                0 => (entry.x - size_x + 1, rng.int(entry.y - size_y + 2, entry.y)),
                1 => (rng.int(entry.x - size_x + 2, entry.x), entry.y - size_y + 1),
                2 => (entry.x, rng.int(entry.y - size_y + 2, entry.y)),
                _ => (rng.int(entry.x - size_x + 2, entry.x), entry.y),
            }
        };
        if top_x < 0 || top_y < 0 {
            return false;
        }
        // MiniGrid's bounds are asymmetric: '>' for x, '>=' for y.
        if top_x + size_x > w || top_y + size_y >= h {
            return false;
        }
        // The room we come from is not checked (it shares the door's wall).
        let previous = rooms.len().saturating_sub(1);
        for r in &rooms[..previous] {
            let non_overlap = top_x + size_x < r.top.x
                || r.top.x + r.size.0 <= top_x
                || top_y + size_y < r.top.y
                || r.top.y + r.size.1 <= top_y;
            if !non_overlap {
                return false;
            }
        }
        rooms.push(Room {
            top: Pos::new(top_x, top_y),
            size: (size_x, size_y),
            entry_door: entry,
        });
        if num_left == 1 {
            return true;
        }
        for _ in 0..8 {
            let walls: [i32; 3] = match entry_wall {
                0 => [1, 2, 3],
                1 => [0, 2, 3],
                2 => [0, 1, 3],
                _ => [0, 1, 2],
            };
            let exit_wall = rng.elem(&walls);
            let next_entry_wall = (exit_wall + 2) % 4;
            let exit = match exit_wall {
                0 => Pos::new(top_x + size_x - 1, top_y + rng.int(1, size_y - 1)),
                1 => Pos::new(top_x + rng.int(1, size_x - 1), top_y + size_y - 1),
                2 => Pos::new(top_x, top_y + rng.int(1, size_y - 1)),
                _ => Pos::new(top_x + rng.int(1, size_x - 1), top_y),
            };
            if Self::place_room(
                rooms,
                rng,
                (w, h),
                num_left - 1,
                max_size,
                next_entry_wall,
                exit,
            ) {
                break;
            }
        }
        true
    }
}

impl Level for MultiRoom {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let (w, h) = (self.width as i32, self.height as i32);
        let num_rooms = rng.int(self.min_rooms as i32, self.max_rooms as i32 + 1) as usize;
        self.best.clear();
        let mut layouts = 0u32;
        while self.best.len() < num_rooms {
            layouts += 1;
            if layouts > MAX_LAYOUT_TRIES {
                return Err(GenError::Invalid(format!(
                    "{num_rooms} rooms of at most {} cells do not fit in {} x {} after {MAX_LAYOUT_TRIES} layouts",
                    self.max_room_size, self.width, self.height
                )));
            }
            self.current.clear();
            // MiniGrid draws both coordinates of the first door with the width.
            let entry = Pos::new(rng.int(0, w - 2), rng.int(0, w - 2));
            Self::place_room(
                &mut self.current,
                rng,
                (w, h),
                num_rooms,
                self.max_room_size,
                2,
                entry,
            );
            if self.current.len() > self.best.len() {
                std::mem::swap(&mut self.best, &mut self.current);
            }
        }
        world.grid.reset(self.width, self.height);
        let mut prev_color: Option<Color> = None;
        for (idx, room) in self.best.iter().enumerate() {
            let (tx, ty) = (room.top.x, room.top.y);
            let (sx, sy) = room.size;
            for i in 0..sx {
                world.grid.set(Pos::new(tx + i, ty), Object::WALL);
                world.grid.set(Pos::new(tx + i, ty + sy - 1), Object::WALL);
            }
            for j in 0..sy {
                world.grid.set(Pos::new(tx, ty + j), Object::WALL);
                world.grid.set(Pos::new(tx + sx - 1, ty + j), Object::WALL);
            }
            if idx > 0 {
                let mut choices = [Color::Red; 6];
                let mut n = 0;
                for c in COLOR_NAMES {
                    if Some(c) != prev_color {
                        choices[n] = c;
                        n += 1;
                    }
                }
                let color = rng.elem(&choices[..n]);
                world
                    .grid
                    .set(room.entry_door, Object::door(color, DoorState::Closed));
                prev_color = Some(color);
            }
        }
        let first = self.best[0];
        let last = self.best[self.best.len() - 1];
        place_agent(
            world,
            rng,
            Area {
                top: first.top,
                size: first.size,
            },
            true,
            UNBOUNDED_TRIES,
        )?;
        place_obj(
            world,
            rng,
            Some(Object::GOAL),
            Area {
                top: last.top,
                size: last.size,
            },
            &accept_all,
            UNBOUNDED_TRIES,
        )?;
        world.max_steps = self.max_steps;
        world.see_through_walls = false;
        world.success = Success::ReachGoal;
        world.mission.clear();
        world
            .mission
            .push_str("traverse the rooms to get to the goal");
        Ok(())
    }
}
