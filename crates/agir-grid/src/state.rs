//! MiniGrid-encoded states: the `initial` object of a conformance trace episode.
//!
//! [`InitialState::to_world`] builds a world from any such state (a recorded one, or a level
//! designed by hand), with the hidden state MiniGrid's encoding leaves out: box contents and the
//! success target. [`InitialState::from_world`] exports a generated level in the same shape, so
//! that `agir layout` output can be replayed and compared with MiniGrid's.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::grid::{Grid, Pos};
use crate::object::{Color, Kind, Object};
use crate::observe::{ViewScratch, MAX_VIEW_SIZE};
use crate::world::{GridWorld, Success};

/// An `[x][y][channel]` encoding (a full grid or an observation image).
pub type Encoded = Vec<Vec<[u8; 3]>>;

/// A box and what it hides.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxInfo {
    /// Its cell.
    pub pos: [i32; 2],
    /// Its colour name.
    pub color: String,
    /// The encoding of its contents, or `null` for an empty box.
    pub contains: Option<[u8; 3]>,
}

/// How the episode is won, as the traces record it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SuccessInfo {
    /// Step onto the goal.
    ReachGoal,
    /// Pick up the object at `pos`.
    PickupTarget {
        /// Its kind name.
        #[serde(rename = "type")]
        kind: String,
        /// Its colour name.
        color: String,
        /// Its encoding.
        encoded: [u8; 3],
        /// Its cell.
        pos: [i32; 2],
    },
}

/// A MiniGrid state in the traces' `initial` shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitialState {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `grid.encode()`, `[x][y][channel]`, without the agent.
    pub grid: Encoded,
    /// The agent's cell.
    pub agent_pos: [i32; 2],
    /// The agent's direction (0 right, 1 down, 2 left, 3 up).
    pub agent_dir: u8,
    /// The encoding of the carried object, if any.
    pub carrying: Option<[u8; 3]>,
    /// The contents of a carried box (agir extension; absent in the traces' `initial`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub carrying_contains: Option<[u8; 3]>,
    /// The mission string.
    pub mission: String,
    /// Steps after which the episode is truncated.
    pub max_steps: u32,
    /// Steps already taken.
    #[serde(default)]
    pub step_count: u32,
    /// Whether sight passes through walls.
    pub see_through_walls: bool,
    /// The side of the egocentric view.
    pub agent_view_size: usize,
    /// Every box and its hidden contents.
    #[serde(default)]
    pub boxes: Vec<BoxInfo>,
    /// How the episode is won.
    pub success: SuccessInfo,
    /// The observation of this state (ignored when loading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<Encoded>,
    /// The observed direction (ignored when loading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<u8>,
}

/// What is wrong with a state.
#[derive(Debug, Error, PartialEq)]
#[error("invalid state: {0}")]
pub struct StateError(pub String);

fn bad<T>(msg: String) -> Result<T, StateError> {
    Err(StateError(msg))
}

fn decode_obj(e: [u8; 3], what: &str) -> Result<Object, StateError> {
    Object::decode(e).map_err(|m| StateError(format!("{what}: {m} in {e:?}")))
}

/// Decodes an `[x][y][channel]` grid of `width x height`.
pub fn decode_grid(grid: &Encoded, width: usize, height: usize) -> Result<Grid, StateError> {
    if grid.len() != width || grid.iter().any(|col| col.len() != height) {
        return bad(format!(
            "the grid must be {width} columns of {height} cells ([x][y][channel])"
        ));
    }
    let mut g = Grid::new(width, height);
    for (x, col) in grid.iter().enumerate() {
        for (y, &e) in col.iter().enumerate() {
            g.set(
                Pos::new(x as i32, y as i32),
                decode_obj(e, &format!("cell ({x}, {y})"))?,
            );
        }
    }
    Ok(g)
}

/// Encodes a grid as `[x][y][channel]` nested lists.
pub fn encode_grid(grid: &Grid) -> Encoded {
    (0..grid.width())
        .map(|x| {
            (0..grid.height())
                .map(|y| {
                    grid.get(Pos::new(x as i32, y as i32))
                        .map_or([1, 0, 0], Object::encode)
                })
                .collect()
        })
        .collect()
}

/// Encodes a flat `[x][y][channel]` image of side `v` as nested lists.
pub fn nest_image(flat: &[u8], v: usize) -> Encoded {
    (0..v)
        .map(|x| {
            (0..v)
                .map(|y| {
                    let i = (x * v + y) * 3;
                    [flat[i], flat[i + 1], flat[i + 2]]
                })
                .collect()
        })
        .collect()
}

impl InitialState {
    /// Builds the world of this state, checking that it is one MiniGrid could be in.
    pub fn to_world(&self) -> Result<GridWorld, StateError> {
        let mut grid = decode_grid(&self.grid, self.width, self.height)?;
        let agent = Pos::new(self.agent_pos[0], self.agent_pos[1]);
        match grid.get(agent) {
            None => {
                return bad(format!(
                    "agent_pos {:?} is outside the {}x{} grid",
                    self.agent_pos, self.width, self.height
                ))
            }
            Some(c) if !c.can_overlap() => {
                return bad(format!(
                    "the agent stands on a {} at {:?}",
                    c.kind.name(),
                    self.agent_pos
                ))
            }
            _ => {}
        }
        if self.agent_dir > 3 {
            return bad(format!("agent_dir must be 0..=3, got {}", self.agent_dir));
        }
        if self.agent_view_size < 3
            || self.agent_view_size.is_multiple_of(2)
            || self.agent_view_size > MAX_VIEW_SIZE
        {
            return bad(format!(
                "agent_view_size must be odd, from 3 to {MAX_VIEW_SIZE}, got {}",
                self.agent_view_size
            ));
        }
        if self.max_steps == 0 {
            return bad("max_steps must be at least 1".into());
        }
        for b in &self.boxes {
            let p = Pos::new(b.pos[0], b.pos[1]);
            let contents = b
                .contains
                .map(|e| decode_obj(e, &format!("contents of the box at {:?}", b.pos)))
                .transpose()?;
            match grid.get_mut(p) {
                Some(cell) if cell.kind == Kind::Box => {
                    cell.contains = contents.map(|c| c.as_contents())
                }
                _ => return bad(format!("boxes lists {:?} but there is no box there", b.pos)),
            }
        }
        let mut carrying = self
            .carrying
            .map(|e| decode_obj(e, "carrying"))
            .transpose()?;
        if let (Some(c), Some(e)) = (carrying.as_mut(), self.carrying_contains) {
            c.contains = Some(decode_obj(e, "carrying_contains")?.as_contents());
        }
        let success = match &self.success {
            SuccessInfo::ReachGoal => Success::ReachGoal,
            SuccessInfo::PickupTarget { encoded, pos, .. } => {
                let p = Pos::new(pos[0], pos[1]);
                match grid.get_mut(p) {
                    Some(cell) if cell.encode() == *encoded => cell.target = true,
                    _ => {
                        return bad(format!(
                            "success.pos {pos:?} does not hold the target {encoded:?}"
                        ))
                    }
                }
                Success::PickupTarget
            }
        };
        Ok(GridWorld {
            grid,
            agent_pos: agent,
            agent_dir: self.agent_dir,
            carrying,
            step_count: self.step_count,
            max_steps: self.max_steps,
            see_through_walls: self.see_through_walls,
            view_size: self.agent_view_size,
            mission: self.mission.clone(),
            success,
        })
    }

    /// The state of `world`, with its observation.
    pub fn from_world(world: &GridWorld) -> InitialState {
        let mut boxes = Vec::new();
        let mut target = None;
        for y in 0..world.grid.height() {
            for x in 0..world.grid.width() {
                let p = Pos::new(x as i32, y as i32);
                let Some(c) = world.grid.get(p) else { continue };
                if c.kind == Kind::Box {
                    boxes.push((x, y, *c));
                }
                if c.target {
                    target = Some((p, *c));
                }
            }
        }
        // The traces list boxes in [x][y] order.
        boxes.sort_by_key(|&(x, y, _)| (x, y));
        let v = world.view_size;
        let mut image = vec![0u8; v * v * 3];
        world.observe_into(&mut ViewScratch::default(), &mut image);
        let success = match (world.success, target) {
            (Success::PickupTarget, Some((p, c))) => SuccessInfo::PickupTarget {
                kind: c.kind.name().to_string(),
                color: c.color.name().to_string(),
                encoded: c.encode(),
                pos: [p.x, p.y],
            },
            _ => SuccessInfo::ReachGoal,
        };
        InitialState {
            width: world.grid.width(),
            height: world.grid.height(),
            grid: encode_grid(&world.grid),
            agent_pos: [world.agent_pos.x, world.agent_pos.y],
            agent_dir: world.agent_dir,
            carrying: world.carrying.map(|c| c.encode()),
            carrying_contains: world
                .carrying
                .and_then(|c| c.contains)
                .map(|c| Object::from(c).encode()),
            mission: world.mission.clone(),
            max_steps: world.max_steps,
            step_count: world.step_count,
            see_through_walls: world.see_through_walls,
            agent_view_size: v,
            boxes: boxes
                .into_iter()
                .map(|(x, y, c)| BoxInfo {
                    pos: [x as i32, y as i32],
                    color: c.color.name().to_string(),
                    contains: c.contains.map(|k| Object::from(k).encode()),
                })
                .collect(),
            success,
            image: Some(nest_image(&image, v)),
            direction: Some(world.agent_dir),
        }
    }
}

/// The colour of a MiniGrid colour name, or an error naming the valid ones.
pub fn color_by_name(name: &str) -> Result<Color, StateError> {
    Color::from_name(name).ok_or_else(|| {
        StateError(format!(
            "unknown colour `{name}` (valid: red, green, blue, purple, yellow, grey)"
        ))
    })
}
