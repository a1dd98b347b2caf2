//! A sampled batch of transitions, in columns the learner turns into tensors.

/// B transitions, one column per field. A sampler resizes the columns to the batch it draws;
/// once they have reached that size, sampling again writes in place and allocates nothing.
///
/// The target of transition b is
/// `rewards[b] + discounts[b] * max_a Q(next_obs[b], a)`, scaled by `weights[b]` in the loss.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Observations, `[B, k, frame_len]` row-major, frames oldest first.
    pub obs: Vec<u8>,
    /// Observations the target bootstraps from (n steps later, or the episode's last frame),
    /// `[B, k, frame_len]`.
    pub next_obs: Vec<u8>,
    /// The action taken in `obs`.
    pub actions: Vec<u32>,
    /// The n-step discounted return `r_t + gamma r_{t+1} + ...` up to n rewards or the episode's
    /// end, without the bootstrap.
    pub rewards: Vec<f32>,
    /// What multiplies the bootstrap value: `gamma^m` after m steps, 0 when the episode
    /// terminated inside the window. Truncation keeps `gamma^m`.
    pub discounts: Vec<f32>,
    /// Whether the episode terminated inside the window (then `discounts` is 0).
    pub terminated: Vec<bool>,
    /// The feedback of the first step: the environment refused `actions[b]` (DQN-F's F(s, a)).
    pub rejected: Vec<bool>,
    /// The transitions' ids in the buffer, to give back to `update_priorities`. Ids are
    /// positions in the stream of frames since the buffer was created, so an id whose frame
    /// has been overwritten since is recognised and ignored.
    pub indices: Vec<usize>,
    /// Importance-sampling weights of prioritised replay, at most 1; 1 for uniform replay.
    pub weights: Vec<f32>,
}

impl Batch {
    /// An empty batch; the first sample sizes it.
    pub fn new() -> Batch {
        Batch::default()
    }

    /// A batch whose columns already hold `batch` transitions of `obs_len` bytes per
    /// observation, so that not even the first sample allocates.
    pub fn with_capacity(batch: usize, obs_len: usize) -> Batch {
        let mut b = Batch::default();
        b.resize(batch, obs_len);
        b
    }

    /// The number of transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the batch holds no transition.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Bytes of one observation (`k * frame_len`), 0 for an empty batch.
    pub fn obs_len(&self) -> usize {
        self.obs.len().checked_div(self.len()).unwrap_or(0)
    }

    /// The observation of transition `b`, `[k, frame_len]`; `None` past the batch.
    pub fn obs_of(&self, b: usize) -> Option<&[u8]> {
        let n = self.obs_len();
        (b < self.len()).then(|| &self.obs[b * n..(b + 1) * n])
    }

    /// The bootstrap observation of transition `b`, `[k, frame_len]`; `None` past the batch.
    pub fn next_obs_of(&self, b: usize) -> Option<&[u8]> {
        let n = self.obs_len();
        (b < self.len()).then(|| &self.next_obs[b * n..(b + 1) * n])
    }

    /// Sizes every column for `batch` transitions; allocates only when growing past the
    /// largest size seen.
    pub(crate) fn resize(&mut self, batch: usize, obs_len: usize) {
        self.obs.resize(batch * obs_len, 0);
        self.next_obs.resize(batch * obs_len, 0);
        self.actions.resize(batch, 0);
        self.rewards.resize(batch, 0.0);
        self.discounts.resize(batch, 0.0);
        self.terminated.resize(batch, false);
        self.rejected.resize(batch, false);
        self.indices.resize(batch, 0);
        self.weights.resize(batch, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resizing_keeps_the_allocation() {
        let mut b = Batch::with_capacity(8, 12);
        assert_eq!((b.len(), b.obs_len(), b.obs.len()), (8, 12, 96));
        let ptr = b.obs.as_ptr();
        b.resize(4, 12);
        b.resize(8, 12);
        assert_eq!(b.obs.as_ptr(), ptr);
        assert_eq!(b.obs_of(7).map(<[u8]>::len), Some(12));
        assert_eq!(b.next_obs_of(8), None);
        assert!(Batch::new().is_empty());
        assert_eq!(Batch::new().obs_len(), 0);
    }
}
