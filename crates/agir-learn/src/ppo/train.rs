//! A PPO run, top to bottom (CleanRL's layout): environments and actor, network and optimiser,
//! then per rollout: act, score the intrinsic reward, GAE, and `update_epochs` passes of
//! minibatches through the clipped losses. Single-threaded, so the same seed gives the same run.
//!
//! Resuming: a checkpoint (every `checkpoint_every` frames and at the end) holds the policy,
//! the optimiser, the intrinsic reward's state, the actor (each environment's episode, replayed
//! from its seed and actions; recurrent states; episodic counts; sampling stream), the
//! minibatch stream, the finished episodes and the counters, so a resumed run continues the
//! uninterrupted run's trajectory exactly (`agir-lab/tests/ppo.rs`).

use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

use agir_core::seed::splitmix64;
use agir_core::{Env, FullState};
use burn::module::Module;
use burn::optim::GradientsParams;
use burn::tensor::activation::{log_softmax, softmax};
use burn::tensor::{Int, Tensor, TensorData};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

use super::config::PpoConfig;
use crate::metrics::MetricsWriter;
use crate::nn::{cpu, seeded, to_vec, GridView, PolicyNet};
use crate::optim::{clip_global_norm, ClipMode, OptimizerConfig, OptimizerKind};
use crate::progress::Progress;
use crate::returns::gae;
use crate::rollout::{
    mask_bias, score_intrinsic, stack_states, Actor, ActorState, EpisodeStats, Unroll,
};
use crate::TrainError;

/// The metric columns of a PPO run, in file order.
pub const COLUMNS: [&str; 13] = [
    "global_step",
    "frames",
    "charts/episodic_return",
    "charts/success_rate",
    "charts/SPS",
    "charts/learning_rate",
    "charts/intrinsic_reward",
    "losses/policy_loss",
    "losses/value_loss",
    "losses/entropy",
    "losses/approx_kl",
    "losses/clipfrac",
    "losses/grad_norm",
];

/// Episodes in the sliding window of the logged returns.
const WINDOW: usize = 100;

/// The losses of the last minibatch of an update, and its diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PpoStats {
    /// The clipped surrogate loss.
    pub policy_loss: f32,
    /// The (clipped) value loss.
    pub value_loss: f32,
    /// Mean entropy (nats).
    pub entropy: f32,
    /// `mean((ratio - 1) - log ratio)`, the low-variance KL estimate.
    pub approx_kl: f32,
    /// Share of steps whose ratio left `[1 - eps, 1 + eps]`.
    pub clipfrac: f32,
    /// Global gradient norm before clipping.
    pub grad_norm: f32,
    /// Mean unscaled intrinsic bonus of the rollout.
    pub intrinsic: f32,
    /// The learning rate used.
    pub lr: f64,
}

/// What a PPO run produced.
#[derive(Clone, Debug, Default)]
pub struct PpoOutcome {
    /// Every finished episode.
    pub episodes: Vec<EpisodeStats>,
    /// Frames used.
    pub frames: u64,
    /// Frames per second.
    pub sps: f64,
    /// The last update's statistics.
    pub last: PpoStats,
    /// Every action taken, per rollout step and environment (for checks such as masking).
    pub actions_taken: Vec<u32>,
}

impl PpoOutcome {
    /// Mean return of the last `n` episodes.
    pub fn recent_return(&self, n: usize) -> f64 {
        let k = self.episodes.len().min(n);
        if k == 0 {
            return 0.0;
        }
        let tail = &self.episodes[self.episodes.len() - k..];
        tail.iter().map(|e| e.episode_return).sum::<f64>() / k as f64
    }
}

pub use crate::run::RunOptions;

/// The loop's own state in a checkpoint (`loop.json`, beside the tensors).
#[derive(Serialize, Deserialize)]
struct LoopState {
    /// Updates done.
    update: u64,
    frames: u64,
    next_log: u64,
    next_checkpoint: u64,
    recent: Vec<EpisodeStats>,
    last: PpoStats,
    rng: Xoshiro256PlusPlus,
    actor: ActorState,
}

/// The policy's name in a PPO run's `checkpoint/` (`policy.bpk`, `policy_optim.bin`).
const POLICY_NAME: &str = "policy";
/// Every finished episode, in a PPO run's `checkpoint/`.
const EPISODES_FILE: &str = "episodes.json.gz";

/// Trains on environments built by `make_env(index)`.
pub fn train_on<E, F, FE>(
    cfg: &PpoConfig,
    opts: RunOptions<'_>,
    make_env: F,
) -> Result<PpoOutcome, TrainError>
where
    E: Env<Obs = u8, Action = u32> + FullState + Send,
    F: Fn(u64) -> Result<E, FE>,
    FE: std::fmt::Display,
{
    cfg.validate()?;
    let envs = (0..cfg.num_envs as u64)
        .map(|i| make_env(i).map_err(TrainError::env))
        .collect::<Result<Vec<_>, _>>()?;
    let grid = GridView::of_space(&envs[0].observation_space(), "PPO")?;
    let actions_n = match envs[0].action_space() {
        agir_core::ActionSpace::Discrete { n } => n as usize,
        s => {
            return Err(TrainError::Env(format!(
                "PPO needs a discrete action space, got {s}"
            )))
        }
    };
    let mut actor = Actor::new(envs, 0, 0, cfg.seed, 0)?;
    let mut net = seeded(cfg.seed, |d| cfg.network.init(grid, actions_n, d));
    let mut optim = OptimizerConfig {
        kind: OptimizerKind::Adam,
        eps: 1e-5,
        ..OptimizerConfig::default()
    }
    .build(0.0, ClipMode::Global);
    let mut intrinsic = cfg
        .intrinsic
        .build(actions_n, grid, splitmix64(cfg.seed ^ 0x1A7))?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(splitmix64(cfg.seed ^ 0x9905));
    let run_dir = opts.run_dir;
    let checkpoint = run_dir.map(|d| d.join("checkpoint"));
    let mut out = PpoOutcome::default();
    let mut recent: VecDeque<EpisodeStats> = VecDeque::new();
    let mut next_log = cfg.log_every;
    let mut next_checkpoint = cfg.checkpoint_every;
    let mut first_update = 0;
    let mut resumed = false;
    if let (Some(c), true) = (&checkpoint, opts.resume) {
        if c.join("loop.json").exists() {
            crate::checkpoint::verify_dir(c)?;
            let st: LoopState = crate::checkpoint::read_json(&c.join("loop.json"))?;
            crate::checkpoint::load_trained(&mut net, &mut optim, c, POLICY_NAME)?;
            if let Some(m) = intrinsic.as_mut() {
                m.load_checkpoint(c)?;
            }
            actor.restore(&st.actor)?;
            out.episodes = crate::checkpoint::read_json_gz(&c.join(EPISODES_FILE))?;
            out.frames = st.frames;
            out.last = st.last;
            recent = st.recent.into();
            rng = st.rng;
            next_log = st.next_log;
            next_checkpoint = st.next_checkpoint;
            first_update = st.update;
            resumed = true;
        }
    }
    let mut metrics = match run_dir {
        Some(d) if resumed => Some(MetricsWriter::resume(d, &COLUMNS, out.frames)?),
        Some(d) => Some(MetricsWriter::create(d, &COLUMNS)?),
        None => None,
    };
    let mut bar = Progress::with_mode(
        format!("ppo {} seed {}", cfg.intrinsic.name(), cfg.seed),
        // Whole rollouts: the frames the run will train (total_frames rounded up).
        cfg.total_frames.div_ceil(cfg.rollout_frames()) * cfg.rollout_frames(),
        opts.progress,
    );
    bar.update(out.frames);
    let d = cpu(true);
    let (b, t) = (cfg.num_envs, cfg.num_steps);
    let mb = b / cfg.num_minibatches;
    let updates = cfg.total_frames.div_ceil(cfg.rollout_frames());
    let start = Instant::now();
    let start_frames = out.frames;

    for update in first_update..updates {
        let lr = if cfg.anneal_lr {
            cfg.lr * (1.0 - update as f64 / updates as f64)
        } else {
            cfg.lr
        };
        let policy = net.valid();
        let (unrolls, episodes) = actor.unroll(&policy, update, t)?;
        out.frames += cfg.rollout_frames();
        for e in episodes {
            if recent.len() == WINDOW {
                recent.pop_front();
            }
            recent.push_back(e);
            out.episodes.push(e);
        }
        out.actions_taken
            .extend(unrolls.iter().flat_map(|u| u.actions.iter().copied()));

        // Rewards, then GAE from the rollout policy's values.
        let mut bonus = vec![0.0f32; b * t];
        let mut stats = PpoStats {
            lr,
            ..PpoStats::default()
        };
        if let Some(m) = intrinsic.as_mut() {
            bonus = score_intrinsic(m.as_mut(), &unrolls, grid)?.0;
            stats.intrinsic = bonus.iter().sum::<f32>() / bonus.len() as f32;
        }
        let beta = cfg.intrinsic.coef();
        let infer = cpu(false);
        let all: Vec<&Unroll> = unrolls.iter().collect();
        let obs: Vec<u8> = unrolls.iter().flat_map(|u| u.obs.iter().copied()).collect();
        let reset: Vec<bool> = unrolls
            .iter()
            .flat_map(|u| u.reset.iter().copied())
            .collect();
        let state = stack_states(&all, policy.state_size(), &infer);
        let values = to_vec(policy.unroll(&obs, b, t + 1, state, &reset, &infer).values);
        let mut advantages = Vec::with_capacity(b * t);
        let mut returns = Vec::with_capacity(b * t);
        for (i, u) in unrolls.iter().enumerate() {
            let r: Vec<f32> = u
                .rewards
                .iter()
                .zip(&bonus[i * t..(i + 1) * t])
                .map(|(r, x)| r + beta * x)
                .collect();
            let discount: Vec<f32> = u
                .done
                .iter()
                .map(|&d| if d { 0.0 } else { cfg.gamma })
                .collect();
            let v = &values[i * (t + 1)..(i + 1) * (t + 1)];
            let g = gae(&r, &discount, &v[..t], v[t], cfg.gae_lambda)?;
            advantages.extend(g.advantages);
            returns.extend(g.returns);
        }

        let mut order: Vec<usize> = (0..b).collect();
        for _ in 0..cfg.update_epochs {
            order.shuffle(&mut rng);
            for chunk in order.chunks(mb) {
                let batch: Vec<Unroll> = chunk.iter().map(|&i| unrolls[i].clone()).collect();
                let refs: Vec<&Unroll> = batch.iter().collect();
                let n = batch.len();
                let pick = |src: &[f32], stride: usize, len: usize| -> Vec<f32> {
                    chunk
                        .iter()
                        .flat_map(|&i| src[i * stride..i * stride + len].iter().copied())
                        .collect()
                };
                let mut adv = pick(&advantages, t, t);
                if cfg.norm_adv {
                    let mean = adv.iter().sum::<f32>() / adv.len() as f32;
                    let var =
                        adv.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / adv.len() as f32;
                    let std = var.sqrt() + 1e-8;
                    adv.iter_mut().for_each(|a| *a = (*a - mean) / std);
                }
                let tensor = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [n, t]), &d);
                let adv = tensor(adv);
                let ret = tensor(pick(&returns, t, t));
                let old_v = tensor(pick(&values, t + 1, t));
                let old_lp = tensor(
                    batch
                        .iter()
                        .flat_map(|u| u.behaviour_log_prob.iter().copied())
                        .collect(),
                );
                let obs: Vec<u8> = batch.iter().flat_map(|u| u.obs.iter().copied()).collect();
                let reset: Vec<bool> = batch.iter().flat_map(|u| u.reset.iter().copied()).collect();
                let state = stack_states(&refs, net.state_size(), &d);
                let o = net.unroll(&obs, n, t + 1, state, &reset, &d);
                let mut logits = o.logits.narrow(1, 0, t);
                if let Some(bias) = mask_bias(&batch, actions_n, &d) {
                    logits = logits + bias;
                }
                let log_pi = log_softmax(logits.clone(), 2);
                let taken = Tensor::<3, Int>::from_data(
                    TensorData::new(
                        batch
                            .iter()
                            .flat_map(|u| u.actions.iter().map(|&a| i64::from(a)))
                            .collect(),
                        [n, t, 1],
                    ),
                    &d,
                );
                let lp = log_pi.clone().gather(2, taken).reshape([n, t]);
                let log_ratio = lp - old_lp;
                let ratio = log_ratio.clone().exp();
                let eps = cfg.clip_coef;
                let pg1 = adv.clone().neg() * ratio.clone();
                let pg2 = adv.neg() * ratio.clone().clamp(1.0 - eps, 1.0 + eps);
                let policy_loss = pg1.max_pair(pg2).mean();
                let v: Tensor<2> = o.values.reshape([n, t + 1]).narrow(1, 0, t);
                let value_loss = if cfg.clip_vloss {
                    let unclipped = (v.clone() - ret.clone()).powf_scalar(2.0);
                    let clipped = old_v.clone() + (v - old_v).clamp(-eps, eps);
                    let clipped = (clipped - ret).powf_scalar(2.0);
                    unclipped.max_pair(clipped).mean() * 0.5
                } else {
                    (v - ret).powf_scalar(2.0).mean() * 0.5
                };
                let entropy = (softmax(logits, 2) * log_pi).sum_dim(2).mean().neg();
                let kl = to_vec(((ratio.clone() - 1.0) - log_ratio.clone()).mean().detach())[0];
                let clipped = to_vec(
                    (ratio.detach() - 1.0)
                        .abs()
                        .greater_elem(eps)
                        .float()
                        .mean(),
                )[0];
                let loss = policy_loss.clone() - entropy.clone() * cfg.ent_coef
                    + value_loss.clone() * cfg.vf_coef;
                let mut grads = GradientsParams::from_grads(loss.backward(), &net);
                stats.grad_norm = clip_global_norm(&net, &mut grads, cfg.max_grad_norm) as f32;
                net = optim.step(lr, net, grads);
                stats.policy_loss = to_vec(policy_loss)[0];
                stats.value_loss = to_vec(value_loss)[0];
                stats.entropy = to_vec(entropy)[0];
                stats.approx_kl = kl;
                stats.clipfrac = clipped;
            }
        }
        crate::losses::check_finite(
            &[
                ("policy", stats.policy_loss),
                ("value", stats.value_loss),
                ("entropy", stats.entropy),
            ],
            out.frames,
        )?;
        out.last = stats;

        bar.update(out.frames);
        let k = recent.len().max(1) as f64;
        let ret = recent.iter().map(|e| e.episode_return).sum::<f64>() / k;
        bar.set_return(ret);
        if out.frames >= next_log || update + 1 == updates {
            next_log = (out.frames / cfg.log_every + 1) * cfg.log_every;
            if let Some(m) = metrics.as_mut() {
                let success = recent.iter().filter(|e| e.success).count() as f64 / k;
                let sps =
                    (out.frames - start_frames) as f64 / start.elapsed().as_secs_f64().max(1e-9);
                m.row(out.frames)
                    .set("frames", out.frames as f64)
                    .set("charts/episodic_return", ret)
                    .set("charts/success_rate", success)
                    .set("charts/SPS", sps)
                    .set("charts/learning_rate", lr)
                    .set("charts/intrinsic_reward", f64::from(stats.intrinsic))
                    .set("losses/policy_loss", f64::from(stats.policy_loss))
                    .set("losses/value_loss", f64::from(stats.value_loss))
                    .set("losses/entropy", f64::from(stats.entropy))
                    .set("losses/approx_kl", f64::from(stats.approx_kl))
                    .set("losses/clipfrac", f64::from(stats.clipfrac))
                    .set("losses/grad_norm", f64::from(stats.grad_norm))
                    .write()?;
            }
        }
        let last = update + 1 == updates;
        let stopping = opts.stop_at.is_some_and(|f| out.frames >= f);
        if let Some(c) = &checkpoint {
            if out.frames >= next_checkpoint || last || stopping {
                next_checkpoint = (out.frames / cfg.checkpoint_every + 1) * cfg.checkpoint_every;
                let st = LoopState {
                    update: update + 1,
                    frames: out.frames,
                    next_log,
                    next_checkpoint,
                    recent: recent.iter().copied().collect(),
                    last: out.last,
                    rng: rng.clone(),
                    actor: actor.snapshot(),
                };
                crate::checkpoint::write_dir_atomic(c, &st, |tmp| {
                    crate::checkpoint::save_trained(&net, &optim, tmp, POLICY_NAME)?;
                    if let Some(m) = &intrinsic {
                        m.save_checkpoint(tmp)?;
                    }
                    crate::checkpoint::write_json_gz(&tmp.join(EPISODES_FILE), &out.episodes)
                })?;
                if stopping && !last {
                    break;
                }
            }
        }
    }
    bar.finish();
    out.sps = (out.frames - start_frames) as f64 / start.elapsed().as_secs_f64().max(1e-9);
    Ok(out)
}

/// The trained policy's file in a PPO run's `checkpoint/`.
pub const POLICY_FILE: &str = "policy.bpk";

/// The policy a PPO run saved in `checkpoint` (the run's `checkpoint/` directory), for
/// `grid` views and `actions` actions.
pub fn load_policy(
    cfg: &PpoConfig,
    checkpoint: &Path,
    grid: GridView,
    actions: usize,
) -> Result<PolicyNet, TrainError> {
    crate::checkpoint::verify_dir(checkpoint)?;
    let net = cfg.network.init(grid, actions, &cpu(false));
    Ok(crate::checkpoint::load_record(
        net,
        checkpoint,
        POLICY_FILE.trim_end_matches(".bpk"),
    )?)
}
