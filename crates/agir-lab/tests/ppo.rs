//! PPO end to end: it learns a small grid world, respects action masks, and is reproducible.

use agir_core::{ActionSpace, Env, ObservationSpace, SpaceError, Step};
use agir_grid::envs::{make, GridEnv};
use agir_lab::envs::train_ppo as train;
use agir_learn::impala::NetworkConfig;
use agir_learn::intrinsic::FullState;
use agir_learn::ppo::{train_on, PpoConfig, RunOptions};
use agir_learn::progress::ProgressMode;

/// Runs in this file take turns: the backend's thread pool is shared by the tests of one binary,
/// and overlapping runs split their float reductions differently, which changes learning curves.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn hidden() -> RunOptions<'static> {
    RunOptions {
        progress: ProgressMode::Hidden,
        ..RunOptions::default()
    }
}

fn small(frames: u64) -> PpoConfig {
    PpoConfig {
        env: "MiniGrid-Empty-5x5-v0".into(),
        total_frames: frames,
        num_envs: 8,
        num_steps: 64,
        num_minibatches: 2,
        update_epochs: 4,
        lr: 1e-3,
        network: NetworkConfig {
            width: 64,
            lstm: true,
            ..NetworkConfig::default()
        },
        log_every: 1000,
        ..PpoConfig::default()
    }
}

/// Empty-5x5 where only turning and moving forward are available, said by an action mask.
struct Masked(GridEnv);

impl Env for Masked {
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
        self.0.step(a, obs)
    }
    fn action_mask(&self, mask: &mut [bool]) -> bool {
        for (i, m) in mask.iter_mut().enumerate() {
            *m = i < 3;
        }
        true
    }
}

impl FullState for Masked {
    fn state_key(&self) -> u64 {
        self.0.state_key()
    }
}

#[test]
fn learns_empty_5x5() {
    let _serial = serial();
    let t = std::time::Instant::now();
    let out = train(&small(30_000), hidden()).unwrap();
    let r = out.recent_return(100);
    eprintln!(
        "PPO Empty-5x5: {} frames in {:.1}s ({:.0} SPS): return {r:.3}",
        out.frames,
        t.elapsed().as_secs_f64(),
        out.sps
    );
    // The uniform random policy averages about 0.22 here (see tests/impala.rs).
    assert!(r > 0.7, "return {r}, last {:?}", out.last);
}

#[test]
fn masked_actions_are_never_taken_and_the_task_is_still_learnt() {
    let _serial = serial();
    let out = train_on(&small(20_000), hidden(), |_| {
        make("MiniGrid-Empty-5x5-v0")
            .map(Masked)
            .map_err(|e| e.to_string())
    })
    .unwrap();
    assert!(out.actions_taken.iter().all(|&a| a < 3));
    assert!(out.recent_return(100) > 0.6, "{}", out.recent_return(100));
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let _serial = serial();
    let a = train(&small(1_024), hidden()).unwrap();
    let b = train(&small(1_024), hidden()).unwrap();
    assert_eq!(a.last, b.last);
    assert_eq!(a.actions_taken, b.actions_taken);
}

#[test]
fn a_resumed_run_follows_the_uninterrupted_trajectory() {
    let _serial = serial();
    let root = std::env::temp_dir().join(format!("agir-ppo-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (a, b) = (root.join("a"), root.join("b"));
    // DoorKey-5x5: episodes longer than a rollout, so the checkpoint falls inside episodes
    // that the resumed run must replay; the LSTM state and the counts carry over.
    let cfg = PpoConfig {
        env: "MiniGrid-DoorKey-5x5-v0".into(),
        checkpoint_every: 2048,
        log_every: 512,
        intrinsic: agir_learn::intrinsic::IntrinsicConfig::Dowham(Default::default()),
        ..small(6_144)
    };
    let opts = |dir| RunOptions {
        run_dir: Some(dir),
        ..hidden()
    };
    let full = train(&cfg, opts(&a)).unwrap();
    let part = train(
        &cfg,
        RunOptions {
            stop_at: Some(2048),
            ..opts(&b)
        },
    )
    .unwrap();
    assert_eq!(part.frames, 2048);
    let resumed = train(
        &cfg,
        RunOptions {
            resume: true,
            ..opts(&b)
        },
    )
    .unwrap();
    assert_eq!(resumed.frames, full.frames);
    assert_eq!(resumed.last, full.last, "the same last update");
    assert_eq!(resumed.episodes, full.episodes, "the same episodes");
    // The metrics file has each row once, with the same values (SPS aside).
    let rows = |d: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(d.join("metrics.csv"))
            .unwrap()
            .lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(4);
                f.join(",")
            })
            .collect()
    };
    assert_eq!(rows(&b), rows(&a));
    let _ = std::fs::remove_dir_all(&root);
}
