//! `agir envs`.

use std::process::ExitCode;

use agir_envs::{EnvSpec, Family};
use anyhow::Result;

/// Lists every registered environment (MiniGrid levels, ForbiddenRooms, text games) with its
/// spaces at the default parameters, its parameters and its description.
pub fn run() -> Result<ExitCode> {
    let all = agir_envs::entries();
    let width = all.iter().map(|e| e.id.len()).max().unwrap_or(0);
    for e in &all {
        let env = agir_envs::make(&EnvSpec::new(e.id))?;
        let params = match e.family {
            // Every MiniGrid level takes the same two; say it once per line all the same.
            Family::Grid => "params rewardless, view_size".to_string(),
            f => format!("params {}", f.params().join(", ")),
        };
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
