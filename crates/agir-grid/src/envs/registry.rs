//! Every environment id agir knows, MiniGrid's names, with a one-line description.

use thiserror::Error;

use super::{BallPit, ColorMaze, Distractors, Playground};
use super::{
    DoorKey, Empty, GridEnv, KeyCorridor, LavaGap, Level, MultiRoom, ObstructedMaze,
    ObstructedMazeVersion::{self, V0, V1},
};
use crate::generate::GenError;
use crate::grid::Pos;

/// A registered environment.
pub struct EnvInfo {
    /// MiniGrid's id, e.g. `MiniGrid-DoorKey-8x8-v0`.
    pub id: &'static str,
    /// One line saying what the level is.
    pub description: &'static str,
    /// Builds the level generator.
    pub level: fn() -> Result<Box<dyn Level>, GenError>,
}

/// An id that is not registered, with the closest registered ones.
#[derive(Debug, Error)]
#[error("unknown environment `{id}`; closest: {}. `agir envs` lists them all", .closest.join(", "))]
pub struct UnknownEnv {
    /// The id asked for.
    pub id: String,
    /// The closest registered ids.
    pub closest: Vec<&'static str>,
}

fn boxed<L: Level + 'static>(l: Result<L, GenError>) -> Result<Box<dyn Level>, GenError> {
    l.map(|l| Box::new(l) as Box<dyn Level>)
}

fn empty(size: usize, random: bool) -> Result<Box<dyn Level>, GenError> {
    boxed(Empty::new(size, (!random).then_some((Pos::new(1, 1), 0))))
}

fn multiroom(n: usize, s: usize) -> Result<Box<dyn Level>, GenError> {
    boxed(MultiRoom::new(n, n, s, 25, 25, None))
}

fn ballpit(distractors: Distractors) -> Result<Box<dyn Level>, GenError> {
    boxed(BallPit::n4_s6(distractors))
}

fn quarters(
    agent_room: (usize, usize),
    key_in_box: bool,
    blocked: bool,
    quarters: usize,
    rooms: u32,
    v: ObstructedMazeVersion,
) -> Result<Box<dyn Level>, GenError> {
    boxed(ObstructedMaze::quarters(
        agent_room, key_in_box, blocked, quarters, rooms, v,
    ))
}

macro_rules! env {
    ($id:literal, $desc:literal, $make:expr) => {
        EnvInfo {
            id: $id,
            description: $desc,
            level: || $make,
        }
    };
}

/// Every registered environment, in `agir envs` order.
pub static ENVS: &[EnvInfo] = &[
    env!(
        "MiniGrid-Empty-5x5-v0",
        "empty 5x5 room, start (1,1) facing right, goal in the far corner",
        empty(5, false)
    ),
    env!(
        "MiniGrid-Empty-Random-5x5-v0",
        "empty 5x5 room, random start, goal in the far corner",
        empty(5, true)
    ),
    env!(
        "MiniGrid-Empty-6x6-v0",
        "empty 6x6 room, start (1,1) facing right, goal in the far corner",
        empty(6, false)
    ),
    env!(
        "MiniGrid-Empty-Random-6x6-v0",
        "empty 6x6 room, random start, goal in the far corner",
        empty(6, true)
    ),
    env!(
        "MiniGrid-Empty-8x8-v0",
        "empty 8x8 room, start (1,1) facing right, goal in the far corner",
        empty(8, false)
    ),
    env!(
        "MiniGrid-Empty-Random-8x8-v0",
        "empty 8x8 room, random start (agir; not registered by MiniGrid)",
        empty(8, true)
    ),
    env!(
        "MiniGrid-Empty-16x16-v0",
        "empty 16x16 room, start (1,1) facing right, goal in the far corner",
        empty(16, false)
    ),
    env!(
        "MiniGrid-Empty-Random-16x16-v0",
        "empty 16x16 room, random start (agir; not registered by MiniGrid)",
        empty(16, true)
    ),
    env!(
        "MiniGrid-DoorKey-5x5-v0",
        "5x5: pick up the key, unlock the yellow door, reach the goal",
        boxed(DoorKey::new(5))
    ),
    env!(
        "MiniGrid-DoorKey-6x6-v0",
        "6x6: pick up the key, unlock the yellow door, reach the goal",
        boxed(DoorKey::new(6))
    ),
    env!(
        "MiniGrid-DoorKey-8x8-v0",
        "8x8: pick up the key, unlock the yellow door, reach the goal",
        boxed(DoorKey::new(8))
    ),
    env!(
        "MiniGrid-DoorKey-16x16-v0",
        "16x16: pick up the key, unlock the yellow door, reach the goal",
        boxed(DoorKey::new(16))
    ),
    env!(
        "MiniGrid-LavaGapS5-v0",
        "5x5: cross a lava column through its one gap to the goal",
        boxed(LavaGap::new(5))
    ),
    env!(
        "MiniGrid-LavaGapS6-v0",
        "6x6: cross a lava column through its one gap to the goal",
        boxed(LavaGap::new(6))
    ),
    env!(
        "MiniGrid-LavaGapS7-v0",
        "7x7: cross a lava column through its one gap to the goal",
        boxed(LavaGap::new(7))
    ),
    env!(
        "MiniGrid-MultiRoom-N2-S4-v0",
        "a chain of 2 rooms (side <= 4) joined by closed doors, goal in the last",
        multiroom(2, 4)
    ),
    env!(
        "MiniGrid-MultiRoom-N4-S5-v0",
        "legacy id: a chain of 6 rooms (side <= 5), as MiniGrid registers it",
        multiroom(6, 5)
    ),
    env!(
        "MiniGrid-MultiRoom-N4-S5-v1",
        "a chain of 4 rooms (side <= 5) joined by closed doors",
        multiroom(4, 5)
    ),
    env!(
        "MiniGrid-MultiRoom-N6-v0",
        "a chain of 6 rooms (side <= 10) joined by closed doors",
        multiroom(6, 10)
    ),
    env!(
        "MiniGrid-MultiRoom-N4-S6-v0",
        "constructed: 4 rooms (side <= 6) on 25x25, as RIDE/NovelD build it",
        multiroom(4, 6)
    ),
    env!(
        "MiniGrid-MultiRoom-N7-S4-v0",
        "constructed: 7 rooms (side <= 4) on 25x25, as RIDE/NovelD build it",
        multiroom(7, 4)
    ),
    env!(
        "MiniGrid-MultiRoom-N12-S10-v0",
        "constructed: 12 rooms (side <= 10) on 25x25, as RIDE/NovelD build it",
        multiroom(12, 10)
    ),
    env!(
        "MiniGrid-KeyCorridorS3R1-v0",
        "3x1 rooms of side 3: fetch the key, unlock the room, pick up the ball",
        boxed(KeyCorridor::new(3, 1, None))
    ),
    env!(
        "MiniGrid-KeyCorridorS3R2-v0",
        "3x2 rooms of side 3: fetch the key, unlock the room, pick up the ball",
        boxed(KeyCorridor::new(3, 2, None))
    ),
    env!(
        "MiniGrid-KeyCorridorS3R3-v0",
        "3x3 rooms of side 3: fetch the key, unlock the room, pick up the ball",
        boxed(KeyCorridor::new(3, 3, None))
    ),
    env!(
        "MiniGrid-KeyCorridorS4R3-v0",
        "3x3 rooms of side 4: fetch the key, unlock the room, pick up the ball",
        boxed(KeyCorridor::new(4, 3, None))
    ),
    env!(
        "MiniGrid-KeyCorridorS5R3-v0",
        "3x3 rooms of side 5: fetch the key, unlock the room, pick up the ball",
        boxed(KeyCorridor::new(5, 3, None))
    ),
    env!(
        "MiniGrid-KeyCorridorS6R3-v0",
        "3x3 rooms of side 6: fetch the key, unlock the room, pick up the ball",
        boxed(KeyCorridor::new(6, 3, None))
    ),
    env!(
        "MiniGrid-ObstructedMaze-1Dl-v0",
        "2 rooms, a locked door, its key loose: pick up the blue ball",
        boxed(Ok(ObstructedMaze::one_door(false, false)))
    ),
    env!(
        "MiniGrid-ObstructedMaze-1Dlh-v0",
        "2 rooms, a locked door, its key hidden in a box",
        boxed(Ok(ObstructedMaze::one_door(true, false)))
    ),
    env!(
        "MiniGrid-ObstructedMaze-1Dlhb-v0",
        "2 rooms, a locked door blocked by a ball, its key in a box",
        boxed(Ok(ObstructedMaze::one_door(true, true)))
    ),
    env!(
        "MiniGrid-ObstructedMaze-2Dl-v0",
        "start in a side room, two locked doors, loose keys",
        quarters((2, 1), false, false, 1, 4, V0)
    ),
    env!(
        "MiniGrid-ObstructedMaze-2Dlh-v0",
        "start in a side room, two locked doors, keys in boxes",
        quarters((2, 1), true, false, 1, 4, V0)
    ),
    env!(
        "MiniGrid-ObstructedMaze-2Dlhb-v0",
        "side room, two locked doors blocked by balls, keys in boxes (v0: may lose a key)",
        quarters((2, 1), true, true, 1, 4, V0)
    ),
    env!(
        "MiniGrid-ObstructedMaze-2Dlhb-v1",
        "side room, two locked doors blocked by balls, keys in boxes (v1: keys never lost)",
        quarters((2, 1), true, true, 1, 4, V1)
    ),
    env!(
        "MiniGrid-ObstructedMaze-1Q-v0",
        "one quarter of the full maze from the centre (v0: may lose a key)",
        quarters((1, 1), true, true, 1, 5, V0)
    ),
    env!(
        "MiniGrid-ObstructedMaze-1Q-v1",
        "one quarter of the full maze from the centre (v1)",
        quarters((1, 1), true, true, 1, 5, V1)
    ),
    env!(
        "MiniGrid-ObstructedMaze-2Q-v0",
        "two quarters of the full maze (v0: may lose a key)",
        quarters((2, 1), true, true, 2, 11, V0)
    ),
    env!(
        "MiniGrid-ObstructedMaze-2Q-v1",
        "two quarters of the full maze (v1)",
        quarters((2, 1), true, true, 2, 11, V1)
    ),
    env!(
        "MiniGrid-ObstructedMaze-Full-v0",
        "3x3 rooms, 8 blocked locked doors, keys in boxes, ball in a corner (v0)",
        quarters((1, 1), true, true, 4, 25, V0)
    ),
    env!(
        "MiniGrid-ObstructedMaze-Full-v1",
        "3x3 rooms, 8 blocked locked doors, keys in boxes, ball in a corner (v1)",
        quarters((1, 1), true, true, 4, 25, V1)
    ),
    env!(
        "MiniGrid-Playground-v0",
        "agir/thesis: rewardless 14x14 sandbox, keys, balls, boxes in the corners, 200 steps",
        boxed(Ok(Playground::new()))
    ),
    env!(
        "MiniGrid-BallPit-N4-S6-None-v0",
        "agir/thesis: BallPit without distractors (MultiRoom-N4-S6)",
        ballpit(Distractors::NONE)
    ),
    env!(
        "MiniGrid-BallPit-N4-S6-Small-v0",
        "agir/thesis: MultiRoom-N4-S6 with 1 distractor object per room, never in the way",
        ballpit(Distractors::SMALL)
    ),
    env!(
        "MiniGrid-BallPit-N4-S6-More-v0",
        "agir/thesis: MultiRoom-N4-S6 with up to 3 distractor objects per room, never in the way",
        ballpit(Distractors::MORE)
    ),
    env!(
        "MiniGrid-BallPit-N4-S6-Max-v0",
        "agir/thesis: MultiRoom-N4-S6 with rooms filled with objects, never in the way",
        ballpit(Distractors::MAX)
    ),
    env!(
        "MiniGrid-ColorMaze-v0",
        "agir/thesis: 4 open coloured rooms, then 2 boxes hiding a key, locked door, blue ball",
        boxed(Ok(ColorMaze::new()))
    ),
];

/// The registered environment of `id` (the `MiniGrid-` prefix may be left out).
pub fn lookup(id: &str) -> Result<&'static EnvInfo, UnknownEnv> {
    let full = if id.starts_with("MiniGrid-") {
        id.to_string()
    } else {
        format!("MiniGrid-{id}")
    };
    if let Some(info) = ENVS.iter().find(|e| e.id == full) {
        return Ok(info);
    }
    let mut scored: Vec<(usize, &'static str)> = ENVS
        .iter()
        .map(|e| {
            (
                strsim::levenshtein(&full.to_lowercase(), &e.id.to_lowercase()),
                e.id,
            )
        })
        .collect();
    scored.sort();
    Err(UnknownEnv {
        id: id.to_string(),
        closest: scored.iter().take(3).map(|&(_, id)| id).collect(),
    })
}

/// Builds the environment of `id`.
pub fn make(id: &str) -> Result<GridEnv, MakeError> {
    let info = lookup(id)?;
    let level = (info.level)()?;
    Ok(GridEnv::new(level)?)
}

/// Why [`make`] failed.
#[derive(Debug, Error)]
pub enum MakeError {
    /// The id is not registered.
    #[error(transparent)]
    Unknown(#[from] UnknownEnv),
    /// The generator could not produce a level.
    #[error(transparent)]
    Generation(#[from] GenError),
}
