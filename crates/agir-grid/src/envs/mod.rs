//! The environments: MiniGrid's layout generators, each a [`Level`], and [`GridEnv`], the
//! [`agir_core::Env`] that plays them.

pub mod amigo;
pub mod ballpit;
pub mod color_maze;
mod doorkey;
mod empty;
pub mod fetch_attr;
pub mod forbidden_rooms;
mod keycorridor;
mod lavagap;
mod multiroom;
mod obstructed_maze;
pub mod playground;
pub mod registry;
pub mod rewardless;
mod roomgrid;

pub use amigo::AmigoEnv;
pub use ballpit::{BallPit, Distractors};
pub use color_maze::ColorMaze;
pub use doorkey::DoorKey;
pub use empty::Empty;
pub use fetch_attr::{FetchAttr, FetchAttrConfig, FetchAttrError, FetchObject};
pub use forbidden_rooms::{ForbiddenRooms, ForbiddenRoomsLevel};
pub use keycorridor::KeyCorridor;
pub use lavagap::LavaGap;
pub use multiroom::MultiRoom;
pub use obstructed_maze::{ObstructedMaze, ObstructedMazeVersion};
pub use playground::Playground;
pub use registry::{lookup, make, EnvInfo, MakeError, UnknownEnv, ENVS};
pub use rewardless::Rewardless;

use agir_core::{env::check_discrete, ActionSpace, DType, Env, ObservationSpace, SpaceError, Step};

use crate::generate::{GenError, GenRng};
use crate::observe::{ViewScratch, MAX_VIEW_SIZE};
use crate::world::{GridAction, GridWorld};

/// A layout generator: writes a new initial state into a world (grid, agent, mission, limits).
pub trait Level: Send + Sync {
    /// Generates a level. A [`GenError::Rejection`] means this draw failed and generation is
    /// retried from the current state of the stream.
    fn generate(&mut self, world: &mut GridWorld, rng: &mut GenRng) -> Result<(), GenError>;
}

/// A fixed initial state: every reset starts from it (loaded traces, hand-designed levels).
#[derive(Clone, Debug)]
pub struct FixedLevel(pub GridWorld);

impl Level for FixedLevel {
    fn generate(&mut self, world: &mut GridWorld, _: &mut GenRng) -> Result<(), GenError> {
        world.clone_from(&self.0);
        world.step_count = 0;
        Ok(())
    }
}

/// Draws after which a generator that keeps failing is reported as broken: far above the
/// handful any valid parameter set needs.
const MAX_GENERATION_ATTEMPTS: u32 = 1000;

/// A MiniGrid environment: a [`Level`] generator and the state of the current episode.
///
/// Actions are MiniGrid's indices `0..7` (left, right, forward, pickup, drop, toggle, done);
/// observations are the `V x V x 3` egocentric image, indexed `[x][y][channel]`; `reset(seed)`
/// seeds the layout generator.
pub struct GridEnv {
    level: Box<dyn Level>,
    world: GridWorld,
    view_size: usize,
    scratch: ViewScratch,
}

impl GridEnv {
    /// An environment generating levels with `level`. Fails if the generator cannot produce a
    /// level (checked on one draw).
    pub fn new(level: Box<dyn Level>) -> Result<GridEnv, GenError> {
        let mut env = GridEnv {
            level,
            world: GridWorld::new(1, 1),
            view_size: 7,
            scratch: ViewScratch::default(),
        };
        env.generate(0)?;
        Ok(env)
    }

    /// An environment whose every episode starts from `world`.
    pub fn from_world(world: GridWorld) -> GridEnv {
        GridEnv {
            view_size: world.view_size,
            world: world.clone(),
            level: Box::new(FixedLevel(world)),
            scratch: ViewScratch::default(),
        }
    }

    /// Sets the side of the egocentric view (odd, 3 to [`MAX_VIEW_SIZE`]; MiniGrid's default is 7).
    pub fn with_view_size(mut self, view_size: usize) -> Result<GridEnv, SpaceError> {
        if view_size < 3 || view_size.is_multiple_of(2) || view_size > MAX_VIEW_SIZE {
            return Err(SpaceError::Invalid(format!(
                "the view size must be odd, from 3 to {MAX_VIEW_SIZE}, got {view_size}"
            )));
        }
        self.view_size = view_size;
        self.world.view_size = view_size;
        Ok(self)
    }

    /// The state of the current episode.
    pub fn world(&self) -> &GridWorld {
        &self.world
    }

    /// The state of the current episode, mutably (for scripted scenarios and tests).
    pub fn world_mut(&mut self) -> &mut GridWorld {
        &mut self.world
    }

    /// Generates the level of `seed` without observing it.
    pub fn generate(&mut self, seed: u64) -> Result<(), GenError> {
        let mut rng = GenRng::new(seed);
        let mut attempts = 0;
        loop {
            self.world.agent_pos = crate::grid::Pos::NONE;
            self.world.agent_dir = 0;
            self.world.carrying = None;
            match self.level.generate(&mut self.world, &mut rng) {
                Ok(()) => break,
                Err(GenError::Rejection(_)) if attempts < MAX_GENERATION_ATTEMPTS => attempts += 1,
                Err(e) => return Err(e),
            }
        }
        self.world.carrying = None;
        self.world.step_count = 0;
        self.world.view_size = self.view_size;
        Ok(())
    }

    /// Writes the observation of the current state into `obs`.
    pub fn observe(&mut self, obs: &mut [u8]) {
        self.world.observe_into(&mut self.scratch, obs);
    }

    /// Applies a typed action, writing the next observation into `obs`.
    pub fn step_action(&mut self, action: GridAction, obs: &mut [u8]) -> Step {
        let step = self.world.step(action);
        self.observe(obs);
        step
    }
}

impl Env for GridEnv {
    type Obs = u8;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete { n: 7 }
    }

    fn observation_space(&self) -> ObservationSpace {
        ObservationSpace::new(vec![self.view_size, self.view_size, 3], DType::U8)
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        // `new` checked that the generator works; a later failure would be a generator bug.
        if let Err(e) = self.generate(seed) {
            panic!("level generation failed for seed {seed}: {e}");
        }
        self.observe(obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        check_discrete(*action, 7)
    }

    fn step(&mut self, action: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        let a = GridAction::from_index(*action).ok_or(SpaceError::OutOfRange {
            index: u64::from(*action),
            n: 7,
        })?;
        Ok(self.step_action(a, obs))
    }
}
