//! The IMPALA learner (Espeholt et al. 2018, sec. 4): a batch of unrolls from possibly stale
//! policies, V-trace targets (sec. 4.1), and one gradient step on the policy-gradient, baseline
//! and entropy losses (sec. 4.2), summed over time and averaged over the batch as the RIDE,
//! DoWhaM and AMIGo code reduce them (`loss_reduction = "sum"`: summed over both, TorchBeast's
//! `monobeast.py`),
//!
//! ```text
//! L = mean_b [ -sum_t rho_t A_t log pi(a_t|x_t) + baseline_cost * 0.5 sum_t (v_t - V(x_t))^2
//!              + entropy_cost * sum_t sum_a pi(a|x_t) log pi(a|x_t) ]
//! ```
//!
//! The intrinsic reward is computed here, on the whole batch, before the models it learns are
//! updated on the same batch (RIDE's order), and added to the extrinsic one with its `beta`.

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::activation::{log_softmax, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use super::config::{ImpalaConfig, LossReduction, RewardClip};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::intrinsic::IntrinsicReward;
use crate::nn::PolicyNet;
use crate::nn::{cpu, seeded, to_vec, GridView};
use crate::optim::clip_global_norm;
use crate::returns::{vtrace, VtraceClip};
use crate::rollout::{mask_bias, score_intrinsic, stack_states, Unroll};
use crate::TrainError;

/// What one learner step measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnStats {
    /// Policy-gradient loss (sum over the batch).
    pub pg: f32,
    /// Baseline loss, `0.5 sum (v_s - V)^2`, before `baseline_cost`.
    pub baseline: f32,
    /// Mean policy entropy per step (nats).
    pub entropy: f32,
    /// Global gradient norm before clipping.
    pub grad_norm: f32,
    /// Mean unscaled intrinsic bonus of the batch.
    pub intrinsic: f32,
    /// Mean extrinsic reward per step.
    pub extrinsic: f32,
    /// Mean policy lag: learner steps between the policy that acted and this update.
    pub policy_lag: f32,
    /// The learning rate used.
    pub lr: f64,
    /// The intrinsic method's forward / predictor loss, if it learns.
    pub intrinsic_forward: Option<f32>,
    /// The intrinsic method's inverse loss, if it has one.
    pub intrinsic_inverse: Option<f32>,
}

/// The learner: the network, its optimiser and the intrinsic reward.
pub struct Learner {
    cfg: ImpalaConfig,
    net: PolicyNet,
    optim: ModuleOptimizer,
    intrinsic: Option<Box<dyn IntrinsicReward>>,
    device: Device,
    steps: u64,
    frames: u64,
}

impl Learner {
    /// A learner for `actions` actions and `grid` views, initialised from the run
    /// seed.
    pub fn new(cfg: &ImpalaConfig, grid: GridView, actions: usize) -> Result<Learner, TrainError> {
        cfg.validate()?;
        let net = seeded(cfg.seed, |d| cfg.network.init(grid, actions, d));
        let intrinsic =
            cfg.intrinsic
                .build(actions, grid, agir_core::seed::splitmix64(cfg.seed ^ 0x1A7))?;
        Ok(Learner {
            cfg: cfg.clone(),
            net,
            optim: cfg.optimizer.build(0.0, crate::optim::ClipMode::Global),
            intrinsic,
            device: cpu(true),
            steps: 0,
            frames: 0,
        })
    }

    /// Replaces the intrinsic reward the config built (a method whose state is shared with
    /// the environments, as AMIGo's teacher).
    pub fn set_intrinsic(&mut self, method: Box<dyn IntrinsicReward>) {
        self.intrinsic = Some(method);
    }

    /// A copy of the policy without autodiff, for actors.
    pub fn policy(&self) -> PolicyNet {
        self.net.valid()
    }

    /// Learner steps taken (the policy version).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Frames consumed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The intrinsic reward, if any.
    pub fn intrinsic(&self) -> Option<&dyn IntrinsicReward> {
        self.intrinsic.as_deref()
    }

    /// The training network.
    pub fn network(&self) -> &PolicyNet {
        &self.net
    }

    /// One learner step on `unrolls` (all of the same length).
    pub fn learn(&mut self, unrolls: &[Unroll]) -> Result<LearnStats, TrainError> {
        let b = unrolls.len();
        let t = unrolls.first().map_or(0, |u| u.len);
        if b == 0 || t == 0 || unrolls.iter().any(|u| u.len != t) {
            return Err(TrainError::Batch(format!(
                "a learner batch needs unrolls of one non-zero length, got {b} unrolls of \
                 lengths {:?}",
                unrolls.iter().map(|u| u.len).collect::<Vec<_>>()
            )));
        }
        let grid = self.net.grid();
        let mut stats = LearnStats {
            policy_lag: unrolls
                .iter()
                .map(|u| self.steps.saturating_sub(u.policy_version) as f32)
                .sum::<f32>()
                / b as f32,
            ..LearnStats::default()
        };

        // Intrinsic rewards on the B x T transitions, env-major.
        let mut bonus = vec![0.0f32; b * t];
        if let Some(m) = self.intrinsic.as_mut() {
            let (r, l) = score_intrinsic(m.as_mut(), unrolls, grid)?;
            bonus = r;
            stats.intrinsic_forward = l.forward;
            stats.intrinsic_inverse = l.inverse;
            stats.intrinsic = bonus.iter().sum::<f32>() / bonus.len().max(1) as f32;
        }
        let beta = self.cfg.intrinsic.coef();
        let rewards: Vec<f32> = unrolls
            .iter()
            .flat_map(|u| u.rewards.iter().copied())
            .zip(&bonus)
            .map(|(r, i)| {
                let total = r + beta * i;
                match self.cfg.reward_clip {
                    RewardClip::AbsOne => total.clamp(-1.0, 1.0),
                    RewardClip::None => total,
                }
            })
            .collect();
        stats.extrinsic =
            unrolls.iter().flat_map(|u| u.rewards.iter()).sum::<f32>() / (b * t) as f32;

        // The network over the T + 1 observations of every unroll.
        let d = &self.device;
        let obs: Vec<u8> = unrolls.iter().flat_map(|u| u.obs.iter().copied()).collect();
        let reset: Vec<bool> = unrolls
            .iter()
            .flat_map(|u| u.reset.iter().copied())
            .collect();
        let refs: Vec<&Unroll> = unrolls.iter().collect();
        let state = stack_states(&refs, self.net.state_size(), d);
        let out = self.net.unroll(&obs, b, t + 1, state, &reset, d);
        let mut logits = out.logits.narrow(1, 0, t);
        if let Some(bias) = mask_bias(unrolls, self.net.actions(), d) {
            logits = logits + bias;
        }
        let log_pi = log_softmax(logits.clone(), 2);
        let actions = Tensor::<3, Int>::from_data(
            TensorData::new(
                unrolls
                    .iter()
                    .flat_map(|u| u.actions.iter().map(|&a| i64::from(a)))
                    .collect(),
                [b, t, 1],
            ),
            d,
        );
        let log_pi_a = log_pi.clone().gather(2, actions).reshape([b, t]);
        let values: Tensor<2> = out.values.reshape([b, t + 1]);
        let target_lp = to_vec(log_pi_a.clone().detach());
        let v_all = to_vec(values.clone().detach());

        // V-trace per unroll on plain slices.
        let clip = VtraceClip {
            rho_bar: self.cfg.vtrace_clip,
            c_bar: self.cfg.vtrace_clip,
            pg_rho_bar: self.cfg.vtrace_clip,
        };
        let mut vs = Vec::with_capacity(b * t);
        let mut adv = Vec::with_capacity(b * t);
        for (i, u) in unrolls.iter().enumerate() {
            let log_rho: Vec<f32> = target_lp[i * t..(i + 1) * t]
                .iter()
                .zip(&u.behaviour_log_prob)
                .map(|(p, m)| p - m)
                .collect();
            let discount: Vec<f32> = u
                .done
                .iter()
                .map(|&d| if d { 0.0 } else { self.cfg.discount })
                .collect();
            let v = &v_all[i * (t + 1)..(i + 1) * (t + 1)];
            let o = vtrace(
                &log_rho,
                &discount,
                &rewards[i * t..(i + 1) * t],
                &v[..t],
                v[t],
                clip,
            )?;
            vs.extend(o.vs);
            adv.extend(o.pg_advantages);
        }
        let vs = Tensor::<2>::from_data(TensorData::new(vs, [b, t]), d);
        let adv = Tensor::<2>::from_data(TensorData::new(adv, [b, t]), d);

        let per_batch = match self.cfg.loss_reduction {
            LossReduction::SumTimeMeanBatch => 1.0 / b as f32,
            LossReduction::Sum => 1.0,
        };
        let pg = (log_pi_a * adv).sum().neg() * per_batch;
        let baseline = (vs - values.narrow(1, 0, t)).powf_scalar(2.0).sum() * (0.5 * per_batch);
        let pi = softmax(logits, 2);
        let neg_entropy = (pi * log_pi).sum() * per_batch;
        stats.pg = to_vec(pg.clone())[0];
        stats.baseline = to_vec(baseline.clone())[0];
        stats.entropy = -to_vec(neg_entropy.clone())[0] / (per_batch * (b * t) as f32);
        let loss = pg + baseline * self.cfg.baseline_cost + neg_entropy * self.cfg.entropy_cost;

        let mut grads = GradientsParams::from_grads(loss.backward(), &self.net);
        stats.grad_norm = clip_global_norm(&self.net, &mut grads, self.cfg.grad_clip) as f32;
        stats.lr = self.cfg.lr_at(self.frames);
        self.net = self.optim.step(stats.lr, self.net.clone(), grads);
        self.steps += 1;
        self.frames += (b * t) as u64;
        Ok(stats)
    }
}

/// The counters of a [`Learner`] (`learner.json` of its checkpoint).
#[derive(Serialize, Deserialize)]
struct Counters {
    steps: u64,
    frames: u64,
}

/// The network, optimiser, intrinsic reward's state and counters.
impl Checkpoint for Learner {
    fn save_checkpoint(&self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        crate::checkpoint::save_trained(&self.net, &self.optim, dir, "policy")?;
        if let Some(m) = &self.intrinsic {
            m.save_checkpoint(dir)?;
        }
        let counters = Counters {
            steps: self.steps,
            frames: self.frames,
        };
        crate::checkpoint::write_json(&dir.join("learner.json"), &counters)
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        crate::checkpoint::load_trained(&mut self.net, &mut self.optim, dir, "policy")?;
        if let Some(m) = self.intrinsic.as_mut() {
            m.load_checkpoint(dir)?;
        }
        let counters: Counters = crate::checkpoint::read_json(&dir.join("learner.json"))?;
        self.steps = counters.steps;
        self.frames = counters.frames;
        Ok(())
    }
}
