//! # agir-learn: networks and learning algorithms
//!
//! What every algorithm of agir shares, and the algorithms themselves. Algorithms reach
//! environments only through the [`agir_core::Env`] contract (and its optional
//! [`agir_core::FullState`]); experiments, presets, summaries and figures are `agir-lab`'s.
//!
//! - [`atomic`]: atomic file writes (results, metrics, checkpoints).
//! - [`checkpoint`]: model parameters as safetensors, written atomically.
//! - [`config`]: what config checks share (every problem at once, size limits).
//! - [`dqn`]: Double DQN and DQN-F (validity classifier, frontier loss).
//! - [`error`]: [`TrainError`], the one error of every algorithm's entry points, made of the
//!   parts' typed errors ([`config::ConfigError`], [`checkpoint::CheckpointError`], ...).
//! - [`higher`]: HIGhER (thesis ch. 4): so far the instruction generator's language metrics.
//! - [`impala`]: IMPALA actor-critic with V-trace, actors on threads, the RIDE/TorchBeast
//!   MiniGrid network, intrinsic rewards plugged in.
//! - [`intrinsic`]: intrinsic rewards behind one interface: DoWhaM (thesis 3.4), COUNT, RND,
//!   RIDE, AMIGo's teacher.
//! - [`losses`]: Huber, MSE, masked BCE and the frontier loss of DQN-F.
//! - [`nn`]: networks on burn's `flex` CPU backend (MiniGrid encoder, MLP, dueling head).
//! - [`optim`]: RMSprop and Adam, learning-rate schedules, global-norm gradient clipping.
//! - [`rollout`]: the actor that steps environments with batched inference into unrolls,
//!   shared by IMPALA and PPO.
//! - [`returns`]: V-trace (IMPALA) and GAE as pure functions over time-indexed slices.
//! - [`replay`]: experience replay, uniform and prioritised (sum-tree), n-step returns, frame
//!   stacks stored without duplicated frames.
//! - [`metrics`]: per-run `metrics.csv` with stable namespaced columns, resumable without
//!   duplicated rows, and read back for reports.
//! - [`tensorboard`]: TensorBoard event files with the tags of `metrics.csv`.
//! - [`ppo`]: PPO (clipped surrogate, GAE, value clipping, action masks) on IMPALA's rollouts.
//! - [`progress`]: progress bar of a long run (frames, SPS, latest return), plain lines in logs.
#![deny(missing_docs)]

/// Atomic file writing, from agir-core (its home since the data crates need it too).
pub use agir_core::atomic;
pub mod checkpoint;
pub mod config;
pub mod dqn;
pub mod error;
pub mod higher;
pub mod impala;
pub mod intrinsic;
pub mod isr;
pub mod losses;
pub mod metrics;
pub mod nn;
pub mod optim;
pub mod ppo;
pub mod progress;
pub mod replay;
pub mod returns;
pub mod rollout;
pub mod run;
pub mod tensorboard;

pub use checkpoint::Checkpoint;
pub use error::TrainError;
