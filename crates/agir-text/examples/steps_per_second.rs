//! Steps per second of the engine: random admissible commands on one game, with the
//! description and inventory texts and the admissible commands computed every step (what
//! TextWorld gives with those infos requested), single thread.
//!
//! `cargo run --release -p agir-text --example steps_per_second [GAME.json] [STEPS]`

use std::sync::Arc;
use std::time::Instant;

use agir_text::{Game, Session};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/conformance/textworld/g1.game.json"
        )
        .to_string()
    });
    let steps: usize = args
        .next()
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(200_000);
    let game = Arc::new(Game::load(&path)?);
    let mut play = Session::new(game.clone());
    play.reset();
    let mut rng = 0x9e3779b97f4a7c15u64;
    let mut text_bytes = 0usize;
    let mut episodes = 0usize;
    let start = Instant::now();
    for _ in 0..steps {
        let adm = play.admissible_commands();
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let cmd = &adm[(rng % adm.len() as u64) as usize];
        let out = play.step(cmd);
        text_bytes += out.feedback.len() + play.description().len() + play.inventory().len();
        if out.done {
            play.reset();
            episodes += 1;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{}: {steps} steps in {secs:.2} s = {:.0} steps/s ({episodes} episodes won, {} MB of text)",
        path,
        steps as f64 / secs,
        text_bytes / 1_000_000
    );
    // The same with pre-parsed commands and no text infos: the RL inner loop over a fixed list.
    let cmds: Vec<_> = game
        .possible_admissible_commands()
        .iter()
        .map(|c| game.parse(c))
        .collect();
    let mut play = Session::new(game.clone());
    play.reset();
    let start = Instant::now();
    for _ in 0..steps {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let out = play.step_parsed(&cmds[(rng % cmds.len() as u64) as usize]);
        if out.done {
            play.reset();
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "pre-parsed possible_admissible_commands, feedback only: {:.0} steps/s",
        steps as f64 / secs
    );
    Ok(())
}
