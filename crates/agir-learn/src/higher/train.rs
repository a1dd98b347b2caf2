//! A HIGhER training run, top to bottom (thesis Algorithm 2): act epsilon-greedily under the
//! episode's instruction, store each finished episode, and, when it ended on a wrong pickup,
//! a copy relabelled with a goal that was achieved (the oracle's, a noisy oracle's or the
//! learnt generator's); train the generator on the successful episodes; one gradient step per
//! environment step; a greedy evaluation on training and held-out instructions at the end.
//!
//! Episodes are stored when they end, so the replay's composition (positive, negative,
//! relabelled and time-out transitions: thesis Fig. 4.6) is known exactly. Time-outs are
//! stored as terminal, as both reference codes do.

use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

use agir_core::seed::episode_seed;
use agir_core::{Env, HindsightGoals};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::agent::{GoalDqn, GoalLayout};
use super::config::HigherConfig;
use super::generator_schedule::{LanguageProbe, LanguageScores, LearntGenerator};
use super::relabel::{
    relabel, relabelled_rewards, shared_attribute_reward, Ending, Method, Relabel,
};
use crate::checkpoint::Checkpoint;
use crate::dqn::LearnStats;
use crate::metrics::MetricsWriter;
use crate::progress::Progress;
use crate::TrainError;

/// The metric columns of a HIGhER run, in file order.
pub const COLUMNS: [&str; 19] = [
    "global_step",
    "frames",
    "charts/success_rate",
    "charts/episodes",
    "charts/epsilon",
    "charts/SPS",
    "losses/td",
    "losses/q_mean",
    "generator/accuracy",
    "generator/pairs",
    "generator/active",
    "generator/heldout_accuracy",
    "generator/correct_attributes",
    "generator/irrelevant_words",
    "generator/repeated_attributes",
    "replay/positive",
    "replay/negative",
    "replay/relabelled",
    "replay/timeout",
];

/// What a stored transition came from (thesis Fig. 4.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Origin {
    /// An episode that picked the instructed object.
    Positive = 0,
    /// An episode that picked another object (stored as it happened).
    Negative = 1,
    /// The relabelled copy of a negative episode.
    Relabelled = 2,
    /// An episode cut by the step limit.
    TimeOut = 3,
}

/// One point of the training curves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Environment steps so far.
    pub frames: u64,
    /// Share of the episodes finished since the last point that picked the instructed object
    /// (P's 5,000-step windows); `None` when none finished.
    pub success_rate: Option<f64>,
    /// The generator's last validation accuracy (`higher` only, once trained).
    pub generator_accuracy: Option<f64>,
    /// Positive pairs collected.
    pub pairs: usize,
    /// Whether the generator's sentences were being used.
    pub generator_active: bool,
    /// The generator's last scores on held-out goals (`higher` with a probe, once trained).
    #[serde(default)]
    pub heldout: Option<LanguageScores>,
    /// Shares of the replay's transitions by origin: positive, negative, relabelled, time-out.
    pub composition: [f64; 4],
}

/// What a run produced.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainOutcome {
    /// The method.
    pub method: String,
    /// The training curves.
    pub curve: Vec<CurvePoint>,
    /// Greedy success rate at the end on episodes of the training objects.
    pub eval_train: f64,
    /// The same on episodes of the held-out objects.
    pub eval_test: f64,
    /// Environment steps.
    pub frames: u64,
    /// Gradient steps.
    pub grad_steps: u64,
    /// Environment steps per second of the whole run (this process).
    pub sps: f64,
    /// Environment steps at which the generator's sentences were first used.
    pub switched_on_at: Option<u64>,
    /// Positive pairs at the end.
    pub pairs: usize,
}

impl TrainOutcome {
    /// The first frame count at which the training success rate reached `level`.
    pub fn frames_to(&self, level: f64) -> Option<u64> {
        self.curve
            .iter()
            .find(|p| p.success_rate.is_some_and(|s| s >= level))
            .map(|p| p.frames)
    }

    /// The mean training success rate over the last `n` points that have one.
    pub fn final_train_success(&self, n: usize) -> f64 {
        let v: Vec<f64> = self
            .curve
            .iter()
            .rev()
            .filter_map(|p| p.success_rate)
            .take(n)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    }
}

pub use crate::run::RunOptions;

/// The loop's own state in a checkpoint.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct LoopState {
    frame: u64,
    episode: u64,
    curve: Vec<CurvePoint>,
    window: (u64, u64),
    origins: VecDeque<Origin>,
    last_losses: LearnStats,
    switched_on_at: Option<u64>,
}

/// The episode being played: its frames (the first and one per step), actions and rewards.
struct Episode {
    frames: Vec<u8>,
    actions: Vec<u32>,
    rewards: Vec<f32>,
}

/// A frame stack: the last `k` frames, oldest first, the first frame repeated at reset.
fn reset_stack(stack: &mut [u8], frame: &[u8]) {
    for chunk in stack.chunks_exact_mut(frame.len()) {
        chunk.copy_from_slice(frame);
    }
}

fn push_stack(stack: &mut [u8], frame: &[u8]) {
    let n = frame.len();
    stack.copy_within(n.., 0);
    let len = stack.len();
    stack[len - n..].copy_from_slice(frame);
}

/// The outcome file of a finished run.
pub const OUTCOME: &str = "outcome.json";

/// Trains a goal-conditioned DQN with `cfg`'s relabelling method on `env`, then evaluates it
/// greedily on `train_eval` (the training objects) and `test_eval` (held-out ones).
pub fn train<E: Env<Obs = u8, Action = u32> + HindsightGoals>(
    cfg: &HigherConfig,
    env: &mut E,
    train_eval: &mut E,
    test_eval: &mut E,
    opts: RunOptions<'_>,
) -> Result<TrainOutcome, TrainError> {
    train_probed(cfg, env, train_eval, test_eval, None, opts)
}

/// [`train`], the learnt generator (`higher`) also scored on `probe`'s held-out goals after
/// every training round (logged as `generator/heldout_accuracy`, `correct_attributes`,
/// `irrelevant_words`, `repeated_attributes`: thesis Fig. 4.6, right). The probe only reads
/// the generator: the run is the same with or without it.
pub fn train_probed<E: Env<Obs = u8, Action = u32> + HindsightGoals>(
    cfg: &HigherConfig,
    env: &mut E,
    train_eval: &mut E,
    test_eval: &mut E,
    probe: Option<LanguageProbe>,
    opts: RunOptions<'_>,
) -> Result<TrainOutcome, TrainError> {
    cfg.validate()?;
    let method = cfg.method()?;
    let actions = match env.action_space() {
        agir_core::ActionSpace::Discrete { n } => n as usize,
        s => {
            return Err(TrainError::Env(format!(
                "HIGhER needs a discrete action space, got {s}"
            )))
        }
    };
    let layout = GoalLayout::of(&env.observation_space(), cfg.frames, env.padding_token())?;
    let mut agent = GoalDqn::new(cfg, actions, env.vocabulary().len(), layout)?;
    let mut generator = (method == Method::Higher)
        .then(|| {
            LearntGenerator::new(
                cfg,
                layout,
                env.vocabulary().len(),
                [env.start_token(), env.end_token(), env.padding_token()],
            )
        })
        .transpose()?;
    if let (Some(g), Some(p)) = (generator.as_mut(), probe) {
        g.set_probe(p);
    }
    let checkpoint_dir = opts.run_dir.map(|d| d.join("checkpoint"));
    let resumed: Option<LoopState> = match (&checkpoint_dir, opts.resume) {
        (Some(c), true) if c.join("loop.json").exists() => {
            crate::checkpoint::verify_dir(c)?;
            agent.load_checkpoint(c)?;
            if let Some(g) = generator.as_mut() {
                g.load_checkpoint(c)?;
            }
            Some(crate::checkpoint::read_json(&c.join("loop.json"))?)
        }
        _ => None,
    };
    let mut metrics = match (opts.run_dir, &resumed) {
        (Some(d), Some(st)) => Some(MetricsWriter::resume(d, &COLUMNS, st.frame)?),
        (Some(d), None) => Some(MetricsWriter::create(d, &COLUMNS)?),
        _ => None,
    };
    let mut bar = Progress::with_mode(
        format!("higher {} seed {}", cfg.method, cfg.seed),
        cfg.total_frames,
        opts.progress,
    );

    let st = resumed.unwrap_or_default();
    let first_frame = st.frame + 1;
    let mut episode = st.episode;
    let mut curve = st.curve;
    let (mut window_episodes, mut window_successes) = st.window;
    let mut origins = st.origins;
    let mut counts = [0usize; 4];
    for o in &origins {
        counts[*o as usize] += 1;
    }
    let mut last_losses = st.last_losses;
    let mut switched_on_at = st.switched_on_at;

    let frame_len = layout.frame_len;
    let mut obs = vec![0u8; frame_len];
    let mut stack = vec![0u8; layout.obs_len()];
    let new_episode = |env: &mut E, episode: u64, obs: &mut Vec<u8>, stack: &mut Vec<u8>| {
        env.reset(episode_seed(cfg.seed, 0, episode), obs);
        reset_stack(stack, obs);
        Episode {
            frames: obs.clone(),
            actions: Vec::new(),
            rewards: Vec::new(),
        }
    };
    let mut ep = new_episode(env, episode, &mut obs, &mut stack);
    let mut next_checkpoint = match cfg.checkpoint_every {
        0 => u64::MAX,
        c => (first_frame / c + 1) * c,
    };
    let start = Instant::now();
    let mut checkpoint_due = false;
    for frame in first_frame..=cfg.total_frames {
        let eps = cfg.epsilon(frame - 1);
        let a = agent.act(&stack, eps);
        let step = env.step(&a, &mut obs)?;
        let achieved = if step.terminated {
            env.achieved_goal()
        } else {
            None
        };
        let mut reward = step.reward as f32;
        if let (Method::Reward, Some(picked)) = (method, achieved) {
            reward = shared_attribute_reward(picked, env.instructed_goal()) as f32;
        }
        push_stack(&mut stack, &obs);
        ep.actions.push(a);
        ep.rewards.push(reward);
        ep.frames.extend_from_slice(&obs);
        if frame.is_multiple_of(cfg.target_update_frames) {
            agent.update_target();
        }
        if step.done() {
            let ending = match achieved {
                _ if step.terminated && step.reward > 0.0 => Ending::Success,
                Some(g) if step.terminated => Ending::WrongPickup(g),
                _ => Ending::TimeOut,
            };
            window_episodes += 1;
            window_successes += u64::from(ending == Ending::Success);
            let origin = match ending {
                Ending::Success => Origin::Positive,
                Ending::WrongPickup(_) => Origin::Negative,
                Ending::TimeOut => Origin::TimeOut,
            };
            store(
                &mut agent,
                &ep,
                &ep.rewards,
                origin,
                &mut origins,
                &mut counts,
                cfg,
            )?;
            // The state where the last action was taken: the generator's input.
            let last = ep.actions.len() - 1;
            let final_frame = &ep.frames[last * frame_len..(last + 1) * frame_len];
            if let (Some(g), Ending::Success) = (generator.as_mut(), ending) {
                g.add_pair(
                    layout.image(final_frame),
                    layout.mission(final_frame),
                    env.instructed_goal(),
                    env.attribute_tokens(env.instructed_goal()),
                )?;
            }
            // One stream draws the relabelling's randomness, seeded per episode.
            let mut relabel_rng =
                rand_pcg::Pcg64Mcg::seed_from_u64(episode_seed(cfg.seed, 7, episode));
            let goal = match relabel(method, ending, &mut relabel_rng) {
                Some(Relabel::Attributes(g)) => Some(env.describe(g, &mut relabel_rng)),
                Some(Relabel::Generated) => generator
                    .as_mut()
                    .filter(|g| g.active())
                    .map(|g| g.generate(layout.image(final_frame), layout.mission_len)),
                None => None,
            };
            if let Some(tokens) = goal {
                let mut copy = Episode {
                    frames: ep.frames.clone(),
                    actions: Vec::new(),
                    rewards: relabelled_rewards(ep.actions.len()),
                };
                for f in copy.frames.chunks_exact_mut(frame_len) {
                    f[layout.mission_offset..layout.mission_offset + layout.mission_len]
                        .copy_from_slice(&tokens[..layout.mission_len]);
                }
                copy.actions.clone_from(&ep.actions);
                store(
                    &mut agent,
                    &copy,
                    &copy.rewards,
                    Origin::Relabelled,
                    &mut origins,
                    &mut counts,
                    cfg,
                )?;
            }
            if let Some(g) = generator.as_mut() {
                g.maybe_retrain(frame)?;
                if g.active() && switched_on_at.is_none() {
                    switched_on_at = Some(frame);
                }
            }
            episode += 1;
            ep = new_episode(env, episode, &mut obs, &mut stack);
            checkpoint_due = frame >= next_checkpoint;
        }
        if frame > cfg.learning_starts && frame.is_multiple_of(cfg.train_every) {
            if let Some(l) = agent.learn()? {
                crate::losses::check_finite(&[("TD", l.td)], frame)?;
                last_losses = l;
            }
        }
        if frame.is_multiple_of(cfg.log_every) || frame == cfg.total_frames {
            let total = origins.len().max(1) as f64;
            let point = CurvePoint {
                frames: frame,
                success_rate: (window_episodes > 0)
                    .then(|| window_successes as f64 / window_episodes as f64),
                generator_accuracy: generator.as_ref().and_then(LearntGenerator::accuracy),
                pairs: generator.as_ref().map_or(0, LearntGenerator::pairs),
                generator_active: generator.as_ref().is_some_and(LearntGenerator::active),
                heldout: generator.as_ref().and_then(LearntGenerator::heldout),
                composition: counts.map(|c| c as f64 / total),
            };
            curve.push(point);
            let episodes = window_episodes;
            (window_episodes, window_successes) = (0, 0);
            let sps = (frame + 1 - first_frame) as f64 / start.elapsed().as_secs_f64().max(1e-9);
            bar.update(frame);
            if let Some(s) = point.success_rate {
                bar.set_return(s);
            }
            if let Some(m) = metrics.as_mut() {
                let c = point.composition;
                m.row(frame)
                    .set("frames", frame as f64)
                    .set_opt("charts/success_rate", point.success_rate)
                    .set("charts/episodes", episodes as f64)
                    .set("charts/epsilon", eps)
                    .set("charts/SPS", sps)
                    .set("losses/td", f64::from(last_losses.td))
                    .set("losses/q_mean", f64::from(last_losses.q_mean))
                    .set_opt("generator/accuracy", point.generator_accuracy)
                    .set("generator/pairs", point.pairs as f64)
                    .set(
                        "generator/active",
                        f64::from(u8::from(point.generator_active)),
                    )
                    .set_opt(
                        "generator/heldout_accuracy",
                        point.heldout.map(|h| h.accuracy),
                    )
                    .set_opt(
                        "generator/correct_attributes",
                        point.heldout.map(|h| h.correct_attributes),
                    )
                    .set_opt(
                        "generator/irrelevant_words",
                        point.heldout.map(|h| h.irrelevant_words),
                    )
                    .set_opt(
                        "generator/repeated_attributes",
                        point.heldout.map(|h| h.repeated_attributes),
                    )
                    .set("replay/positive", c[0])
                    .set("replay/negative", c[1])
                    .set("replay/relabelled", c[2])
                    .set("replay/timeout", c[3])
                    .write()?;
            }
        }
        // Checkpoints between episodes (the environment's state is its episode seed), after
        // the step's learning and logging, so that a resumed run continues from the next step.
        if checkpoint_due {
            checkpoint_due = false;
            if let Some(c) = &checkpoint_dir {
                let st = LoopState {
                    frame,
                    episode,
                    curve: curve.clone(),
                    window: (window_episodes, window_successes),
                    origins: origins.clone(),
                    last_losses,
                    switched_on_at,
                };
                crate::checkpoint::write_dir_atomic(c, &st, |tmp| {
                    agent.save_checkpoint(tmp)?;
                    match &generator {
                        Some(g) => g.save_checkpoint(tmp),
                        None => Ok(()),
                    }
                })?;
                if opts.stop_at.is_some_and(|s| frame >= s) {
                    return Ok(TrainOutcome {
                        method: cfg.method.clone(),
                        curve,
                        frames: frame,
                        ..TrainOutcome::default()
                    });
                }
            }
            next_checkpoint = (frame / cfg.checkpoint_every + 1) * cfg.checkpoint_every;
        }
    }
    bar.finish();
    let frames_run = cfg.total_frames + 1 - first_frame;
    let mut out = TrainOutcome {
        method: cfg.method.clone(),
        curve,
        frames: cfg.total_frames,
        grad_steps: agent.grad_steps(),
        sps: frames_run as f64 / start.elapsed().as_secs_f64().max(1e-9),
        switched_on_at,
        pairs: generator.as_ref().map_or(0, LearntGenerator::pairs),
        ..TrainOutcome::default()
    };
    let eval_start = std::time::Instant::now();
    opts.progress.stage(&format!(
        "higher {} seed {}: greedy evaluation on training and held-out objects, {} episodes each...",
        cfg.method, cfg.seed, cfg.eval_episodes
    ));
    out.eval_train = evaluate(&mut agent, train_eval, cfg, 1)?;
    out.eval_test = evaluate(&mut agent, test_eval, cfg, 2)?;
    opts.progress.stage(&format!(
        "higher {} seed {}: evaluated in {:.1} s",
        cfg.method,
        cfg.seed,
        eval_start.elapsed().as_secs_f64()
    ));
    if let Some(d) = opts.run_dir {
        crate::checkpoint::write_json_pretty(&d.join(OUTCOME), &out)?;
        agent.save(d)?;
    }
    Ok(out)
}

/// Stores an episode (its frames, `actions` and `rewards`) as one replay episode, the last
/// transition terminal, and counts its transitions as `origin`.
fn store(
    agent: &mut GoalDqn,
    ep: &Episode,
    rewards: &[f32],
    origin: Origin,
    origins: &mut VecDeque<Origin>,
    counts: &mut [usize; 4],
    cfg: &HigherConfig,
) -> Result<(), TrainError> {
    let n = agent.layout().frame_len;
    let mut frames = ep.frames.chunks_exact(n);
    let first = frames
        .next()
        .ok_or_else(|| TrainError::Batch("an episode without frames".into()))?;
    agent.buffer.start_episode(first)?;
    let len = ep.actions.len();
    for (t, (frame, (&a, &r))) in frames.zip(ep.actions.iter().zip(rewards)).enumerate() {
        agent.buffer.push(a, r, t + 1 == len, false, false, frame)?;
        origins.push_back(origin);
        counts[origin as usize] += 1;
        if origins.len() > cfg.buffer_size {
            if let Some(o) = origins.pop_front() {
                counts[o as usize] -= 1;
            }
        }
    }
    Ok(())
}

/// The greedy success rates on `train_env` and `test_env` of the network a finished run saved
/// in `dir` (`q.safetensors`), over `cfg.eval_episodes` episodes each.
pub fn evaluate_saved<E: Env<Obs = u8, Action = u32> + HindsightGoals>(
    cfg: &HigherConfig,
    dir: &Path,
    train_env: &mut E,
    test_env: &mut E,
) -> Result<(f64, f64), TrainError> {
    let actions = train_env.action_space().cardinality().unwrap_or(0) as usize;
    let layout = GoalLayout::of(
        &train_env.observation_space(),
        cfg.frames,
        train_env.padding_token(),
    )?;
    let mut agent = GoalDqn::new(cfg, actions, train_env.vocabulary().len(), layout)?;
    agent.load(dir)?;
    Ok((
        evaluate(&mut agent, train_env, cfg, 1)?,
        evaluate(&mut agent, test_env, cfg, 2)?,
    ))
}

/// The share of `cfg.eval_episodes` episodes (seeds of `stream`) that `agent` solves at
/// `cfg.eval_epsilon`.
fn evaluate<E: Env<Obs = u8, Action = u32>>(
    agent: &mut GoalDqn,
    env: &mut E,
    cfg: &HigherConfig,
    stream: u64,
) -> Result<f64, TrainError> {
    let layout = agent.layout();
    let mut obs = vec![0u8; layout.frame_len];
    let mut stack = vec![0u8; layout.obs_len()];
    let mut solved = 0u64;
    for e in 0..cfg.eval_episodes {
        env.reset(episode_seed(cfg.seed ^ 0xE7A1, stream, e), &mut obs);
        reset_stack(&mut stack, &obs);
        loop {
            let a = agent.act(&stack, cfg.eval_epsilon);
            let st = env.step(&a, &mut obs)?;
            push_stack(&mut stack, &obs);
            if st.done() {
                solved += u64::from(st.terminated && st.reward > 0.0);
                break;
            }
        }
    }
    Ok(solved as f64 / cfg.eval_episodes.max(1) as f64)
}
