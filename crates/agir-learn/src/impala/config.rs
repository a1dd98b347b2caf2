//! The configuration of an IMPALA run, read from TOML and validated when built. Defaults are the
//! RIDE / TorchBeast MiniGrid settings (prior-art table B1) except where a comment says why.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::intrinsic::IntrinsicConfig;
use crate::nn::NetworkConfig;
use crate::optim::OptimizerConfig;

/// How rewards are clipped before the return computation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardClip {
    /// The total reward (extrinsic + beta x intrinsic) clipped to [-1, 1] (TorchBeast's
    /// `abs_one`, what RIDE and the DoWhaM fork use).
    #[default]
    AbsOne,
    /// No clipping.
    None,
}

/// How the per-step losses of a batch are reduced to one number.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LossReduction {
    /// Summed over time, averaged over the batch: `torch.sum(torch.mean(x, dim=1))` in the
    /// losses of RIDE, the DoWhaM fork and AMIGo, which the thesis' runs used.
    #[default]
    SumTimeMeanBatch,
    /// Summed over time and batch, as TorchBeast's `monobeast.py` (the gradient is `B` times
    /// larger, so the global-norm clip binds `B` times earlier).
    Sum,
}

/// An IMPALA run (Espeholt et al. 2018) with an optional intrinsic reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImpalaConfig {
    /// The environment id (`agir envs` lists them), e.g. `MiniGrid-MultiRoom-N7-S4-v0`.
    pub env: String,
    /// Drop the extrinsic reward (the rewardless runs of thesis 3.6.2).
    pub rewardless: bool,
    /// The run seed: initialisation, action sampling and every episode's layout
    /// (`episode_seed(seed, environment index, episode)`).
    pub seed: u64,
    /// Environment frames of the run.
    pub total_frames: u64,
    /// Frames over which the learning rate decays linearly to 0 (0: `total_frames`). Kept apart
    /// from the run length because shortening a run silently changes the schedule otherwise
    /// (RIDE issue #4; prior-art note N1.5).
    pub lr_decay_frames: u64,
    /// Unroll length T.
    pub unroll_length: usize,
    /// Unrolls per learner batch (B).
    pub batch_size: usize,
    /// Actor threads; 0 runs actor and learner in turn on the calling thread (no policy lag).
    /// Every learner batch is one unroll of every actor's environments, so
    /// `max(actors, 1) * envs_per_actor` must equal `batch_size`.
    pub actors: usize,
    /// Environments each actor steps together with one batched inference; 0 (the default):
    /// `batch_size / max(actors, 1)`, so that changing `batch_size` alone keeps one learner
    /// batch per actor call.
    pub envs_per_actor: usize,
    /// With actor threads, the learner steps between the parameters that played a batch and
    /// the step that learns from it (1: the actors play the next batch while the learner learns
    /// this one). Fixed rather than left to thread timing, so a seed and a thread count give
    /// one run; V-trace corrects the lag.
    pub policy_lag: u64,
    /// The discount gamma.
    pub discount: f32,
    /// Weight of the baseline (value) loss.
    pub baseline_cost: f32,
    /// Weight of the entropy bonus (RIDE: 5e-4 for DoWhaM, 1e-3 for RIDE and COUNT).
    pub entropy_cost: f32,
    /// Base learning rate (1e-4).
    pub lr: f64,
    /// The optimiser (RMSprop, alpha 0.99, eps 1e-5, no momentum). An `[optimizer]` table
    /// replaces the whole default: its missing keys take [`OptimizerConfig`]'s defaults
    /// (eps 1e-8), so give `eps` too.
    pub optimizer: OptimizerConfig,
    /// Global-norm gradient clipping (40).
    pub grad_clip: f32,
    /// How the losses are reduced over time and batch.
    pub loss_reduction: LossReduction,
    /// Reward clipping.
    pub reward_clip: RewardClip,
    /// V-trace's rho-bar and c-bar (1).
    pub vtrace_clip: f32,
    /// The network.
    pub network: NetworkConfig,
    /// The intrinsic reward, with its coefficient.
    pub intrinsic: IntrinsicConfig,
    /// Write a metrics row every this many frames.
    pub log_every: u64,
    /// Write a checkpoint every this many frames (0: only at the end; 1 M by default, about six
    /// minutes of a width-128 run on two cores).
    pub checkpoint_every: u64,
}

impl Default for ImpalaConfig {
    fn default() -> Self {
        ImpalaConfig {
            env: "MiniGrid-MultiRoom-N7-S4-v0".into(),
            rewardless: false,
            seed: 1,
            total_frames: 30_000_000,
            lr_decay_frames: 0,
            unroll_length: 100,
            batch_size: 32,
            // Two cores: one actor thread stepping many environments beats many actors.
            actors: 1,
            envs_per_actor: 0,
            policy_lag: 1,
            discount: 0.99,
            baseline_cost: 0.5,
            entropy_cost: 5e-4,
            lr: 1e-4,
            optimizer: OptimizerConfig {
                eps: 1e-5,
                ..OptimizerConfig::default()
            },
            grad_clip: 40.0,
            loss_reduction: LossReduction::SumTimeMeanBatch,
            reward_clip: RewardClip::AbsOne,
            vtrace_clip: 1.0,
            network: NetworkConfig::default(),
            intrinsic: IntrinsicConfig::None,
            log_every: 10_000,
            checkpoint_every: 1_000_000,
        }
    }
}

/// The most actor threads a run may ask for.
pub const MAX_ACTORS: usize = 1024;

impl ImpalaConfig {
    /// Reads and validates a TOML config.
    pub fn from_toml(text: &str) -> Result<ImpalaConfig, ConfigError> {
        let cfg: ImpalaConfig = toml::from_str(text).map_err(|e| ConfigError::toml("IMPALA", e))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The config as TOML (saved beside a run).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks the values and reports every problem at once, each saying what it should be.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut problems = crate::config::Problems::default();
        let mut check = |ok: bool, msg: &str| -> Result<(), ConfigError> {
            problems.require(ok, msg);
            Ok(())
        };
        check(self.total_frames > 0, "total_frames must be > 0")?;
        check(
            self.unroll_length > 0,
            "unroll_length must be > 0 (IMPALA: 100)",
        )?;
        check(self.batch_size > 0, "batch_size must be > 0 (IMPALA: 32)")?;
        if let Err(e) = crate::config::batch_fits(
            self.unroll_length,
            self.batch_size,
            "unroll_length x batch_size",
        ) {
            check(false, &e.to_string())?;
        }
        check(
            self.actors <= MAX_ACTORS,
            &format!(
                "actors = {} is above the limit of {MAX_ACTORS} (each actor is a thread; the \
                 papers' 40 on a 40-core machine, 1 or 2 here)",
                self.actors
            ),
        )?;
        let actors = self.actors.max(1);
        if self.envs_per_actor == 0 {
            check(
                self.batch_size.is_multiple_of(actors),
                &format!(
                    "batch_size = {} must be a multiple of the {actors} actor(s): each steps \
                     batch_size / actors environments",
                    self.batch_size
                ),
            )?;
        } else {
            check(
                actors * self.envs_per_actor == self.batch_size,
                &format!(
                    "each learner batch is one unroll of every actor: max(actors, 1) x \
                     envs_per_actor = {actors} x {} = {} must equal batch_size = {} (leave \
                     envs_per_actor out, or 0, to use batch_size / actors)",
                    self.envs_per_actor,
                    actors * self.envs_per_actor,
                    self.batch_size
                ),
            )?;
        }
        check(
            self.actors == 0 || (1..=1000).contains(&self.policy_lag),
            "policy_lag must be in 1..=1000 with actor threads (1: actors play the next batch \
             while the learner learns this one)",
        )?;
        check(
            (0.0..=1.0).contains(&self.discount),
            "discount must be in [0, 1] (0.99)",
        )?;
        check(
            self.baseline_cost >= 0.0 && self.entropy_cost >= 0.0,
            "baseline_cost and entropy_cost must be >= 0",
        )?;
        check(
            self.lr.is_finite() && self.lr > 0.0,
            "lr must be > 0 (1e-4)",
        )?;
        check(
            self.grad_clip >= 0.0,
            "grad_clip must be >= 0 (0 = no clipping; 40)",
        )?;
        check(self.vtrace_clip > 0.0, "vtrace_clip must be > 0 (1)")?;
        check(self.log_every > 0, "log_every must be > 0")?;
        for r in [
            self.optimizer.validate("optimizer"),
            self.network.validate(),
            self.intrinsic
                .validate()
                .map_err(|e| ConfigError::new(e.to_string())),
        ] {
            if let Err(e) = r {
                check(false, &e.to_string())?;
            }
        }
        problems.finish()
    }

    /// Environments per actor: [`envs_per_actor`](Self::envs_per_actor), or
    /// `batch_size / max(actors, 1)` when it is 0.
    pub fn actor_envs(&self) -> usize {
        match self.envs_per_actor {
            0 => self.batch_size / self.actors.max(1),
            n => n,
        }
    }

    /// Frames of the learning-rate decay.
    pub fn decay_frames(&self) -> u64 {
        if self.lr_decay_frames == 0 {
            self.total_frames
        } else {
            self.lr_decay_frames
        }
    }

    /// The learning rate after `frames` frames: linear from `lr` to 0 over
    /// [`decay_frames`](Self::decay_frames) (TorchBeast's `LambdaLR`), then 0.
    pub fn lr_at(&self, frames: u64) -> f64 {
        let p = (frames as f64 / self.decay_frames() as f64).min(1.0);
        self.lr * (1.0 - p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_with_intrinsic_section_and_validation_messages() {
        let cfg = ImpalaConfig::from_toml(
            "env = \"MiniGrid-Empty-5x5-v0\"\ntotal_frames = 1000\n\
             [intrinsic]\nmethod = \"dowham\"\ncoef = 0.1\n",
        )
        .unwrap();
        assert_eq!(cfg.intrinsic.coef(), 0.1);
        assert!(ImpalaConfig::from_toml("unrol_length = 3").is_err());
        let e = ImpalaConfig::from_toml("batch_size = 0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("batch_size"), "{e}");
    }

    #[test]
    fn learning_rate_decays_linearly_over_its_own_horizon() {
        let cfg = ImpalaConfig {
            total_frames: 100,
            lr_decay_frames: 200,
            lr: 1.0,
            ..ImpalaConfig::default()
        };
        assert!((cfg.lr_at(0) - 1.0).abs() < 1e-12);
        assert!((cfg.lr_at(100) - 0.5).abs() < 1e-12);
        assert_eq!(cfg.lr_at(400), 0.0);
    }
}
