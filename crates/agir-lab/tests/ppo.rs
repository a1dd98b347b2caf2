//! PPO end to end: it learns a small grid world, respects action masks, and is reproducible.

use agir_core::{ActionSpace, Env, ObservationSpace, SpaceError, Step};
use agir_grid::envs::{make, GridEnv};
use agir_lab::envs::train_ppo as train;
use agir_learn::impala::NetworkConfig;
use agir_learn::intrinsic::FullState;
use agir_learn::ppo::{train_on, PpoConfig};
use agir_learn::progress::ProgressMode;

/// Runs in this file take turns: the backend's thread pool is shared by the tests of one binary,
/// and overlapping runs split their float reductions differently, which changes learning curves.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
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
    let out = train(&small(30_000), None, ProgressMode::Hidden).unwrap();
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
    let out = train_on(&small(20_000), None, ProgressMode::Hidden, |_| {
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
    let a = train(&small(1_024), None, ProgressMode::Hidden).unwrap();
    let b = train(&small(1_024), None, ProgressMode::Hidden).unwrap();
    assert_eq!(a.last, b.last);
    assert_eq!(a.actions_taken, b.actions_taken);
}
