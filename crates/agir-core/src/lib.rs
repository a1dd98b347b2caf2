//! # agir-core: the action-centric environment contract
//!
//! Every environment of agir, grid world or text game, speaks the contract defined here, and every
//! algorithm reaches environments only through it. It puts actions first, after the taxonomy of
//! the thesis (ch. 2.1):
//!
//! - [`space`]: action spaces (discrete index, vectorial/multi-discrete, continuous bounded,
//!   hybrid/parametrised) with their sizes and a sampler, and observation spaces with shape and
//!   dtype.
//! - [`feedback`]: what the environment says about the action it was given: [`Feedback::rejected`]
//!   (MDP-F's signal F(s, a) = 1: the action was refused and the state is unchanged) and
//!   [`Feedback::effective`] (the full underlying state changed, s_{t+1} != s_t).
//! - [`env`]: the [`Env`] trait: `reset(seed)`, `step(action)`, an optional action mask for
//!   environments that know availability before acting. Observations are written into a buffer the
//!   caller owns, so stepping never allocates.
//! - [`vector`]: [`VecEnv`], N copies stepped together with auto-reset, writing observations into
//!   one contiguous buffer and rewards, flags and feedback into slices, optionally on several
//!   threads.
//! - [`wrappers`]: time limit, frame stacking and action duplication (k copies of each action, one
//!   valid in each context; the others are rejected with feedback).
//! - [`inspect`]: optional views beyond the observation: the full state ([`FullState`]: a key
//!   for counts, task solved, agent cell) and the goal protocol of goal-setting environments
//!   ([`GoalTeacher`]).
//! - [`seed`]: deterministic derivation of per-environment, per-episode seeds.
//! - [`atomic`]: atomic file writing (a reader sees the old file or the new one, never half).
//!
//! This crate depends on nothing that learns.
#![deny(missing_docs)]

pub mod atomic;
pub mod env;
pub mod feedback;
pub mod inspect;
pub mod seed;
pub mod space;
pub mod vector;
pub mod wrappers;

pub use env::{Env, EnvExt, Step};
pub use feedback::Feedback;
pub use inspect::{Attributes, FullState, GoalOutcome, GoalTeacher, HindsightGoals, LevelView};
pub use space::{Action, ActionSpace, DType, Element, ObsPart, ObservationSpace, SpaceError};
pub use vector::{AutoReset, VecEnv};
