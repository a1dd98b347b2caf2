//! # agir-py: agir for Python
//!
//! The extension module `agir._agir` behind the Python package `agir` (`python/agir`): the
//! Python side makes Gymnasium environments of it, this side does the work.
//!
//! - [`env`]: one environment of any registered id ([`env::PyEnv`]), stepped one call per
//!   step, with what MiniGrid's wrappers read of a grid (its cells, the agent, frames);
//! - [`vector`]: N copies stepped in Rust on threads, one call per step, observations written
//!   straight into the numpy batch, Gymnasium's next-step auto-reset ([`vector::PyVecEnv`]);
//! - [`sweep`]: the experiments of `agir repro` as lists of runs that Ray (or anything else)
//!   can train one by one in separate processes, then the same report.
//!
//! Every error is a Python exception that says what was wrong: an unknown id or parameter
//! (`ValueError`), an action outside the space (`ValueError`), stepping an episode that ended
//! (`RuntimeError`). Rust panics become `pyo3_runtime.PanicException`, never an abort.

use pyo3::prelude::*;

pub mod env;
pub mod sweep;
pub mod vector;

/// The seed of episode `episode` of copy `index` in a run seeded with `run_seed` (the one
/// derivation every agir vector and single environment uses: episode 0 of copy 0 is the run
/// seed itself).
#[pyfunction]
fn episode_seed(run_seed: u64, index: u64, episode: u64) -> u64 {
    agir_core::seed::episode_seed(run_seed, index, episode)
}

/// Every registered environment as `(id, family, description, parameter names)`.
#[pyfunction]
fn registered() -> Vec<(String, String, String, Vec<String>)> {
    agir_envs::entries()
        .into_iter()
        .map(|e| {
            (
                e.id.to_string(),
                env::family_name(e.family).to_string(),
                e.description.to_string(),
                e.family.params().iter().map(|p| p.to_string()).collect(),
            )
        })
        .collect()
}

/// The family of `id` (an alias or an id without `MiniGrid-` works too); an unknown id is a
/// `ValueError` naming the closest ones.
#[pyfunction]
fn family_of(id: &str) -> PyResult<&'static str> {
    agir_envs::lookup(id)
        .map(|e| env::family_name(e.family))
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

/// The MiniGrid conformance traces shipped with agir, as `(file name, gzipped JSON bytes)`.
#[pyfunction]
fn conformance_traces() -> Vec<(String, Vec<u8>)> {
    agir_grid::conformance::shipped()
        .into_iter()
        .map(|(name, bytes)| (name.to_string(), bytes.to_vec()))
        .collect()
}

/// The extension module.
#[pymodule]
fn _agir(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::PyEnv>()?;
    m.add_class::<vector::PyVecEnv>()?;
    m.add_class::<sweep::PySweep>()?;
    m.add_function(wrap_pyfunction!(episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(registered, m)?)?;
    m.add_function(wrap_pyfunction!(family_of, m)?)?;
    m.add_function(wrap_pyfunction!(conformance_traces, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
