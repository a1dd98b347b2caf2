//! `agir envs`.

use std::process::ExitCode;

use agir_core::Env;
use anyhow::Result;

/// Lists every registered environment with its description and spaces.
pub fn run() -> Result<ExitCode> {
    let width = agir_grid::envs::ENVS
        .iter()
        .map(|e| e.id.len())
        .max()
        .unwrap_or(0);
    for info in agir_grid::envs::ENVS {
        let env = agir_grid::GridEnv::new((info.level)()?)?;
        println!(
            "{:width$}  actions {}  observations {}  {}",
            info.id,
            env.action_space(),
            env.observation_space(),
            info.description
        );
    }
    Ok(ExitCode::SUCCESS)
}
