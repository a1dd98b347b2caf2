//! IMPALA end to end on small grid worlds: it learns, is reproducible, runs its actors on
//! threads, resumes from checkpoints and takes every intrinsic reward.

use agir_core::seed::episode_seed;
use agir_core::Env;
use agir_lab::envs::train_impala as train;
use agir_learn::impala::{sample, ImpalaConfig, NetworkConfig, RunOptions};
use agir_learn::intrinsic::{
    AmigoConfig, CountConfig, DowhamConfig, IntrinsicConfig, RideConfig, RndConfig,
};
use agir_learn::metrics::read_metrics;
use agir_learn::progress::ProgressMode;
use rand::SeedableRng;

/// Runs in this file take turns: the backend's thread pool is shared by the tests of one binary,
/// and overlapping runs split their float reductions differently, which changes learning curves.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn quiet() -> RunOptions<'static> {
    RunOptions {
        progress: ProgressMode::Hidden,
        ..RunOptions::default()
    }
}

/// A small, fast config: width 64, T = 20, B = 8, 8 environments stepped in turn with the
/// learner (reproducible), lr 1e-3 and entropy 0.01 for a short budget.
fn small(env: &str, frames: u64) -> ImpalaConfig {
    ImpalaConfig {
        env: env.into(),
        total_frames: frames,
        network: NetworkConfig {
            width: 64,
            lstm: true,
            ..NetworkConfig::default()
        },
        lr: 1e-3,
        entropy_cost: 0.01,
        unroll_length: 20,
        batch_size: 8,
        envs_per_actor: 8,
        actors: 0,
        log_every: 1000,
        ..ImpalaConfig::default()
    }
}

/// Mean return of the uniform random policy over `episodes` episodes.
fn random_return(env_id: &str, episodes: u64) -> f64 {
    let mut env = agir_grid::envs::make(env_id).unwrap();
    let mut obs = vec![0u8; env.observation_space().len()];
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    let mut total = 0.0;
    for e in 0..episodes {
        env.reset(episode_seed(11, 0, e), &mut obs);
        loop {
            let (a, _) = sample(&[0.0; 7], &mut rng);
            let st = env.step(&a, &mut obs).unwrap();
            total += st.reward;
            if st.done() {
                break;
            }
        }
    }
    total / episodes as f64
}

#[test]
fn learns_empty_5x5_and_beats_a_random_policy() {
    let _serial = serial();
    let env = "MiniGrid-Empty-5x5-v0";
    let random = random_return(env, 300);
    let cfg = small(env, 40_000);
    let t = std::time::Instant::now();
    let out = train(&cfg, quiet()).unwrap();
    let learnt = out.recent_return(100);
    eprintln!(
        "IMPALA Empty-5x5: {} frames in {:.1}s ({:.0} SPS): return {learnt:.3} vs random {random:.3}",
        out.frames,
        t.elapsed().as_secs_f64(),
        out.sps
    );
    assert!(out.frames >= 40_000);
    assert!(
        learnt > random + 0.4 && learnt > 0.7,
        "return {learnt} vs random {random}"
    );
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let _serial = serial();
    let cfg = small("MiniGrid-Empty-5x5-v0", 2_000);
    let a = train(&cfg, quiet()).unwrap();
    let b = train(&cfg, quiet()).unwrap();
    assert_eq!(a.curve, b.curve);
    assert_eq!(a.last, b.last);
    assert_eq!(a.episodes, b.episodes);
    let c = train(
        &ImpalaConfig {
            seed: 2,
            ..cfg.clone()
        },
        quiet(),
    )
    .unwrap();
    assert_ne!(a.last, c.last);
}

#[test]
fn actor_threads_feed_the_learner_and_the_lag_is_logged() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("agir-impala-threads-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = ImpalaConfig {
        actors: 2,
        envs_per_actor: 4,
        ..small("MiniGrid-Empty-5x5-v0", 6_000)
    };
    let out = train(
        &cfg,
        RunOptions {
            run_dir: Some(&dir),
            progress: ProgressMode::Hidden,
            resume: false,
            stop_at: None,
        },
    )
    .unwrap();
    assert!(out.frames >= 6_000 && !out.episodes.is_empty());
    assert!(out.mean_policy_lag >= 0.0);
    let table = read_metrics(dir.join("metrics.csv")).unwrap();
    let lag = table.column("charts/policy_lag").unwrap();
    assert!(!lag.is_empty() && lag.iter().all(|v| v.is_some()));
    eprintln!(
        "threaded: mean policy lag {:.2} learner steps",
        out.mean_policy_lag
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn actor_threads_give_one_run_per_seed_whatever_the_timing() {
    let _serial = serial();
    let cfg = ImpalaConfig {
        actors: 2,
        envs_per_actor: 4,
        policy_lag: 1,
        ..small("MiniGrid-Empty-5x5-v0", 4_000)
    };
    let a = train(&cfg, quiet()).unwrap();
    // Load the machine differently the second time: a busy thread beside the run.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let busy = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut x = 0u64;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            x
        })
    };
    let b = train(&cfg, quiet()).unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = busy.join();
    assert_eq!(a.curve, b.curve);
    assert_eq!(a.last, b.last);
    assert_eq!(a.episodes, b.episodes);
    // Batch k plays the parameters after step k - 1 (the first two the initial ones).
    let steps = a.steps as f64;
    assert!(
        (a.mean_policy_lag - (steps - 1.0) / steps).abs() < 1e-9,
        "mean lag {} over {steps} steps",
        a.mean_policy_lag
    );
    let lag2 = train(
        &ImpalaConfig {
            policy_lag: 2,
            ..cfg.clone()
        },
        quiet(),
    )
    .unwrap();
    assert!(lag2.mean_policy_lag > a.mean_policy_lag);
}

#[test]
fn a_batch_must_be_one_unroll_of_every_actor() {
    let cfg = ImpalaConfig {
        actors: 2,
        envs_per_actor: 3,
        ..small("MiniGrid-Empty-5x5-v0", 4_000)
    };
    let e = cfg.validate().unwrap_err().to_string();
    assert!(
        e.contains("envs_per_actor") && e.contains("batch_size = 8"),
        "{e}"
    );
    // Left out, the actors split the batch.
    let derived = ImpalaConfig {
        actors: 2,
        envs_per_actor: 0,
        ..small("MiniGrid-Empty-5x5-v0", 4_000)
    };
    assert!(derived.validate().is_ok());
    assert_eq!(derived.actor_envs(), 4);
    let odd = ImpalaConfig {
        actors: 3,
        envs_per_actor: 0,
        ..small("MiniGrid-Empty-5x5-v0", 4_000)
    };
    assert!(odd
        .validate()
        .unwrap_err()
        .to_string()
        .contains("multiple of the 3 actor(s)"));
    let lag0 = ImpalaConfig {
        actors: 2,
        envs_per_actor: 4,
        policy_lag: 0,
        ..small("MiniGrid-Empty-5x5-v0", 4_000)
    };
    assert!(lag0
        .validate()
        .unwrap_err()
        .to_string()
        .contains("policy_lag"));
}

#[test]
fn a_stopped_run_resumes_from_its_checkpoint() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("agir-impala-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = RunOptions {
        run_dir: Some(&dir),
        resume: true,
        progress: ProgressMode::Hidden,
        stop_at: None,
    };
    let cfg = ImpalaConfig {
        intrinsic: IntrinsicConfig::Dowham(DowhamConfig::default()),
        ..small("MiniGrid-Empty-5x5-v0", 1_600)
    };
    let first = train(&cfg, opts).unwrap();
    assert_eq!(first.frames, 1_600);
    let counts = std::fs::read_to_string(dir.join("checkpoint/dowham.json")).unwrap();
    let more = ImpalaConfig {
        total_frames: 3_200,
        ..cfg
    };
    let second = train(&more, opts).unwrap();
    // The learner continued: 10 more steps of 160 frames, counters carried over.
    assert_eq!(second.frames, 3_200);
    assert_eq!(second.steps, 20);
    let after = std::fs::read_to_string(dir.join("checkpoint/dowham.json")).unwrap();
    let used = |s: &str| -> u64 {
        let v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["used"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .sum()
    };
    assert_eq!(used(&counts), 1_600);
    assert_eq!(used(&after), 3_200);
    let visits: Vec<((u32, u32), u64)> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("visits.json")).unwrap()).unwrap();
    let total: u64 = visits.iter().map(|&(_, n)| n).sum();
    assert!(total >= 3_200, "visits carried over the resume: {total}");
    let explored = agir_learn::impala::Exploration::read(&dir).unwrap();
    assert_eq!(explored.frames, 3_200);
    assert_eq!(
        explored.episodes,
        (first.episodes.len() + second.episodes.len()) as u64,
        "episode counts carried over the resume"
    );
    assert!(explored.action_uses.iter().sum::<u64>() >= 3_200);
    let table = read_metrics(dir.join("metrics.csv")).unwrap();
    let frames: Vec<f64> = table
        .column("frames")
        .unwrap()
        .into_iter()
        .flatten()
        .collect();
    assert!(frames.windows(2).all(|w| w[0] < w[1]), "{frames:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resumed_run_follows_the_uninterrupted_one_in_turn_and_on_actor_threads() {
    let _serial = serial();
    let root = std::env::temp_dir().join(format!("agir-impala-exact-{}", std::process::id()));
    for (actors, envs_per_actor, lag) in [(0, 8, 1), (1, 8, 1), (2, 4, 2)] {
        let _ = std::fs::remove_dir_all(&root);
        let (a, b) = (root.join("a"), root.join("b"));
        let opts = |dir, resume| RunOptions {
            run_dir: Some(dir),
            resume,
            progress: ProgressMode::Hidden,
            stop_at: None,
        };
        // DoorKey-5x5: episodes outlast a checkpoint interval, so the resumed actors replay
        // episodes under way; DoWhaM's counts and the LSTM states carry over.
        let cfg = ImpalaConfig {
            actors,
            envs_per_actor,
            policy_lag: lag,
            intrinsic: IntrinsicConfig::Dowham(DowhamConfig::default()),
            checkpoint_every: 800,
            log_every: 160,
            lr_decay_frames: 100_000,
            ..small("MiniGrid-DoorKey-5x5-v0", 2_400)
        };
        train(&cfg, opts(&a, false)).unwrap();
        let part = ImpalaConfig {
            total_frames: 800,
            ..cfg.clone()
        };
        train(&part, opts(&b, false)).unwrap();
        let resumed = train(&cfg, opts(&b, true)).unwrap();
        assert_eq!(resumed.frames, 2_400);
        // Every logged row equal, wall-clock speed aside.
        let rows = |d: &std::path::Path| -> Vec<String> {
            let text = std::fs::read_to_string(d.join("metrics.csv")).unwrap();
            let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            let sps = header.iter().position(|h| *h == "charts/SPS").unwrap();
            text.lines()
                .map(|l| {
                    let mut f: Vec<&str> = l.split(',').collect();
                    f.remove(sps);
                    f.join(",")
                })
                .collect()
        };
        assert_eq!(rows(&b), rows(&a), "actors {actors}, lag {lag}");
        let explored = |d| agir_learn::impala::Exploration::read(d).unwrap();
        let (ea, eb) = (explored(&a), explored(&b));
        assert_eq!(
            (ea.episodes, ea.visits.clone(), ea.action_uses.clone()),
            (eb.episodes, eb.visits.clone(), eb.action_uses.clone()),
            "actors {actors}"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn every_intrinsic_reward_plugs_in() {
    let _serial = serial();
    for intrinsic in [
        IntrinsicConfig::Dowham(DowhamConfig::default()),
        IntrinsicConfig::Count(CountConfig::default()),
        IntrinsicConfig::Rnd(RndConfig::default()),
        IntrinsicConfig::Ride(RideConfig::default()),
    ] {
        let name = intrinsic.name();
        let cfg = ImpalaConfig {
            rewardless: true,
            intrinsic,
            ..small("MiniGrid-DoorKey-5x5-v0", 480)
        };
        let out = train(&cfg, quiet()).unwrap();
        assert!(out.last.intrinsic > 0.0, "{name}: {:?}", out.last);
        assert_eq!(out.last.extrinsic, 0.0, "{name}: rewardless");
        let learns = matches!(name, "rnd" | "ride");
        assert_eq!(out.last.intrinsic_forward.is_some(), learns, "{name}");
    }
}

#[test]
fn amigo_students_are_paid_for_teacher_goals_and_the_teacher_is_checkpointed() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("agir-impala-amigo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = ImpalaConfig {
        rewardless: true,
        intrinsic: IntrinsicConfig::Amigo(AmigoConfig {
            teacher_batch: 4,
            ..AmigoConfig::default()
        }),
        log_every: 160,
        ..small("MiniGrid-Empty-5x5-v0", 3_200)
    };
    let opts = RunOptions {
        run_dir: Some(&dir),
        resume: true,
        progress: ProgressMode::Hidden,
        stop_at: None,
    };
    let out = train(&cfg, opts).unwrap();
    assert_eq!(out.frames, 3_200);
    // In a 3x3 room the student walks onto some of the teacher's goals: the bonus was paid.
    let table = read_metrics(dir.join("metrics.csv")).unwrap();
    let paid: f64 = table
        .column("charts/intrinsic_reward")
        .unwrap()
        .into_iter()
        .flatten()
        .sum();
    assert!(paid > 0.0, "no goal reached in {} frames", out.frames);
    // The teacher learnt (its batches of 4 outcomes) and was saved with the learner.
    let teacher: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("checkpoint/amigo_teacher.json")).unwrap(),
    )
    .unwrap();
    let schedule = &teacher["schedule"];
    assert!(
        schedule["t_star"].as_u64().unwrap() > 7 || schedule["streak"].as_u64().unwrap() > 0,
        "the threshold schedule saw teacher batches: {teacher}"
    );
    // And a resumed run loads it back.
    let more = ImpalaConfig {
        total_frames: 4_800,
        ..cfg
    };
    assert_eq!(train(&more, opts).unwrap().frames, 4_800);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rewardless_runs_count_the_episodes_that_solved_the_task() {
    let _serial = serial();
    let cfg = ImpalaConfig {
        rewardless: true,
        intrinsic: IntrinsicConfig::Count(CountConfig::default()),
        ..small("MiniGrid-Empty-5x5-v0", 4_000)
    };
    let out = train(&cfg, quiet()).unwrap();
    assert!(out
        .episodes
        .iter()
        .all(|e| e.episode_return == 0.0 && !e.success));
    let solved = out.episodes.iter().filter(|e| e.task_solved).count();
    assert!(solved > 0, "{} episodes, none solved", out.episodes.len());
    // Every step's agent cell is counted, and only floor cells of the 5x5 room (1..=3) appear.
    let total: u64 = out.visits.iter().map(|&(_, n)| n).sum();
    assert!(
        total >= out.frames,
        "{total} visits for {} frames",
        out.frames
    );
    assert!(out
        .visits
        .iter()
        .all(|&((x, y), _)| (1..=3).contains(&x) && (1..=3).contains(&y)));
    assert!(
        out.visits.iter().any(|&(c, _)| c == (3, 3)),
        "the goal cell"
    );
    // The exploration record: every episode and every action use is counted.
    let e = &out.exploration;
    assert_eq!(e.episodes, out.episodes.len() as u64);
    assert_eq!(e.task_solved_episodes, solved as u64);
    assert_eq!(e.success_episodes, 0);
    assert_eq!(e.action_uses.len(), 7);
    assert!(e.action_uses.iter().sum::<u64>() >= out.frames);
    assert!(e
        .action_uses
        .iter()
        .zip(&e.action_effective_uses)
        .all(|(u, i)| i <= u));
    // Turning always changes the state; `done` never does.
    assert_eq!(e.action_effective_uses[0], e.action_uses[0]);
    assert_eq!(e.action_effective_uses[6], 0);
    assert_eq!(e.grid, Some((5, 5)));
}

#[test]
fn the_shipped_presets_parse_and_carry_the_reference_coefficients() {
    let _serial = serial();
    let want = [
        ("none", 0.0, 5e-4),
        ("dowham", 0.05, 5e-4),
        ("count", 0.005, 1e-3),
        ("rnd", 0.1, 1e-4),
        // RIDE's README commands for MultiRoom-N7-S4 and KeyCorridorS3R3.
        ("ride", 0.1, 5e-4),
        ("amigo", 1.0, 5e-4),
    ];
    for (method, beta, entropy) in want {
        let name = format!("impala-{method}");
        let preset = agir_lab::presets::shipped(&name).unwrap();
        let cfg = agir_lab::RunConfig::from_toml(preset.text)
            .and_then(agir_lab::RunConfig::into_impala)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(cfg.intrinsic.name(), method);
        assert!((cfg.intrinsic.coef() - beta).abs() < 1e-9, "{method}");
        assert!((cfg.entropy_cost - entropy).abs() < 1e-9, "{method}");
        assert_eq!(cfg.decay_frames(), 100_000_000);
        assert_eq!(
            cfg.loss_reduction,
            agir_learn::impala::LossReduction::SumTimeMeanBatch
        );
    }
}
