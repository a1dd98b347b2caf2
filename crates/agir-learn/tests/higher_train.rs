//! HIGhER's training loop on FetchAttr: what each method stores, the generator's schedule,
//! resume equal to an uninterrupted run, and bad configs.

use agir_core::{Env, EnvExt, HindsightGoals};
use agir_grid::envs::fetch_attr::Split;
use agir_grid::envs::fetch_attr::VOCABULARY;
use agir_grid::envs::{FetchAttr, FetchAttrConfig};
use agir_learn::higher::generator_schedule::PositivePair;
use agir_learn::higher::{
    train, train_probed, HigherConfig, LanguageProbe, RunOptions, TrainOutcome,
};

fn room(split: Split) -> FetchAttr {
    FetchAttr::new(FetchAttrConfig {
        split,
        ..FetchAttrConfig::default()
    })
    .unwrap()
}

/// A small config: a few hundred steps, a small batch, the generator early.
fn small(method: &str, frames: u64) -> HigherConfig {
    let mut c = HigherConfig::from_toml(&format!(
        "method = \"{method}\"\ntotal_frames = {frames}\nbatch_size = 16\nlog_every = {frames}\n\
         eval_episodes = 5\neps_decay_frames = 100\neps_end = 0.5\ncheckpoint_every = 0\n\
         [generator]\nswitch_on = 3\nretrain_at = [3, 6]\nretrain_every = 0\n\
         steps_per_round = 5\nbatch = 8\n"
    ))
    .unwrap();
    c.seed = 3;
    c
}

/// A fresh scratch directory.
fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("agir-higher-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cfg: &HigherConfig, opts: RunOptions<'_>) -> TrainOutcome {
    let (mut env, mut a, mut b) = (room(Split::Train), room(Split::Train), room(Split::Test));
    train(cfg, &mut env, &mut a, &mut b, opts).unwrap()
}

/// A probe of held-out goals: rooms of the test split, the view facing each room's target
/// and its instruction (as agir-lab's scripted collector builds them).
fn probe() -> LanguageProbe {
    let mut env = room(Split::Test);
    let image = env.observation_space().part("image").unwrap().clone();
    let mission = env.observation_space().part("mission").unwrap().clone();
    let mut pairs = Vec::new();
    let mut seed = 0;
    while pairs.len() < 12 {
        let mut obs = env.reset_owned(seed);
        seed += 1;
        let target = env.target();
        let Some((cell, _)) = env.objects().find(|(_, o)| *o == target) else {
            continue;
        };
        let Some(plan) = env.plan_to_face(cell) else {
            continue;
        };
        if plan.iter().any(|a| env.step(a, &mut obs).unwrap().done()) {
            continue;
        }
        let view = image.of(&obs).to_vec();
        let goal = env.instructed_goal();
        let sentence = mission.of(&obs).to_vec();
        pairs.push(PositivePair {
            view,
            sentence,
            words: env.attribute_tokens(goal),
        });
    }
    LanguageProbe {
        pairs,
        vocabulary: VOCABULARY.iter().map(|w| (*w).to_string()).collect(),
        attributes: VOCABULARY[7..25].iter().map(|w| (*w).to_string()).collect(),
    }
}

#[test]
fn her_stores_a_relabelled_copy_of_every_wrong_pickup_and_dqn_none() {
    let her = run(&small("her", 600), RunOptions::default());
    let c = her.curve.last().unwrap().composition;
    // [positive, negative, relabelled, time-out]: each wrong-pickup episode is stored twice,
    // as it happened and relabelled, with the same length.
    assert!(c[1] > 0.0, "some wrong pickups in 600 random steps: {c:?}");
    assert!((c[1] - c[2]).abs() < 1e-12, "{c:?}");
    assert!(c[3] > 0.0, "time-outs are stored, not relabelled: {c:?}");
    assert!((c.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    for method in ["dqn", "reward"] {
        let o = run(&small(method, 600), RunOptions::default());
        let c = o.curve.last().unwrap().composition;
        assert_eq!(c[2], 0.0, "{method} never relabels: {c:?}");
        assert!(c[1] > 0.0);
    }
}

#[test]
fn the_generator_trains_at_its_schedule_and_relabels_once_switched_on() {
    let mut cfg = small("higher", 1500);
    cfg.eps_end = 1.0;
    cfg.generator.switch_on = 2;
    cfg.generator.retrain_at = vec![1, 2];
    let o = run(&cfg, RunOptions::default());
    let last = o.curve.last().unwrap();
    assert!(o.pairs >= 2, "successful episodes give pairs: {}", o.pairs);
    assert!(
        last.generator_accuracy.is_some(),
        "trained at 1 and 2 pairs"
    );
    assert!(last.generator_active);
    let on = o.switched_on_at.expect("switched on after 2 positives");
    assert!(on <= 1500);
    assert!(
        last.composition[2] > 0.0,
        "its sentences relabel: {:?}",
        last.composition
    );
    // A probe of held-out goals scores the generator after every round, and only reads it:
    // the run is the same with it.
    let (mut env, mut a, mut b) = (room(Split::Train), room(Split::Train), room(Split::Test));
    let probed = train_probed(
        &cfg,
        &mut env,
        &mut a,
        &mut b,
        Some(probe()),
        RunOptions::default(),
    )
    .unwrap();
    let h = probed
        .curve
        .last()
        .unwrap()
        .heldout
        .expect("scored once trained");
    assert!((0.0..=1.0).contains(&h.accuracy), "{h:?}");
    assert!((0.0..=4.0).contains(&h.correct_attributes), "{h:?}");
    assert!(
        h.irrelevant_words >= 0.0 && h.repeated_attributes >= 0.0,
        "{h:?}"
    );
    let strip = |o: &TrainOutcome| {
        let mut o = o.clone();
        o.sps = 0.0;
        for p in &mut o.curve {
            p.heldout = None;
        }
        o
    };
    assert_eq!(strip(&probed), strip(&o));
    assert!(
        o.curve.iter().all(|p| p.heldout.is_none()),
        "no probe, no scores"
    );
    // Before the switch-on nothing is relabelled: a run that never gets there has none.
    let mut late = small("higher", 400);
    late.generator.switch_on = 1_000_000;
    let o = run(&late, RunOptions::default());
    assert_eq!(o.curve.last().unwrap().composition[2], 0.0);
    assert!(o.switched_on_at.is_none());
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    for method in ["her", "higher"] {
        let mut cfg = small(method, 900);
        cfg.checkpoint_every = 300;
        cfg.log_every = 100;
        let whole_dir = scratch(&format!("{method}-whole"));
        let whole = run(
            &cfg,
            RunOptions {
                run_dir: Some(whole_dir.as_path()),
                ..RunOptions::default()
            },
        );
        let dir = scratch(&format!("{method}-resumed"));
        let first = run(
            &cfg,
            RunOptions {
                run_dir: Some(dir.as_path()),
                stop_at: Some(300),
                ..RunOptions::default()
            },
        );
        assert!(first.frames >= 300 && first.frames < 900);
        let resumed = run(
            &cfg,
            RunOptions {
                run_dir: Some(dir.as_path()),
                resume: true,
                ..RunOptions::default()
            },
        );
        assert_eq!(resumed.curve, whole.curve, "{method}");
        assert_eq!(resumed.eval_train, whole.eval_train, "{method}");
        assert_eq!(resumed.grad_steps, whole.grad_steps, "{method}");
        let metrics = |d: &std::path::Path| {
            let text = std::fs::read_to_string(d.join("metrics.csv")).unwrap();
            // SPS differs between the runs; every other column must agree.
            text.lines()
                .map(|l| {
                    let mut f: Vec<&str> = l.split(',').collect();
                    f.remove(5);
                    f.join(",")
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(
            metrics(dir.as_path()),
            metrics(whole_dir.as_path()),
            "{method}"
        );
    }
}

#[test]
fn bad_configs_are_refused_with_what_to_do() {
    let e = HigherConfig::from_toml("method = \"noisy:x\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("probability in [0, 1]"), "{e}");
    let mut cfg = small("her", 10);
    cfg.method = "oracle".into();
    let (mut env, mut a, mut b) = (room(Split::Train), room(Split::Train), room(Split::Test));
    let e = train(&cfg, &mut env, &mut a, &mut b, RunOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown method `oracle`"), "{e}");
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let mut cfg = small("her", 900);
    cfg.log_every = 100;
    let a = run(&cfg, RunOptions::default());
    let b = run(&cfg, RunOptions::default());
    // Everything but the measured speed.
    assert_eq!(
        TrainOutcome { sps: 0.0, ..a },
        TrainOutcome { sps: 0.0, ..b }
    );
}

#[test]
fn dqn_learns_to_fetch_the_only_object_of_a_small_room() {
    // One object on a 4 x 4 floor: every pickup of it succeeds, so the task is to reach it
    // and pick it. A random policy succeeds in about 15 % of the episodes; the training
    // success rate of this run rises from 0.33 to about 0.8 over its 12,000 steps.
    let small_room = || {
        FetchAttr::new(FetchAttrConfig {
            size: 6,
            objects: 1,
            max_steps: 20,
            ..FetchAttrConfig::default()
        })
        .unwrap()
    };
    let mut cfg = HigherConfig::from_toml(
        "method = \"dqn\"\ntotal_frames = 12000\nbatch_size = 32\nlr = 1e-3\n\
         eps_decay_frames = 8000\nlog_every = 1000\neval_episodes = 100\ncheckpoint_every = 0\n\
         target_update_frames = 250\neval_epsilon = 0.05\n",
    )
    .unwrap();
    cfg.seed = 1;
    let (mut env, mut a, mut b) = (small_room(), small_room(), small_room());
    let o = train(&cfg, &mut env, &mut a, &mut b, RunOptions::default()).unwrap();
    let mut random = cfg.clone();
    random.total_frames = 1;
    random.eval_epsilon = 1.0;
    let r = train(&random, &mut env, &mut a, &mut b, RunOptions::default()).unwrap();
    assert!(
        o.eval_train > r.eval_train + 0.3,
        "greedy {} against random {}",
        o.eval_train,
        r.eval_train
    );
}

/// A diagnostic, not part of the suite (`cargo test --workspace
/// her_grounds_the_instruction_in_a_two_object_room -- --ignored --nocapture`): two objects on
/// a 4 x 4 floor, so an agent blind to the instruction picks the right one half of the time
/// and one that reads it does better. Prints each method's greedy success rate.
#[test]
#[ignore]
fn her_grounds_the_instruction_in_a_two_object_room() {
    let two = || {
        FetchAttr::new(FetchAttrConfig {
            size: 6,
            objects: 2,
            max_steps: 20,
            ..FetchAttrConfig::default()
        })
        .unwrap()
    };
    let frames: u64 = std::env::var("AGIR_DIAG_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40000);
    // AGIR_DIAG_GAMMA: the discount (the thesis' 0.99 by default).
    let gamma: f64 = std::env::var("AGIR_DIAG_GAMMA")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.99);
    let methods = std::env::var("AGIR_DIAG_METHODS").unwrap_or_else(|_| "her,dqn".into());
    for method in methods.split(',') {
        let mut cfg = HigherConfig::from_toml(&format!(
            "method = \"{method}\"\ntotal_frames = {frames}\nbatch_size = 32\nlr = 1e-3\n\
             eps_decay_frames = {}\nlog_every = 2000\neval_episodes = 200\ncheckpoint_every = 0\n\
             target_update_frames = 250\neval_epsilon = 0.05\ngamma = {gamma}\n",
            frames / 2
        ))
        .unwrap();
        cfg.seed = 1;
        // AGIR_DIAG_UNIFORM=1: uniform replay (the prototype P's) instead of PER.
        if std::env::var("AGIR_DIAG_UNIFORM").as_deref() == Ok("1") {
            cfg.prioritized = None;
        }
        let (mut env, mut a, mut b) = (two(), two(), two());
        // AGIR_DIAG_OUT: a directory to keep each method's run in (its network for
        // `grounding_diagnostic_q_of_pickup_says_whether_the_faced_object_is_named`).
        let out = std::env::var("AGIR_DIAG_OUT")
            .ok()
            .map(|d| std::path::PathBuf::from(d).join(method));
        if let Some(d) = &out {
            std::fs::create_dir_all(d).unwrap();
        }
        let opts = RunOptions {
            run_dir: out.as_deref(),
            ..RunOptions::default()
        };
        let o = train(&cfg, &mut env, &mut a, &mut b, opts).unwrap();
        let curve: Vec<String> = o
            .curve
            .iter()
            .map(|p| format!("{:.2}", p.success_rate.unwrap_or(f64::NAN)))
            .collect();
        println!(
            "{method}: greedy {:.3} (train objects) {:.3} (held out); training curve {}",
            o.eval_train,
            o.eval_test,
            curve.join(" ")
        );
    }
}
