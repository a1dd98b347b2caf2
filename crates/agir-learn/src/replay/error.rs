//! What can go wrong when building, filling or sampling a replay buffer.

/// An error of the replay module. Every bad argument comes back as one of these; nothing in the
/// module panics on user input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// A buffer or a sum tree was asked to hold nothing.
    #[error("replay capacity is 0: give a capacity of at least frame_stack + 1 frames")]
    ZeroCapacity,
    /// The ring cannot hold one full frame stack plus the next frame.
    #[error(
        "replay capacity {capacity} cannot hold a stack of {frame_stack} frames and the next \
         frame: give a capacity of at least {}",
        frame_stack + 1
    )]
    CapacityTooSmall {
        /// The capacity asked for, in frames.
        capacity: usize,
        /// The number of frames in an observation.
        frame_stack: usize,
    },
    /// The buffer would not fit in memory (a typo such as an extra zero in `buffer_size`).
    #[error(
        "a replay of {capacity} frames of {frame_len} bytes needs about {gib:.1} GiB, above the \
         limit of {limit} GiB: give a smaller buffer_size"
    )]
    TooLarge {
        /// The capacity asked for, in frames.
        capacity: usize,
        /// Bytes of one frame.
        frame_len: usize,
        /// The estimate, in GiB.
        gib: f64,
        /// The limit, in GiB ([`super::MAX_REPLAY_GIB`]).
        limit: f64,
    },
    /// Frames of zero bytes.
    #[error("frame_len is 0: give the number of bytes of one frame (the observation of one step)")]
    ZeroFrameLen,
    /// An observation of zero stacked frames.
    #[error("frame_stack (k) is 0: an observation stacks at least 1 frame")]
    ZeroFrameStack,
    /// The n of n-step returns is 0.
    #[error("n_step is 0: n-step returns need n >= 1 (n = 1 is the one-step DQN target)")]
    ZeroNStep,
    /// The discount is outside [0, 1] or not finite.
    #[error("gamma = {gamma} is not a discount: give a value in [0, 1]")]
    InvalidGamma {
        /// The discount given.
        gamma: f32,
    },
    /// A frame of the wrong number of bytes.
    #[error("frame of {got} bytes where the buffer stores frames of {expected} bytes")]
    FrameLen {
        /// The buffer's frame length.
        expected: usize,
        /// The length of the frame given.
        got: usize,
    },
    /// A reward that is NaN or infinite.
    #[error("reward {reward} is not finite: check the environment's reward function")]
    NonFiniteReward {
        /// The reward given.
        reward: f32,
    },
    /// `push` before any `start_episode`.
    #[error("push before any episode started: call start_episode with the first frame first")]
    NoEpisode,
    /// `push` after a terminated or truncated step.
    #[error(
        "push after the episode ended (terminated or truncated): call start_episode with the \
         first frame of the next episode"
    )]
    EpisodeOver,
    /// A batch of zero transitions.
    #[error("batch size is 0: ask for at least one transition")]
    ZeroBatch,
    /// More transitions asked for than the buffer can sample.
    #[error(
        "batch of {batch} transitions but only {available} can be sampled: wait until the buffer \
         holds at least {batch} transitions (a warm-up period) or sample a smaller batch"
    )]
    BatchTooLarge {
        /// The batch size asked for.
        batch: usize,
        /// The number of transitions that can be sampled now.
        available: usize,
    },
    /// A sum-tree leaf outside the tree.
    #[error("index {index} is outside the sum tree of {len} leaves")]
    IndexOutOfRange {
        /// The index given.
        index: usize,
        /// The number of leaves.
        len: usize,
    },
    /// A priority that is negative or not finite.
    #[error("priority {priority} is not a finite non-negative number")]
    InvalidPriority {
        /// The priority given.
        priority: f64,
    },
    /// `update_priorities` with slices of different lengths.
    #[error("{indices} indices but {td_errors} TD errors: give one TD error per sampled index")]
    LengthMismatch {
        /// The number of indices.
        indices: usize,
        /// The number of TD errors.
        td_errors: usize,
    },
    /// `n_step_return` with reward and discount windows of different lengths.
    #[error("{rewards} rewards but {discounts} discounts: give one discount per reward")]
    WindowMismatch {
        /// The number of rewards.
        rewards: usize,
        /// The number of discounts.
        discounts: usize,
    },
    /// A TD error that is NaN or infinite (the learner diverged).
    #[error("TD error {td_error} at position {position} is not finite: the learner diverged")]
    NonFiniteTdError {
        /// The position of the TD error in the slice.
        position: usize,
        /// The TD error.
        td_error: f32,
    },
    /// A prioritised-replay hyper-parameter outside its range.
    #[error("prioritised replay {name} = {value} is out of range: {expected}")]
    InvalidPriorityConfig {
        /// The hyper-parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range it must lie in.
        expected: &'static str,
    },
    /// A checkpoint whose buffer state is inconsistent.
    #[error("corrupt replay checkpoint: {0}")]
    Corrupt(String),
}
