//! # agir-lab: experiments
//!
//! Where environments (through `agir-envs`' registry) and algorithms (`agir-learn`) meet: the
//! library behind `agir train`, `agir eval` and `agir presets`, and the place experiments are
//! written (the command line only parses and prints).
//!
//! - [`presets`]: the shipped presets (embedded, so runs work anywhere), `--set` overrides on
//!   the TOML tree, and the `algorithm = "..."` key every preset and run config carries;
//! - [`algorithms`]: the algorithm registry: [`algorithms::RunConfig`] (one variant per
//!   algorithm, read and checked once), training into a run directory with resume, and the
//!   evaluation of a run;
//! - [`envs`]: the environments each algorithm's config names, built from the registry (the
//!   rewardless option and AMIGo's goal-setting wrapper included);
//! - [`analyse`]: `agir analyse`: what IMPALA runs explored, and their bonuses along a
//!   scripted path;
//! - [`run_dir`]: run directories (a new run refuses a directory that holds one; a resumed run
//!   must have the config it was started with) and atomic result files.
#![deny(missing_docs)]

pub mod algorithms;
pub mod analyse;
pub mod envs;
mod error;
pub mod experiments;
pub mod plot;
pub mod presets;
pub mod run_dir;
pub mod summary;

pub use algorithms::{Algorithm, RunConfig};
pub use error::LabError;
