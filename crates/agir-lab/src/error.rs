//! The errors of the experiments library.

use std::path::PathBuf;

use thiserror::Error;

/// Why a preset could not be read, a run trained or a run evaluated.
#[derive(Debug, Error)]
pub enum LabError {
    /// A preset or config is not valid TOML, or names no known algorithm.
    #[error("{0}")]
    Preset(String),
    /// A config value is wrong (the message names it and what it should be).
    #[error("invalid config: {0}")]
    Config(String),
    /// A config's values were refused by its algorithm (every problem at once).
    #[error("invalid config: {0}")]
    Invalid(#[from] agir_learn::config::ConfigError),
    /// Training, evaluating or restoring failed in the algorithm.
    #[error(transparent)]
    Train(#[from] agir_learn::TrainError),
    /// A checkpoint or a run file could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] agir_learn::checkpoint::CheckpointError),
    /// The environment a config names could not be made.
    #[error(transparent)]
    Env(#[from] agir_envs::EnvError),
    /// A file could not be read or written.
    // The system's error is part of the message, not a `source`: a chain printer would repeat
    // it.
    #[error("{}: {cause}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        cause: std::io::Error,
    },
    /// A run directory cannot be used as asked (the message says what to do).
    #[error("{0}")]
    RunDir(String),
    /// Training or evaluation failed.
    #[error("{0}")]
    Run(String),
    /// A summary could not be built or written.
    #[error(transparent)]
    Summary(#[from] crate::summary::SummaryError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A run's metrics could not be read back.
    #[error(transparent)]
    Metrics(#[from] agir_learn::metrics::MetricsError),
}

impl LabError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, cause: std::io::Error) -> LabError {
        LabError::Io {
            path: path.into(),
            cause,
        }
    }
}
