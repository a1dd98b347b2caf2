//! An IMPALA run, top to bottom: environments, learner, actors (on threads, or in turn with the
//! learner when `actors = 0`), the learn loop, metrics and checkpoints.
//!
//! Threads: each actor thread owns `envs_per_actor` environments; a learner batch is one unroll
//! from every actor, taken in actor order. Batch `k` is played with the parameters after learner
//! step `k - policy_lag` exactly (each actor receives every new policy in order and waits for
//! the one it must use), so the actors play ahead while the learner learns, and the run depends
//! on the seed and the number of actors, never on thread timing. The lag is corrected by V-trace
//! and logged as `charts/policy_lag`. `actors = 0` runs one actor in turn with the learner.
//!
//! Resuming: a checkpoint holds the network, optimiser, intrinsic-reward state (counts, models),
//! the frame counters and every actor ([`ActorState`]: each environment's episode, replayed from
//! its seed and actions, recurrent states, episodic counts, sampling stream) with the unrolls it
//! had played ahead of the learner (the policy lag's), taken at the point where it waits for the
//! learner's next policy; so a resumed run continues the uninterrupted run exactly. AMIGo's
//! environments draw goals from a teacher that a replay cannot reproduce: an AMIGo run, or one
//! resumed from a checkpoint without actors, restarts fresh episodes numbered from the frame
//! count, with zero recurrent states.

use std::collections::VecDeque;
use std::path::Path;
use std::sync::mpsc::{channel, sync_channel, Receiver, Sender};
use std::sync::Arc;
use std::time::Instant;

use agir_core::{Env, FullState};
use serde::{Deserialize, Serialize};

use super::config::ImpalaConfig;
use super::learner::{LearnStats, Learner};
use crate::checkpoint::{write_json, Checkpoint, CheckpointError};
use crate::intrinsic::IntrinsicReward;
use crate::metrics::MetricsWriter;
use crate::nn::{GridView, PolicyNet};
use crate::progress::Progress;
use crate::rollout::{Actor, ActorState, EpisodeStats, Tally, Unroll, Visits};
use crate::TrainError;

/// The metric columns of an IMPALA run, in file order. The keys IMPALA shares with PPO
/// (`charts/episodic_return`, `losses/policy_loss`, `losses/value_loss`, `losses/entropy`,
/// `losses/grad_norm`, ...) are one name per concept, CleanRL's.
pub const COLUMNS: [&str; 17] = [
    "global_step",
    "frames",
    "charts/episodic_return",
    "charts/success_rate",
    "charts/task_solved_rate",
    "charts/episode_length",
    "charts/SPS",
    "charts/learning_rate",
    "charts/intrinsic_reward",
    "charts/extrinsic_reward",
    "charts/policy_lag",
    "losses/policy_loss",
    "losses/value_loss",
    "losses/entropy",
    "losses/grad_norm",
    "losses/intrinsic_forward",
    "losses/intrinsic_inverse",
];

/// Episodes in the sliding window of the logged returns.
const WINDOW: usize = 100;

pub use crate::run::RunOptions;

/// One logged point of the training curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Frames so far.
    pub frames: u64,
    /// Mean extrinsic return over the last episodes.
    pub episodic_return: f64,
    /// Success rate over the last episodes.
    pub success_rate: f64,
    /// Mean policy lag of the last learner step.
    pub policy_lag: f64,
}

/// What a run produced.
#[derive(Clone, Debug, Default)]
pub struct TrainOutcome {
    /// The curve, one point per logging step.
    pub curve: Vec<CurvePoint>,
    /// Every finished episode, in the order the learner received them.
    pub episodes: Vec<EpisodeStats>,
    /// Frames consumed by the learner.
    pub frames: u64,
    /// Learner steps.
    pub steps: u64,
    /// Frames per second of this invocation.
    pub sps: f64,
    /// Mean policy lag over the run.
    pub mean_policy_lag: f64,
    /// The last learner step's statistics.
    pub last: LearnStats,
    /// Visits of each agent cell `(x, y)` over the whole run (resumed runs included), sorted;
    /// also written to `run_dir/visits.json`.
    pub visits: Visits,
    /// What the run explored (also `run_dir/exploration.json`, rewritten at every checkpoint).
    pub exploration: Exploration,
    /// Where this invocation's time went.
    pub profile: Profile,
}

/// Where a run's time went, in seconds of this invocation. With actor threads the actors'
/// time overlaps the learner's; in turn (`actors = 0`) the parts add up to the run's time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Learner steps: intrinsic reward, forward, backward, optimiser (and publishing the new
    /// policy to the actors).
    pub learner_seconds: f64,
    /// The learner waiting for unrolls (with threads), or the actor's turn (in turn).
    pub wait_seconds: f64,
    /// Actors stepping environments, sampling and filling unrolls.
    pub actor_env_seconds: f64,
    /// Actors' batched policy inference.
    pub actor_inference_seconds: f64,
}

/// What a run explored, over its whole length (resumes included): the record behind
/// `agir analyse exploration` (thesis Fig. 3.8, 3.9, 3.11 and Table 3.1).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Exploration {
    /// The environment id.
    pub env: String,
    /// Trained without the extrinsic reward.
    pub rewardless: bool,
    /// The intrinsic reward (`none`, `dowham`, ...).
    pub method: String,
    /// The run seed.
    pub seed: u64,
    /// Frames consumed by the learner.
    pub frames: u64,
    /// The full grid's `(width, height)`, when the environment has one.
    pub grid: Option<(u32, u32)>,
    /// Finished episodes.
    pub episodes: u64,
    /// Episodes that ended by collecting the extrinsic reward.
    pub success_episodes: u64,
    /// Episodes in which the task's success condition held at some step: in a rewardless run,
    /// the episodes that would have collected the extrinsic reward (Table 3.1).
    pub task_solved_episodes: u64,
    /// Uses `U(a)` of each action.
    pub action_uses: Vec<u64>,
    /// Effective uses `I(a)` of each action (the state changed).
    pub action_effective_uses: Vec<u64>,
    /// Visits of each agent cell `(x, y)`, sorted.
    pub visits: Visits,
}

impl Exploration {
    /// Reads `run_dir/exploration.json`.
    pub fn read(run_dir: &Path) -> Result<Exploration, CheckpointError> {
        let path = run_dir.join("exploration.json");
        if !path.exists() {
            return Err(CheckpointError::Mismatch(format!(
                "{} has no exploration.json: is it an IMPALA run directory?",
                run_dir.display()
            )));
        }
        crate::checkpoint::read_json(&path)
    }

    /// The share of finished episodes that solved the task.
    pub fn task_solved_share(&self) -> f64 {
        self.task_solved_episodes as f64 / self.episodes.max(1) as f64
    }

    fn add(&mut self, tally: Tally, visits: &mut std::collections::BTreeMap<(u32, u32), u64>) {
        for (c, n) in tally.visits {
            *visits.entry(c).or_insert(0) += n;
        }
        for (into, from) in [
            (&mut self.action_uses, tally.uses),
            (&mut self.action_effective_uses, tally.effective),
        ] {
            if into.len() < from.len() {
                into.resize(from.len(), 0);
            }
            for (a, n) in from.into_iter().enumerate() {
                into[a] += n;
            }
        }
    }
}

impl TrainOutcome {
    /// Mean return of the last `n` episodes.
    pub fn recent_return(&self, n: usize) -> f64 {
        let k = self.episodes.len().min(n);
        if k == 0 {
            return 0.0;
        }
        self.episodes[self.episodes.len() - k..]
            .iter()
            .map(|e| e.episode_return)
            .sum::<f64>()
            / k as f64
    }
}

/// Trains on environments built by `make_env(global index)`.
pub fn train_on<E, F, FE>(
    cfg: &ImpalaConfig,
    opts: RunOptions<'_>,
    make_env: F,
) -> Result<TrainOutcome, TrainError>
where
    E: Env<Obs = u8, Action = u32> + FullState + Send + 'static,
    F: Fn(u64) -> Result<E, FE>,
    FE: std::fmt::Display,
{
    train_with(cfg, opts, make_env, None)
}

/// [`train_on`] with an intrinsic reward built by the caller instead of from the config (one
/// that shares state with the environments).
pub fn train_with<E, F, FE>(
    cfg: &ImpalaConfig,
    opts: RunOptions<'_>,
    make_env: F,
    method: Option<Box<dyn IntrinsicReward>>,
) -> Result<TrainOutcome, TrainError>
where
    E: Env<Obs = u8, Action = u32> + FullState + Send + 'static,
    F: Fn(u64) -> Result<E, FE>,
    FE: std::fmt::Display,
{
    cfg.validate()?;
    let probe = make_env(0).map_err(TrainError::env)?;
    let grid = GridView::of_space(&probe.observation_space(), "IMPALA")?;
    let actions = match probe.action_space() {
        agir_core::ActionSpace::Discrete { n } => n as usize,
        s => {
            return Err(TrainError::Env(format!(
                "IMPALA needs a discrete action space, got {s}"
            )))
        }
    };
    let mut learner = Learner::new(cfg, grid, actions)?;
    if let Some(m) = method {
        learner.set_intrinsic(m);
    }
    let checkpoint = opts.run_dir.map(|d| d.join("checkpoint"));
    let mut state = LoopState::default();
    // The actors as the checkpoint left them (none: fresh episodes).
    let mut saved_actors: Option<SavedActors> = None;
    let exact = !matches!(cfg.intrinsic, crate::intrinsic::IntrinsicConfig::Amigo(_));
    if let (Some(c), true) = (&checkpoint, opts.resume) {
        if c.join("loop.json").exists() {
            crate::checkpoint::verify_dir(c)?;
            learner.load_checkpoint(c)?;
            state = crate::checkpoint::read_json(&c.join("loop.json"))?;
            state.resumes += 1;
            if exact && c.join(ACTORS_FILE).exists() {
                saved_actors = Some(crate::checkpoint::read_json_gz(&c.join(ACTORS_FILE))?);
            }
        }
    }
    if let Some(d) = opts.run_dir {
        std::fs::create_dir_all(d).map_err(|e| CheckpointError::io("create", d, e))?;
        crate::checkpoint::write_file(&d.join("config.toml"), cfg.to_toml().as_bytes())?;
    }
    let mut metrics = match opts.run_dir {
        Some(d) if state.resumes > 0 => Some(MetricsWriter::resume(d, &COLUMNS, learner.frames())?),
        Some(d) => Some(MetricsWriter::create(d, &COLUMNS)?),
        None => None,
    };
    let mut bar = Progress::with_mode(
        format!("impala {} seed {}", cfg.intrinsic.name(), cfg.seed),
        // Whole batches: the frames the run will train (total_frames rounded up).
        {
            let batch = (cfg.unroll_length * cfg.batch_size) as u64;
            cfg.total_frames.div_ceil(batch) * batch
        },
        opts.progress,
    )
    .starting_at(learner.frames());

    let resumed_actors = saved_actors.is_some();
    let mut pending = saved_actors
        .as_mut()
        .map(|s| std::mem::take(&mut s.pending))
        .unwrap_or_default();
    // Actors: environments numbered globally so episode seeds never repeat across actors.
    let first_episode = learner.frames();
    let per = cfg.actor_envs();
    let build_actor = |k: usize| -> Result<Actor<E>, TrainError> {
        let envs = (0..per)
            .map(|i| make_env((k * per + i) as u64).map_err(TrainError::env))
            .collect::<Result<Vec<_>, _>>()?;
        let mut actor = Actor::new(
            envs,
            (k * per) as u64,
            first_episode,
            cfg.seed,
            ((state.resumes as u64) << 32) | k as u64,
        )?;
        if let Some(saved) = &saved_actors {
            let snapshot = saved.actors.get(k).ok_or_else(|| {
                CheckpointError::Mismatch(format!(
                    "the checkpoint holds {} actors, the config asks for {}: resume with the \
                     same config",
                    saved.actors.len(),
                    cfg.actors.max(1)
                ))
            })?;
            actor.restore(snapshot)?;
        }
        Ok(actor)
    };
    let mut source = if cfg.actors == 0 {
        let ahead = pending.pop().unwrap_or_default();
        let ahead = ahead.into_iter().flat_map(|b| b.unrolls).collect();
        Source::InTurn(Box::new(build_actor(0)?), ahead)
    } else {
        let first = Arc::new(learner.policy());
        let mut links = Vec::new();
        pending.resize(cfg.actors, Vec::new());
        for (k, ahead) in pending.into_iter().enumerate() {
            let mut actor = build_actor(k)?;
            let (params_tx, params_rx) = channel::<ToActor>();
            // Room for the lag's batches and a snapshot.
            let (unrolls_tx, unrolls_rx) =
                sync_channel::<ActorMessage>(cfg.policy_lag as usize + 2);
            let (mut net, mut version) = (first.clone(), learner.steps());
            let (lag, t) = (cfg.policy_lag, cfg.unroll_length);
            // A restored actor has played batches up to `steps - 1 + lag` and waits for the
            // policy after step `steps`.
            let first_batch = if resumed_actors {
                learner.steps() + lag
            } else {
                0
            };
            let handle = std::thread::spawn(move || {
                for batch in first_batch.. {
                    // Batch k plays the parameters after step k - lag: the first lag + 1
                    // batches the starting ones, then one new policy per batch. While it
                    // waits, the actor answers snapshot requests (for checkpoints).
                    if batch > lag {
                        loop {
                            match params_rx.recv() {
                                Ok(ToActor::Policy(n, v)) => {
                                    (net, version) = (n, v);
                                    break;
                                }
                                Ok(ToActor::Snapshot) => {
                                    let reply = Ok(ActorReply::Snapshot(actor.snapshot()));
                                    if unrolls_tx.send(reply).is_err() {
                                        return;
                                    }
                                }
                                Err(_) => return,
                            }
                        }
                    }
                    let r = actor.unroll(&net, version, t).map(|(u, e)| {
                        ActorReply::Batch(SavedBatch {
                            unrolls: u,
                            episodes: e,
                            tally: actor.take_tally(),
                        })
                    });
                    let failed = r.is_err();
                    if unrolls_tx.send(r).is_err() || failed {
                        break;
                    }
                }
            });
            links.push(ActorLink {
                params: params_tx,
                unrolls: unrolls_rx,
                ahead: ahead.into(),
                handle,
            });
        }
        Source::Threads(links)
    };
    if resumed_actors {
        // The restored actors wait for the policy after the checkpoint's step.
        source.publish(&learner);
    }

    let start = Instant::now();
    let start_frames = learner.frames();
    let mut out = TrainOutcome::default();
    let mut recent: VecDeque<EpisodeStats> = state.recent.iter().copied().collect();
    let mut lag_sum = 0.0f64;
    // Visits accumulate in a map; the record carries them only when it is written.
    let mut explored = std::mem::take(&mut state.exploration);
    let saved_visits = match std::mem::take(&mut explored.visits) {
        v if v.is_empty() => std::mem::take(&mut state.visits),
        v => v,
    };
    let mut visits: std::collections::BTreeMap<(u32, u32), u64> =
        saved_visits.into_iter().collect();
    explored.env = cfg.env.clone();
    explored.rewardless = cfg.rewardless;
    explored.method = cfg.intrinsic.name().to_string();
    explored.seed = cfg.seed;
    explored.grid = probe.grid_size();
    let mut next_log = (learner.frames() / cfg.log_every + 1) * cfg.log_every;
    let mut next_checkpoint = match cfg.checkpoint_every {
        0 => u64::MAX,
        c => (learner.frames() / c + 1) * c,
    };
    let result = (|| -> Result<(), TrainError> {
        while learner.frames() < cfg.total_frames {
            let clock = Instant::now();
            let (batch, episodes, seen) = source.next_batch(cfg, &learner)?;
            out.profile.wait_seconds += clock.elapsed().as_secs_f64();
            for t in seen {
                out.profile.actor_env_seconds += t.env_seconds;
                out.profile.actor_inference_seconds += t.inference_seconds;
                explored.add(t, &mut visits);
            }
            for e in episodes {
                explored.episodes += 1;
                explored.success_episodes += u64::from(e.success);
                explored.task_solved_episodes += u64::from(e.task_solved);
                if recent.len() == WINDOW {
                    recent.pop_front();
                }
                recent.push_back(e);
                out.episodes.push(e);
            }
            let clock = Instant::now();
            let stats = learner.learn(&batch)?;
            crate::losses::check_finite(
                &[
                    ("policy-gradient", stats.pg),
                    ("baseline", stats.baseline),
                    ("entropy", stats.entropy),
                ],
                learner.frames(),
            )?;
            out.profile.learner_seconds += clock.elapsed().as_secs_f64();
            lag_sum += f64::from(stats.policy_lag);
            out.last = stats;
            let frames = learner.frames();
            bar.update(frames);
            let n = recent.len().max(1) as f64;
            let ret = recent.iter().map(|e| e.episode_return).sum::<f64>() / n;
            bar.set_return(ret);
            if frames >= next_log || frames >= cfg.total_frames {
                next_log = (frames / cfg.log_every + 1) * cfg.log_every;
                let success = recent.iter().filter(|e| e.success).count() as f64 / n;
                let solved = recent.iter().filter(|e| e.task_solved).count() as f64 / n;
                let length = recent.iter().map(|e| e.length as f64).sum::<f64>() / n;
                out.curve.push(CurvePoint {
                    frames,
                    episodic_return: ret,
                    success_rate: success,
                    policy_lag: f64::from(stats.policy_lag),
                });
                let sps = (frames - start_frames) as f64 / start.elapsed().as_secs_f64().max(1e-9);
                if let Some(m) = metrics.as_mut() {
                    m.row(frames)
                        .set("frames", frames as f64)
                        .set("charts/episodic_return", ret)
                        .set("charts/success_rate", success)
                        .set("charts/task_solved_rate", solved)
                        .set("charts/episode_length", length)
                        .set("charts/SPS", sps)
                        .set("charts/learning_rate", stats.lr)
                        .set("charts/intrinsic_reward", f64::from(stats.intrinsic))
                        .set("charts/extrinsic_reward", f64::from(stats.extrinsic))
                        .set("charts/policy_lag", f64::from(stats.policy_lag))
                        .set("losses/policy_loss", f64::from(stats.pg))
                        .set("losses/value_loss", f64::from(stats.baseline))
                        .set("losses/entropy", f64::from(stats.entropy))
                        .set("losses/grad_norm", f64::from(stats.grad_norm))
                        .set_opt(
                            "losses/intrinsic_forward",
                            stats.intrinsic_forward.map(f64::from),
                        )
                        .set_opt(
                            "losses/intrinsic_inverse",
                            stats.intrinsic_inverse.map(f64::from),
                        )
                        .write()?;
                }
            }
            let last = frames >= cfg.total_frames;
            let stopping = opts.stop_at.is_some_and(|f| frames >= f);
            if let Some(c) = &checkpoint {
                if frames >= next_checkpoint || last || stopping {
                    if let Some(k) = frames.checked_div(cfg.checkpoint_every) {
                        next_checkpoint = (k + 1) * cfg.checkpoint_every;
                    }
                    let st = LoopState {
                        resumes: state.resumes,
                        recent: recent.iter().copied().collect(),
                        visits: Vec::new(),
                        exploration: Exploration {
                            frames,
                            visits: visits.iter().map(|(&c, &n)| (c, n)).collect(),
                            ..explored.clone()
                        },
                    };
                    // Before the new policy goes out, so that every actor is taken at the
                    // same point of its schedule.
                    let actors = if exact {
                        Some(source.snapshot()?)
                    } else {
                        None
                    };
                    write_checkpoint(&learner, &st, actors.as_ref(), c)?;
                    if let Some(d) = opts.run_dir {
                        write_json(&d.join("exploration.json"), &st.exploration)?;
                    }
                    if stopping {
                        break;
                    }
                }
            }
            source.publish(&learner);
        }
        Ok(())
    })();
    source.stop();
    result?;
    bar.finish();
    out.frames = learner.frames();
    out.steps = learner.steps();
    out.sps = (out.frames - start_frames) as f64 / start.elapsed().as_secs_f64().max(1e-9);
    out.mean_policy_lag = lag_sum / (out.steps.max(1) as f64);
    out.visits = visits.into_iter().collect();
    explored.frames = out.frames;
    explored.visits = out.visits.clone();
    out.exploration = explored;
    if let Some(d) = opts.run_dir {
        write_json(&d.join("visits.json"), &out.visits)?;
        write_json(&d.join("exploration.json"), &out.exploration)?;
    }
    Ok(out)
}

/// The loop's own state in a checkpoint.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct LoopState {
    resumes: u32,
    recent: Vec<EpisodeStats>,
    /// Cell visits, as checkpoints written before `exploration` held them (read only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    visits: Visits,
    /// The exploration record so far.
    #[serde(default)]
    exploration: Exploration,
}

/// The checkpoint's file of the actors' states and the batches they had played ahead.
const ACTORS_FILE: &str = "actors.json.gz";

/// One actor's share of a learner batch: its unrolls, the episodes that ended while it played
/// them and its tally.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct SavedBatch {
    unrolls: Vec<Unroll>,
    episodes: Vec<EpisodeStats>,
    tally: Tally,
}

/// The actors in a checkpoint: each one's state, and the batches it had played that the
/// learner had not taken yet (the in-turn actor's leftover unrolls as one batch).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct SavedActors {
    actors: Vec<ActorState>,
    pending: Vec<Vec<SavedBatch>>,
}

/// What the learner sends an actor thread.
enum ToActor {
    /// A new policy, with its version (learner steps taken).
    Policy(Arc<PolicyNet>, u64),
    /// Send your state (answered while waiting for the next policy).
    Snapshot,
}

/// What an actor thread sends the learner.
enum ActorReply {
    /// Its share of the next learner batch.
    Batch(SavedBatch),
    /// Its state, as asked.
    Snapshot(ActorState),
}

/// One actor thread and its two channels.
struct ActorLink {
    /// Every new policy, in order, and snapshot requests.
    params: Sender<ToActor>,
    /// The actor's unrolls, one message per learner batch, and its snapshots.
    unrolls: Receiver<ActorMessage>,
    /// Batches received but not yet used (read while taking a snapshot, or restored).
    ahead: VecDeque<SavedBatch>,
    handle: std::thread::JoinHandle<()>,
}

type ActorMessage = Result<ActorReply, TrainError>;

/// A learner batch with the episodes that ended while it was played and the actors' tallies.
type Batch = (Vec<Unroll>, Vec<EpisodeStats>, Vec<Tally>);

/// Where unrolls come from.
enum Source<E: Env<Obs = u8, Action = u32> + FullState + Send> {
    /// One actor run in turn with the learner on this thread.
    InTurn(Box<Actor<E>>, VecDeque<Unroll>),
    /// Actor threads, in the order their unrolls fill a batch.
    Threads(Vec<ActorLink>),
}

impl<E: Env<Obs = u8, Action = u32> + FullState + Send> Source<E> {
    fn next_batch(&mut self, cfg: &ImpalaConfig, learner: &Learner) -> Result<Batch, TrainError> {
        let b = cfg.batch_size;
        let mut episodes = Vec::new();
        let mut visits = Vec::new();
        match self {
            Source::InTurn(actor, pending) => {
                if pending.len() < b {
                    let net = learner.policy();
                    while pending.len() < b {
                        let (u, e) = actor.unroll(&net, learner.steps(), cfg.unroll_length)?;
                        pending.extend(u);
                        episodes.extend(e);
                        visits.push(actor.take_tally());
                    }
                }
                Ok((pending.drain(..b).collect(), episodes, visits))
            }
            Source::Threads(links) => {
                let mut batch = Vec::with_capacity(b);
                for link in links.iter_mut() {
                    let part = match link.ahead.pop_front() {
                        Some(part) => part,
                        None => match link.unrolls.recv().map_err(|_| actor_stopped())?? {
                            ActorReply::Batch(part) => part,
                            ActorReply::Snapshot(_) => {
                                return Err(TrainError::Actor(
                                    "an actor sent a snapshot nobody asked for".into(),
                                ))
                            }
                        },
                    };
                    batch.extend(part.unrolls);
                    episodes.extend(part.episodes);
                    visits.push(part.tally);
                }
                Ok((batch, episodes, visits))
            }
        }
    }

    /// Every actor's state and the batches it played ahead, taken before the learner's next
    /// policy goes out: each actor thread answers when it waits for that policy, after the
    /// batches the lag lets it play.
    fn snapshot(&mut self) -> Result<SavedActors, TrainError> {
        match self {
            Source::InTurn(actor, pending) => Ok(SavedActors {
                actors: vec![actor.snapshot()],
                pending: vec![vec![SavedBatch {
                    unrolls: pending.iter().cloned().collect(),
                    ..SavedBatch::default()
                }]],
            }),
            Source::Threads(links) => {
                let mut saved = SavedActors::default();
                for link in links.iter() {
                    link.params
                        .send(ToActor::Snapshot)
                        .map_err(|_| actor_stopped())?;
                }
                for link in links.iter_mut() {
                    loop {
                        match link.unrolls.recv().map_err(|_| actor_stopped())?? {
                            ActorReply::Batch(part) => link.ahead.push_back(part),
                            ActorReply::Snapshot(state) => {
                                saved.actors.push(state);
                                break;
                            }
                        }
                    }
                    saved.pending.push(link.ahead.iter().cloned().collect());
                }
                Ok(saved)
            }
        }
    }

    fn publish(&self, learner: &Learner) {
        if let Source::Threads(links) = self {
            let net = Arc::new(learner.policy());
            for link in links {
                // A stopped actor says why through its unroll channel.
                let _ = link
                    .params
                    .send(ToActor::Policy(net.clone(), learner.steps()));
            }
        }
    }

    fn stop(self) {
        if let Source::Threads(links) = self {
            // Closing both channels unblocks an actor waiting for a policy or for room to
            // send; then it finishes.
            let handles: Vec<_> = links.into_iter().map(|l| l.handle).collect();
            for h in handles {
                let _ = h.join();
            }
        }
    }
}

/// Writes a checkpoint atomically (see [`crate::checkpoint::write_dir_atomic`]).
fn write_checkpoint(
    learner: &Learner,
    st: &LoopState,
    actors: Option<&SavedActors>,
    dir: &Path,
) -> Result<(), TrainError> {
    crate::checkpoint::write_dir_atomic(dir, st, |tmp| {
        learner.save_checkpoint(tmp)?;
        match actors {
            Some(a) => crate::checkpoint::write_json_gz(&tmp.join(ACTORS_FILE), a),
            None => Ok(()),
        }
    })?;
    Ok(())
}

/// The error of a learner whose actor thread is gone (it panicked or returned early; its own
/// error, if it sent one, comes first).
fn actor_stopped() -> TrainError {
    TrainError::Actor("an actor thread stopped".into())
}
