//! MiniGrid's `RoomGrid`: a grid of equal square rooms sharing their walls, the base of
//! KeyCorridor and ObstructedMaze.

use crate::generate::{place_agent, place_obj, Area, GenError, GenRng};
use crate::grid::{Pos, DIR_TO_VEC};
use crate::object::{Color, DoorState, Kind, Object, COLOR_NAMES};
use crate::world::GridWorld;

/// One room of the grid. Wall indices are 0 right, 1 down, 2 left, 3 up.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Room {
    pub top: Pos,
    pub size: i32,
    /// Where the door on each wall goes (drawn at generation; `None` on the outer walls).
    pub door_pos: [Option<Pos>; 4],
    /// The room behind each wall.
    pub neighbors: [Option<usize>; 4],
    /// Whether each wall has a door or was removed (MiniGrid's truthy `room.doors[k]`).
    pub doors: [bool; 4],
    /// MiniGrid's `room.locked`: set by the last `add_door` on this room.
    pub locked: bool,
}

/// The rooms of a `RoomGrid` and its helpers.
#[derive(Clone, Debug)]
pub(crate) struct RoomGrid {
    pub room_size: i32,
    pub rows: usize,
    pub cols: usize,
    pub rooms: Vec<Room>,
    /// Scratch of `connect_all`'s reachability search, kept to avoid allocating per reset.
    reach: Vec<bool>,
    stack: Vec<usize>,
}

/// MiniGrid's `reject_next_to`: the agent's cell and its four neighbours.
pub(crate) fn reject_next_to(world: &GridWorld, p: Pos) -> bool {
    (p.x - world.agent_pos.x).abs() + (p.y - world.agent_pos.y).abs() < 2
}

impl RoomGrid {
    pub fn new(room_size: usize, rows: usize, cols: usize) -> Result<RoomGrid, GenError> {
        if room_size < 3 || rows == 0 || cols == 0 {
            return Err(GenError::Invalid(format!(
                "a room grid needs room_size >= 3 and at least one row and column, got size {room_size}, {rows} x {cols}"
            )));
        }
        Ok(RoomGrid {
            room_size: room_size as i32,
            rows,
            cols,
            rooms: Vec::with_capacity(rows * cols),
            reach: vec![false; rows * cols],
            stack: Vec::with_capacity(4 * rows * cols),
        })
    }

    pub fn width(&self) -> usize {
        (self.room_size as usize - 1) * self.cols + 1
    }

    pub fn height(&self) -> usize {
        (self.room_size as usize - 1) * self.rows + 1
    }

    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.cols + i
    }

    pub fn room(&self, i: usize, j: usize) -> &Room {
        &self.rooms[self.index(i, j)]
    }

    pub fn area(&self, i: usize, j: usize) -> Area {
        let r = self.room(i, j);
        Area {
            top: r.top,
            size: (r.size, r.size),
        }
    }

    /// MiniGrid's `room_from_pos`.
    pub fn room_from_pos(&self, p: Pos) -> usize {
        let s = self.room_size - 1;
        let i = ((p.x / s) as usize).min(self.cols - 1);
        let j = ((p.y / s) as usize).min(self.rows - 1);
        self.index(i, j)
    }

    /// `RoomGrid._gen_grid`: walls, door positions (drawn row by row), provisional agent.
    pub fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) {
        let s = self.room_size;
        world.grid.reset(self.width(), self.height());
        self.rooms.clear();
        for j in 0..self.rows {
            for i in 0..self.cols {
                let top = Pos::new(i as i32 * (s - 1), j as i32 * (s - 1));
                world.grid.wall_rect(top.x, top.y, s, s);
                self.rooms.push(Room {
                    top,
                    size: s,
                    ..Room::default()
                });
            }
        }
        for j in 0..self.rows {
            for i in 0..self.cols {
                let idx = self.index(i, j);
                let top = self.rooms[idx].top;
                let (x_l, y_l) = (top.x + 1, top.y + 1);
                let (x_m, y_m) = (top.x + s - 1, top.y + s - 1);
                if i + 1 < self.cols {
                    self.rooms[idx].neighbors[0] = Some(self.index(i + 1, j));
                    self.rooms[idx].door_pos[0] = Some(Pos::new(x_m, rng.int(y_l, y_m)));
                }
                if j + 1 < self.rows {
                    self.rooms[idx].neighbors[1] = Some(self.index(i, j + 1));
                    self.rooms[idx].door_pos[1] = Some(Pos::new(rng.int(x_l, x_m), y_m));
                }
                if i > 0 {
                    let n = self.index(i - 1, j);
                    self.rooms[idx].neighbors[2] = Some(n);
                    self.rooms[idx].door_pos[2] = self.rooms[n].door_pos[0];
                }
                if j > 0 {
                    let n = self.index(i, j - 1);
                    self.rooms[idx].neighbors[3] = Some(n);
                    self.rooms[idx].door_pos[3] = self.rooms[n].door_pos[1];
                }
            }
        }
        world.agent_pos = Pos::new(
            (self.cols as i32 / 2) * (s - 1) + s / 2,
            (self.rows as i32 / 2) * (s - 1) + s / 2,
        );
        world.agent_dir = 0;
        world.see_through_walls = false;
    }

    /// `RoomGrid.place_in_room`: a free cell of room (i, j) not next to the agent, 1000 tries.
    pub fn place_in_room(
        &self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        i: usize,
        j: usize,
        obj: Object,
    ) -> Result<Pos, GenError> {
        place_obj(
            world,
            rng,
            Some(obj),
            self.area(i, j),
            &reject_next_to,
            1000,
        )
    }

    /// `RoomGrid.add_object(i, j, kind, color)`: a random kind among key/ball/box when `None`,
    /// then a random colour when `None`.
    pub fn add_object(
        &self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        i: usize,
        j: usize,
        kind: Option<Kind>,
        color: Option<Color>,
    ) -> Result<(Object, Pos), GenError> {
        let kind = kind.unwrap_or_else(|| rng.elem(&[Kind::Key, Kind::Ball, Kind::Box]));
        let color = color.unwrap_or_else(|| rng.color());
        let obj = if kind == Kind::Box {
            Object::boxed(color, None)
        } else {
            Object::new(kind, color)
        };
        Ok((obj, self.place_in_room(world, rng, i, j, obj)?))
    }

    /// `RoomGrid.add_door`: a closed (or locked) door on wall `door_idx` of room (i, j), a random
    /// wall with a neighbour and no door when `None`, random colour and lock when `None`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_door(
        &mut self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        i: usize,
        j: usize,
        door_idx: Option<usize>,
        color: Option<Color>,
        locked: Option<bool>,
    ) -> Result<(Object, Pos), GenError> {
        let idx = self.index(i, j);
        let k = match door_idx {
            Some(k) => k,
            None => {
                let room = &self.rooms[idx];
                if !(0..4).any(|k| room.neighbors[k].is_some() && !room.doors[k]) {
                    return Err(GenError::Invalid(format!(
                        "room ({i}, {j}) has no wall left for a door"
                    )));
                }
                loop {
                    let k = rng.int(0, 4) as usize;
                    if room.neighbors[k].is_some() && !room.doors[k] {
                        break k;
                    }
                }
            }
        };
        let color = color.unwrap_or_else(|| rng.color());
        let locked = locked.unwrap_or_else(|| rng.bool());
        let (Some(pos), Some(n)) = (self.rooms[idx].door_pos[k], self.rooms[idx].neighbors[k])
        else {
            return Err(GenError::Invalid(format!(
                "room ({i}, {j}) has no neighbour on wall {k}"
            )));
        };
        if self.rooms[idx].doors[k] {
            return Err(GenError::Invalid(format!(
                "room ({i}, {j}) already has a door on wall {k}"
            )));
        }
        self.rooms[idx].locked = locked;
        let state = if locked {
            DoorState::Locked
        } else {
            DoorState::Closed
        };
        let door = Object::door(color, state);
        world.grid.set(pos, door);
        self.rooms[idx].doors[k] = true;
        self.rooms[n].doors[(k + 2) % 4] = true;
        Ok((door, pos))
    }

    /// `RoomGrid.remove_wall`: empties the inner cells of wall `k` of room (i, j).
    pub fn remove_wall(&mut self, world: &mut GridWorld, i: usize, j: usize, k: usize) {
        let idx = self.index(i, j);
        let Room { top, size, .. } = self.rooms[idx];
        let Some(n) = self.rooms[idx].neighbors[k] else {
            return;
        };
        for t in 1..size - 1 {
            let p = match k {
                0 => Pos::new(top.x + size - 1, top.y + t),
                1 => Pos::new(top.x + t, top.y + size - 1),
                2 => Pos::new(top.x, top.y + t),
                _ => Pos::new(top.x + t, top.y),
            };
            world.grid.set(p, Object::EMPTY);
        }
        self.rooms[idx].doors[k] = true;
        self.rooms[n].doors[(k + 2) % 4] = true;
    }

    /// `RoomGrid.place_agent(i, j)`: a free cell of the room (random room when `None`), random
    /// direction, redrawn until the agent does not face a door or an object.
    pub fn place_agent(
        &self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        i: Option<usize>,
        j: Option<usize>,
    ) -> Result<Pos, GenError> {
        let i = i.unwrap_or_else(|| rng.int(0, self.cols as i32) as usize);
        let j = j.unwrap_or_else(|| rng.int(0, self.rows as i32) as usize);
        let area = self.area(i, j);
        for _ in 0..crate::generate::UNBOUNDED_TRIES {
            place_agent(world, rng, area, true, 1000)?;
            let front = world
                .grid
                .get(world.front_pos())
                .copied()
                .unwrap_or(Object::WALL);
            if front.is_empty() || front.kind == Kind::Wall {
                return Ok(world.agent_pos);
            }
        }
        Err(GenError::Rejection(
            "no start cell facing a free cell or a wall",
        ))
    }

    /// `RoomGrid.connect_all`: random closed, unlocked doors between rooms until every room is
    /// reachable from the agent's (locks ignored); never on a locked room.
    pub fn connect_all(
        &mut self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        door_colors: &[Color],
    ) -> Result<(), GenError> {
        let start = self.room_from_pos(world.agent_pos);
        let mut reach = std::mem::take(&mut self.reach);
        let mut stack = std::mem::take(&mut self.stack);
        let result = self.connect_from(world, rng, door_colors, start, &mut reach, &mut stack);
        self.reach = reach;
        self.stack = stack;
        result
    }

    fn connect_from(
        &mut self,
        world: &mut GridWorld,
        rng: &mut GenRng,
        door_colors: &[Color],
        start: usize,
        reach: &mut [bool],
        stack: &mut Vec<usize>,
    ) -> Result<(), GenError> {
        let total = self.rows * self.cols;
        for _ in 0..=5000 {
            reach.fill(false);
            stack.clear();
            stack.push(start);
            let mut count = 0;
            while let Some(r) = stack.pop() {
                if reach[r] {
                    continue;
                }
                reach[r] = true;
                count += 1;
                for k in 0..4 {
                    if self.rooms[r].doors[k] {
                        if let Some(n) = self.rooms[r].neighbors[k] {
                            stack.push(n);
                        }
                    }
                }
            }
            if count == total {
                return Ok(());
            }
            let i = rng.int(0, self.cols as i32) as usize;
            let j = rng.int(0, self.rows as i32) as usize;
            let k = rng.int(0, 4) as usize;
            let room = self.rooms[self.index(i, j)];
            let (Some(_), Some(n)) = (room.door_pos[k], room.neighbors[k]) else {
                continue;
            };
            if room.doors[k] || room.locked || self.rooms[n].locked {
                continue;
            }
            let color = rng.elem(door_colors);
            self.add_door(world, rng, i, j, Some(k), Some(color), Some(false))?;
        }
        Err(GenError::Rejection(
            "connect_all did not connect every room",
        ))
    }

    /// The cell inside room (i, j) in front of its door on wall `k` (ObstructedMaze's blocking
    /// ball goes there).
    pub fn inside_door(&self, i: usize, j: usize, k: usize) -> Option<Pos> {
        let p = self.room(i, j).door_pos[k]?;
        let (dx, dy) = DIR_TO_VEC[k];
        Some(Pos::new(p.x - dx, p.y - dy))
    }
}

/// Every colour, in MiniGrid's sampling order.
pub(crate) const ALL_COLORS: [Color; 6] = COLOR_NAMES;
