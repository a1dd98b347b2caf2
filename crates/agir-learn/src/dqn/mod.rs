//! DQN and DQN-F (thesis ch. 2.3-2.6): Double DQN with a target network and epsilon-greedy
//! exploration; DQN-F adds a validity classifier and the frontier loss.

pub(crate) mod agent;
mod config;
mod network;
mod train;

pub use agent::{argmax, play_episode, DqnAgent, EpisodeStats, LearnStats, Memory};
pub use config::{
    DqnConfig, EnvConfig, EpsSchedule, FrontierConfig, FrontierVariant, TextGameConfig,
};
pub use network::{token_batch, Input, QNetwork, TextNetConfig};
pub use train::{
    train_agent_on, train_on, CurvePoint, QSnapshot, RunOptions, TrainOutcome, COLUMNS,
};
