//! `agir train`, `agir eval` and `agir presets`: the command-line side of `agir_lab`'s
//! algorithm registry (any preset, any run).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use agir_lab::algorithms::{self, Report};
use agir_lab::presets::{self, PRESETS};
use agir_lab::RunConfig;
use agir_learn::dqn::DqnConfig;
use agir_learn::progress::ProgressMode;
use anyhow::Result;

pub use agir_lab::presets::apply_sets;

/// The DQN config of a preset's text with `key=value` overrides.
pub fn resolve(text: &str, sets: &[String]) -> Result<DqnConfig> {
    Ok(RunConfig::from_toml(&apply_sets(text, sets)?)?.into_dqn()?)
}

/// The text of the shipped preset `name`.
pub fn preset_text(name: &str) -> &'static str {
    presets::shipped(name).map_or("", |p| p.text)
}

fn print_report(report: &Report) {
    for (k, v) in report {
        if algorithms::COUNTS.contains(k) || *k == "sps" {
            println!("{k} {v:.0}");
        } else {
            println!("{k} {v:.3}");
        }
    }
}

/// `agir train PRESET [--seed N] [--set key=value]... [--out DIR] [--resume]`.
pub fn train_cmd(
    preset: &Path,
    seed: Option<u64>,
    sets: &[String],
    out: Option<PathBuf>,
    resume: bool,
) -> Result<ExitCode> {
    let (stem, text) = presets::read(preset)?;
    let mut cfg = RunConfig::from_toml(&apply_sets(&text, sets)?)
        .map_err(|e| presets::annotate(e, preset, sets))?;
    if let Some(s) = seed {
        cfg.set_seed(s);
    }
    let dir = out.unwrap_or_else(|| PathBuf::from(format!("runs/{stem}-seed{}", cfg.seed())));
    let report = algorithms::train(&cfg, &dir, ProgressMode::Auto, resume)?;
    println!("run {}", dir.display());
    println!("algorithm {}", cfg.algorithm().name());
    print_report(&report);
    Ok(ExitCode::SUCCESS)
}

/// `agir eval RUN [--episodes N]`: episodes with the run's checkpoint.
pub fn eval_cmd(run: &Path, episodes: u64) -> Result<ExitCode> {
    if episodes == 0 {
        anyhow::bail!("--episodes must be at least 1");
    }
    eprintln!("evaluating {}: {episodes} episodes...", run.display());
    print_report(&algorithms::eval(run, episodes)?);
    Ok(ExitCode::SUCCESS)
}

/// `agir presets`: every shipped preset, one line each.
pub fn presets_cmd() -> Result<ExitCode> {
    let width = PRESETS.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in PRESETS {
        let algo = RunConfig::from_toml(p.text).map(|c| c.algorithm().name())?;
        println!("{:width$}  {algo:6}  {}", p.name, p.description());
    }
    Ok(ExitCode::SUCCESS)
}
