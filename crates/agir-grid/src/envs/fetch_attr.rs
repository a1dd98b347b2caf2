//! FetchAttr, the environment of HIGhER (thesis 4.6.1; Cideron et al. 2020): a walled room
//! with objects described by four attributes, a language instruction naming one of them, and a
//! single pickup that ends the episode. A wrong pickup says what was achieved instead (the
//! picked object and a sentence describing it): the signal hindsight relabelling rewrites
//! the instruction from.
//!
//! Following the thesis and its 2019 prototype (`geoffreycid/ther`): a 12 x 12 grid whose border
//! is wall (a 10 x 10 floor), 10 objects, 4 actions, 40 steps, a see-through 7 x 7 view with 4
//! channels `[type, colour, shade, size]`, and the three adjectives of a description in a
//! random order re-drawn every episode, the noun last. The later code's choices are options:
//! an 11 x 11 floor (`size = 13`), 6 objects on a 6 x 6 floor, the fixed attribute order
//! `colour type shade size`.
//!
//! Objects are drawn with replacement from the split's list (the reference's 240 training
//! objects, its 60 held-out ones, or all 300) and placed on uniformly random empty cells by
//! rejection; the agent then on a random empty cell with a random direction; the target is one
//! of the placed objects. Reward 1 when the picked object equals the target on all four
//! attributes (an identical duplicate counts), 0 otherwise.

use agir_core::{
    env::check_discrete, ActionSpace, Attributes, DType, Env, Feedback, HindsightGoals,
    ObservationSpace, SpaceError, Step,
};
use thiserror::Error;

use crate::generate::GenRng;
use crate::grid::{Pos, DIR_TO_VEC};

/// The object types of FetchAttr, with MiniGrid's type indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FetchKind {
    /// A key (type index 5).
    Key,
    /// A ball (type index 6).
    Ball,
}

impl FetchKind {
    /// MiniGrid's type index.
    pub fn index(self) -> u8 {
        match self {
            FetchKind::Key => 5,
            FetchKind::Ball => 6,
        }
    }

    /// The noun of a description.
    pub fn word(self) -> &'static str {
        match self {
            FetchKind::Key => "key",
            FetchKind::Ball => "ball",
        }
    }
}

/// Colour words, in index order (MiniGrid's six colours).
pub const COLOURS: [&str; 6] = ["red", "green", "blue", "purple", "yellow", "grey"];
/// Shade words, in index order.
pub const SHADES: [&str; 5] = ["very_light", "light", "neutral", "dark", "very_dark"];
/// Size words, in index order.
pub const SIZES: [&str; 5] = ["tiny", "small", "medium", "large", "giant"];

/// An object of FetchAttr: type and three attribute indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FetchObject {
    /// Key or ball.
    pub kind: FetchKind,
    /// Index into [`COLOURS`].
    pub colour: u8,
    /// Index into [`SHADES`].
    pub shade: u8,
    /// Index into [`SIZES`].
    pub size: u8,
}

impl FetchObject {
    /// Its observation code `[type, colour, shade, size]`.
    pub fn encode(self) -> [u8; 4] {
        [self.kind.index(), self.colour, self.shade, self.size]
    }

    /// Every one of the 300 objects, in the order (type, colour, shade, size).
    pub fn all() -> impl Iterator<Item = FetchObject> {
        [FetchKind::Key, FetchKind::Ball]
            .into_iter()
            .flat_map(|kind| {
                (0..6u8).flat_map(move |colour| {
                    (0..5u8).flat_map(move |shade| {
                        (0..5u8).map(move |size| FetchObject {
                            kind,
                            colour,
                            shade,
                            size,
                        })
                    })
                })
            })
    }

    /// Whether it is one of the 60 held-out objects of the reference's 80/20 split.
    pub fn held_out(self) -> bool {
        HELD_OUT.iter().any(|&(c, k, z, s)| {
            COLOURS[self.colour as usize] == c
                && self.kind.word() == k
                && SIZES[self.size as usize] == z
                && SHADES[self.shade as usize] == s
        })
    }
}

/// The 60 held-out objects of the reference's 80/20 split, as (colour, type, size, shade):
/// the 240 others are the training objects. Restated from `higher-details.md` 1.5 (the lists
/// the prototype and the later code share).
pub const HELD_OUT: [(&str, &str, &str, &str); 60] = [
    ("blue", "ball", "small", "neutral"),
    ("blue", "ball", "tiny", "light"),
    ("green", "ball", "large", "dark"),
    ("green", "ball", "large", "light"),
    ("green", "ball", "small", "dark"),
    ("grey", "ball", "medium", "neutral"),
    ("grey", "ball", "medium", "very_dark"),
    ("grey", "ball", "small", "very_dark"),
    ("grey", "ball", "tiny", "light"),
    ("purple", "ball", "giant", "dark"),
    ("purple", "ball", "giant", "light"),
    ("purple", "ball", "giant", "very_dark"),
    ("purple", "ball", "medium", "light"),
    ("purple", "ball", "medium", "neutral"),
    ("purple", "ball", "small", "dark"),
    ("purple", "ball", "small", "very_light"),
    ("purple", "ball", "tiny", "light"),
    ("purple", "ball", "tiny", "very_light"),
    ("red", "ball", "giant", "dark"),
    ("red", "ball", "giant", "neutral"),
    ("red", "ball", "giant", "very_light"),
    ("red", "ball", "large", "dark"),
    ("red", "ball", "medium", "dark"),
    ("red", "ball", "small", "very_dark"),
    ("yellow", "ball", "giant", "neutral"),
    ("yellow", "ball", "large", "dark"),
    ("yellow", "ball", "large", "very_dark"),
    ("yellow", "ball", "medium", "light"),
    ("blue", "key", "giant", "very_dark"),
    ("blue", "key", "large", "light"),
    ("blue", "key", "large", "very_dark"),
    ("blue", "key", "medium", "dark"),
    ("blue", "key", "medium", "neutral"),
    ("blue", "key", "medium", "very_light"),
    ("green", "key", "giant", "very_dark"),
    ("green", "key", "giant", "very_light"),
    ("green", "key", "large", "neutral"),
    ("green", "key", "medium", "dark"),
    ("grey", "key", "giant", "very_dark"),
    ("grey", "key", "large", "light"),
    ("grey", "key", "small", "very_dark"),
    ("grey", "key", "small", "very_light"),
    ("grey", "key", "tiny", "dark"),
    ("purple", "key", "large", "dark"),
    ("purple", "key", "large", "neutral"),
    ("purple", "key", "large", "very_dark"),
    ("purple", "key", "medium", "light"),
    ("purple", "key", "small", "light"),
    ("red", "key", "giant", "light"),
    ("red", "key", "medium", "dark"),
    ("red", "key", "medium", "very_dark"),
    ("red", "key", "small", "very_dark"),
    ("red", "key", "tiny", "neutral"),
    ("yellow", "key", "giant", "dark"),
    ("yellow", "key", "giant", "neutral"),
    ("yellow", "key", "large", "dark"),
    ("yellow", "key", "small", "dark"),
    ("yellow", "key", "small", "light"),
    ("yellow", "key", "small", "neutral"),
    ("yellow", "key", "small", "very_light"),
];

/// Which objects episodes draw from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Split {
    /// The 240 training objects (the default: training never sees a held-out object).
    #[default]
    Train,
    /// The 60 held-out objects (evaluation on unseen instructions).
    Test,
    /// All 300 (the prototype's main learning curves, `use_defined_missions = 0`).
    All,
}

/// The order of the three adjectives of a description.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AttributeOrder {
    /// Colour, size and shade in a random order re-drawn every episode, the noun last (the
    /// thesis' Table 4.2 and the prototype).
    #[default]
    Shuffled,
    /// `colour type shade size`, the noun second (the later code).
    Fixed,
}

/// The vocabulary of the prototype (`word2idx`): 27 tokens, padding 0, `BEG` 25, `END` 26.
pub const VOCABULARY: [&str; 27] = [
    "PAD",
    "get",
    "a",
    "go",
    "fetch",
    "you",
    "must",
    "red",
    "green",
    "blue",
    "purple",
    "yellow",
    "grey",
    "key",
    "ball",
    "very_light",
    "light",
    "neutral",
    "dark",
    "very_dark",
    "tiny",
    "small",
    "medium",
    "large",
    "giant",
    "BEG",
    "END",
];
/// The padding token.
pub const PAD: u8 = 0;
/// The start token.
pub const BEG: u8 = 25;
/// The end token.
pub const END: u8 = 26;
/// Tokens of a mission: `BEG`, at most 8 words, `END`, padded.
pub const MISSION_TOKENS: usize = 10;
/// The five instruction templates; the description follows ` a `.
pub const CLAUSES: [&str; 5] = ["get", "go get", "fetch", "go fetch", "you must fetch"];

/// An instruction: its text and its tokens (`BEG words END`, padded to [`MISSION_TOKENS`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mission {
    /// The sentence, e.g. `go fetch a small very_light green key`.
    pub text: String,
    /// Its token ids in [`VOCABULARY`].
    pub tokens: [u8; MISSION_TOKENS],
}

impl Mission {
    /// The sentence for `object` with template `clause` (index into [`CLAUSES`]) and the
    /// adjectives in `order` (a permutation of colour 0, size 1, shade 2; used when shuffled).
    pub fn describe(
        object: FetchObject,
        clause: usize,
        style: AttributeOrder,
        order: [usize; 3],
    ) -> Mission {
        let adjective = |a: usize| match a {
            0 => COLOURS[object.colour as usize],
            1 => SIZES[object.size as usize],
            _ => SHADES[object.shade as usize],
        };
        let mut words: Vec<&str> = CLAUSES[clause % CLAUSES.len()].split(' ').collect();
        words.push("a");
        match style {
            AttributeOrder::Shuffled => {
                words.extend(order.iter().map(|&a| adjective(a)));
                words.push(object.kind.word());
            }
            AttributeOrder::Fixed => {
                words.extend([
                    COLOURS[object.colour as usize],
                    object.kind.word(),
                    SHADES[object.shade as usize],
                    SIZES[object.size as usize],
                ]);
            }
        }
        let mut tokens = [PAD; MISSION_TOKENS];
        tokens[0] = BEG;
        for (i, w) in words.iter().enumerate() {
            tokens[i + 1] = token(w);
        }
        tokens[words.len() + 1] = END;
        Mission {
            text: words.join(" "),
            tokens,
        }
    }
}

/// The id of a word of [`VOCABULARY`] (every word a mission uses is in it).
fn token(word: &str) -> u8 {
    VOCABULARY.iter().position(|w| *w == word).unwrap_or(0) as u8
}

/// The settings of a FetchAttr room.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FetchAttrConfig {
    /// Side of the grid, border walls included (12: a 10 x 10 floor; 13 the later code's).
    pub size: usize,
    /// Objects per episode (10; 6 in the later code's small variant).
    pub objects: usize,
    /// The objects episodes draw from.
    pub split: Split,
    /// The order of a description's adjectives.
    pub order: AttributeOrder,
    /// Steps before the episode is cut (40).
    pub max_steps: u32,
}

impl Default for FetchAttrConfig {
    fn default() -> Self {
        FetchAttrConfig {
            size: 12,
            objects: 10,
            split: Split::Train,
            order: AttributeOrder::Shuffled,
            max_steps: 40,
        }
    }
}

/// A FetchAttr configuration that cannot be played.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum FetchAttrError {
    /// The room is too small or too large.
    #[error("FetchAttr size must be from 5 to 64 (the grid with its walls; 12 is a 10 x 10 floor), got {0}")]
    Size(usize),
    /// More objects than the floor holds beside the agent, or none.
    #[error("FetchAttr needs 1 to {max} objects on a {side} x {side} floor (one cell is the agent's), got {got}")]
    Objects {
        /// What was asked.
        got: usize,
        /// The most that fit.
        max: usize,
        /// The floor's side.
        side: usize,
    },
    /// A zero step limit.
    #[error("FetchAttr max_steps must be at least 1 (40)")]
    MaxSteps,
}

/// The side of the view.
pub const VIEW: usize = 7;
/// Channels of a view cell: type, colour, shade, size.
pub const CHANNELS: usize = 4;
const WALL: [u8; 4] = [2, 5, 0, 0];
const EMPTY: [u8; 4] = [1, 0, 0, 0];

/// FetchAttr's actions, MiniGrid's first three and pickup.
pub mod action {
    /// Turn left.
    pub const LEFT: u32 = 0;
    /// Turn right.
    pub const RIGHT: u32 = 1;
    /// Move forward.
    pub const FORWARD: u32 = 2;
    /// Pick up the object ahead (ends the episode).
    pub const PICKUP: u32 = 3;
}

/// The FetchAttr environment. Observations are `image [7, 7, 4]` (`[x][y][channel]`, the agent
/// at column 3, row 6, facing up) then `mission [10]` tokens, in one u8 buffer.
#[derive(Clone, Debug)]
pub struct FetchAttr {
    cfg: FetchAttrConfig,
    pool: Vec<FetchObject>,
    /// Floor cells, row-major over the whole grid (walls hold `None` too; see `floor`).
    cells: Vec<Option<FetchObject>>,
    agent: Pos,
    dir: u8,
    target: FetchObject,
    mission: Mission,
    picked: Option<FetchObject>,
    hindsight: Option<Mission>,
    steps: u32,
    rng: GenRng,
}

impl FetchAttr {
    /// A room with these settings (the episode starts at the first [`Env::reset`]).
    pub fn new(cfg: FetchAttrConfig) -> Result<FetchAttr, FetchAttrError> {
        if !(5..=64).contains(&cfg.size) {
            return Err(FetchAttrError::Size(cfg.size));
        }
        let side = cfg.size - 2;
        let max = side * side - 1;
        if cfg.objects == 0 || cfg.objects > max {
            return Err(FetchAttrError::Objects {
                got: cfg.objects,
                max,
                side,
            });
        }
        if cfg.max_steps == 0 {
            return Err(FetchAttrError::MaxSteps);
        }
        let pool = FetchObject::all()
            .filter(|o| match cfg.split {
                Split::Train => !o.held_out(),
                Split::Test => o.held_out(),
                Split::All => true,
            })
            .collect();
        let probe = FetchObject {
            kind: FetchKind::Key,
            colour: 0,
            shade: 0,
            size: 0,
        };
        Ok(FetchAttr {
            cfg,
            pool,
            cells: vec![None; cfg.size * cfg.size],
            agent: Pos::new(1, 1),
            dir: 0,
            target: probe,
            mission: Mission::describe(probe, 0, cfg.order, [0, 1, 2]),
            picked: None,
            hindsight: None,
            steps: 0,
            rng: GenRng::new(0),
        })
    }

    /// The settings.
    pub fn config(&self) -> FetchAttrConfig {
        self.cfg
    }

    /// The objects episodes draw from (240, 60 or 300).
    pub fn pool(&self) -> &[FetchObject] {
        &self.pool
    }

    /// The episode's instruction.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The object the instruction names.
    pub fn target(&self) -> FetchObject {
        self.target
    }

    /// The objects on the floor with their cells.
    pub fn objects(&self) -> impl Iterator<Item = (Pos, FetchObject)> + '_ {
        let s = self.cfg.size;
        self.cells
            .iter()
            .enumerate()
            .filter_map(move |(i, c)| c.map(|o| (Pos::new((i % s) as i32, (i / s) as i32), o)))
    }

    /// The agent's cell and direction (0 east, 1 south, 2 west, 3 north).
    pub fn agent(&self) -> (Pos, u8) {
        (self.agent, self.dir)
    }

    /// The object picked up this episode, if any (the step that picked it ended the episode).
    pub fn picked(&self) -> Option<FetchObject> {
        self.picked
    }

    /// After a wrong pickup, a sentence describing the object picked instead (a fresh template
    /// and adjective order): the hindsight signal. `None` otherwise, and after a time-out.
    pub fn hindsight_mission(&self) -> Option<&Mission> {
        self.hindsight.as_ref()
    }

    /// Steps taken this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The shortest actions (turns and forward moves) that bring the agent in front of `cell`,
    /// facing it, around the objects; `None` if it cannot be reached. A scripted agent's plan:
    /// append [`action::PICKUP`] to pick the object there.
    pub fn plan_to_face(&self, cell: Pos) -> Option<Vec<u32>> {
        let pose = |p: Pos, d: u8| (p.y as usize * self.cfg.size + p.x as usize) * 4 + d as usize;
        let mut parent: Vec<Option<(usize, u32)>> = vec![None; self.cfg.size * self.cfg.size * 4];
        let start = pose(self.agent, self.dir);
        let mut seen = vec![false; parent.len()];
        seen[start] = true;
        let mut queue = std::collections::VecDeque::from([(self.agent, self.dir)]);
        while let Some((p, d)) = queue.pop_front() {
            let (dx, dy) = DIR_TO_VEC[d as usize];
            let ahead = Pos::new(p.x + dx, p.y + dy);
            if ahead == cell {
                let mut plan = Vec::new();
                let mut at = pose(p, d);
                while let Some((prev, a)) = parent[at] {
                    plan.push(a);
                    at = prev;
                }
                plan.reverse();
                return Some(plan);
            }
            let mut next = vec![
                (p, (d + 3) % 4, action::LEFT),
                (p, (d + 1) % 4, action::RIGHT),
            ];
            if self.floor(ahead) && self.at(ahead).is_none() {
                next.push((ahead, d, action::FORWARD));
            }
            for (q, e, a) in next {
                let k = pose(q, e);
                if !seen[k] {
                    seen[k] = true;
                    parent[k] = Some((pose(p, d), a));
                    queue.push_back((q, e));
                }
            }
        }
        None
    }

    fn floor(&self, p: Pos) -> bool {
        let s = self.cfg.size as i32;
        p.x >= 1 && p.y >= 1 && p.x < s - 1 && p.y < s - 1
    }

    fn at(&self, p: Pos) -> Option<FetchObject> {
        if self.floor(p) {
            self.cells[p.y as usize * self.cfg.size + p.x as usize]
        } else {
            None
        }
    }

    fn random_floor(&mut self) -> Pos {
        let s = self.cfg.size as i32;
        Pos::new(self.rng.int(1, s - 1), self.rng.int(1, s - 1))
    }

    fn draw_mission(&mut self, object: FetchObject) -> Mission {
        let clause = self.rng.int(0, CLAUSES.len() as i32) as usize;
        let order = self.rng.permutation([0usize, 1, 2]);
        Mission::describe(object, clause, self.cfg.order, order)
    }

    fn front(&self) -> Pos {
        let (dx, dy) = DIR_TO_VEC[self.dir as usize & 3];
        Pos::new(self.agent.x + dx, self.agent.y + dy)
    }

    /// Writes the observation: the see-through 7 x 7 view, then the mission tokens.
    fn observe(&self, obs: &mut [u8]) {
        let (dx, dy) = DIR_TO_VEC[self.dir as usize & 3];
        let (rx, ry) = (-dy, dx);
        let half = (VIEW / 2) as i32;
        for i in 0..VIEW {
            for j in 0..VIEW {
                let ahead = (VIEW - 1 - j) as i32;
                let side = i as i32 - half;
                let p = Pos::new(
                    self.agent.x + dx * ahead + rx * side,
                    self.agent.y + dy * ahead + ry * side,
                );
                let code = if i == VIEW / 2 && j == VIEW - 1 {
                    self.picked.map_or(EMPTY, FetchObject::encode)
                } else if !self.floor(p) {
                    WALL
                } else {
                    self.at(p).map_or(EMPTY, FetchObject::encode)
                };
                obs[(i * VIEW + j) * CHANNELS..][..CHANNELS].copy_from_slice(&code);
            }
        }
        obs[VIEW * VIEW * CHANNELS..][..MISSION_TOKENS].copy_from_slice(&self.mission.tokens);
    }
}

impl FetchObject {
    /// The object of an observation code `[type, colour, shade, size]`; `None` when a code is
    /// not one of FetchAttr's (type 5 or 6, colour below 6, shade and size below 5).
    pub fn decode(code: Attributes) -> Option<FetchObject> {
        let kind = match code[0] {
            5 => FetchKind::Key,
            6 => FetchKind::Ball,
            _ => return None,
        };
        (code[1] < 6 && code[2] < 5 && code[3] < 5).then_some(FetchObject {
            kind,
            colour: code[1],
            shade: code[2],
            size: code[3],
        })
    }
}

impl HindsightGoals for FetchAttr {
    fn instructed_goal(&self) -> Attributes {
        self.target.encode()
    }

    fn achieved_goal(&self) -> Option<Attributes> {
        self.picked
            .filter(|&o| o != self.target)
            .map(FetchObject::encode)
    }

    fn describe(&self, goal: Attributes, rng: &mut dyn rand::RngCore) -> Vec<u8> {
        use rand::Rng;
        let Some(object) = FetchObject::decode(goal) else {
            return vec![PAD; MISSION_TOKENS];
        };
        let clause = rng.random_range(0..CLAUSES.len());
        let mut order = [0usize, 1, 2];
        for k in (1..3).rev() {
            order.swap(k, rng.random_range(0..=k));
        }
        Mission::describe(object, clause, self.cfg.order, order)
            .tokens
            .to_vec()
    }

    fn attribute_tokens(&self, goal: Attributes) -> [u8; 4] {
        let word = |w: &str| token(w);
        [
            if goal[0] == 5 {
                word("key")
            } else {
                word("ball")
            },
            COLOURS.get(goal[1] as usize).map_or(PAD, |w| word(w)),
            SHADES.get(goal[2] as usize).map_or(PAD, |w| word(w)),
            SIZES.get(goal[3] as usize).map_or(PAD, |w| word(w)),
        ]
    }

    fn vocabulary(&self) -> &[&'static str] {
        &VOCABULARY
    }

    fn start_token(&self) -> u8 {
        BEG
    }

    fn end_token(&self) -> u8 {
        END
    }

    fn padding_token(&self) -> u8 {
        PAD
    }
}

impl Env for FetchAttr {
    type Obs = u8;
    type Action = u32;

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete { n: 4 }
    }

    fn observation_space(&self) -> ObservationSpace {
        ObservationSpace::with_parts(
            DType::U8,
            &[
                ("image", &[VIEW, VIEW, CHANNELS]),
                ("mission", &[MISSION_TOKENS]),
            ],
        )
        .with_categories("mission", VOCABULARY.len())
    }

    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.rng = GenRng::new(seed);
        self.cells.fill(None);
        self.picked = None;
        self.hindsight = None;
        self.steps = 0;
        let mut placed = Vec::with_capacity(self.cfg.objects);
        for _ in 0..self.cfg.objects {
            let object = self.rng.elem(&self.pool);
            let p = loop {
                let p = self.random_floor();
                if self.at(p).is_none() {
                    break p;
                }
            };
            self.cells[p.y as usize * self.cfg.size + p.x as usize] = Some(object);
            placed.push(object);
        }
        self.agent = loop {
            let p = self.random_floor();
            if self.at(p).is_none() {
                break p;
            }
        };
        self.dir = self.rng.int(0, 4) as u8;
        self.target = self.rng.elem(&placed);
        self.mission = self.draw_mission(self.target);
        self.observe(obs);
    }

    fn check_action(&self, action: &u32) -> Result<(), SpaceError> {
        check_discrete(*action, 4)
    }

    fn step(&mut self, action: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        check_discrete(*action, 4)?;
        let mut step = Step::default();
        let front = self.front();
        let effective = match *action {
            action::LEFT => {
                self.dir = (self.dir + 3) % 4;
                true
            }
            action::RIGHT => {
                self.dir = (self.dir + 1) % 4;
                true
            }
            action::FORWARD => {
                let free = self.floor(front) && self.at(front).is_none();
                if free {
                    self.agent = front;
                }
                free
            }
            _ => match self.at(front) {
                Some(object) => {
                    self.cells[front.y as usize * self.cfg.size + front.x as usize] = None;
                    self.picked = Some(object);
                    step.terminated = true;
                    if object == self.target {
                        step.reward = 1.0;
                    } else {
                        self.hindsight = Some(self.draw_mission(object));
                    }
                    true
                }
                None => false,
            },
        };
        self.steps += 1;
        step.truncated = self.steps >= self.cfg.max_steps;
        step.feedback = Feedback {
            rejected: false,
            effective,
        };
        self.observe(obs);
        Ok(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_is_240_and_60_and_the_held_out_list_names_real_objects() {
        assert_eq!(FetchObject::all().count(), 300);
        assert_eq!(FetchObject::all().filter(|o| o.held_out()).count(), 60);
        for (c, k, z, s) in HELD_OUT {
            assert!(
                COLOURS.contains(&c) && SIZES.contains(&z) && SHADES.contains(&s),
                "{c} {z} {s}"
            );
            assert!(k == "key" || k == "ball");
        }
        let train = FetchAttr::new(FetchAttrConfig::default()).unwrap();
        assert_eq!(train.pool().len(), 240);
        let test = FetchAttr::new(FetchAttrConfig {
            split: Split::Test,
            ..FetchAttrConfig::default()
        })
        .unwrap();
        assert_eq!(test.pool().len(), 60);
    }

    #[test]
    fn missions_follow_the_templates_and_tokens() {
        let o = FetchObject {
            kind: FetchKind::Key,
            colour: 1,
            shade: 0,
            size: 1,
        };
        let m = Mission::describe(o, 3, AttributeOrder::Shuffled, [1, 2, 0]);
        assert_eq!(m.text, "go fetch a small very_light green key");
        assert_eq!(m.tokens, [BEG, 3, 4, 2, 21, 15, 8, 13, END, PAD]);
        let f = Mission::describe(o, 0, AttributeOrder::Fixed, [0, 1, 2]);
        assert_eq!(f.text, "get a green key very_light small");
        let longest = Mission::describe(o, 4, AttributeOrder::Shuffled, [0, 1, 2]);
        assert_eq!(longest.text.split(' ').count(), 8);
        assert_eq!(longest.tokens[9], END);
    }
}
