//! ForbiddenRooms, the DQN-F maze (thesis ch. 2.5.1; the authors' `SafeCrossing(size=7,
//! obstacle_type="none")`): reach the green goal from a random start in a room whose floor colour
//! says which of `k` copies of {left, right, forward} is valid. A wrong copy is rejected: the
//! state is unchanged, the reward is 0 and the feedback says `rejected`. The agent sees the last 3
//! frames; episodes last at most 200 steps.

use agir_core::wrappers::{ActionDuplication, FrameStack, TimeLimit};
use agir_core::{ActionSpace, Env, ObservationSpace, SpaceError, Step};

use crate::envs::{GridEnv, Level};
use crate::generate::{place_agent, Area, GenError, GenRng, UNBOUNDED_TRIES};
use crate::grid::Pos;
use crate::object::{Color, Kind, Object};
use crate::world::{GridAction, GridWorld, Success};

/// The floor colour of each room type, in copy order (green is the goal's).
pub const ZONE_COLORS: [Color; 5] = [
    Color::Red,
    Color::Blue,
    Color::Purple,
    Color::Yellow,
    Color::Grey,
];

/// The base actions that are duplicated: left, right, forward.
pub const BASE_ACTIONS: [GridAction; 3] =
    [GridAction::Left, GridAction::Right, GridAction::Forward];

/// The largest room: far above any maze an agent learns in, and a grid small enough to
/// allocate (a size of 100000 would ask for 10^10 cells).
pub const MAX_SIZE: usize = 255;

/// The layout: a `size x size` walled room floored with the colour of a room type drawn per
/// episode, the goal in the bottom-right corner, the agent anywhere else facing anywhere.
///
/// The authors cycle the room type with the reset count (`n_reset % k`); agir draws it uniformly
/// from the episode seed, which gives the same marginal distribution and keeps `reset(seed)` a
/// function of the seed alone.
#[derive(Clone, Debug)]
pub struct ForbiddenRoomsLevel {
    size: usize,
    zones: usize,
    max_steps: u32,
}

impl ForbiddenRoomsLevel {
    /// A `size x size` room (walls included, 4 to [`MAX_SIZE`]) with `zones` room types
    /// (1..=5).
    pub fn new(size: usize, zones: usize, max_steps: u32) -> Result<Self, GenError> {
        if !(4..=MAX_SIZE).contains(&size) {
            return Err(GenError::Invalid(format!(
                "ForbiddenRooms needs 4 <= size <= {MAX_SIZE} (the thesis: 7), got {size}"
            )));
        }
        if !(1..=ZONE_COLORS.len()).contains(&zones) {
            return Err(GenError::Invalid(format!(
                "ForbiddenRooms has 1 to {} room types (one floor colour each), got {zones}",
                ZONE_COLORS.len()
            )));
        }
        Ok(ForbiddenRoomsLevel {
            size,
            zones,
            max_steps,
        })
    }
}

impl Level for ForbiddenRoomsLevel {
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError> {
        let s = self.size as i32;
        let zone = rng.int(0, self.zones as i32) as usize;
        world.grid.reset(self.size, self.size);
        world.grid.wall_rect(0, 0, s, s);
        world.grid.set(Pos::new(s - 2, s - 2), Object::GOAL);
        // The agent is placed before the floor is laid: `place_obj` only picks empty cells.
        place_agent(world, rng, Area::all(world), true, UNBOUNDED_TRIES)?;
        let floor = Object::new(Kind::Floor, ZONE_COLORS[zone]);
        for y in 1..s - 1 {
            for x in 1..s - 1 {
                let p = Pos::new(x, y);
                if world.grid.is_empty_at(p) {
                    world.grid.set(p, floor);
                }
            }
        }
        world.max_steps = self.max_steps;
        world.see_through_walls = false;
        world.success = Success::ReachGoal;
        world.mission.clear();
        world.mission.push_str("get to the green goal square");
        Ok(())
    }
}

/// The room type the agent stands in: the index of its floor colour in [`ZONE_COLORS`].
pub fn zone(env: &GridEnv) -> u32 {
    let w = env.world();
    w.grid
        .get(w.agent_pos)
        .and_then(|c| {
            ZONE_COLORS
                .iter()
                .position(|&z| c.kind == Kind::Floor && z == c.color)
        })
        .map_or(0, |z| z as u32)
}

type Duplicated = ActionDuplication<GridEnv, fn(&GridEnv) -> u32>;

/// The DQN-F maze as an environment: `3 k` actions (copy-major: action `c * 3 + b` is copy `c` of
/// left/right/forward), observations `[frames, V, V, 3]`.
pub struct ForbiddenRooms {
    env: TimeLimit<FrameStack<Duplicated>>,
}

impl ForbiddenRooms {
    /// The thesis' maze: 7 x 7, k = 5, 3 frames, 200 steps.
    pub fn thesis() -> ForbiddenRooms {
        ForbiddenRooms::new(7, 5, 3, 200).expect("the thesis parameters are valid")
    }

    /// A `size x size` maze with `zones` room types, `frames` stacked frames and at most
    /// `max_steps` steps (rejected ones included).
    pub fn new(
        size: usize,
        zones: usize,
        frames: usize,
        max_steps: u32,
    ) -> Result<ForbiddenRooms, GenError> {
        let invalid = |e: SpaceError| GenError::Invalid(e.to_string());
        let level = ForbiddenRoomsLevel::new(size, zones, max_steps)?;
        let grid = GridEnv::new(Box::new(level))?;
        let base = BASE_ACTIONS.iter().map(|&a| a as u32).collect();
        let dup = ActionDuplication::new(grid, base, zones as u32, zone as fn(&GridEnv) -> u32)
            .map_err(invalid)?;
        let stacked = FrameStack::new(dup, frames).map_err(invalid)?;
        Ok(ForbiddenRooms {
            env: TimeLimit::new(stacked, u64::from(max_steps)).map_err(invalid)?,
        })
    }

    /// The grid environment inside (its world is the full state).
    pub fn grid(&self) -> &GridEnv {
        self.env.inner().inner().inner()
    }

    /// The copy of the base actions that is valid now.
    pub fn valid_copy(&self) -> u32 {
        self.env.inner().inner().valid_copy()
    }
}

impl Env for ForbiddenRooms {
    type Obs = u8;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        self.env.action_space()
    }

    fn observation_space(&self) -> ObservationSpace {
        self.env.observation_space()
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.env.reset(seed, obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        self.env.check_action(action)
    }

    fn step(&mut self, action: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        self.env.step(action, obs)
    }

    fn action_mask(&self, mask: &mut [bool]) -> bool {
        self.env.action_mask(mask)
    }
}
