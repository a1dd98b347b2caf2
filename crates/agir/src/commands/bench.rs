//! `agir bench envs` and `agir bench resets`.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use agir_core::{Env, VecEnv};
use anyhow::{ensure, Result};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::make_env;

/// The workloads of the speed goal.
const DEFAULT_ENVS: [&str; 4] = [
    "MiniGrid-MultiRoom-N7-S4-v0",
    "MiniGrid-KeyCorridorS4R3-v0",
    "MiniGrid-ObstructedMaze-2Dlh-v0",
    "MiniGrid-DoorKey-8x8-v0",
];

/// Steps and resets counted over a measured duration.
struct Rate {
    steps: u64,
    resets: u64,
    elapsed: Duration,
}

impl Rate {
    fn per_sec(&self, n: u64) -> f64 {
        n as f64 / self.elapsed.as_secs_f64()
    }
}

/// One environment, random actions, observation every step, reset on every episode end.
fn single(id: &str, seconds: f64) -> Result<Rate> {
    let mut env = make_env(id)?;
    let mut obs = vec![0u8; env.observation_space().len()];
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let mut seed = 0u64;
    env.reset(seed, &mut obs);
    let mut run = |budget: Duration| -> Result<Rate> {
        let (mut steps, mut resets) = (0u64, 0u64);
        let start = Instant::now();
        while start.elapsed() < budget {
            for _ in 0..1024 {
                let a: u32 = rng.random_range(0..7);
                let st = env.step(&a, &mut obs)?;
                if st.done() {
                    seed += 1;
                    env.reset(seed, &mut obs);
                    resets += 1;
                }
                black_box(&obs);
            }
            steps += 1024;
        }
        Ok(Rate {
            steps,
            resets,
            elapsed: start.elapsed(),
        })
    };
    run(Duration::from_secs_f64(0.2))?;
    run(Duration::from_secs_f64(seconds))
}

/// A vector of 16 copies stepped on the calling thread, with auto-reset.
fn vec16(id: &str, seconds: f64) -> Result<Rate> {
    let envs = (0..16).map(|_| make_env(id)).collect::<Result<Vec<_>>>()?;
    let mut venv = VecEnv::new(envs)?;
    venv.reset(0);
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let mut actions = [0u32; 16];
    let mut run = |budget: Duration| -> Result<Rate> {
        let (mut steps, mut resets) = (0u64, 0u64);
        let start = Instant::now();
        while start.elapsed() < budget {
            for _ in 0..64 {
                for a in actions.iter_mut() {
                    *a = rng.random_range(0..7);
                }
                venv.step(&actions)?;
                let done = venv
                    .terminated()
                    .iter()
                    .zip(venv.truncated())
                    .filter(|(t, u)| **t || **u)
                    .count();
                resets += done as u64;
                black_box(venv.observations());
            }
            steps += 64 * 16;
        }
        Ok(Rate {
            steps,
            resets,
            elapsed: start.elapsed(),
        })
    };
    run(Duration::from_secs_f64(0.2))?;
    run(Duration::from_secs_f64(seconds))
}

fn resolve(envs: &[String]) -> Result<Vec<String>> {
    let ids: Vec<String> = if envs.is_empty() {
        DEFAULT_ENVS.iter().map(|s| s.to_string()).collect()
    } else {
        envs.to_vec()
    };
    for id in &ids {
        agir_grid::envs::lookup(id)?;
    }
    Ok(ids)
}

/// The longest measurement `agir bench envs` takes per environment and mode.
const MAX_SECONDS: f64 = 86_400.0;

/// `agir bench envs`.
pub fn envs(envs: &[String], seconds: f64, json: bool) -> Result<ExitCode> {
    ensure!(
        seconds > 0.0 && seconds <= MAX_SECONDS,
        "--seconds must be a number of seconds above 0 and at most {MAX_SECONDS} (a day), got \
         {seconds}"
    );
    let ids = resolve(envs)?;
    if !json {
        println!(
            "{:34} {:>7} {:>14} {:>12}",
            "env", "mode", "steps/s", "resets/s"
        );
    }
    for id in &ids {
        let full = agir_grid::envs::lookup(id)?.id;
        for (mode, rate) in [
            ("single", single(id, seconds)?),
            ("vec16", vec16(id, seconds)?),
        ] {
            let (sps, rps) = (rate.per_sec(rate.steps), rate.per_sec(rate.resets));
            if json {
                println!(
                    "{}",
                    serde_json::json!({"env": full, "mode": mode, "steps_per_sec": sps, "resets_per_sec": rps})
                );
            } else {
                println!("{full:34} {mode:>7} {sps:>14.0} {rps:>12.0}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `agir bench resets`: mean time of one reset (generation and first observation).
pub fn resets(envs: &[String], count: u32, json: bool) -> Result<ExitCode> {
    ensure!(count > 0, "--count must be at least 1");
    let ids: Vec<&str> = if envs.is_empty() {
        agir_grid::envs::ENVS.iter().map(|e| e.id).collect()
    } else {
        envs.iter().map(String::as_str).collect()
    };
    for id in ids {
        let mut env = make_env(id)?;
        let full = agir_grid::envs::lookup(id)?.id;
        let mut obs = vec![0u8; env.observation_space().len()];
        env.reset(u64::MAX, &mut obs);
        let start = Instant::now();
        for s in 0..u64::from(count) {
            env.reset(s, &mut obs);
            black_box(&obs);
        }
        let ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(count);
        if json {
            println!(
                "{}",
                serde_json::json!({"env": full, "mean_reset_ms": ms, "resets": count})
            );
        } else {
            println!("{full:34} {ms:>10.4} ms");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `agir bench dqn`: training throughput of the DQN-F preset on DoorKey-8x8 with 3 stacked
/// frames (the workload of `scripts/bench_dqn_torch.py`): frames and gradient steps per second
/// once learning has started, and the learner step alone.
pub fn dqn(frames: u64, threads: usize, json: bool) -> Result<ExitCode> {
    use agir_core::wrappers::FrameStack;
    use agir_learn::dqn::{train_agent_on, DqnConfig, RunOptions};
    use agir_learn::progress::ProgressMode;
    ensure!(
        frames > 1000,
        "--frames must exceed the 1000 frames before learning starts"
    );
    ensure!(threads >= 1, "--threads must be at least 1");
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| anyhow::anyhow!("cannot set up {threads} threads: {e}"))?;
    let preset = super::train::preset_text("dqn-f-grid");
    let sets = [
        format!("total_frames={frames}"),
        "eval_episodes=0".to_string(),
    ];
    let cfg: DqnConfig = super::train::resolve(preset, &sets)?;
    let id = "MiniGrid-DoorKey-8x8-v0";
    let mut env = FrameStack::new(make_env(id)?, 3)?;
    let mut probe = FrameStack::new(make_env(id)?, 3)?;
    let (out, mut agent) = train_agent_on(
        &cfg,
        &mut env,
        &mut probe,
        RunOptions {
            progress: ProgressMode::Hidden,
            ..RunOptions::default()
        },
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    let steps = 200;
    let start = Instant::now();
    for _ in 0..steps {
        agent.learn();
    }
    let learner_ms = start.elapsed().as_secs_f64() * 1e3 / f64::from(steps);
    let line = serde_json::json!({
        "impl": "agir", "env": id, "frames_per_sec": out.learning_sps,
        "grad_steps_per_sec": out.grad_steps_per_sec, "learner_step_ms": learner_ms, "threads": threads,
    });
    if json {
        println!("{line}");
    } else {
        println!("DQN-F preset on {id} (3 stacked frames), {threads} thread(s), {frames} frames");
        println!("frames/s (learning)  {:.0}", out.learning_sps);
        println!("grad steps/s         {:.1}", out.grad_steps_per_sec);
        println!("learner step         {learner_ms:.3} ms");
    }
    Ok(ExitCode::SUCCESS)
}

/// `agir bench impala`: IMPALA training throughput on MultiRoom-N7-S4 without intrinsic reward
/// (the workload of `scripts/bench_impala_torch.py`): frames per second end to end, the learner
/// step alone, and where the time went. `actors = 0` runs actor and learner in turn on one
/// thread as the PyTorch script does; the default (1) overlaps them on two threads.
pub fn impala(
    frames: u64,
    threads: usize,
    width: usize,
    actors: usize,
    json: bool,
) -> Result<ExitCode> {
    use agir_lab::envs::train_impala as train;
    use agir_learn::impala::{ImpalaConfig, RunOptions};
    use agir_learn::progress::ProgressMode;
    ensure!(threads >= 1, "--threads must be at least 1");
    ensure!(width >= 1, "--width must be at least 1");
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| anyhow::anyhow!("cannot set up {threads} threads: {e}"))?;
    let batch_size = ImpalaConfig::default().batch_size;
    ensure!(
        batch_size % actors.max(1) == 0,
        "--actors must divide the batch of {batch_size} unrolls (each actor steps its share)"
    );
    let cfg = ImpalaConfig {
        total_frames: frames,
        actors,
        envs_per_actor: batch_size / actors.max(1),
        network: agir_learn::impala::NetworkConfig {
            width,
            ..Default::default()
        },
        ..ImpalaConfig::default()
    };
    let batch = (cfg.unroll_length * cfg.batch_size) as u64;
    ensure!(
        frames >= 2 * batch,
        "--frames must be at least two learner batches ({})",
        2 * batch
    );
    let out = train(
        &cfg,
        RunOptions {
            progress: ProgressMode::Hidden,
            ..RunOptions::default()
        },
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    let p = out.profile;
    let steps = out.steps.max(1) as f64;
    let unrolls = (out.frames / cfg.unroll_length as u64 / cfg.actor_envs() as u64).max(1) as f64;
    let line = serde_json::json!({
        "impl": "agir", "env": cfg.env, "width": width, "threads": threads, "actors": actors,
        "frames": out.frames, "sps": out.sps,
        "learner_ms": p.learner_seconds * 1e3 / steps,
        "actor_env_s": p.actor_env_seconds / unrolls,
        "actor_inference_s": p.actor_inference_seconds / unrolls,
        "learner_wait_s": p.wait_seconds / steps,
        "mean_policy_lag": out.mean_policy_lag,
    });
    if json {
        println!("{line}");
    } else {
        println!(
            "IMPALA on {} (width {width}, {threads} thread(s), {actors} actor thread(s)), {} frames",
            cfg.env, out.frames
        );
        println!("frames/s                 {:.0}", out.sps);
        println!(
            "learner step             {:.1} ms",
            p.learner_seconds * 1e3 / steps
        );
        println!(
            "actor env per unroll     {:.3} s",
            p.actor_env_seconds / unrolls
        );
        println!(
            "actor inference / unroll {:.3} s",
            p.actor_inference_seconds / unrolls
        );
        println!("learner waiting / step   {:.3} s", p.wait_seconds / steps);
        println!("mean policy lag          {:.2}", out.mean_policy_lag);
    }
    Ok(ExitCode::SUCCESS)
}
