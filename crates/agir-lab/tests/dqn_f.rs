//! DQN and DQN-F on ForbiddenRooms at smoke scale: DQN-F takes fewer forbidden actions, and
//! plain DQN never reads the feedback.

use agir_core::{ActionSpace, Env, ObservationSpace, SpaceError, Step};
use agir_lab::envs::{dqn_grid_env as make_env, train_dqn as train_with};
use agir_learn::dqn::{train_on, DqnConfig, FrontierConfig, FrontierVariant};
use agir_learn::progress::ProgressMode;

/// Trains on the config's maze, as `agir train` does without a run directory option set.
fn train(
    cfg: &DqnConfig,
    run_dir: Option<&std::path::Path>,
    progress: ProgressMode,
) -> Result<agir_learn::dqn::TrainOutcome, agir_lab::LabError> {
    let opts = agir_learn::dqn::RunOptions {
        run_dir,
        progress,
        ..Default::default()
    };
    train_with(cfg, opts)
}

/// Training runs in this file take turns: the backend's thread pool is shared by the tests of
/// one binary, and runs that overlap can split their float reductions differently, which breaks
/// the bit-for-bit comparisons below.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn smoke(frontier: Option<FrontierConfig>, frames: u64) -> DqnConfig {
    DqnConfig {
        total_frames: frames,
        eps_decay_frames: frames / 2,
        learning_starts: 500,
        batch_size: 64,
        train_every: 4,
        target_update: 250,
        log_every: 500,
        eval_episodes: 20,
        frontier,
        ..DqnConfig::default()
    }
}

#[test]
fn dqn_f_takes_fewer_forbidden_actions_than_dqn() {
    let _serial = serial();
    let frontier = FrontierConfig {
        classifier_lr: 1e-3,
        ..FrontierConfig::default()
    };
    let dqn = train(&smoke(None, 6000), None, ProgressMode::Hidden).unwrap();
    let dqn_f = train(
        &smoke(Some(frontier.clone()), 6000),
        None,
        ProgressMode::Hidden,
    )
    .unwrap();
    // The authors' batch variant: no classifier, the frontier between the batch's transitions
    // with and without feedback.
    let batch = FrontierConfig {
        variant: FrontierVariant::Batch,
        ..frontier
    };
    let dqn_fb = train(&smoke(Some(batch), 6000), None, ProgressMode::Hidden).unwrap();
    let (a, b) = (
        dqn.eval_forbidden_per_episode(),
        dqn_f.eval_forbidden_per_episode(),
    );
    let last = |o: &agir_learn::dqn::TrainOutcome| o.curve.last().unwrap().forbidden_per_episode;
    let (ta, tb, tc) = (last(&dqn), last(&dqn_f), last(&dqn_fb));
    let c = dqn_fb.eval_forbidden_per_episode();
    let msg = format!(
        "forbidden actions per episode, training window: DQN {ta:.1}, DQN-F {tb:.1}, batch DQN-F {tc:.1}; greedy: DQN {a:.1}, DQN-F {b:.1}, batch DQN-F {c:.1}"
    );
    eprintln!("{msg}");
    assert!(tb < ta, "{msg}");
    assert!(b < a, "{msg}");
    assert!(tc < ta, "{msg}");
    assert!(c < a, "{msg}");
}

/// The same environment with every `rejected` flag inverted.
struct FlippedFeedback<E>(E);

impl<E: Env<Obs = u8, Action = u32>> Env for FlippedFeedback<E> {
    type Obs = u8;
    type Action = u32;
    fn action_space(&self) -> ActionSpace {
        self.0.action_space()
    }
    fn observation_space(&self) -> ObservationSpace {
        self.0.observation_space()
    }
    fn reset(&mut self, seed: u64, obs: &mut [u8]) {
        self.0.reset(seed, obs)
    }
    fn check_action(&self, a: &u32) -> Result<(), SpaceError> {
        self.0.check_action(a)
    }
    fn step(&mut self, a: &u32, obs: &mut [u8]) -> Result<Step, SpaceError> {
        let mut st = self.0.step(a, obs)?;
        st.feedback.rejected = !st.feedback.rejected;
        Ok(st)
    }
}

#[test]
fn plain_dqn_never_reads_the_feedback() {
    let _serial = serial();
    let cfg = DqnConfig {
        eval_episodes: 3,
        ..smoke(None, 1500)
    };
    let run = |flip: bool| {
        let (mut env, mut probe) = (make_env(&cfg).unwrap(), make_env(&cfg).unwrap());
        if flip {
            let (mut e, mut p) = (FlippedFeedback(env), FlippedFeedback(probe));
            let o = train_on(&cfg, &mut e, &mut p, None, ProgressMode::Hidden).unwrap();
            (
                o.snapshots,
                o.curve
                    .iter()
                    .map(|c| c.episodic_return)
                    .collect::<Vec<_>>(),
            )
        } else {
            let o = train_on(&cfg, &mut env, &mut probe, None, ProgressMode::Hidden).unwrap();
            (
                o.snapshots,
                o.curve.iter().map(|c| c.episodic_return).collect(),
            )
        }
    };
    let (plain, flipped) = (run(false), run(true));
    assert_eq!(
        plain.0[1].q, flipped.0[1].q,
        "DQN's Q-values must not depend on the feedback"
    );
    assert_eq!(plain.1, flipped.1);
    // DQN-F does read it: the same flip changes its learning.
    let cfg_f = DqnConfig {
        frontier: Some(FrontierConfig {
            classifier_lr: 1e-3,
            ..FrontierConfig::default()
        }),
        ..cfg.clone()
    };
    let (mut e, mut p) = (
        FlippedFeedback(make_env(&cfg_f).unwrap()),
        FlippedFeedback(make_env(&cfg_f).unwrap()),
    );
    let flipped_f = train_on(&cfg_f, &mut e, &mut p, None, ProgressMode::Hidden).unwrap();
    let plain_f = train(&cfg_f, None, ProgressMode::Hidden).unwrap();
    assert_ne!(plain_f.snapshots[1].q, flipped_f.snapshots[1].q);
}

#[test]
fn configs_say_what_is_wrong() {
    let _serial = serial();
    assert!(DqnConfig::from_toml("total_frames = 0")
        .unwrap_err()
        .to_string()
        .contains("total_frames"));
    assert!(DqnConfig::from_toml("batch = 3")
        .unwrap_err()
        .to_string()
        .contains("unknown field"));
    let cfg = DqnConfig::from_toml("seed = 4\n[frontier]\nweight = 3.0").unwrap();
    assert_eq!(
        cfg.frontier.unwrap().margin,
        0.1,
        "unspecified values take their defaults"
    );
    assert_eq!(
        DqnConfig::default().epsilon(15_000),
        1.0 + 0.5 * (0.04 - 1.0)
    );
}

#[test]
fn adam_with_a_schedule_and_global_clipping_trains() {
    let _serial = serial();
    let cfg = DqnConfig::from_toml(
        "total_frames = 1500\nlearning_starts = 300\nbatch_size = 32\ntrain_every = 4\n\
         eval_episodes = 2\nlr = 1e-3\ngrad_clip = 1.0\ngrad_clip_mode = \"global\"\n\
         lr_schedule = { kind = \"linear\", end = 0.0 }\n[optimizer]\nkind = \"adam\"",
    )
    .unwrap();
    assert_eq!(cfg.lr_at(0), 1e-3);
    assert_eq!(cfg.lr_at(cfg.total_grad_steps()), 0.0);
    let out = train(&cfg, None, ProgressMode::Hidden).unwrap();
    assert!(out.grad_steps > 200);
    assert!(out
        .snapshots
        .iter()
        .all(|s| s.q.iter().all(|q| q.is_finite())));
    // Adam moved the network: the late Q-values differ from the early ones.
    assert_ne!(out.snapshots[0].q, out.snapshots[1].q);
    assert!(DqnConfig::from_toml("[optimizer]\nkind = \"sgd\"")
        .unwrap_err()
        .to_string()
        .contains("unknown variant"));
    assert!(DqnConfig::from_toml("grad_clip = -1.0")
        .unwrap_err()
        .to_string()
        .contains("grad_clip"));
}

#[test]
fn a_resumed_run_follows_the_uninterrupted_trajectory() {
    let _serial = serial();
    use agir_learn::dqn::RunOptions;
    let cfg = DqnConfig {
        checkpoint_every: 800,
        eval_episodes: 2,
        frontier: Some(FrontierConfig {
            classifier_lr: 1e-3,
            ..FrontierConfig::default()
        }),
        ..smoke(None, 2000)
    };
    let root = std::env::temp_dir().join(format!("agir-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (a, b) = (root.join("a"), root.join("b"));
    let opts = |dir| RunOptions {
        run_dir: Some(dir),
        progress: ProgressMode::Hidden,
        ..RunOptions::default()
    };
    let full = train_with(&cfg, opts(&a)).unwrap();
    let part = train_with(
        &cfg,
        RunOptions {
            stop_at: Some(900),
            ..opts(&b)
        },
    )
    .unwrap();
    assert!(
        part.frames >= 900 && part.frames < 2000,
        "stopped at {}",
        part.frames
    );
    assert!(
        b.join("checkpoint/replay.json.gz").exists() && b.join("checkpoint/q_optim.bin").exists()
    );
    let resumed = train_with(
        &cfg,
        RunOptions {
            resume: true,
            ..opts(&b)
        },
    )
    .unwrap();
    assert_eq!(resumed.curve, full.curve, "the same training curve");
    assert_eq!(resumed.snapshots, full.snapshots, "the same Q-values");
    assert_eq!(
        resumed.eval.iter().map(|e| e.forbidden).collect::<Vec<_>>(),
        full.eval.iter().map(|e| e.forbidden).collect::<Vec<_>>()
    );
    // The metrics file has each step once, with the same values (SPS aside).
    let (ma, mb) = (
        agir_learn::metrics::read_metrics(&a).unwrap(),
        agir_learn::metrics::read_metrics(&b).unwrap(),
    );
    assert_eq!(ma.column("global_step"), mb.column("global_step"));
    assert_eq!(ma.column("losses/td"), mb.column("losses/td"));
    assert_eq!(
        ma.column("charts/forbidden_actions"),
        mb.column("charts/forbidden_actions")
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn dueling_prioritised_n_step_dqn_trains() {
    let _serial = serial();
    let cfg = DqnConfig::from_toml(
        "total_frames = 1500\nlearning_starts = 300\nbatch_size = 32\ntrain_every = 4\n\
         dueling = true\nn_step = 3\neval_episodes = 2\n[prioritized]\nalpha = 0.6",
    )
    .unwrap();
    assert_eq!(
        cfg.prioritized.unwrap().beta0,
        0.4,
        "unspecified priority values default"
    );
    let (mut env, mut probe) = (make_env(&cfg).unwrap(), make_env(&cfg).unwrap());
    let (out, agent) = agir_learn::dqn::train_agent_on(
        &cfg,
        &mut env,
        &mut probe,
        agir_learn::dqn::RunOptions::default(),
    )
    .unwrap();
    assert!(out.grad_steps > 200);
    assert!(out
        .snapshots
        .iter()
        .all(|s| s.q.iter().all(|q| q.is_finite())));
    match &agent.buffer {
        agir_learn::dqn::Memory::Prioritized(p) => {
            assert!(p.total_priority() > 0.0);
            // New transitions enter at the largest priority seen; TD errors give others less.
            let (total, n) = (p.total_priority(), p.transitions() as f64);
            assert!(
                total < n * p.max_priority() - 1e-6,
                "TD errors were given back as priorities: total {total}, {n} transitions, max {}",
                p.max_priority()
            );
        }
        _ => panic!("the config asked for prioritised replay"),
    }
}

#[test]
fn the_authors_schedules_copy_the_target_per_episode_and_decay_epsilon_exponentially() {
    let _serial = serial();
    let cfg = DqnConfig::from_toml(
        "total_frames = 3000\nlearning_starts = 300\nbatch_size = 32\ntrain_every = 4\n\
         eval_episodes = 2\neps_decay_frames = 30000\n\
         eps_schedule = { kind = \"exponential\", rate = 2.5 }\n\
         target_update = 1000000\ntarget_update_episodes = 2\n",
    )
    .unwrap();
    // max(0.04, exp(-2.5 t / 30000)).
    assert_eq!(cfg.epsilon(0), 1.0);
    assert!((cfg.epsilon(30_000) - (-2.5f64).exp()).abs() < 1e-12);
    assert_eq!(cfg.epsilon(40_000), 0.04);
    assert!(cfg.epsilon(10_000) < cfg.epsilon(9_999));
    // With the step schedule never due, only the per-episode copies move the target: a run
    // without them (the target frozen at its initial weights) learns other values.
    let per_episode = train(&cfg, None, ProgressMode::Hidden).unwrap();
    let frozen = train(
        &DqnConfig {
            target_update_episodes: 0,
            ..cfg.clone()
        },
        None,
        ProgressMode::Hidden,
    )
    .unwrap();
    assert_eq!(per_episode.grad_steps, frozen.grad_steps);
    assert_ne!(
        per_episode.snapshots.last().unwrap().q,
        frozen.snapshots.last().unwrap().q
    );
    assert!(
        DqnConfig::from_toml("eps_schedule = { kind = \"exponential\", rate = 0.0 }")
            .unwrap_err()
            .to_string()
            .contains("eps_schedule.rate")
    );
}

#[test]
fn a_diverging_run_stops_with_an_error_naming_the_loss_and_the_frame() {
    let _serial = serial();
    use agir_learn::dqn::RunOptions;
    // A learning rate no network survives, unclipped: the Q-values overflow within steps.
    let cfg = DqnConfig {
        lr: 1e30,
        grad_clip: 0.0,
        ..smoke(None, 3000)
    };
    let err = train_with(
        &cfg,
        RunOptions {
            progress: ProgressMode::Hidden,
            ..RunOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("loss became") && err.contains("at frame") && err.contains("learning rate"),
        "{err}"
    );
}
