//! IMPALA (Espeholt et al. 2018) with V-trace, as RIDE, AMIGo and the DoWhaM experiments train
//! (thesis 3.5.2.1), with an optional intrinsic reward from [`crate::intrinsic`]. One folder,
//! Acme's file set: [`config`](ImpalaConfig), the [`PolicyNet`] network (in [`crate::nn`]), the
//! [`Actor`] (in [`crate::rollout`], shared with PPO), the [`Learner`] and the run ([`train`]).

mod config;
mod learner;
mod train;

pub use crate::nn::{CoreState, NetworkConfig, PolicyNet, PolicyOutput};
pub use crate::rollout::{
    mask_bias, sample, score_intrinsic, stack_states, Actor, EpisodeStats, Tally, Unroll, Visits,
};
pub use config::{ImpalaConfig, LossReduction, RewardClip};
pub use learner::{LearnStats, Learner};
pub use train::{
    train_on, train_with, CurvePoint, Exploration, Profile, RunOptions, TrainOutcome, COLUMNS,
};
