//! The configuration of a HIGhER run (goal-conditioned DQN with a relabelling method), read
//! from TOML and validated before anything trains.
//!
//! Defaults follow the thesis where it states a value and the 2019 prototype (P) elsewhere;
//! the later code's (L) choices are options (`higher-details.md` 2.2 and 4.3): replay 20,000
//! with PER (T) at L's alpha 0.9 / beta 0.6, RMSprop 1e-5 with each gradient element clamped
//! to [-1, 1] (P), batch 128, one gradient step per environment step from the first batch
//! (P, L), the target copied every 1,000 environment steps (P), epsilon 1 to 0.05 linearly
//! over 400,000 steps (P's DQN and HIGhER; 100,000 for HER and noisy HER), 4 stacked frames,
//! concatenation (T; `fusion = "gated_attention"` for L), time-outs stored as terminal (both
//! codes).

use serde::{Deserialize, Serialize};

use super::relabel::Method;
use crate::config::ConfigError;
use crate::replay::PriorityConfig;

/// When the instruction generator is trained and when its sentences are used (thesis
/// Algorithm 2; P's schedule).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeneratorSchedule {
    /// Positive trajectories before the generator's sentences are used (T: 1,000; Fig. 4.5
    /// also 0 and 2,000).
    pub switch_on: usize,
    /// The generator is used only while its validation accuracy (all four attributes named)
    /// is at least this (T's gate; P disabled its 0.65). 0: no gate.
    pub gate: f64,
    /// Dataset sizes (positive pairs) at which the generator is (re)trained, continuing from
    /// its weights (P's list, from 800 pairs on).
    pub retrain_at: Vec<usize>,
    /// After the last size of `retrain_at`, retrain every this many new pairs (0: never).
    pub retrain_every: usize,
    /// Adam steps per (re)training round (P trains to early stopping, up to 1e5 iterations).
    pub steps_per_round: usize,
    /// The last share of the pairs, in insertion order, held out as D_val (P: 0.1).
    pub val_share: f64,
    /// Pairs per Adam step (128).
    pub batch: usize,
    /// Adam's learning rate (T: 3e-4).
    pub lr: f64,
}

impl Default for GeneratorSchedule {
    fn default() -> Self {
        GeneratorSchedule {
            switch_on: 1000,
            gate: 0.0,
            retrain_at: vec![
                800, 1000, 1500, 2000, 3000, 4000, 5000, 7000, 10_000, 12_000, 15_000, 18_000,
                20_000, 22_000, 25_000, 28_000, 30_000, 35_000, 40_000, 45_000, 50_000, 55_000,
                60_000,
            ],
            retrain_every: 10_000,
            steps_per_round: 2000,
            val_share: 0.1,
            batch: 128,
            lr: 3e-4,
        }
    }
}

/// A HIGhER run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HigherConfig {
    /// Seeds the networks, the replay sampling, exploration and the environment's episodes.
    pub seed: u64,
    /// The relabelling method: `dqn`, `her`, `noisy:P`, `higher` or `reward`.
    pub method: String,
    /// The FetchAttr room (`agir envs` lists them).
    pub env: String,
    /// The objects training episodes draw from: `train` (the 240; the default), `all` (300,
    /// P's learning curves) or `test`.
    pub train_split: String,
    /// `shuffled` (T, P) or `fixed` (L) adjective order.
    pub attribute_order: String,
    /// Stacked frames (4).
    pub frames: usize,
    /// Environment steps of the run.
    pub total_frames: u64,
    /// Replay capacity in transitions (T: 20,000; P 50,000; L 500,000).
    pub buffer_size: usize,
    /// Transitions per gradient step (128).
    pub batch_size: usize,
    /// Discount (0.99).
    pub gamma: f64,
    /// n-step returns (1; L's variants 3 and 5).
    pub n_step: usize,
    /// RMSprop's learning rate (1e-5).
    pub lr: f64,
    /// RMSprop's smoothing constant (PyTorch's 0.99).
    pub rms_alpha: f32,
    /// RMSprop's epsilon (PyTorch's 1e-8).
    pub rms_eps: f32,
    /// Each gradient element is clamped to `[-grad_clamp, grad_clamp]` (P: 1; 0 = none).
    pub grad_clamp: f32,
    /// Huber threshold (1).
    pub huber_delta: f32,
    /// Double DQN targets (both codes).
    pub double: bool,
    /// Environment steps between hard target copies (P: 1,000).
    pub target_update_frames: u64,
    /// Exploration at the start.
    pub eps_start: f64,
    /// Exploration after the decay (P 0.05; L 0.04).
    pub eps_end: f64,
    /// Environment steps of the linear decay (P: 400,000 for DQN and HIGhER, 100,000 for HER).
    pub eps_decay_frames: u64,
    /// Transitions stored before the first gradient step (P, L: one batch).
    pub learning_starts: u64,
    /// Environment steps per gradient step (1).
    pub train_every: u64,
    /// Prioritised replay (T, L: alpha 0.9, beta 0.6 fixed, eps 1e-6); absent = uniform (P).
    pub prioritized: Option<PriorityConfig>,
    /// `concat` (T) or `gated_attention` (L).
    pub fusion: String,
    /// Hidden units of each dueling stream (T: 128; P 64).
    pub head_hidden: usize,
    /// The instruction generator's schedule (`higher` only).
    pub generator: GeneratorSchedule,
    /// Environment steps between metric rows (the training success rate is over the
    /// episodes finished in this window: P's 5,000).
    pub log_every: u64,
    /// Environment steps between checkpoints (0 = none).
    pub checkpoint_every: u64,
    /// Greedy episodes at the end on each split (training and held-out objects).
    pub eval_episodes: u64,
    /// Exploration during those episodes.
    pub eval_epsilon: f64,
}

impl Default for HigherConfig {
    fn default() -> Self {
        HigherConfig {
            seed: 0,
            method: "her".into(),
            env: "MiniGrid-FetchAttr-10x10-N10-v0".into(),
            train_split: "train".into(),
            attribute_order: "shuffled".into(),
            frames: 4,
            total_frames: 5_000_000,
            buffer_size: 20_000,
            batch_size: 128,
            gamma: 0.99,
            n_step: 1,
            lr: 1e-5,
            rms_alpha: 0.99,
            rms_eps: 1e-8,
            grad_clamp: 1.0,
            huber_delta: 1.0,
            double: true,
            target_update_frames: 1000,
            eps_start: 1.0,
            eps_end: 0.05,
            eps_decay_frames: 400_000,
            learning_starts: 128,
            train_every: 1,
            prioritized: Some(PriorityConfig {
                alpha: 0.9,
                beta0: 0.6,
                // L's beta is fixed: annealing over 9.2e18 steps keeps it at 0.6.
                beta_steps: i64::MAX as u64,
                eps: 1e-6,
            }),
            fusion: "concat".into(),
            head_hidden: 128,
            generator: GeneratorSchedule::default(),
            log_every: 5000,
            checkpoint_every: 100_000,
            eval_episodes: 500,
            eval_epsilon: 0.0,
        }
    }
}

/// The most environment steps a run may ask for.
pub const MAX_FRAMES: u64 = 1_000_000_000;

impl HigherConfig {
    /// Reads a config from TOML (unknown keys are errors) and validates it.
    pub fn from_toml(text: &str) -> Result<HigherConfig, ConfigError> {
        let cfg: HigherConfig = toml::from_str(text).map_err(|e| ConfigError::toml("HIGhER", e))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> Result<String, ConfigError> {
        toml::to_string(self).map_err(|e| ConfigError::new(e.to_string()))
    }

    /// The relabelling method.
    pub fn method(&self) -> Result<Method, ConfigError> {
        self.method
            .parse::<Method>()
            .map_err(|e| ConfigError::new(e.to_string()))
    }

    /// The fusion of visual and instruction codes.
    pub fn fusion(&self) -> Result<super::network::Fusion, ConfigError> {
        match self.fusion.as_str() {
            "concat" => Ok(super::network::Fusion::Concat),
            "gated_attention" => Ok(super::network::Fusion::GatedAttention),
            other => Err(ConfigError::new(format!(
                "fusion: unknown `{other}` (concat, the thesis', or gated_attention, the later code's)"
            ))),
        }
    }

    /// Exploration at environment step `t`.
    pub fn epsilon(&self, t: u64) -> f64 {
        if self.eps_decay_frames == 0 {
            return self.eps_end;
        }
        let f = (t as f64 / self.eps_decay_frames as f64).min(1.0);
        self.eps_start + f * (self.eps_end - self.eps_start)
    }

    /// Checks every value and reports every problem at once, each saying which value is wrong
    /// and what it may be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut problems = crate::config::Problems::default();
        problems.merge(self.method().map(|_| ()));
        problems.merge(self.fusion().map(|_| ()));
        let mut check = |ok: bool, m: &str| -> Result<(), ConfigError> {
            problems.require(ok, m);
            Ok(())
        };
        check(
            ["train", "test", "all"].contains(&self.train_split.as_str()),
            "train_split must be train, test or all",
        )?;
        check(
            ["shuffled", "fixed"].contains(&self.attribute_order.as_str()),
            "attribute_order must be shuffled or fixed",
        )?;
        check(
            (1..=16).contains(&self.frames),
            "frames must be from 1 to 16 (4)",
        )?;
        check(
            (1..=MAX_FRAMES).contains(&self.total_frames),
            "total_frames must be from 1 to 1e9",
        )?;
        check(
            (1..=10_000_000).contains(&self.buffer_size),
            "buffer_size must be from 1 to 1e7 transitions",
        )?;
        check(
            (1..=4096).contains(&self.batch_size),
            "batch_size must be from 1 to 4096",
        )?;
        check(
            self.gamma.is_finite() && (0.0..=1.0).contains(&self.gamma),
            "gamma must be in [0, 1]",
        )?;
        check(
            (1..=100).contains(&self.n_step),
            "n_step must be from 1 to 100",
        )?;
        check(
            self.lr.is_finite() && self.lr > 0.0,
            "lr must be a positive number",
        )?;
        check(
            (0.0..1.0).contains(&self.rms_alpha) && self.rms_eps > 0.0,
            "rms_alpha must be in [0, 1) and rms_eps > 0",
        )?;
        check(
            self.grad_clamp.is_finite() && self.grad_clamp >= 0.0,
            "grad_clamp must be >= 0 (0: no clamping)",
        )?;
        check(
            self.huber_delta.is_finite() && self.huber_delta > 0.0,
            "huber_delta must be > 0",
        )?;
        check(
            self.target_update_frames >= 1,
            "target_update_frames must be at least 1",
        )?;
        for (v, name) in [
            (self.eps_start, "eps_start"),
            (self.eps_end, "eps_end"),
            (self.eval_epsilon, "eval_epsilon"),
        ] {
            check(
                v.is_finite() && (0.0..=1.0).contains(&v),
                &format!("{name} must be in [0, 1]"),
            )?;
        }
        check(self.train_every >= 1, "train_every must be at least 1")?;
        check(
            self.learning_starts >= 1,
            "learning_starts must be at least 1",
        )?;
        if let Some(p) = &self.prioritized {
            if let Err(e) = p.validate() {
                check(false, &format!("prioritized: {e}"))?;
            }
        }
        check(
            (1..=4096).contains(&self.head_hidden),
            "head_hidden must be from 1 to 4096",
        )?;
        check(self.log_every >= 1, "log_every must be at least 1")?;
        check(
            self.eval_episodes <= 1_000_000,
            "eval_episodes must be at most 1e6",
        )?;
        let g = &self.generator;
        check(
            g.gate.is_finite() && (0.0..=1.0).contains(&g.gate),
            "generator.gate must be in [0, 1]",
        )?;
        check(
            g.retrain_at.windows(2).all(|w| w[0] < w[1]) && !g.retrain_at.contains(&0),
            "generator.retrain_at must be increasing dataset sizes of at least 1",
        )?;
        check(
            g.val_share.is_finite() && (0.0..0.9).contains(&g.val_share),
            "generator.val_share must be in [0, 0.9)",
        )?;
        check(
            (1..=4096).contains(&g.batch) && g.lr.is_finite() && g.lr > 0.0,
            "generator.batch must be from 1 to 4096 and generator.lr > 0",
        )?;
        check(
            g.steps_per_round <= 1_000_000,
            "generator.steps_per_round must be at most 1e6",
        )?;
        problems.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip() {
        let c = HigherConfig::default();
        c.validate().unwrap();
        assert_eq!(HigherConfig::from_toml(&c.to_toml().unwrap()).unwrap(), c);
        assert!((c.epsilon(0) - 1.0).abs() < 1e-12);
        assert!((c.epsilon(200_000) - 0.525).abs() < 1e-12);
        assert!((c.epsilon(10_000_000) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn bad_values_say_what_is_wrong() {
        let e = HigherConfig::from_toml("method = \"hindsight\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown method `hindsight`"), "{e}");
        let e = HigherConfig::from_toml("method = \"noisy:2\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("probability in [0, 1]"), "{e}");
        let e = HigherConfig::from_toml("fusion = \"sum\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("gated_attention"), "{e}");
        let e = HigherConfig::from_toml("batch_sise = 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("batch_sise"), "{e}");
        let e = HigherConfig::from_toml("[generator]\nretrain_at = [5, 3]")
            .unwrap_err()
            .to_string();
        assert!(e.contains("increasing"), "{e}");
    }
}
