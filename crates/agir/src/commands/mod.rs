//! One module per command.

pub mod analyse;
pub mod bench;
pub mod bench_text;
pub mod conformance;
pub mod envs;
pub mod layout;
pub mod play;
pub mod play_text;
pub mod render;
pub mod repro;
pub mod speech;
pub mod train;

use agir_grid::GridEnv;
use anyhow::Result;

/// The environment of `id`, with the registry's error (closest ids) on a bad one.
pub fn make_env(id: &str) -> Result<GridEnv> {
    Ok(agir_grid::make(id)?)
}
