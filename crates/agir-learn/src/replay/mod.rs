//! Experience replay: a ring of u8 frames sampled uniformly ([`ReplayBuffer`]) or in proportion
//! to TD errors ([`PrioritizedReplay`], on a [`SumTree`]), with n-step returns ([`n_step`]) and
//! frame stacks rebuilt at sample time, so each frame is stored once.
//!
//! An agent's side, the same for both buffers:
//!
//! ```
//! use agir_learn::replay::{Batch, NStep, ReplayBuffer, ReplayConfig};
//! use rand::SeedableRng;
//!
//! let config = ReplayConfig { capacity: 1000, frame_len: 4, frame_stack: 3, n_step: NStep { n: 3, gamma: 0.99 } };
//! let mut buf = ReplayBuffer::new(config)?;
//! buf.start_episode(&[0, 0, 0, 0])?;
//! for t in 1..=10u8 {
//!     // action, reward, terminated, truncated, rejected (feedback), next frame
//!     buf.push(1, 0.5, t == 10, false, false, &[t, t, t, t])?;
//! }
//! let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
//! let mut batch = Batch::new(); // kept between updates: sampling then allocates nothing
//! buf.sample(8, &mut rng, &mut batch)?;
//! assert_eq!(batch.obs.len(), 8 * 3 * 4); // [B, k, frame_len]
//! # Ok::<(), agir_learn::replay::ReplayError>(())
//! ```
//!
//! The code is plain slices and vectors, with no tensor library, so DQN, HER and IMPALA can
//! share it and it is tested on its own.
//!
//! - [`sum_tree`]: sum and min trees over priorities.
//! - [`n_step`]: n-step returns as a pure function.
//! - [`ReplayBuffer`] (`uniform.rs`), [`PrioritizedReplay`] (`prioritized.rs`): the two
//!   samplers, over one storage (`storage.rs`) of frames and the transitions between them.
//! - [`Batch`]: what a sample fills; [`Replay`]: the calls a learner makes, for code generic
//!   over the sampler.

mod batch;
mod config;
mod error;
pub mod n_step;
mod prioritized;
mod storage;
pub mod sum_tree;
mod uniform;

pub use batch::Batch;
pub use config::{ReplayConfig, MAX_REPLAY_GIB};
pub use error::ReplayError;
pub use n_step::{n_step_return, NStep};
pub use prioritized::{importance_weight, PrioritizedReplay, PriorityConfig};
pub use sum_tree::SumTree;
pub use uniform::ReplayBuffer;

use rand::RngCore;

/// What an agent and its learner do with a replay buffer, whichever the sampler; object safe,
/// so an agent can hold a `Box<dyn Replay>` chosen by its config.
pub trait Replay {
    /// What the buffer stores and samples.
    fn config(&self) -> &ReplayConfig;

    /// The transitions that can be sampled now.
    fn transitions(&self) -> usize;

    /// Starts an episode with the frame of the environment's reset.
    fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError>;

    /// Records one step of the current episode and the frame it led to.
    fn push(
        &mut self,
        action: u32,
        reward: f32,
        terminated: bool,
        truncated: bool,
        rejected: bool,
        next_frame: &[u8],
    ) -> Result<(), ReplayError>;

    /// Draws `batch` transitions into `out` with the config's n-step returns; `step` is the
    /// point of prioritised replay's beta schedule (uniform replay ignores it).
    fn sample_batch(
        &self,
        batch: usize,
        step: u64,
        rng: &mut dyn RngCore,
        out: &mut Batch,
    ) -> Result<(), ReplayError>;

    /// Gives back the TD errors of a sampled batch; returns how many priorities were set
    /// (always 0 for uniform replay, which has none).
    fn update_priorities(
        &mut self,
        indices: &[usize],
        td_errors: &[f32],
    ) -> Result<usize, ReplayError>;
}

impl Replay for ReplayBuffer {
    fn config(&self) -> &ReplayConfig {
        ReplayBuffer::config(self)
    }

    fn transitions(&self) -> usize {
        ReplayBuffer::transitions(self)
    }

    fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError> {
        ReplayBuffer::start_episode(self, first_frame)
    }

    fn push(
        &mut self,
        action: u32,
        reward: f32,
        terminated: bool,
        truncated: bool,
        rejected: bool,
        next_frame: &[u8],
    ) -> Result<(), ReplayError> {
        ReplayBuffer::push(
            self, action, reward, terminated, truncated, rejected, next_frame,
        )
    }

    fn sample_batch(
        &self,
        batch: usize,
        _step: u64,
        rng: &mut dyn RngCore,
        out: &mut Batch,
    ) -> Result<(), ReplayError> {
        self.sample(batch, rng, out)
    }

    fn update_priorities(
        &mut self,
        indices: &[usize],
        td_errors: &[f32],
    ) -> Result<usize, ReplayError> {
        if indices.len() != td_errors.len() {
            return Err(ReplayError::LengthMismatch {
                indices: indices.len(),
                td_errors: td_errors.len(),
            });
        }
        Ok(0)
    }
}

impl Replay for PrioritizedReplay {
    fn config(&self) -> &ReplayConfig {
        PrioritizedReplay::config(self)
    }

    fn transitions(&self) -> usize {
        PrioritizedReplay::transitions(self)
    }

    fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError> {
        PrioritizedReplay::start_episode(self, first_frame)
    }

    fn push(
        &mut self,
        action: u32,
        reward: f32,
        terminated: bool,
        truncated: bool,
        rejected: bool,
        next_frame: &[u8],
    ) -> Result<(), ReplayError> {
        PrioritizedReplay::push(
            self, action, reward, terminated, truncated, rejected, next_frame,
        )
    }

    fn sample_batch(
        &self,
        batch: usize,
        step: u64,
        rng: &mut dyn RngCore,
        out: &mut Batch,
    ) -> Result<(), ReplayError> {
        self.sample(batch, step, rng, out)
    }

    fn update_priorities(
        &mut self,
        indices: &[usize],
        td_errors: &[f32],
    ) -> Result<usize, ReplayError> {
        PrioritizedReplay::update_priorities(self, indices, td_errors)
    }
}
