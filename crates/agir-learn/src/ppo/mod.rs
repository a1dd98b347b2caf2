//! PPO (Schulman et al. 2017, "Proximal Policy Optimization Algorithms") on IMPALA's rollout
//! storage: the same [`Actor`](crate::rollout::Actor), [`Unroll`](crate::rollout::Unroll)s and
//! [`PolicyNet`](crate::nn::PolicyNet), GAE advantages ([`crate::returns::gae`]), the
//! clipped surrogate, value clipping, minibatch epochs over whole unrolls (so the LSTM replays
//! from its stored initial states) and action masking where the environment gives a mask. The
//! second baseline of the DoWhaM experiments, and ISR's learner.

mod config;
mod train;

pub use config::PpoConfig;
pub use train::{load_policy, train_on, PpoOutcome, PpoStats, RunOptions, COLUMNS, POLICY_FILE};
