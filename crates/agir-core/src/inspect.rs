//! What a learner may ask an environment beyond its observation: the full underlying state
//! ([`FullState`]), and the goal-setting protocol between an environment that sets the agent
//! goals and the teacher that proposes them ([`GoalTeacher`], AMIGo's shape).
//!
//! Both are optional: an environment implements them when it has such a state or such goals,
//! and the algorithms that need them (the intrinsic rewards of thesis ch. 3, their analyses)
//! name them in their bounds. Environments implement the traits; learners only read them, so
//! the dependency still points from learning code to the contract.

use std::error::Error;

use rand::RngCore;

/// The full underlying state of an environment, as the intrinsic rewards and their analyses
/// need it: a key for state counts, whether the task's success condition holds (for rewardless
/// runs, where success pays nothing and ends nothing: thesis Table 3.1 counts the episodes that
/// would have collected the extrinsic reward), and where the agent is.
pub trait FullState {
    /// A deterministic 64-bit key of the current full state: two equal keys mean, up to hash
    /// collisions, the same state.
    fn state_key(&self) -> u64;

    /// Whether the task's success condition holds in the current state (false when unknown).
    fn task_solved(&self) -> bool {
        false
    }

    /// The agent's cell `(x, y)` in the full grid, for state-visitation heatmaps (thesis
    /// Fig. 3.8, 3.11); `None` when the environment has no such notion.
    fn agent_cell(&self) -> Option<(u32, u32)> {
        None
    }

    /// The full grid's `(width, height)`, for heatmaps; `None` when there is no grid.
    fn grid_size(&self) -> Option<(u32, u32)> {
        None
    }

    /// Whether the last step reached a goal the environment had set the agent (goals from a
    /// [`GoalTeacher`]); false for environments without such goals.
    fn goal_reached(&self) -> bool {
        false
    }
}

/// A level as a goal teacher sees it: the full grid in MiniGrid's `(object, colour, state)`
/// encoding, laid out `[x][y][3]` (cell `x * height + y`), and the agent's cell.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LevelView {
    /// Columns of the grid.
    pub width: usize,
    /// Rows of the grid.
    pub height: usize,
    /// `width * height * 3` bytes.
    pub cells: Vec<u8>,
    /// The agent's cell `(x, y)` (may lie outside the grid in hand-made states).
    pub agent: (i32, i32),
}

/// A goal's outcome, as a teacher learns from it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GoalOutcome {
    /// The level when the goal was proposed.
    pub level: LevelView,
    /// The goal cell `(x, y)`.
    pub goal: (i32, i32),
    /// Whether the agent reached it.
    pub reached: bool,
    /// Steps the agent took to reach it (or had, if it failed).
    pub steps: u32,
}

/// Why a teacher could not learn from an outcome.
pub type TeacherError = Box<dyn Error + Send + Sync>;

/// A teacher proposing goal cells to the environments that set their agents goals (AMIGo,
/// Campero et al. 2021): shared by every such environment (on actor threads) and trained by
/// the learner from the outcomes the environments report.
pub trait GoalTeacher: Send + Sync {
    /// Samples a goal cell `(x, y)` for `level`, drawing randomness from `rng` only.
    fn propose(&self, level: &LevelView, rng: &mut dyn RngCore) -> (i32, i32);

    /// Reports a goal's outcome (the teacher may take a learning step).
    fn record(&self, outcome: GoalOutcome) -> Result<(), TeacherError>;

    /// Whether a goal also counts as reached when its cell's content changes (AMIGo's
    /// `modify` option), besides the agent standing on it.
    fn counts_modification(&self) -> bool {
        false
    }
}

/// A goal described by attributes (FetchAttr's `[type, colour, shade, size]` codes, as its
/// observation writes them).
pub type Attributes = [u8; 4];

/// An environment whose instruction names a goal by its attributes and which, when an episode
/// ends on another goal than the instructed one, says which (HIGhER's hindsight signal, thesis
/// 4.4): what hindsight relabelling rewrites the instruction from. The instruction's tokens
/// are the observation part [`HindsightGoals::INSTRUCTION`]; the learner rewrites that part of
/// stored observations with [`HindsightGoals::describe`].
pub trait HindsightGoals {
    /// The name of the observation part holding the instruction's tokens.
    const INSTRUCTION: &'static str = "mission";

    /// The attributes of the instructed goal of the current episode.
    fn instructed_goal(&self) -> Attributes;

    /// After a step that ended the episode on another goal than the instructed one (a wrong
    /// pickup): the attributes of the goal achieved. `None` otherwise: running, success,
    /// time-out.
    fn achieved_goal(&self) -> Option<Attributes>;

    /// The instruction tokens describing `goal`, as the observation's instruction part holds
    /// them, in a form (template, word order) drawn from `rng`.
    fn describe(&self, goal: Attributes, rng: &mut dyn RngCore) -> Vec<u8>;

    /// The token of each attribute's word in the instruction vocabulary, in attribute order
    /// (for scoring generated instructions: thesis 4.6.2.2).
    fn attribute_tokens(&self, goal: Attributes) -> [u8; 4];

    /// The instruction vocabulary: the word of each token id.
    fn vocabulary(&self) -> &[&'static str];

    /// The token that starts an instruction.
    fn start_token(&self) -> u8;

    /// The token that ends an instruction.
    fn end_token(&self) -> u8;

    /// The token that pads instructions (not a word).
    fn padding_token(&self) -> u8 {
        0
    }
}
