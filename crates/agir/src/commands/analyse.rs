//! `agir analyse exploration RUN...` and `agir analyse forced-path RUN...`: the analyses of
//! `agir_lab::analyse`, printed.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;

fn print(lines: Vec<String>) -> ExitCode {
    for l in lines {
        println!("{l}");
    }
    ExitCode::SUCCESS
}

/// What IMPALA runs explored: heatmaps, `U(a)` / `I(a)`, the task-solved share.
pub fn exploration(runs: &[PathBuf], out: &Path) -> Result<ExitCode> {
    Ok(print(agir_lab::analyse::exploration(runs, out)?))
}

/// Each run's bonus along a scripted trajectory of level `seed`.
pub fn forced_path(runs: &[PathBuf], out: &Path, seed: u64) -> Result<ExitCode> {
    Ok(print(agir_lab::analyse::forced_path(runs, out, seed)?))
}
