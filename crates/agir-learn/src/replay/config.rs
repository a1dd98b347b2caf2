//! The shape of a replay buffer, validated when the buffer is built.

use super::{NStep, ReplayError};
use serde::{Deserialize, Serialize};

/// What a replay buffer stores and what it samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReplayConfig {
    /// Number of frames the ring holds. Each frame is stored once, whatever the frame stack; an
    /// episode of T steps takes T + 1 frames (its last frame is kept for the last transition's
    /// next observation), so the ring holds `capacity` minus one per episode transitions.
    pub capacity: usize,
    /// Bytes of one frame: the observation of one environment step, before stacking.
    pub frame_len: usize,
    /// Number of frames stacked into an observation, oldest first (k of DQN's frame stack;
    /// 1 for no stacking). Frames before an episode's start repeat its first frame.
    pub frame_stack: usize,
    /// The returns [`super::ReplayBuffer::sample`] computes (n = 1 for one-step DQN).
    pub n_step: NStep,
}

/// The largest replay buffer a config may ask for, in GiB: far above the papers' (a million
/// 7x7x4 frames is 0.2 GiB), below what a typo asks (`buffer_size=4000000000`).
pub const MAX_REPLAY_GIB: f64 = 32.0;

impl ReplayConfig {
    /// Checks every field: `frame_len >= 1`, `frame_stack >= 1`, `capacity >= frame_stack + 1`
    /// (a full stack and the next frame must fit), a valid [`NStep`].
    pub fn validate(&self) -> Result<(), ReplayError> {
        if self.frame_len == 0 {
            return Err(ReplayError::ZeroFrameLen);
        }
        if self.frame_stack == 0 {
            return Err(ReplayError::ZeroFrameStack);
        }
        if self.capacity == 0 {
            return Err(ReplayError::ZeroCapacity);
        }
        if self.capacity <= self.frame_stack {
            return Err(ReplayError::CapacityTooSmall {
                capacity: self.capacity,
                frame_stack: self.frame_stack,
            });
        }
        // Per frame: its bytes, the step index, action and reward (4 bytes each) and flags.
        let bytes = self.capacity as f64 * (self.frame_len as f64 + 13.0);
        let gib = bytes / f64::from(1u32 << 30);
        if gib > MAX_REPLAY_GIB {
            return Err(ReplayError::TooLarge {
                capacity: self.capacity,
                frame_len: self.frame_len,
                gib,
                limit: MAX_REPLAY_GIB,
            });
        }
        self.n_step.validate()
    }

    /// Bytes of one stacked observation: `frame_stack * frame_len`.
    pub fn obs_len(&self) -> usize {
        self.frame_stack * self.frame_len
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ReplayConfig {
        ReplayConfig {
            capacity: 10,
            frame_len: 4,
            frame_stack: 3,
            n_step: NStep::one_step(0.99),
        }
    }

    #[test]
    fn a_buffer_that_cannot_fit_is_refused_with_its_size() {
        let huge = ReplayConfig {
            capacity: 4_000_000_000,
            frame_len: 147,
            ..config()
        };
        let e = huge.validate().unwrap_err().to_string();
        assert!(e.contains("596.0 GiB") && e.contains("buffer_size"), "{e}");
        let papers = ReplayConfig {
            capacity: 1_000_000,
            frame_len: 196,
            ..config()
        };
        assert_eq!(papers.validate(), Ok(()));
    }

    #[test]
    fn a_good_config_passes() {
        assert_eq!(config().validate(), Ok(()));
        assert_eq!(config().obs_len(), 12);
    }

    #[test]
    fn each_bad_field_has_its_error() {
        let cases = [
            (
                ReplayConfig {
                    capacity: 0,
                    ..config()
                },
                ReplayError::ZeroCapacity,
            ),
            (
                ReplayConfig {
                    capacity: 3,
                    ..config()
                },
                ReplayError::CapacityTooSmall {
                    capacity: 3,
                    frame_stack: 3,
                },
            ),
            (
                ReplayConfig {
                    frame_len: 0,
                    ..config()
                },
                ReplayError::ZeroFrameLen,
            ),
            (
                ReplayConfig {
                    frame_stack: 0,
                    ..config()
                },
                ReplayError::ZeroFrameStack,
            ),
            (
                ReplayConfig {
                    n_step: NStep { n: 0, gamma: 0.9 },
                    ..config()
                },
                ReplayError::ZeroNStep,
            ),
        ];
        for (config, error) in cases {
            assert_eq!(config.validate(), Err(error));
        }
    }
}
