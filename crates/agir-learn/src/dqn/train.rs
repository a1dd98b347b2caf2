//! A DQN / DQN-F training run, top to bottom: environment, agent, the act-store-learn loop,
//! metrics, and a greedy evaluation at the end.

use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

use agir_core::seed::episode_seed;
use agir_core::Env;
use serde::{Deserialize, Serialize};

use super::agent::{play_episode, DqnAgent, EpisodeStats, LearnStats};
use super::config::DqnConfig;
use super::network::Input;
use crate::checkpoint::Checkpoint;
use crate::metrics::MetricsWriter;
use crate::progress::{Progress, ProgressMode};
use crate::TrainError;

/// The metric columns of a DQN run, in file order.
pub const COLUMNS: [&str; 11] = [
    "global_step",
    "frames",
    "charts/episodic_return",
    "charts/success_rate",
    "charts/forbidden_actions",
    "charts/epsilon",
    "charts/SPS",
    "losses/td",
    "losses/frontier",
    "losses/classifier",
    "losses/q_mean",
];

/// Episodes in the sliding window of the training curves.
const WINDOW: usize = 100;

/// One point of the training curves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Frames so far.
    pub frames: u64,
    /// Success rate over the last episodes.
    pub success_rate: f64,
    /// Rejected actions per episode over the last episodes.
    pub forbidden_per_episode: f64,
    /// Mean return over the last episodes.
    pub episodic_return: f64,
}

/// Q-values of all actions in the probe state, with which actions are valid there.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct QSnapshot {
    /// Frames when taken.
    pub frames: u64,
    /// Q-value per action.
    pub q: Vec<f32>,
    /// Valid (true) or rejected (false), per action.
    pub valid: Vec<bool>,
}

/// What a run produced.
#[derive(Clone, Debug, Default)]
pub struct TrainOutcome {
    /// The training curves, one point per logging step.
    pub curve: Vec<CurvePoint>,
    /// Q-values in the probe state early and late in training.
    pub snapshots: Vec<QSnapshot>,
    /// Greedy evaluation at the end.
    pub eval: Vec<EpisodeStats>,
    /// Frames used.
    pub frames: u64,
    /// Gradient steps taken.
    pub grad_steps: u64,
    /// Frames per second of the whole run.
    pub sps: f64,
    /// Frames per second once learning had started (acting, storing and learning).
    pub learning_sps: f64,
    /// Gradient steps per second once learning had started.
    pub grad_steps_per_sec: f64,
}

impl TrainOutcome {
    /// Success rate of the final greedy evaluation.
    pub fn eval_success_rate(&self) -> f64 {
        mean(self.eval.iter().map(|e| f64::from(u8::from(e.success))))
    }

    /// Rejected actions per episode in the final greedy evaluation.
    pub fn eval_forbidden_per_episode(&self) -> f64 {
        mean(self.eval.iter().map(|e| e.forbidden as f64))
    }
}

fn mean(it: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = it.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

pub use crate::run::RunOptions;

/// The loop's own state in a checkpoint (the small JSON beside the tensors).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct LoopState {
    frame: u64,
    episode: u64,
    recent: Vec<EpisodeStats>,
    curve: Vec<CurvePoint>,
    snapshots: Vec<QSnapshot>,
    last_losses: LearnStats,
}

/// Trains on any environment with discrete actions and stacked grid observations
/// (`[frames, 7, 7, 3]` u8). `probe_env` is a second copy used for Q-value snapshots.
pub fn train_on<E: Env<Obs = u8, Action = u32>>(
    cfg: &DqnConfig,
    env: &mut E,
    probe_env: &mut E,
    run_dir: Option<&Path>,
    progress: ProgressMode,
) -> Result<TrainOutcome, TrainError> {
    let opts = RunOptions {
        run_dir,
        progress,
        ..RunOptions::default()
    };
    train_agent_on(cfg, env, probe_env, opts).map(|(o, _)| o)
}

/// [`train_on`], also returning the trained agent. The Q-network reads what the observation
/// space holds ([`super::Input::of_space`]): stacked grid frames, or the token fields of a text
/// game packed as bytes ([`agir_core::wrappers::Packed`]).
pub fn train_agent_on<E: Env<Obs = u8, Action = u32>>(
    cfg: &DqnConfig,
    env: &mut E,
    probe_env: &mut E,
    opts: RunOptions<'_>,
) -> Result<(TrainOutcome, DqnAgent), TrainError> {
    let (run_dir, progress) = (opts.run_dir, opts.progress);
    cfg.validate()?;
    let space = env.observation_space();
    let input = Input::of_space(&space)?;
    let actions = match env.action_space() {
        agir_core::ActionSpace::Discrete { n } => n as usize,
        s => {
            return Err(TrainError::Env(format!(
                "DQN needs a discrete action space, got {s}"
            )))
        }
    };
    let mut agent = DqnAgent::with_input(cfg, actions, input)?;
    let checkpoint_dir = run_dir.map(|d| d.join("checkpoint"));
    let resumed: Option<LoopState> = match (&checkpoint_dir, opts.resume) {
        (Some(c), true) if c.join("loop.json").exists() => {
            crate::checkpoint::verify_dir(c)?;
            agent.load_checkpoint(c)?;
            Some(crate::checkpoint::read_json(&c.join("loop.json"))?)
        }
        _ => None,
    };
    let mut metrics = match (run_dir, &resumed) {
        (Some(d), Some(st)) => Some(MetricsWriter::resume(d, &COLUMNS, st.frame)?),
        (Some(d), None) => Some(MetricsWriter::create(d, &COLUMNS)?),
        _ => None,
    };
    let label = if cfg.frontier.is_some() {
        "dqn_f"
    } else {
        "dqn"
    };
    let mut bar = Progress::with_mode(
        format!("{label} seed {}", cfg.seed),
        cfg.total_frames,
        progress,
    );

    // The probe state of the Q-value snapshots: the first state of a fixed episode.
    let mut probe = vec![0u8; space.len()];
    probe_env.reset(episode_seed(cfg.seed, u64::MAX, 0), &mut probe);
    let mut probe_mask = vec![false; actions];
    let has_mask = probe_env.action_mask(&mut probe_mask);
    let snapshot = |agent: &mut DqnAgent, frames: u64| QSnapshot {
        frames,
        q: agent.q_values(&probe),
        valid: if has_mask {
            probe_mask.clone()
        } else {
            vec![true; actions]
        },
    };

    let mut out = TrainOutcome::default();
    let mut obs = vec![0u8; space.len()];
    let state = resumed.unwrap_or_default();
    let first_frame = state.frame + 1;
    let mut episode = state.episode;
    let mut recent: VecDeque<EpisodeStats> = state.recent.into_iter().collect();
    out.curve = state.curve;
    out.snapshots = state.snapshots;
    let mut last_losses = state.last_losses;
    env.reset(episode_seed(cfg.seed, 0, episode), &mut obs);
    if first_frame == 1 {
        agent.buffer.start_episode(agent.newest_frame(&obs))?;
    }
    let mut current = EpisodeStats::default();
    let mut next_checkpoint = match cfg.checkpoint_every {
        0 => u64::MAX,
        c => (first_frame / c + 1) * c,
    };
    let early = (cfg.total_frames / 10).max(1);

    let start = Instant::now();
    let mut learning_start: Option<Instant> = None;
    for frame in first_frame..=cfg.total_frames {
        if frame == cfg.learning_starts + 1 {
            learning_start = Some(Instant::now());
        }
        let eps = cfg.epsilon(frame - 1);
        let a = agent.act(&obs, eps);
        let st = env.step(&a, &mut obs)?;
        current.episode_return += st.reward;
        current.length += 1;
        current.forbidden += u64::from(st.feedback.rejected);
        // The feedback is stored with every transition; only DQN-F's learner reads it.
        agent.buffer.push(
            a,
            st.reward as f32,
            st.terminated,
            st.truncated,
            st.feedback.rejected,
            agent.newest_frame(&obs),
        )?;
        if st.done() {
            current.success = st.terminated && st.reward > 0.0;
            if recent.len() == WINDOW {
                recent.pop_front();
            }
            recent.push_back(current);
            current = EpisodeStats::default();
            episode += 1;
            if cfg.target_update_episodes > 0 && episode.is_multiple_of(cfg.target_update_episodes)
            {
                agent.update_target();
            }
            env.reset(episode_seed(cfg.seed, 0, episode), &mut obs);
            agent.buffer.start_episode(agent.newest_frame(&obs))?;
            // Checkpoints are taken between episodes, where the environment's state is its
            // episode seed, so that a resumed run continues the same trajectory.
            if frame >= next_checkpoint {
                if let Some(c) = &checkpoint_dir {
                    let st = LoopState {
                        frame,
                        episode,
                        recent: recent.iter().copied().collect(),
                        curve: out.curve.clone(),
                        snapshots: out.snapshots.clone(),
                        last_losses,
                    };
                    write_checkpoint(&agent, &st, c)?;
                    if opts.stop_at.is_some_and(|s| frame >= s) {
                        out.frames = frame;
                        return Ok((out, agent));
                    }
                }
                next_checkpoint = (frame / cfg.checkpoint_every + 1) * cfg.checkpoint_every;
            }
        }
        if frame > cfg.learning_starts && frame % cfg.train_every == 0 {
            if let Some(l) = agent.learn() {
                crate::losses::check_finite(
                    &[
                        ("TD", l.td),
                        ("frontier", l.frontier),
                        ("classifier", l.classifier),
                    ],
                    frame,
                )?;
                last_losses = l;
            }
        }
        if frame == early {
            out.snapshots.push(snapshot(&mut agent, frame));
        }
        if frame % cfg.log_every == 0 || frame == cfg.total_frames {
            let point = CurvePoint {
                frames: frame,
                success_rate: mean(recent.iter().map(|e| f64::from(u8::from(e.success)))),
                forbidden_per_episode: mean(recent.iter().map(|e| e.forbidden as f64)),
                episodic_return: mean(recent.iter().map(|e| e.episode_return)),
            };
            out.curve.push(point);
            let sps = frame as f64 / start.elapsed().as_secs_f64().max(1e-9);
            bar.update(frame);
            bar.set_return(point.episodic_return);
            if let Some(m) = metrics.as_mut() {
                let f = cfg.frontier.is_some();
                m.row(frame)
                    .set("frames", frame as f64)
                    .set("charts/episodic_return", point.episodic_return)
                    .set("charts/success_rate", point.success_rate)
                    .set("charts/forbidden_actions", point.forbidden_per_episode)
                    .set("charts/epsilon", eps)
                    .set("charts/SPS", sps)
                    .set("losses/td", f64::from(last_losses.td))
                    .set_opt(
                        "losses/frontier",
                        f.then_some(f64::from(last_losses.frontier)),
                    )
                    .set_opt(
                        "losses/classifier",
                        f.then_some(f64::from(last_losses.classifier)),
                    )
                    .set("losses/q_mean", f64::from(last_losses.q_mean))
                    .write()?;
            }
        }
    }
    out.snapshots.push(snapshot(&mut agent, cfg.total_frames));
    out.frames = cfg.total_frames;
    out.grad_steps = agent.grad_steps();
    out.sps = cfg.total_frames as f64 / start.elapsed().as_secs_f64().max(1e-9);
    if let Some(t) = learning_start {
        let secs = t.elapsed().as_secs_f64().max(1e-9);
        out.learning_sps = (cfg.total_frames - cfg.learning_starts) as f64 / secs;
        out.grad_steps_per_sec = out.grad_steps as f64 / secs;
    }
    bar.finish();
    if let Some(d) = run_dir {
        agent.save(d)?;
    }
    let eval_start = Instant::now();
    if cfg.eval_episodes > 0 {
        opts.progress.stage(&format!(
            "{label} seed {}: greedy evaluation, {} episodes...",
            cfg.seed, cfg.eval_episodes
        ));
    }
    for e in 0..cfg.eval_episodes {
        let seed = episode_seed(cfg.seed ^ 0xE7A1, 1, e);
        out.eval
            .push(play_episode(&mut agent, env, seed, 0.0, &mut obs)?);
    }
    if cfg.eval_episodes > 0 {
        opts.progress.stage(&format!(
            "{label} seed {}: evaluated in {:.1} s, success rate {:.3}",
            cfg.seed,
            eval_start.elapsed().as_secs_f64(),
            out.eval_success_rate()
        ));
    }
    Ok((out, agent))
}

/// Writes a checkpoint atomically (see [`crate::checkpoint::write_dir_atomic`]).
fn write_checkpoint(agent: &DqnAgent, st: &LoopState, dir: &Path) -> Result<(), TrainError> {
    Ok(crate::checkpoint::write_dir_atomic(dir, st, |tmp| {
        agent.save_checkpoint(tmp)
    })?)
}
