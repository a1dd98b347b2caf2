//! Writes a generated game as TextWorld's game JSON (playable with `agir play text`, loadable
//! by TextWorld's `Game.load`).
//!
//! `cargo run --release -p agir-text --example generate_game -- WORLD_SIZE NB_OBJECTS
//! QUEST_LENGTH SEED [doors] > game.json`

use agir_text::generate::{generate, GenerateConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: generate_game WORLD_SIZE NB_OBJECTS QUEST_LENGTH SEED [doors]";
    if args.len() < 4 {
        return Err(usage.into());
    }
    let num = |i: usize| -> Result<u64, Box<dyn std::error::Error>> {
        args[i]
            .parse()
            .map_err(|_| format!("`{}` is not a number; {usage}", args[i]).into())
    };
    let cfg = GenerateConfig {
        world_size: num(0)? as usize,
        nb_objects: num(1)? as usize,
        quest_length: num(2)? as usize,
        seed: num(3)?,
        one_object_quest: false,
        doors: args.get(4).map(String::as_str) == Some("doors"),
    };
    let game = generate(&cfg)?;
    println!("{}", serde_json::to_string(&game)?);
    Ok(())
}
