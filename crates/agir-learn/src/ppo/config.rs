//! The configuration of a PPO run, read from TOML and validated when built. Defaults are
//! CleanRL's `ppo.py` (Huang et al. 2022, "The 37 Implementation Details of PPO") unless a
//! comment says otherwise.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::intrinsic::IntrinsicConfig;
use crate::nn::NetworkConfig;

/// A PPO run with an optional intrinsic reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// The environment id, e.g. `MiniGrid-DoorKey-5x5-v0`.
    pub env: String,
    /// Drop the extrinsic reward.
    pub rewardless: bool,
    /// The run seed: initialisation, sampling, minibatch order and episode layouts.
    pub seed: u64,
    /// Environment frames of the run.
    pub total_frames: u64,
    /// Environments stepped together.
    pub num_envs: usize,
    /// Steps per environment per rollout.
    pub num_steps: usize,
    /// Adam's learning rate (2.5e-4).
    pub lr: f64,
    /// Anneal the learning rate linearly to 0 over the run.
    pub anneal_lr: bool,
    /// The discount gamma.
    pub gamma: f32,
    /// GAE's lambda.
    pub gae_lambda: f32,
    /// Minibatches per epoch (whole unrolls each; must divide `num_envs`).
    pub num_minibatches: usize,
    /// Epochs over each rollout.
    pub update_epochs: usize,
    /// Normalise advantages per minibatch.
    pub norm_adv: bool,
    /// The surrogate's clipping epsilon.
    pub clip_coef: f32,
    /// Clip the value loss around the rollout's values.
    pub clip_vloss: bool,
    /// Weight of the entropy bonus.
    pub ent_coef: f32,
    /// Weight of the value loss.
    pub vf_coef: f32,
    /// Global-norm gradient clipping.
    pub max_grad_norm: f32,
    /// The network (the IMPALA one).
    pub network: NetworkConfig,
    /// The intrinsic reward, with its coefficient.
    pub intrinsic: IntrinsicConfig,
    /// Write a metrics row every this many frames.
    pub log_every: u64,
    /// Write a checkpoint every this many frames (and at the end).
    pub checkpoint_every: u64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            env: "MiniGrid-DoorKey-5x5-v0".into(),
            rewardless: false,
            seed: 1,
            total_frames: 500_000,
            num_envs: 16,
            num_steps: 128,
            lr: 2.5e-4,
            anneal_lr: true,
            gamma: 0.99,
            gae_lambda: 0.95,
            num_minibatches: 4,
            update_epochs: 4,
            norm_adv: true,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.01,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            network: NetworkConfig::default(),
            intrinsic: IntrinsicConfig::None,
            log_every: 10_000,
            checkpoint_every: 100_000,
        }
    }
}

impl PpoConfig {
    /// Reads and validates a TOML config.
    pub fn from_toml(text: &str) -> Result<PpoConfig, ConfigError> {
        let cfg: PpoConfig = toml::from_str(text).map_err(|e| ConfigError::toml("PPO", e))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks the values and reports every problem at once.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut problems = crate::config::Problems::default();
        let mut check = |ok: bool, msg: &str| -> Result<(), ConfigError> {
            problems.require(ok, msg);
            Ok(())
        };
        check(self.total_frames > 0, "total_frames must be > 0")?;
        check(self.checkpoint_every > 0, "checkpoint_every must be > 0")?;
        check(
            self.num_envs > 0 && self.num_steps > 0,
            "num_envs and num_steps must be > 0",
        )?;
        if let Err(e) =
            crate::config::batch_fits(self.num_steps, self.num_envs, "num_steps x num_envs")
        {
            check(false, &e.to_string())?;
        }
        check(
            self.num_minibatches > 0 && self.num_envs.is_multiple_of(self.num_minibatches),
            "num_minibatches must divide num_envs (minibatches hold whole unrolls)",
        )?;
        check(self.update_epochs > 0, "update_epochs must be > 0")?;
        check(
            self.lr.is_finite() && self.lr > 0.0,
            "lr must be > 0 (2.5e-4)",
        )?;
        check((0.0..=1.0).contains(&self.gamma), "gamma must be in [0, 1]")?;
        check(
            (0.0..=1.0).contains(&self.gae_lambda),
            "gae_lambda must be in [0, 1]",
        )?;
        check(self.clip_coef > 0.0, "clip_coef must be > 0 (0.2)")?;
        check(
            self.ent_coef >= 0.0 && self.vf_coef >= 0.0 && self.max_grad_norm >= 0.0,
            "ent_coef, vf_coef and max_grad_norm must be >= 0",
        )?;
        check(self.log_every > 0, "log_every must be > 0")?;
        for r in [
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

    /// Frames per rollout.
    pub fn rollout_frames(&self) -> u64 {
        (self.num_envs * self.num_steps) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minibatches_must_divide_the_environments() {
        let e = PpoConfig::from_toml("num_envs = 6\nnum_minibatches = 4")
            .unwrap_err()
            .to_string();
        assert!(e.contains("num_minibatches"), "{e}");
        assert!(PpoConfig::from_toml("num_envs = 8\nnum_minibatches = 4").is_ok());
        assert!(PpoConfig::from_toml("clip = 0.1").is_err());
    }
}
