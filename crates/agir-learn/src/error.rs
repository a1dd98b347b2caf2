//! Why training, evaluating or restoring a learner stopped: one error type for every
//! algorithm's entry points, made of the typed errors of the parts (configs, checkpoints,
//! metrics, replay, returns, intrinsic rewards, the instruction generator).

use crate::checkpoint::CheckpointError;
use crate::config::ConfigError;

/// The error of an algorithm's `train`, `learn`, `save`/`load` and evaluation.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The config was refused (every problem, each saying what the value should be).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A checkpoint or a run file could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The metrics file could not be written or resumed.
    #[error(transparent)]
    Metrics(#[from] crate::metrics::MetricsError),
    /// The replay buffer refused a transition or a batch.
    #[error(transparent)]
    Replay(#[from] crate::replay::ReplayError),
    /// V-trace or GAE got inconsistent inputs.
    #[error(transparent)]
    Returns(#[from] crate::returns::ReturnsError),
    /// An intrinsic reward could not score or learn from a batch.
    #[error(transparent)]
    Intrinsic(#[from] crate::intrinsic::IntrinsicError),
    /// HIGhER's instruction generator could not be built or trained.
    #[error(transparent)]
    Generator(#[from] crate::higher::generator::GeneratorError),
    /// An environment refused an action or does not fit the algorithm (its observation or
    /// action space): the message says which and what the algorithm needs.
    #[error("{0}")]
    Env(String),
    /// A learner batch is malformed (unrolls of different or zero lengths).
    #[error("{0}")]
    Batch(String),
    /// A loss became NaN or infinite.
    #[error(
        "the {loss} loss became {value} at {at}: the run is stopped (its last checkpoint is \
         intact); lower the learning rate, clip gradients (grad_clip) or check the rewards"
    )]
    Diverged {
        /// Which loss.
        loss: String,
        /// Its value.
        value: f32,
        /// Where in the run (`frame 1200`, `step 30`).
        at: String,
    },
    /// An actor thread stopped or broke the protocol with the learner.
    #[error("{0}")]
    Actor(String),
}

impl TrainError {
    /// An environment error or misfit, as its message.
    pub fn env(e: impl std::fmt::Display) -> TrainError {
        TrainError::Env(e.to_string())
    }
}

impl From<agir_core::SpaceError> for TrainError {
    fn from(e: agir_core::SpaceError) -> TrainError {
        TrainError::Env(e.to_string())
    }
}

impl From<agir_core::vector::VecError> for TrainError {
    fn from(e: agir_core::vector::VecError) -> TrainError {
        TrainError::Env(e.to_string())
    }
}
