//! Uniform experience replay (Lin 1992; Mnih et al. 2015, the DQN replay memory).

use super::storage::FrameStore;
use super::{Batch, NStep, ReplayConfig, ReplayError};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A replay memory of u8 frames that samples transitions uniformly.
///
/// Frames are stored once each and stacked at sample time (see the [module](super) docs), so a
/// stack of k frames costs the memory of one. An agent calls
/// [`start_episode`](Self::start_episode) with the frame reset returned, then
/// [`push`](Self::push) once per step with the step's outcome and the frame it led to, and
/// [`sample`](Self::sample) into a [`Batch`] it keeps between updates.
///
/// The buffer is serialisable: a checkpoint restores the exact frames, episodes and position,
/// so the same RNG state then draws the same batches.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ReplayBuffer {
    store: FrameStore,
}

impl ReplayBuffer {
    /// An empty buffer; fails when the config does not validate.
    pub fn new(config: ReplayConfig) -> Result<ReplayBuffer, ReplayError> {
        Ok(ReplayBuffer {
            store: FrameStore::new(config)?,
        })
    }

    /// What the buffer stores and samples.
    pub fn config(&self) -> &ReplayConfig {
        self.store.config()
    }

    /// The most frames the ring holds.
    pub fn capacity(&self) -> usize {
        self.config().capacity
    }

    /// The frames held now (at most [`capacity`](Self::capacity)).
    pub fn len(&self) -> usize {
        self.store.len()
    }

    /// Whether no frame has been stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The transitions that can be sampled now: stored steps whose whole frame stack is still
    /// in the ring. A batch may not be larger.
    pub fn transitions(&self) -> usize {
        self.store.sampleable()
    }

    /// Starts an episode with `first_frame`, the frame of the environment's reset. An episode
    /// still going on ends there (its last transition then bootstraps, as after truncation).
    /// Calling it twice in a row replaces the first frame.
    pub fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError> {
        self.store.start_episode(first_frame)
    }

    /// Records one step of the current episode: the action taken from the newest frame, the
    /// reward, whether the episode terminated or was truncated, whether the environment
    /// rejected the action (feedback, stored for DQN-F), and `next_frame`, the frame it led
    /// to. After a terminated or truncated step, the next call must be
    /// [`start_episode`](Self::start_episode).
    pub fn push(
        &mut self,
        action: u32,
        reward: f32,
        terminated: bool,
        truncated: bool,
        rejected: bool,
        next_frame: &[u8],
    ) -> Result<(), ReplayError> {
        self.store
            .push(action, reward, terminated, truncated, rejected, next_frame)
    }

    /// Draws `batch` transitions uniformly, with replacement, into `out`, with the config's
    /// n-step returns. Weights are 1.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        batch: usize,
        rng: &mut R,
        out: &mut Batch,
    ) -> Result<(), ReplayError> {
        self.sample_with(batch, self.config().n_step, rng, out)
    }

    /// [`sample`](Self::sample) with other n-step returns than the config's (DQfD, for one,
    /// mixes one-step and n-step losses on the same transitions).
    pub fn sample_with<R: Rng + ?Sized>(
        &self,
        batch: usize,
        n_step: NStep,
        rng: &mut R,
        out: &mut Batch,
    ) -> Result<(), ReplayError> {
        n_step.validate()?;
        self.store.check_batch(batch)?;
        out.resize(batch, self.config().obs_len());
        for b in 0..batch {
            let pos = self.store.draw_uniform(rng);
            self.store.write_transition(pos, n_step, b, out);
            out.weights[b] = 1.0;
        }
        Ok(())
    }
}
