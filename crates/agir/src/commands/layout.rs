//! `agir layout`.

use std::io::Write;
use std::process::ExitCode;

use agir_grid::state::InitialState;
use anyhow::{Context, Result};

use super::make_env;

/// Prints the initial state of the levels of seeds `seed..seed+count`, one JSON object a line.
pub fn run(id: &str, seed: u64, count: u64) -> Result<ExitCode> {
    if count == 0 {
        anyhow::bail!("--count must be at least 1 (the number of levels to print)");
    }
    let Some(last) = seed.checked_add(count - 1) else {
        anyhow::bail!(
            "--seed {seed} --count {count} runs past the largest seed, {}: give --seed at most {}",
            u64::MAX,
            u64::MAX - (count - 1)
        );
    };
    let mut env = make_env(id)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for s in seed..=last {
        env.generate(s)
            .with_context(|| format!("generating {id} with seed {s}"))?;
        let state = InitialState::from_world(env.world());
        serde_json::to_writer(&mut out, &state).context("writing to standard output")?;
        writeln!(out).context("writing to standard output")?;
    }
    out.flush().context("writing to standard output")?;
    Ok(ExitCode::SUCCESS)
}
