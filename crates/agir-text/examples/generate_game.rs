//! Writes a generated game as TextWorld's game JSON (playable with `agir play text`, loadable
//! by TextWorld's `Game.load`).
//!
//! `cargo run --release -p agir-text --example generate_game -- WORLD_SIZE NB_OBJECTS
//! QUEST_LENGTH SEED [doors] [parallel=N] [breadth=B] > game.json` (tw-make's
//! `--nb-parallel-quests` and `--quest-breadth`)

use agir_text::generate::{generate, GenerateConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: generate_game WORLD_SIZE NB_OBJECTS QUEST_LENGTH SEED [doors] [parallel=N] [breadth=B]";
    if args.len() < 4 {
        return Err(usage.into());
    }
    let num = |i: usize| -> Result<u64, Box<dyn std::error::Error>> {
        args[i]
            .parse()
            .map_err(|_| format!("`{}` is not a number; {usage}", args[i]).into())
    };
    let mut cfg = GenerateConfig {
        world_size: num(0)? as usize,
        nb_objects: num(1)? as usize,
        quest_length: num(2)? as usize,
        seed: num(3)?,
        ..GenerateConfig::default()
    };
    for a in &args[4..] {
        let value = |v: &str| -> Result<usize, Box<dyn std::error::Error>> {
            v.parse()
                .map_err(|_| format!("`{a}`: `{v}` is not a number; {usage}").into())
        };
        match a.split_once('=') {
            None if a == "doors" => cfg.doors = true,
            Some(("parallel", v)) => cfg.parallel_quests = value(v)?,
            Some(("breadth", v)) => cfg.quest_breadth = value(v)?,
            _ => return Err(format!("unknown option `{a}`; {usage}").into()),
        }
    }
    let game = generate(&cfg)?;
    println!("{}", serde_json::to_string(&game)?);
    Ok(())
}
