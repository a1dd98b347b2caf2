//! The state of a MiniGrid episode and its dynamics (`MiniGridEnv.step` of minigrid 3.2.0).

use agir_core::{Feedback, Step};

use crate::grid::{Grid, Pos, DIR_TO_VEC};
use crate::object::{Kind, Object};

/// MiniGrid's seven actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum GridAction {
    /// Turn left (counter-clockwise).
    Left = 0,
    /// Turn right (clockwise).
    Right = 1,
    /// Move one cell forward if the cell can be walked on.
    Forward = 2,
    /// Pick up the object in front, with empty hands.
    Pickup = 3,
    /// Drop the carried object onto the empty cell in front.
    Drop = 4,
    /// Toggle the object in front (open/close/unlock a door, open a box).
    Toggle = 5,
    /// Do nothing (does not end the episode).
    Done = 6,
}

impl GridAction {
    /// All actions, in index order.
    pub const ALL: [GridAction; 7] = [
        GridAction::Left,
        GridAction::Right,
        GridAction::Forward,
        GridAction::Pickup,
        GridAction::Drop,
        GridAction::Toggle,
        GridAction::Done,
    ];

    /// The action of a MiniGrid action index.
    pub fn from_index(i: u32) -> Option<GridAction> {
        GridAction::ALL.get(i as usize).copied()
    }

    /// MiniGrid's name of the action.
    pub fn name(self) -> &'static str {
        [
            "left", "right", "forward", "pickup", "drop", "toggle", "done",
        ][self as usize]
    }
}

/// How an episode is won.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Success {
    /// Stepping onto the goal (Empty, DoorKey, LavaGap, MultiRoom).
    ReachGoal,
    /// A pickup after which the agent carries the target object (KeyCorridor, ObstructedMaze).
    PickupTarget,
}

/// The full state of a grid-world episode.
#[derive(Clone, Debug)]
pub struct GridWorld {
    /// The cells (the agent is not stored in the grid).
    pub grid: Grid,
    /// The agent's cell.
    pub agent_pos: Pos,
    /// The agent's direction: 0 right, 1 down, 2 left, 3 up.
    pub agent_dir: u8,
    /// What the agent carries.
    pub carrying: Option<Object>,
    /// Steps taken in the episode.
    pub step_count: u32,
    /// Steps after which the episode is truncated.
    pub max_steps: u32,
    /// Whether walls and closed doors hide what is behind them (false) or not (true).
    pub see_through_walls: bool,
    /// The side of the egocentric view (odd, at least 3; MiniGrid's default is 7).
    pub view_size: usize,
    /// The mission string.
    pub mission: String,
    /// How the episode is won.
    pub success: Success,
}

impl GridWorld {
    /// An empty `width x height` world with MiniGrid's defaults.
    pub fn new(width: usize, height: usize) -> GridWorld {
        GridWorld {
            grid: Grid::new(width, height),
            agent_pos: Pos::NONE,
            agent_dir: 0,
            carrying: None,
            step_count: 0,
            max_steps: 100,
            see_through_walls: false,
            view_size: 7,
            mission: String::new(),
            success: Success::ReachGoal,
        }
    }

    /// The cell in front of the agent.
    #[inline]
    pub fn front_pos(&self) -> Pos {
        let (dx, dy) = DIR_TO_VEC[self.agent_dir as usize & 3];
        Pos::new(self.agent_pos.x + dx, self.agent_pos.y + dy)
    }

    /// MiniGrid's reward for success at the current step: `1 - 0.9 * (step_count / max_steps)`.
    #[inline]
    pub fn success_reward(&self) -> f64 {
        1.0 - 0.9 * (f64::from(self.step_count) / f64::from(self.max_steps))
    }

    /// One step of MiniGrid's dynamics. The feedback's `effective` is true exactly when the agent
    /// position, direction, carried object or some grid cell changed; actions are never rejected.
    pub fn step(&mut self, action: GridAction) -> Step {
        // A loaded state may start at any count; saturating keeps u32::MAX from overflowing.
        self.step_count = self.step_count.saturating_add(1);
        let mut reward = 0.0;
        let mut terminated = false;
        let mut effective = false;
        let fwd_pos = self.front_pos();
        let fwd = self.grid.get(fwd_pos).copied();
        match action {
            GridAction::Left => {
                self.agent_dir = (self.agent_dir + 3) % 4;
                effective = true;
            }
            GridAction::Right => {
                self.agent_dir = (self.agent_dir + 1) % 4;
                effective = true;
            }
            GridAction::Forward => {
                // Outside the grid MiniGrid would index out of range; the agent is always walled
                // in, so the front cell always exists in a well-formed level.
                if let Some(cell) = fwd {
                    if cell.can_overlap() {
                        self.agent_pos = fwd_pos;
                        effective = true;
                    }
                    match cell.kind {
                        Kind::Goal => {
                            terminated = true;
                            reward = self.success_reward();
                        }
                        Kind::Lava => terminated = true,
                        _ => {}
                    }
                }
            }
            GridAction::Pickup => {
                if let Some(cell) = fwd {
                    if cell.can_pickup() && self.carrying.is_none() {
                        self.carrying = Some(cell);
                        self.grid.set(fwd_pos, Object::EMPTY);
                        effective = true;
                    }
                }
            }
            GridAction::Drop => {
                if let (Some(cell), Some(carried)) = (fwd, self.carrying) {
                    if cell.is_empty() {
                        self.grid.set(fwd_pos, carried);
                        self.carrying = None;
                        effective = true;
                    }
                }
            }
            GridAction::Toggle => {
                if let Some(cell) = fwd {
                    effective = self.toggle(fwd_pos, cell);
                }
            }
            GridAction::Done => {}
        }
        if self.success == Success::PickupTarget
            && action == GridAction::Pickup
            && self.carrying.is_some_and(|c| c.target)
        {
            reward = self.success_reward();
            terminated = true;
        }
        Step {
            reward,
            terminated,
            truncated: self.step_count >= self.max_steps,
            feedback: Feedback::accepted(effective),
        }
    }

    /// Toggles the object at `pos`; returns whether anything changed.
    fn toggle(&mut self, pos: Pos, cell: Object) -> bool {
        use crate::object::DoorState::*;
        match cell.kind {
            Kind::Door => {
                let state = match cell.state {
                    Locked => match self.carrying {
                        Some(k) if k.kind == Kind::Key && k.color == cell.color => Open,
                        _ => return false,
                    },
                    Open => Closed,
                    Closed => Open,
                };
                self.grid.set(pos, Object { state, ..cell });
                true
            }
            Kind::Box => {
                let revealed = cell.contains.map_or(Object::EMPTY, Object::from);
                self.grid.set(pos, revealed);
                true
            }
            _ => false,
        }
    }
}
