//! Wrappers: environments built from environments.
//!
//! - [`TimeLimit`]: truncates episodes after a number of steps;
//! - [`FrameStack`]: the observation is the last k observations, oldest first;
//! - [`ActionDuplication`]: k copies of each action, one valid per context; the others are
//!   rejected with feedback and leave the state unchanged (the ForbiddenRooms construction of
//!   thesis ch. 2.5.1);
//! - [`Packed`]: the observation as little-endian bytes, each named part keeping its own element
//!   type ([`crate::ObservationSpace::packed`]), so that byte stores (replay buffers) hold any
//!   environment's observations.

mod action_duplication;
mod frame_stack;
mod packed;
mod time_limit;

pub use action_duplication::ActionDuplication;
pub use frame_stack::FrameStack;
pub use packed::Packed;
pub use time_limit::TimeLimit;
