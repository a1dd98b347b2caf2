//! `agir bench text`: steps per second of a text game with a random policy over the thesis' 46
//! verb-object commands, as an RL environment (token observations of feedback, description and
//! inventory) and as a game producing those three texts as strings (what TextWorld returns).

use std::hint::black_box;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use agir_core::Env;
use agir_text::{Game, Session, TextEnv, TextEnvConfig, Vocabulary};
use anyhow::{Context, Result};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Random commands for `seconds` (after a short warm-up): steps/s and episodes.
fn measure(
    seconds: f64,
    mut step: impl FnMut(&mut Pcg64Mcg) -> Result<bool>,
) -> Result<(f64, u64)> {
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let warm = Instant::now();
    while warm.elapsed() < Duration::from_millis(200) {
        step(&mut rng)?;
    }
    let (mut steps, mut episodes) = (0u64, 0u64);
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < seconds {
        for _ in 0..256 {
            episodes += u64::from(step(&mut rng)?);
        }
        steps += 256;
    }
    Ok((steps as f64 / start.elapsed().as_secs_f64(), episodes))
}

/// Benchmarks `game` (a game JSON; by default the generated 3-room, 7-object, length-4 game).
pub fn run(game: Option<&Path>, seconds: f64, json_out: bool) -> Result<ExitCode> {
    let (json, name) = match game {
        Some(p) => (
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?,
            p.display().to_string(),
        ),
        None => {
            let cfg = agir_text::generate::GenerateConfig {
                seed: 1,
                one_object_quest: true,
                ..agir_text::generate::GenerateConfig::default()
            };
            let g = agir_text::generate::generate(&cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
            (g.to_json_string(), "generated w3-o7-q4 seed 1".to_string())
        }
    };
    let game = Arc::new(Game::from_json_str(&json).map_err(|e| anyhow::anyhow!("{e}"))?);
    let vocab = Arc::new(Vocabulary::for_game_json(&json).map_err(|e| anyhow::anyhow!("{e}"))?);
    let cfg = TextEnvConfig {
        max_steps: 100,
        ..TextEnvConfig::default()
    };
    let mut env = TextEnv::new(game.clone(), vocab, cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
    let n = env.commands().len() as u32;
    let mut obs = vec![0u32; env.observation_space().len()];
    env.reset(0, &mut obs);
    let (env_sps, env_eps) = measure(seconds, |rng| {
        let a = rng.random_range(0..n);
        let st = env.step(&a, &mut obs)?;
        black_box(&obs);
        if st.done() {
            env.reset(0, &mut obs);
        }
        Ok(st.done())
    })?;

    // The texts as strings, as TextWorld's infos give them (feedback, description, inventory),
    // with the admissible commands too, over the same 46 commands.
    let parsed: Vec<_> = env.commands().iter().map(|c| game.parse(c)).collect();
    let mut play = Session::new(game.clone());
    play.reset();
    let mut t = 0u32;
    let (text_sps, _) = measure(seconds, |rng| {
        let a = rng.random_range(0..parsed.len());
        let out = play.step_parsed(&parsed[a]);
        black_box((&out.feedback, play.description(), play.inventory()));
        black_box(play.admissible_commands());
        t += 1;
        let done = out.done || t >= 100;
        if done {
            play = Session::new(game.clone());
            play.reset();
            t = 0;
        }
        Ok(done)
    })?;
    if json_out {
        println!(
            "{}",
            serde_json::json!({
                "game": name, "commands": n, "env_steps_per_sec": env_sps,
                "env_episodes": env_eps, "text_steps_per_sec": text_sps,
            })
        );
    } else {
        println!("{name}: {n} commands, random policy, 100-step episodes, 1 thread");
        println!("TextEnv (token observations)            {env_sps:>12.0} steps/s");
        println!("Session (3 texts + admissible commands)  {text_sps:>12.0} steps/s");
    }
    Ok(ExitCode::SUCCESS)
}
