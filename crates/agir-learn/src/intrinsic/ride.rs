//! RIDE, "Rewarding Impact-Driven Exploration" (Raileanu & Rocktaschel 2020, sec. 3): the bonus
//! is the change a step makes in a learnt state embedding, discounted by the episodic count,
//!
//! ```text
//! r^i(s_t, a_t, s_{t+1}) = ||phi(s_{t+1}) - phi(s_t)||_2 / sqrt(N^tau(s_{t+1}))
//! ```
//!
//! and `phi` is shaped by an inverse model (predict `a_t` from `phi(s_t), phi(s_{t+1})`, so
//! `phi` keeps what the agent controls) and a forward model (predict `phi(s_{t+1})` from
//! `phi(s_t), a_t`), as in ICM (Pathak et al. 2017). Losses as in the RIDE code: forward x 10,
//! inverse x 0.1; the forward loss is the (unsquared) L2 norm of the error, as `torch.norm` in
//! RIDE's `losses.py`, with the gradient flowing into both embeddings; both losses summed over
//! an unroll's steps and averaged over unrolls, as there. The networks are RIDE's MiniGrid
//! ones (`models.py`): the state embedding is three convolutions ending in 128 channels, the
//! models one hidden layer of 256, all initialised orthogonally with zero biases; the
//! embedding, forward and inverse models are clipped each on its own gradient norm.

use std::path::Path;

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::nets::{self, ObsNet};
use super::{IntrinsicError, IntrinsicLosses, IntrinsicReward, TransitionBatch};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::nn::{cpu, seeded, to_vec, GridView, Mlp, MlpConfig};
use crate::optim::clip_global_norm;

/// RIDE's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RideConfig {
    /// beta, the weight of the bonus (0.5, the RIDE code's default and its MultiRoom-N12-S10
    /// value; the preset uses 0.1, the value of its commands for MultiRoom-N7-S4 and
    /// KeyCorridorS3R3).
    pub coef: f32,
    /// Size of the embedding phi.
    pub embed: usize,
    /// Hidden width of the forward and inverse models.
    pub hidden: usize,
    /// Learning rate of the embedding and models (1e-4 as the policy's).
    pub lr: f64,
    /// Weight of the forward-model loss (10 in the RIDE code).
    pub forward_coef: f32,
    /// Weight of the inverse-model loss (0.1 in the RIDE code).
    pub inverse_coef: f32,
    /// Global-norm gradient clipping (40 as the policy's).
    pub grad_clip: f32,
}

impl Default for RideConfig {
    fn default() -> Self {
        RideConfig {
            coef: 0.5,
            embed: 128,
            hidden: 256,
            lr: 1e-4,
            forward_coef: 10.0,
            inverse_coef: 0.1,
            grad_clip: 40.0,
        }
    }
}

impl RideConfig {
    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), IntrinsicError> {
        if self.embed == 0 || self.hidden == 0 || !self.lr.is_finite() || self.lr <= 0.0 {
            return Err(IntrinsicError::Config(format!(
                "ride needs embed > 0, hidden > 0 and lr > 0, got {}, {}, {}",
                self.embed, self.hidden, self.lr
            )));
        }
        if self.forward_coef.is_nan()
            || self.forward_coef < 0.0
            || self.inverse_coef.is_nan()
            || self.inverse_coef < 0.0
        {
            return Err(IntrinsicError::Config(
                "ride forward_coef and inverse_coef must be >= 0".into(),
            ));
        }
        Ok(())
    }
}

/// The embedding and the two models RIDE trains together.
#[derive(Module, Debug)]
pub struct RideModels {
    embedding: ObsNet,
    forward_model: Mlp,
    inverse_model: Mlp,
}

/// RIDE: its models and their optimiser.
pub struct Ride {
    cfg: RideConfig,
    actions: usize,
    grid: GridView,
    models: RideModels,
    optim: ModuleOptimizer,
    train_device: Device,
    infer_device: Device,
}

impl Ride {
    /// The models initialised from `seed`, for `actions` actions and `grid` views.
    pub fn new(
        cfg: RideConfig,
        actions: usize,
        grid: GridView,
        seed: u64,
    ) -> Result<Ride, IntrinsicError> {
        cfg.validate()?;
        let (e, h) = (cfg.embed, cfg.hidden);
        // RIDE's models.py: orthogonal weights (ReLU's gain in hidden layers, 1 in output
        // layers), zero biases.
        let gain = crate::nn::init::RELU_GAIN;
        let models = seeded(seed, |d| {
            crate::nn::materialised(RideModels {
                embedding: ObsNet::state_embedding(grid, e, d),
                forward_model: MlpConfig {
                    sizes: vec![e + actions, h, e],
                }
                .init(d)
                .orthogonal(gain, 1.0),
                inverse_model: MlpConfig {
                    sizes: vec![2 * e, h, actions],
                }
                .init(d)
                .orthogonal(gain, 1.0),
            })
        });
        Ok(Ride {
            cfg,
            actions,
            grid,
            models,
            optim: nets::optimizer(),
            train_device: cpu(true),
            infer_device: cpu(false),
        })
    }

    fn check_actions(&self, batch: &TransitionBatch<'_>) -> Result<(), IntrinsicError> {
        match batch.actions.iter().find(|&&a| a as usize >= self.actions) {
            Some(&a) => Err(IntrinsicError::Action {
                action: a,
                actions: self.actions,
            }),
            None => Ok(()),
        }
    }

    /// `||phi(s_{t+1}) - phi(s_t)||_2` per transition, before the episodic discount.
    pub fn impact(&self, batch: &TransitionBatch<'_>) -> Vec<f32> {
        let n = batch.len();
        let d = &self.infer_device;
        let phi = self.models.embedding.valid();
        let now = phi.forward_bytes(batch.obs, n, self.grid, d);
        let next = phi.forward_bytes(batch.next_obs, n, self.grid, d);
        to_vec((next - now).powf_scalar(2.0).sum_dim(1).sqrt())
    }
}

impl IntrinsicReward for Ride {
    fn name(&self) -> &'static str {
        "ride"
    }

    fn rewards(&mut self, batch: &TransitionBatch<'_>) -> Result<Vec<f32>, IntrinsicError> {
        batch.check()?;
        if batch.is_empty() {
            return Ok(Vec::new());
        }
        Ok(self
            .impact(batch)
            .into_iter()
            .zip(batch.episodic_count)
            .map(|(i, &n)| i / (n.max(1) as f32).sqrt())
            .collect())
    }

    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<IntrinsicLosses, IntrinsicError> {
        batch.check()?;
        self.check_actions(batch)?;
        if batch.is_empty() {
            return Ok(IntrinsicLosses::default());
        }
        let n = batch.len();
        let d = &self.train_device;
        let m = &self.models;
        let now = m.embedding.forward_bytes(batch.obs, n, self.grid, d);
        let next = m.embedding.forward_bytes(batch.next_obs, n, self.grid, d);
        let mut onehot = vec![0.0f32; n * self.actions];
        for (i, &a) in batch.actions.iter().enumerate() {
            onehot[i * self.actions + a as usize] = 1.0;
        }
        let onehot = Tensor::<2>::from_data(TensorData::new(onehot, [n, self.actions]), d);
        let predicted = m
            .forward_model
            .forward(Tensor::cat(vec![now.clone(), onehot], 1));
        // The 1e-12 keeps the norm's gradient finite (0) where a prediction is exact.
        let forward = (predicted - next.clone())
            .powf_scalar(2.0)
            .sum_dim(1)
            .add_scalar(1e-12)
            .sqrt()
            .mean();
        let logits = m.inverse_model.forward(Tensor::cat(vec![now, next], 1));
        let taken = Tensor::<2, Int>::from_data(
            TensorData::new(
                batch.actions.iter().map(|&a| i64::from(a)).collect(),
                [n, 1],
            ),
            d,
        );
        let inverse = log_softmax(logits, 1).gather(1, taken).mean().neg();
        let (fv, iv) = (to_vec(forward.clone())[0], to_vec(inverse.clone())[0]);
        // RIDE's losses.py sums over an unroll's steps and averages over unrolls.
        let scale = batch.steps_per_unroll() as f32;
        let loss = (forward * self.cfg.forward_coef + inverse * self.cfg.inverse_coef) * scale;
        let models = self.models.clone();
        self.models = nets::step_clipping_parts(
            &mut self.optim,
            models,
            loss,
            self.cfg.lr,
            self.cfg.grad_clip,
            |m, grads, clip| {
                clip_global_norm(&m.embedding, grads, clip);
                clip_global_norm(&m.forward_model, grads, clip);
                clip_global_norm(&m.inverse_model, grads, clip);
            },
        );
        Ok(IntrinsicLosses {
            forward: Some(fv),
            inverse: Some(iv),
        })
    }
}

impl Checkpoint for Ride {
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError> {
        nets::save_trained(&self.models, &self.optim, dir, "ride")
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        nets::load_trained(&mut self.models, &mut self.optim, dir, "ride")
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::Owned;
    use super::*;

    fn varied() -> Owned {
        let mut o = Owned::new(&[2, 1, 5], &[true, true, false], &[1, 2, 3], &[1, 4, 1]);
        for (i, x) in o.obs.iter_mut().enumerate() {
            *x = (i % 7) as u8;
        }
        for (i, x) in o.next_obs.iter_mut().enumerate() {
            *x = (i % 5) as u8;
        }
        o
    }

    #[test]
    fn bonus_is_zero_when_the_embedding_does_not_move() {
        let mut m = Ride::new(RideConfig::default(), 7, GridView::MINIGRID, 1).unwrap();
        let mut o = varied();
        o.next_obs = o.obs.clone();
        let r = m.rewards(&o.batch()).unwrap();
        assert!(r.iter().all(|&x| x == 0.0), "{r:?}");
    }

    #[test]
    fn bonus_is_discounted_by_the_episodic_count() {
        let mut m = Ride::new(RideConfig::default(), 7, GridView::MINIGRID, 1).unwrap();
        let mut o = varied();
        // Same transition twice, second time the fourth visit of s_{t+1}.
        o.obs = [
            o.obs[..147].to_vec(),
            o.obs[..147].to_vec(),
            o.obs[..147].to_vec(),
        ]
        .concat();
        o.next_obs = [
            o.next_obs[..147].to_vec(),
            o.next_obs[..147].to_vec(),
            o.next_obs[..147].to_vec(),
        ]
        .concat();
        let r = m.rewards(&o.batch()).unwrap();
        assert!(r[0] > 0.0);
        assert!((r[1] - r[0] / 2.0).abs() < 1e-5, "{r:?}");
    }

    #[test]
    fn forward_and_inverse_losses_fall_on_a_fixed_batch() {
        let cfg = RideConfig {
            lr: 1e-3,
            ..RideConfig::default()
        };
        let mut m = Ride::new(cfg, 7, GridView::MINIGRID, 2).unwrap();
        let o = varied();
        let first = m.update(&o.batch()).unwrap();
        let mut last = first;
        for _ in 0..80 {
            last = m.update(&o.batch()).unwrap();
        }
        assert!(
            last.inverse.unwrap() < first.inverse.unwrap(),
            "{first:?} -> {last:?}"
        );
        assert!(
            last.forward.unwrap() < first.forward.unwrap(),
            "{first:?} -> {last:?}"
        );
        let bad = Owned::new(&[9], &[true], &[1], &[1]);
        assert!(m.update(&bad.batch()).is_err());
    }

    /// `unrolls` unrolls of `len` random-action steps on MultiRoom-N7-S4 (its 7 actions).
    fn multiroom(unrolls: usize, len: usize, seed: u64) -> Owned {
        use agir_core::Env;
        use rand::{Rng, SeedableRng};
        let mut env = agir_grid::envs::make("MiniGrid-MultiRoom-N7-S4-v0").unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut o = Owned::new(&[], &[], &[], &[]);
        let mut obs = vec![0u8; 147];
        let mut episode = seed * 1000;
        env.reset(episode, &mut obs);
        for _ in 0..unrolls * len {
            let a = rng.random_range(0..7u32);
            o.obs.extend_from_slice(&obs);
            let st = env.step(&a, &mut obs).unwrap();
            o.next_obs.extend_from_slice(&obs);
            o.actions.push(a);
            o.effective.push(st.feedback.effective);
            o.keys.push(0);
            o.episodic.push(1);
            o.done.push(st.done());
            if st.done() {
                episode += 1;
                env.reset(episode, &mut obs);
            }
        }
        o
    }

    /// The inverse model learns which action was taken from the embeddings of MultiRoom
    /// transitions at the preset's learning rate, with RIDE's initialisation and loss
    /// reduction: the inverse loss falls clearly below chance (ln 7 = 1.946) in 200 updates.
    /// With burn's default initialisation and losses averaged over all transitions it did not
    /// move (docs/dowham.md). The forward loss is off here: at RIDE's weight of 10 it pulls
    /// the embedding toward a constant and the inverse loss stays at chance, in agir and in
    /// the reference alike on these transitions (`scripts/ride/inverse_reference.py`).
    #[test]
    fn the_inverse_model_learns_multiroom_actions_with_rides_initialisation() {
        let cfg = RideConfig {
            coef: 0.1,
            forward_coef: 0.0,
            ..RideConfig::default()
        };
        let mut ride = Ride::new(cfg, 7, GridView::MINIGRID, 0).unwrap();
        let (unrolls, len) = (8, 50);
        let pool: Vec<Owned> = (0..4).map(|s| multiroom(unrolls, len, s)).collect();
        let held_out = multiroom(unrolls, len, 99);
        fn held(o: &Owned, unrolls: usize) -> TransitionBatch<'_> {
            TransitionBatch {
                unrolls,
                ..o.batch()
            }
        }
        let first = ride.update(&held(&pool[0], unrolls)).unwrap();
        for i in 0..200 {
            ride.update(&held(&pool[i % pool.len()], unrolls)).unwrap();
        }
        // Measured on unseen transitions, with a negligible learning rate (the loss only).
        ride.cfg.lr = 1e-30;
        let last = ride.update(&held(&held_out, unrolls)).unwrap();
        let (before, after) = (first.inverse.unwrap(), last.inverse.unwrap());
        assert!(
            (before - 7f32.ln()).abs() < 0.05,
            "initial inverse loss {before}"
        );
        assert!(after < 1.80, "inverse loss {before} -> {after}");
    }

    /// The diagnostic behind `scripts/ride/inverse_reference.py`: RIDE's losses and mean
    /// impact on MultiRoom transitions every 25 updates (env `FC`, `LR`, `STEPS`); with `DUMP`
    /// set, writes the transitions there as JSON for the PyTorch reference instead.
    #[test]
    #[ignore = "a diagnostic: prints, asserts nothing"]
    fn ride_losses_on_multiroom_transitions() {
        let env = |k: &str, d: f64| {
            std::env::var(k)
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(d)
        };
        let cfg = RideConfig {
            coef: 0.1,
            forward_coef: env("FC", 10.0) as f32,
            lr: env("LR", 1e-4),
            ..RideConfig::default()
        };
        let mut ride = Ride::new(cfg, 7, GridView::MINIGRID, 0).unwrap();
        let (unrolls, len) = (8, 50);
        let pool: Vec<Owned> = (0..4).map(|s| multiroom(unrolls, len, s)).collect();
        if let Ok(path) = std::env::var("DUMP") {
            let batches: Vec<_> = pool
                .iter()
                .map(|o| {
                    serde_json::json!({"obs": o.obs, "next_obs": o.next_obs, "actions": o.actions})
                })
                .collect();
            let all = serde_json::json!({"unrolls": unrolls, "len": len, "batches": batches});
            std::fs::write(path, all.to_string()).unwrap();
            return;
        }
        for i in 0..env("STEPS", 300.0) as usize {
            let batch = TransitionBatch {
                unrolls,
                ..pool[i % pool.len()].batch()
            };
            let l = ride.update(&batch).unwrap();
            if i % 25 == 0 {
                let imp = ride.impact(&pool[0].batch());
                let mean = imp.iter().sum::<f32>() / imp.len() as f32;
                eprintln!("{i} {l:?} impact {mean:.5}");
            }
        }
    }
}
