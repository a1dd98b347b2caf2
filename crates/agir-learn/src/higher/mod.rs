//! HIGhER (thesis ch. 4; Cideron et al. 2020): goal-conditioned DQN with hindsight relabelling
//! of language goals. The goal-conditioned Q-network ([`network`]) and its agent ([`agent`]),
//! the instruction generator ([`generator`]) and its schedule inside a run
//! ([`generator_schedule`]), the relabelling variants as pure decisions ([`relabel`]), the
//! generator's language metrics ([`language`]), the run's config ([`config`]) and its loop
//! ([`train`]). The environment is any [`agir_core::HindsightGoals`] one (FetchAttr).

pub mod agent;
pub mod config;
pub mod generator;
pub mod generator_schedule;
pub mod language;
pub mod network;
pub mod relabel;
pub mod train;

pub use agent::{GoalDqn, GoalLayout};
pub use config::{GeneratorSchedule, HigherConfig};
pub use generator_schedule::{LanguageProbe, LanguageScores};
pub use train::{
    train, train_probed, CurvePoint, Origin, RunOptions, TrainOutcome, COLUMNS, OUTCOME,
};
