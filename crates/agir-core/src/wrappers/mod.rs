//! Wrappers: environments built from environments.
//!
//! - [`TimeLimit`]: truncates episodes after a number of steps;
//! - [`FrameStack`]: the observation is the last k observations, oldest first;
//! - [`ActionDuplication`]: k copies of each action, one valid per context; the others are
//!   rejected with feedback and leave the state unchanged (the ForbiddenRooms construction of
//!   thesis ch. 2.5.1).

mod action_duplication;
mod frame_stack;
mod time_limit;

pub use action_duplication::ActionDuplication;
pub use frame_stack::FrameStack;
pub use time_limit::TimeLimit;
