//! `MiniGrid-ColorMaze-v0` (agir; thesis ch. 3.6.3, "ColorMaze"): a variation of
//! ObstructedMaze-2Dlh where four open rooms with coloured floors lie between the agent and the
//! boxes.
//!
//! The thesis says: a sequence of open rooms without doors between them, with coloured floors
//! whose colours are drawn per episode; a distractor room at the beginning, leading to nothing;
//! then two boxes, one hiding a key; a locked door leading to the blue ball, to be picked up
//! within 576 steps. It gives no code, so agir fixes the layout as one row of seven
//! `RoomGrid` rooms of side 6 (ObstructedMaze's room size), a 36 x 6 grid:
//!
//! ```text
//!  col:   0          1      2      3      4      5          6
//!      distractor | C1  ->  C2  ->  C3  ->  C4 | boxes  [L]  ball
//!      (plain)      (start)                      (2 grey)    (blue)
//! ```
//!
//! - room 0, the distractor: a plain empty room, open onto C1 and nothing else;
//! - rooms 1 to 4, C1..C4: every floor cell is a floor tile of the room's colour; the four
//!   colours are the first four of a random permutation of MiniGrid's six colours, so they
//!   differ from each other and change every episode; the agent starts in C1;
//! - room 5: two grey boxes, one hiding the key of the locked door, the other empty; neither is
//!   next to the room's opening or its door, and the room's free cells stay connected, so the way
//!   is never obstructed (the "h" of 2Dlh, not the "b");
//! - room 6: the blue ball, the target, behind a locked door of a random colour between rooms 5
//!   and 6.
//!
//! Neighbouring rooms 0..5 are joined by openings: the cell `RoomGrid` draws for a door on their
//! shared wall is left empty (no door, no floor tile), so each room keeps its walls and the
//! sequence reads as distinct rooms. Success is ObstructedMaze's: a pickup after which the agent
//! carries the blue ball, rewarded `1 - 0.9 t / 576`.
//!
//! Generation order (all draws from the episode's stream): `RoomGrid`'s door positions, the
//! floor-colour permutation, the locked door's colour, the key's box then the empty box (each a
//! uniform free cell inside room 5's walls, not next to its opening or door, leaving the room's
//! free cells connected), the ball (a uniform
//! cell inside room 6's walls), the agent (a uniform cell inside C1's walls, random direction);
//! the floors are laid last, under the agent too, since MiniGrid's placement treats floor tiles
//! as occupied. Everything is placed inside the rooms' walls, never on an opening.

use crate::envs::roomgrid::{reject_next_to, RoomGrid};
use crate::envs::Level;
use crate::generate::{place_agent, place_obj, Area, GenError, GenRng};
use crate::grid::Pos;
use crate::object::{Color, Kind, Object, COLOR_NAMES};
use crate::world::{GridWorld, Success};

/// The rooms' side, walls included (ObstructedMaze's).
const ROOM_SIZE: usize = 6;
/// Rooms in the row.
const COLS: usize = 7;
/// The column of the first coloured room.
pub const FIRST_COLORED_ROOM: usize = 1;
/// How many coloured rooms there are.
pub const COLORED_ROOMS: usize = 4;
/// The column of the room with the boxes.
pub const BOX_ROOM: usize = 5;
/// The column of the room with the ball.
pub const BALL_ROOM: usize = 6;
/// The episode length: ObstructedMaze-2Dlh's `4 * 4 * 36`.
pub const COLOR_MAZE_MAX_STEPS: u32 = 576;
/// The boxes' colour (ObstructedMaze's).
const BOX_COLOR: Color = Color::Grey;

/// The ColorMaze level: see the module documentation for the layout.
#[derive(Clone, Debug)]
pub struct ColorMaze {
    rooms: RoomGrid,
}

impl ColorMaze {
    /// The thesis' ColorMaze.
    pub fn new() -> ColorMaze {
        ColorMaze {
            rooms: RoomGrid::new(ROOM_SIZE, 1, COLS).expect("valid fixed room grid"),
        }
    }

    /// The cells inside the walls of room `i`.
    fn interior(&self, i: usize) -> Area {
        let top = self.rooms.room(i, 0).top;
        Area {
            top: Pos::new(top.x + 1, top.y + 1),
            size: (ROOM_SIZE as i32 - 2, ROOM_SIZE as i32 - 2),
        }
    }

    /// Opens the shared wall between room `i` and room `i + 1` at its drawn door position.
    fn open(&mut self, world: &mut GridWorld, i: usize) {
        let a = self.rooms.index(i, 0);
        let b = self.rooms.index(i + 1, 0);
        if let Some(p) = self.rooms.rooms[a].door_pos[0] {
            world.grid.set(p, Object::EMPTY);
        }
        self.rooms.rooms[a].doors[0] = true;
        self.rooms.rooms[b].doors[2] = true;
    }
}

impl Default for ColorMaze {
    fn default() -> ColorMaze {
        ColorMaze::new()
    }
}

fn adjacent(a: Pos, b: Pos) -> bool {
    (a.x - b.x).abs() + (a.y - b.y).abs() == 1
}

/// Whether the free cells of `area` (a room's inside) stay connected with `blocked` filled.
fn free_cells_connected(world: &GridWorld, area: Area, blocked: Pos) -> bool {
    const N: usize = (ROOM_SIZE - 2) * (ROOM_SIZE - 2);
    let (w, h) = (area.size.0 as usize, area.size.1 as usize);
    debug_assert!(w * h <= N);
    let at = |i: usize| Pos::new(area.top.x + (i % w) as i32, area.top.y + (i / w) as i32);
    let free = |i: usize| at(i) != blocked && world.grid.is_empty_at(at(i));
    let total = (0..w * h).filter(|&i| free(i)).count();
    let Some(start) = (0..w * h).find(|&i| free(i)) else {
        return true;
    };
    let (mut seen, mut stack, mut top) = ([false; N], [0usize; N], 1);
    seen[start] = true;
    stack[0] = start;
    let mut count = 1;
    while top > 0 {
        top -= 1;
        let i = stack[top];
        let (x, y) = (i % w, i / w);
        let next = [
            (x + 1 < w).then(|| i + 1),
            (x > 0).then(|| i - 1),
            (y + 1 < h).then(|| i + w),
            (y > 0).then(|| i - w),
        ];
        for n in next.into_iter().flatten() {
            if !seen[n] && free(n) {
                seen[n] = true;
                stack[top] = n;
                top += 1;
                count += 1;
            }
        }
    }
    count == total
}

impl Level for ColorMaze {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        self.rooms.generate(world, rng);
        let floor_colors = rng.permutation(COLOR_NAMES);
        let door_color = rng.color();
        for i in 0..BOX_ROOM {
            self.open(world, i);
        }
        let (_, door) = self.rooms.add_door(
            world,
            rng,
            BOX_ROOM,
            0,
            Some(0),
            Some(door_color),
            Some(true),
        )?;
        let entry = self.rooms.room(BOX_ROOM, 0).door_pos[2].unwrap_or(Pos::NONE);
        let key = Object::new(Kind::Key, door_color);
        let area = self.interior(BOX_ROOM);
        for contents in [Some(key.as_contents()), None] {
            place_obj(
                world,
                rng,
                Some(Object::boxed(BOX_COLOR, contents)),
                area,
                &|w, p| {
                    reject_next_to(w, p)
                        || adjacent(p, entry)
                        || adjacent(p, door)
                        || !free_cells_connected(w, area, p)
                },
                1000,
            )?;
        }
        let mut ball = Object::new(Kind::Ball, Color::Blue);
        ball.target = true;
        place_obj(
            world,
            rng,
            Some(ball),
            self.interior(BALL_ROOM),
            &reject_next_to,
            1000,
        )?;
        // Inside C1's walls. C1 holds no object and no door, so the agent always faces a free
        // cell or a wall, as `RoomGrid.place_agent` requires.
        place_agent(world, rng, self.interior(FIRST_COLORED_ROOM), true, 1000)?;
        let s = ROOM_SIZE as i32;
        for (k, &color) in floor_colors.iter().take(COLORED_ROOMS).enumerate() {
            let top = self.rooms.room(FIRST_COLORED_ROOM + k, 0).top;
            for y in top.y + 1..top.y + s - 1 {
                for x in top.x + 1..top.x + s - 1 {
                    let p = Pos::new(x, y);
                    if world.grid.is_empty_at(p) {
                        world.grid.set(p, Object::new(Kind::Floor, color));
                    }
                }
            }
        }
        world.max_steps = COLOR_MAZE_MAX_STEPS;
        world.success = Success::PickupTarget;
        world.mission.clear();
        world.mission.push_str("pick up the blue ball");
        Ok(())
    }
}
