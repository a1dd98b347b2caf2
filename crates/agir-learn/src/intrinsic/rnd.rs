//! Random network distillation (Burda et al. 2019, "Exploration by Random Network
//! Distillation", sec. 2.2): a predictor is trained to match a fixed, randomly initialised
//! target network on the next observation; the prediction error `||f^(s') - f(s')||_2` is the
//! bonus, high on observations the predictor has seen little of.
//!
//! The bonus is the raw error times beta, as in the RND baseline of the RIDE code
//! (`src/algos/rnd.py`) that the thesis compares with; `normalise = true` divides it by the
//! running standard deviation of the raw bonuses instead (Burda et al. normalise by the std of
//! intrinsic *returns*; per-step normalisation is the simpler form). The predictor loss is
//! weighted by `loss_coef` (0.1 in the RIDE code's RND baseline), summed over an unroll's steps
//! and averaged over unrolls as that code's `losses.py`; target and predictor are both its
//! state embedding network (`ObsNet::state_embedding`, orthogonally initialised).

use std::path::Path;

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use super::nets::{self, ObsNet, RunningStats};
use super::{IntrinsicError, IntrinsicLosses, IntrinsicReward, TransitionBatch};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::nn::{cpu, seeded, to_vec, GridView};

/// RND's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RndConfig {
    /// beta, the weight of the bonus (0.1: the RIDE sweep).
    pub coef: f32,
    /// Size of the target's output.
    pub embed: usize,
    /// Learning rate of the predictor (1e-4 as the policy's).
    pub lr: f64,
    /// Weight of the predictor loss (0.1 in the RIDE code).
    pub loss_coef: f32,
    /// Divide the bonus by the running std of raw bonuses. Off by default: the RND baseline
    /// the thesis compares with (RIDE's `src/algos/rnd.py`) pays the raw error times beta.
    pub normalise: bool,
    /// Global-norm gradient clipping of the predictor (40 as the policy's).
    pub grad_clip: f32,
}

impl Default for RndConfig {
    fn default() -> Self {
        RndConfig {
            coef: 0.1,
            embed: 128,
            lr: 1e-4,
            loss_coef: 0.1,
            normalise: false,
            grad_clip: 40.0,
        }
    }
}

impl RndConfig {
    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), IntrinsicError> {
        if self.embed == 0
            || !self.lr.is_finite()
            || self.lr <= 0.0
            || self.loss_coef.is_nan()
            || self.loss_coef <= 0.0
        {
            return Err(IntrinsicError::Config(format!(
                "rnd needs embed > 0, lr > 0 and loss_coef > 0, got {}, {}, {}",
                self.embed, self.lr, self.loss_coef
            )));
        }
        Ok(())
    }
}

/// RND: the fixed target, the trained predictor and the bonus statistics.
pub struct Rnd {
    cfg: RndConfig,
    grid: GridView,
    target: ObsNet,
    predictor: ObsNet,
    optim: ModuleOptimizer,
    stats: RunningStats,
    train_device: Device,
    infer_device: Device,
}

impl Rnd {
    /// Both networks initialised from `seed`, for `grid` views.
    pub fn new(cfg: RndConfig, grid: GridView, seed: u64) -> Result<Rnd, IntrinsicError> {
        cfg.validate()?;
        let train_device = cpu(true);
        let infer_device = cpu(false);
        // The target never trains: it lives on the device without autodiff.
        let (target, predictor) = seeded(seed, |d| {
            (
                crate::nn::materialised(ObsNet::state_embedding(grid, cfg.embed, d)).valid(),
                crate::nn::materialised(ObsNet::state_embedding(grid, cfg.embed, d)),
            )
        });
        Ok(Rnd {
            cfg,
            grid,
            target,
            predictor,
            optim: nets::optimizer(),
            stats: RunningStats::default(),
            train_device,
            infer_device,
        })
    }

    /// The raw prediction errors `||f^(s') - f(s')||_2` of the batch's next observations.
    pub fn prediction_errors(&self, batch: &TransitionBatch<'_>) -> Vec<f32> {
        let n = batch.len();
        let d = &self.infer_device;
        let t = self.target.forward_bytes(batch.next_obs, n, self.grid, d);
        let p = self
            .predictor
            .valid()
            .forward_bytes(batch.next_obs, n, self.grid, d);
        to_vec((p - t).powf_scalar(2.0).sum_dim(1).sqrt())
    }
}

impl IntrinsicReward for Rnd {
    fn name(&self) -> &'static str {
        "rnd"
    }

    fn rewards(&mut self, batch: &TransitionBatch<'_>) -> Result<Vec<f32>, IntrinsicError> {
        batch.check()?;
        if batch.is_empty() {
            return Ok(Vec::new());
        }
        let raw = self.prediction_errors(batch);
        if !self.cfg.normalise {
            return Ok(raw);
        }
        self.stats.update(&raw);
        let std = self.stats.std() as f32;
        Ok(raw.iter().map(|r| r / std).collect())
    }

    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<IntrinsicLosses, IntrinsicError> {
        batch.check()?;
        if batch.is_empty() {
            return Ok(IntrinsicLosses::default());
        }
        let n = batch.len();
        let target = self
            .target
            .forward_bytes(batch.next_obs, n, self.grid, &self.infer_device);
        let target = burn::tensor::Tensor::from_data(target.into_data(), &self.train_device);
        let pred = self
            .predictor
            .forward_bytes(batch.next_obs, n, self.grid, &self.train_device);
        // RIDE's rnd.py trains the predictor on the L2 norm of its error (unsquared, as the
        // forward model of RIDE); the 1e-12 keeps the gradient finite at an exact match.
        let loss = (pred - target)
            .powf_scalar(2.0)
            .sum_dim(1)
            .add_scalar(1e-12)
            .sqrt()
            .mean();
        let value = to_vec(loss.clone())[0];
        // Summed over an unroll's steps and averaged over unrolls, as RIDE's losses.py.
        let scale = batch.steps_per_unroll() as f32;
        let predictor = self.predictor.clone();
        self.predictor = nets::step(
            &mut self.optim,
            predictor,
            loss * (self.cfg.loss_coef * scale),
            self.cfg.lr,
            self.cfg.grad_clip,
        );
        Ok(IntrinsicLosses {
            forward: Some(value),
            inverse: None,
        })
    }
}

impl Checkpoint for Rnd {
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError> {
        nets::save_trained(&self.predictor, &self.optim, dir, "rnd_predictor")?;
        crate::checkpoint::save_record(&self.target, dir, "rnd_target")?;
        crate::checkpoint::write_json(&dir.join("rnd_stats.json"), &self.stats)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        nets::load_trained(&mut self.predictor, &mut self.optim, dir, "rnd_predictor")?;
        self.target = crate::checkpoint::load_record(self.target.clone(), dir, "rnd_target")?;
        self.stats = crate::checkpoint::read_json(&dir.join("rnd_stats.json"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::Owned;
    use super::*;

    fn fixed_batch() -> Owned {
        let mut o = Owned::new(&[2, 2], &[true, true], &[1, 2], &[1, 1]);
        for (i, x) in o.next_obs.iter_mut().enumerate() {
            *x = (i % 11) as u8;
        }
        o
    }

    #[test]
    fn predictor_learns_a_fixed_observation_and_its_bonus_falls() {
        let cfg = RndConfig {
            lr: 1e-3,
            normalise: false,
            ..RndConfig::default()
        };
        let mut m = Rnd::new(cfg, GridView::MINIGRID, 3).unwrap();
        let o = fixed_batch();
        let before = m.rewards(&o.batch()).unwrap()[0];
        let first = m.update(&o.batch()).unwrap().forward.unwrap();
        let mut last = first;
        for _ in 0..60 {
            last = m.update(&o.batch()).unwrap().forward.unwrap();
        }
        let after = m.rewards(&o.batch()).unwrap()[0];
        assert!(last < 0.5 * first, "loss {first} -> {last}");
        assert!(after < before, "bonus {before} -> {after}");
    }

    #[test]
    fn same_seed_same_bonus() {
        let o = fixed_batch();
        let a = Rnd::new(RndConfig::default(), GridView::MINIGRID, 9)
            .unwrap()
            .prediction_errors(&o.batch());
        let b = Rnd::new(RndConfig::default(), GridView::MINIGRID, 9)
            .unwrap()
            .prediction_errors(&o.batch());
        assert_eq!(a, b);
        assert!(a[0] > 0.0);
    }
}
