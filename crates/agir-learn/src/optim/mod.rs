//! Optimisers (RMSprop, Adam), learning-rate schedules and gradient clipping, shared by every
//! algorithm: a config says which optimiser, how its rate moves over training and how gradients
//! are clipped; the learner asks for the rate of its current step and clips before stepping.

mod clip;
mod config;
mod schedule;

pub use clip::{clip_global_norm, global_norm};
pub use config::{ClipMode, OptimizerConfig, OptimizerKind};
pub use schedule::LrSchedule;
