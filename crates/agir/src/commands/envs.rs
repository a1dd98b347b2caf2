//! `agir envs`.

use std::process::ExitCode;

use agir_envs::EnvSpec;
use anyhow::Result;

/// Lists every registered environment (MiniGrid levels, ForbiddenRooms, text games) with its
/// spaces at the default parameters, its parameters and its description.
pub fn run() -> Result<ExitCode> {
    let all = agir_envs::entries();
    let width = all.iter().map(|e| e.id.len()).max().unwrap_or(0);
    for e in &all {
        let env = agir_envs::make(&EnvSpec::new(e.id))?;
        let params = format!("params {}", e.family.params().join(", "));
        println!(
            "{:width$}  actions {}  observations {}  {params}  {}",
            e.id,
            env.action_space(),
            env.observation_space(),
            e.description
        );
    }
    Ok(ExitCode::SUCCESS)
}
