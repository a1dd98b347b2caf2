//! The configuration of a DQN / DQN-F run, read from TOML and validated when built.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::optim::{ClipMode, LrSchedule, OptimizerConfig};

/// How epsilon falls from `eps_start` to `eps_end` over `eps_decay_frames`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum EpsSchedule {
    /// A straight line, reaching `eps_end` at `eps_decay_frames` (the Dopamine/CleanRL form).
    #[default]
    Linear,
    /// `max(eps_end, eps_start * exp(-rate * t / eps_decay_frames))`: the DQN-F authors'
    /// `max(0.04, exp(-2.5 t / 30000))` with `rate = 2.5` (0.08 at 30k frames, the floor at
    /// about 36k).
    Exponential {
        /// The decay rate per `eps_decay_frames` (2.5).
        rate: f64,
    },
}

/// The environment of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Which environment: `forbidden-rooms` (the DQN-F maze, thesis 2.5.1) or `text` (a
    /// TextWorld game, thesis 2.5.2; built by the caller, see `agir_text`).
    pub name: String,
    /// Side of the room, walls included.
    pub size: usize,
    /// Room types k: the action space has 3 k actions.
    pub zones: usize,
    /// Stacked frames.
    pub frames: usize,
    /// Steps per episode, rejected ones included.
    pub max_steps: u32,
    /// Text games: the settings of the game and its action space.
    pub text: TextGameConfig,
}

/// Which text game a `text` run plays, and how it is presented to the agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TextGameConfig {
    /// A TextWorld game JSON to play; empty: a game generated from the values below.
    pub game: String,
    /// Generated game: rooms.
    pub world_size: usize,
    /// Generated game: objects (containers, supporters, keys, food, portable objects).
    pub nb_objects: usize,
    /// Generated game: quest length.
    pub quest_length: usize,
    /// Generated game: the generator's seed.
    pub game_seed: u64,
    /// Generated game: only quests whose walkthrough uses verb-object commands (playable
    /// with the `verb-object` action space).
    pub one_object_quest: bool,
    /// `verb-object` (every verb x object and the four directions: 46 actions in the thesis'
    /// games) or `templates` (every command template instantiated, two-object commands too).
    pub actions: String,
    /// The reward: `intermediate` (TextWorld's intermediate reward, +1 closer to the goal, -1
    /// farther; the authors' setting) or `score` (the score delta: 1 on winning).
    pub reward: String,
    /// Tokens kept of each text (feedback, description, inventory); longer texts keep their
    /// first tokens.
    pub tokens: usize,
}

impl Default for TextGameConfig {
    fn default() -> Self {
        TextGameConfig {
            game: String::new(),
            world_size: 3,
            nb_objects: 7,
            quest_length: 4,
            game_seed: 1,
            one_object_quest: true,
            actions: "verb-object".into(),
            reward: "intermediate".into(),
            tokens: 64,
        }
    }
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            name: "forbidden-rooms".into(),
            size: 7,
            zones: 5,
            frames: 3,
            max_steps: 200,
            text: TextGameConfig::default(),
        }
    }
}

/// DQN-F's additions (thesis 2.4.2): the validity classifier and the frontier loss.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrontierConfig {
    /// eta_F, the weight of the frontier loss (thesis 0.5; the authors' code 3).
    pub weight: f32,
    /// The margin m by which rejected Q-values must sit below valid ones.
    pub margin: f32,
    /// The classifier counts an action as valid when its sigmoid exceeds this (the authors'
    /// `0.5 + c` with certainty c = 0.4).
    pub threshold: f32,
    /// Learning rate of the classifier (RMSprop).
    pub classifier_lr: f64,
    /// Weight decay of the classifier.
    pub classifier_weight_decay: f32,
    /// Let the frontier loss also raise the smallest valid Q-value (Algorithm 1 differentiated
    /// through both terms); off by default, see [`crate::losses::frontier`].
    pub raise_valid: bool,
    /// Which frontier: per state with the validity classifier (thesis Algorithm 1), or the
    /// authors' batch variant without a classifier.
    pub variant: FrontierVariant,
}

/// Where the frontier loss finds the valid actions it compares a rejected one with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrontierVariant {
    /// Per state: the actions the validity classifier confidently calls valid (thesis
    /// Algorithm 1, eq. 2.1; the authors' `feedback_frontier_margin_learnt_feedback`).
    #[default]
    Classifier,
    /// Per batch: the taken actions of the transitions without feedback against those with
    /// feedback (the authors' `feedback_frontier_margin`); no classifier is trained. See
    /// [`crate::losses::frontier_batch`].
    Batch,
}

impl Default for FrontierConfig {
    fn default() -> Self {
        FrontierConfig {
            weight: 0.5,
            margin: 0.1,
            threshold: 0.9,
            classifier_lr: 1e-4,
            classifier_weight_decay: 1e-5,
            raise_valid: false,
            variant: FrontierVariant::Classifier,
        }
    }
}

/// Every hyper-parameter of a DQN run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DqnConfig {
    /// The environment.
    pub env: EnvConfig,
    /// The run seed: network initialisation, exploration, replay sampling and episode seeds.
    pub seed: u64,
    /// Environment steps of the run.
    pub total_frames: u64,
    /// Replay capacity, in frames.
    pub buffer_size: usize,
    /// Transitions per gradient step.
    pub batch_size: usize,
    /// Discount.
    pub gamma: f32,
    /// Base learning rate of the Q-network.
    pub lr: f64,
    /// The Q-network's optimiser (RMSprop as in the thesis, or Adam); the classifier's uses the
    /// same family with its own rate and weight decay.
    pub optimizer: OptimizerConfig,
    /// How the Q-network's rate moves over the run's gradient steps (the classifier's rate is
    /// constant).
    pub lr_schedule: LrSchedule,
    /// Epsilon at the start of training.
    pub eps_start: f64,
    /// Epsilon after `eps_decay_frames` (the floor of the exponential schedule).
    pub eps_end: f64,
    /// Frames over which epsilon decays (the time constant of the exponential schedule).
    pub eps_decay_frames: u64,
    /// The shape of epsilon's decay.
    pub eps_schedule: EpsSchedule,
    /// Frames before learning starts.
    pub learning_starts: u64,
    /// Environment steps between gradient steps.
    pub train_every: u64,
    /// Gradient steps between target-network copies.
    pub target_update: u64,
    /// When > 0, the target network is copied every this many episodes instead (the DQN-F
    /// authors' loop: every 40 episodes, up to 8,000 frames apart early on), and
    /// `target_update` is not used.
    pub target_update_episodes: u64,
    /// Hidden width of the MLP on top of the encoder.
    pub hidden: usize,
    /// The text encoders' sizes (text games only).
    pub text_net: super::network::TextNetConfig,
    /// Dueling head.
    pub dueling: bool,
    /// Prioritised replay (alpha, beta annealed over `beta_steps` gradient steps); `None` is
    /// uniform replay.
    pub prioritized: Option<crate::replay::PriorityConfig>,
    /// Steps of the returns (1: one-step Q-learning).
    pub n_step: usize,
    /// Double DQN targets (argmax by the online network, value by the target network).
    pub double: bool,
    /// Huber threshold of the TD loss.
    pub huber_delta: f32,
    /// eta_DQN, the weight of the TD loss.
    pub td_weight: f32,
    /// Gradient norm clip (0 = none).
    pub grad_clip: f32,
    /// Whether `grad_clip` bounds each parameter tensor's gradient or all of them together.
    pub grad_clip_mode: ClipMode,
    /// DQN-F: the classifier and frontier loss; `None` is plain DQN, which never reads the
    /// feedback.
    pub frontier: Option<FrontierConfig>,
    /// Frames between metric rows.
    pub log_every: u64,
    /// Greedy evaluation episodes at the end of the run.
    pub eval_episodes: u64,
    /// Frames between checkpoints (taken at the next episode boundary; 0 = none).
    pub checkpoint_every: u64,
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            env: EnvConfig::default(),
            seed: 0,
            total_frames: 120_000,
            buffer_size: 40_000,
            batch_size: 256,
            gamma: 0.99,
            lr: 5e-4,
            optimizer: OptimizerConfig::default(),
            lr_schedule: LrSchedule::default(),
            eps_start: 1.0,
            eps_end: 0.04,
            eps_decay_frames: 30_000,
            eps_schedule: EpsSchedule::Linear,
            learning_starts: 1_000,
            train_every: 1,
            target_update: 40,
            target_update_episodes: 0,
            hidden: 256,
            text_net: super::network::TextNetConfig::default(),
            dueling: false,
            prioritized: None,
            n_step: 1,
            double: true,
            huber_delta: 1.0,
            td_weight: 1.0,
            grad_clip: 10.0,
            grad_clip_mode: ClipMode::PerTensor,
            frontier: None,
            log_every: 1_000,
            eval_episodes: 100,
            checkpoint_every: 20_000,
        }
    }
}

impl DqnConfig {
    /// Parses a TOML config, filling unspecified fields with defaults.
    pub fn from_toml(text: &str) -> Result<DqnConfig, ConfigError> {
        let cfg: DqnConfig = toml::from_str(text).map_err(|e| ConfigError::toml("DQN", e))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The config as TOML (the resolved config saved beside a run).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks the values and reports every problem at once (one per line).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut problems = crate::config::Problems::default();
        let mut check = |ok: bool, msg: &str| -> Result<(), ConfigError> {
            problems.require(ok, msg);
            Ok(())
        };
        check(
            self.env.name == "forbidden-rooms" || self.env.name == "text",
            "env.name must be \"forbidden-rooms\" or \"text\"",
        )?;
        if self.env.name == "text" {
            let t = &self.env.text;
            check(
                t.actions == "verb-object" || t.actions == "templates",
                "env.text.actions must be \"verb-object\" or \"templates\"",
            )?;
            check(
                t.reward == "intermediate" || t.reward == "score",
                "env.text.reward must be \"intermediate\" or \"score\"",
            )?;
            check(t.tokens > 0, "env.text.tokens must be > 0")?;
            check(
                self.text_net.embed > 0 && self.text_net.hidden > 0,
                "text_net.embed and text_net.hidden must be > 0",
            )?;
        }
        check(self.total_frames > 0, "total_frames must be > 0")?;
        check(self.batch_size > 0, "batch_size must be > 0")?;
        check(
            self.buffer_size > self.env.frames + 1,
            "buffer_size must exceed env.frames + 1",
        )?;
        check((0.0..=1.0).contains(&self.gamma), "gamma must be in [0, 1]")?;
        check(self.lr > 0.0, "lr must be > 0")?;
        if let Err(e) = self.optimizer.validate("optimizer") {
            check(false, &e.to_string())?;
        }
        if let Err(e) = self.lr_schedule.validate() {
            check(false, &e.to_string())?;
        }
        check(self.grad_clip >= 0.0, "grad_clip must be >= 0")?;
        check(
            (0.0..=1.0).contains(&self.eps_start) && (0.0..=1.0).contains(&self.eps_end),
            "eps_start and eps_end must be in [0, 1]",
        )?;
        check(self.train_every > 0, "train_every must be > 0")?;
        check(self.target_update > 0, "target_update must be > 0")?;
        if let EpsSchedule::Exponential { rate } = self.eps_schedule {
            check(
                rate.is_finite() && rate > 0.0,
                "eps_schedule.rate must be > 0 (the authors': 2.5)",
            )?;
        }
        check(self.hidden > 0, "hidden must be > 0")?;
        check(self.n_step >= 1, "n_step must be >= 1")?;
        if let Some(p) = &self.prioritized {
            if let Err(e) = p.validate() {
                check(false, &format!("prioritized: {e}"))?;
            }
        }
        check(self.log_every > 0, "log_every must be > 0")?;
        check(
            self.batch_size <= self.buffer_size,
            &format!(
                "batch_size ({}) must not exceed buffer_size ({}): a batch is drawn from the buffer",
                self.batch_size, self.buffer_size
            ),
        )?;
        check(
            self.learning_starts < self.total_frames,
            &format!(
                "learning_starts ({}) must be below total_frames ({}): the run would take no \
                 gradient step",
                self.learning_starts, self.total_frames
            ),
        )?;
        check(
            self.hidden <= crate::config::MAX_WIDTH,
            &format!(
                "hidden = {} needs about {:.0} GiB for its layers (the limit is {})",
                self.hidden,
                crate::config::width_gib(self.hidden),
                crate::config::MAX_WIDTH
            ),
        )?;
        if let Some(f) = &self.frontier {
            check(f.margin >= 0.0, "frontier.margin must be >= 0")?;
            check(
                (0.5..1.0).contains(&f.threshold),
                "frontier.threshold must be in [0.5, 1)",
            )?;
            check(f.classifier_lr > 0.0, "frontier.classifier_lr must be > 0")?;
        }
        problems.finish()
    }

    /// Gradient steps the run will take (the horizon of the learning-rate schedule).
    pub fn total_grad_steps(&self) -> u64 {
        (self.total_frames.saturating_sub(self.learning_starts) / self.train_every).max(1)
    }

    /// The Q-network's learning rate at gradient step `step`.
    pub fn lr_at(&self, step: u64) -> f64 {
        self.lr_schedule
            .lr(self.lr, step as f64 / self.total_grad_steps() as f64)
    }

    /// Epsilon after `frame` frames, by [`eps_schedule`](Self::eps_schedule).
    pub fn epsilon(&self, frame: u64) -> f64 {
        let t = frame as f64 / self.eps_decay_frames.max(1) as f64;
        match self.eps_schedule {
            EpsSchedule::Linear if t >= 1.0 => self.eps_end,
            EpsSchedule::Linear => self.eps_start + t * (self.eps_end - self.eps_start),
            EpsSchedule::Exponential { rate } => {
                (self.eps_start * (-rate * t).exp()).max(self.eps_end)
            }
        }
    }
}
