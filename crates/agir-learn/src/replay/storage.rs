//! The ring of single frames and the transitions between them, shared by uniform and
//! prioritised replay.
//!
//! Every frame an episode sees is written once, at logical position `pos` (frames written since
//! the buffer was created), in slot `pos % capacity`. Beside it go its index in its episode
//! (`step`, 0 for the frame after reset) and the transition that left it: action, reward, flags.
//! The transition at `pos` exists when the frame at `pos + 1` is stored and continues the same
//! episode (`step > 0`); its observation is the stack of frames `pos - k + 1 ..= pos` clamped
//! to the episode's first frame (Gymnasium `FrameStackObservation`, `padding_type="reset"`), and
//! it can be sampled only while all those frames are still in the ring. A sample therefore
//! never mixes episodes and never reads an overwritten slot.
//!
//! Positions only grow, so the ring's content is the window `[written - capacity, written)` and
//! the frames after a transition are always newer than it: the overwrite point can cut a stack
//! at the tail of the ring, never a next observation.

use super::n_step::NStepAccumulator;
use super::{Batch, NStep, ReplayConfig, ReplayError};
use rand::Rng;
use serde::{Deserialize, Serialize};

const TERMINATED: u8 = 1;
const TRUNCATED: u8 = 2;
const REJECTED: u8 = 4;

/// `bit` when `set`, else 0.
fn flag(set: bool, bit: u8) -> u8 {
    if set {
        bit
    } else {
        0
    }
}

/// Tries of rejection sampling before the exact (linear) fallback. Invalid positions are the
/// last frame of each episode and at most k - 1 at the tail, so one try almost always does.
const UNIFORM_TRIES: usize = 64;

/// A transition that became sampleable, or stopped being sampleable, during the last write:
/// what a prioritised buffer mirrors in its sum tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Change {
    /// The transition at this position can now be sampled.
    Added(u64),
    /// The transition at this position can no longer be sampled (its slot or a frame of its
    /// stack was overwritten).
    Removed(u64),
}

/// Frames and transitions in columns; see the module documentation.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "FrameStoreState")]
pub(crate) struct FrameStore {
    config: ReplayConfig,
    /// `capacity * frame_len` bytes, frame of slot `s` at `s * frame_len`.
    frames: Vec<u8>,
    /// Index of each frame in its episode (0 = first frame), saturating.
    step: Vec<u32>,
    /// Action of the transition leaving each frame.
    actions: Vec<u32>,
    /// Reward of the transition leaving each frame.
    rewards: Vec<f32>,
    /// Terminated, truncated and rejected bits of the transition leaving each frame.
    flags: Vec<u8>,
    /// Frames written since the buffer was created: the next frame's position.
    written: u64,
    /// Whether `push` may continue the current episode.
    in_episode: bool,
    /// Number of sampleable transitions, recomputed when a checkpoint is loaded.
    #[serde(skip)]
    sampleable: usize,
    /// What the last write changed; cleared by every write.
    #[serde(skip)]
    changes: Vec<Change>,
}

/// A checkpoint's [`FrameStore`] before it has been checked.
#[derive(Deserialize)]
struct FrameStoreState {
    config: ReplayConfig,
    frames: Vec<u8>,
    step: Vec<u32>,
    actions: Vec<u32>,
    rewards: Vec<f32>,
    flags: Vec<u8>,
    written: u64,
    in_episode: bool,
}

impl FrameStore {
    pub(crate) fn new(config: ReplayConfig) -> Result<FrameStore, ReplayError> {
        config.validate()?;
        let c = config.capacity;
        Ok(FrameStore {
            config,
            frames: vec![0; c * config.frame_len],
            step: vec![0; c],
            actions: vec![0; c],
            rewards: vec![0.0; c],
            flags: vec![0; c],
            written: 0,
            in_episode: false,
            sampleable: 0,
            changes: Vec::with_capacity(config.frame_stack + 1),
        })
    }

    pub(crate) fn config(&self) -> &ReplayConfig {
        &self.config
    }

    /// Frames in the ring.
    pub(crate) fn len(&self) -> usize {
        self.written.min(self.capacity_u64()) as usize
    }

    /// Transitions that can be sampled now.
    pub(crate) fn sampleable(&self) -> usize {
        self.sampleable
    }

    /// What the last `start_episode` or `push` changed.
    pub(crate) fn changes(&self) -> &[Change] {
        &self.changes
    }

    /// The slot of position `pos`.
    pub(crate) fn slot(&self, pos: u64) -> usize {
        (pos % self.capacity_u64()) as usize
    }

    /// The position stored in `slot` now (or the one it will hold, for a slot not yet
    /// written: then it is at least `written` and not sampleable).
    pub(crate) fn position_of_slot(&self, slot: usize) -> u64 {
        let c = self.capacity_u64();
        let oldest = self.oldest();
        oldest + (slot as u64 + c - oldest % c) % c
    }

    /// Whether the transition at `pos` can be sampled now.
    pub(crate) fn is_sampleable(&self, pos: u64) -> bool {
        self.is_sampleable_with(pos, self.oldest())
    }

    /// Starts an episode with the frame the environment's reset returned. A previous episode
    /// that is still going on ends there, as if truncated; an episode that has no step yet has
    /// its first frame replaced.
    pub(crate) fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError> {
        self.check_frame(first_frame)?;
        self.changes.clear();
        if self.in_episode && self.step[self.slot(self.written - 1)] == 0 {
            // Nothing refers to a first frame without a step: rewrite it in place rather than
            // leave a frame no transition can use.
            let slot = self.slot(self.written - 1);
            self.frame_mut(slot).copy_from_slice(first_frame);
        } else {
            self.write_frame(first_frame, 0);
        }
        self.in_episode = true;
        Ok(())
    }

    /// Records the step taken from the newest frame and the frame it led to.
    pub(crate) fn push(
        &mut self,
        action: u32,
        reward: f32,
        terminated: bool,
        truncated: bool,
        rejected: bool,
        next_frame: &[u8],
    ) -> Result<(), ReplayError> {
        self.check_frame(next_frame)?;
        if !reward.is_finite() {
            return Err(ReplayError::NonFiniteReward { reward });
        }
        if !self.in_episode {
            return Err(if self.written == 0 {
                ReplayError::NoEpisode
            } else {
                ReplayError::EpisodeOver
            });
        }
        self.changes.clear();
        let head = self.slot(self.written - 1);
        self.actions[head] = action;
        self.rewards[head] = reward;
        self.flags[head] =
            flag(terminated, TERMINATED) | flag(truncated, TRUNCATED) | flag(rejected, REJECTED);
        let step = self.step[head].saturating_add(1);
        self.write_frame(next_frame, step);
        self.in_episode = !(terminated || truncated);
        Ok(())
    }

    /// Checks that `batch` transitions can be drawn.
    pub(crate) fn check_batch(&self, batch: usize) -> Result<(), ReplayError> {
        if batch == 0 {
            return Err(ReplayError::ZeroBatch);
        }
        if batch > self.sampleable {
            return Err(ReplayError::BatchTooLarge {
                batch,
                available: self.sampleable,
            });
        }
        Ok(())
    }

    /// Draws the position of a sampleable transition uniformly. There must be one.
    pub(crate) fn draw_uniform<R: Rng + ?Sized>(&self, rng: &mut R) -> u64 {
        let oldest = self.oldest();
        // Candidates: every stored frame but the newest, which has no transition yet.
        let span = self.written - 1 - oldest;
        for _ in 0..UNIFORM_TRIES {
            let pos = oldest + rng.random_range(0..span);
            if self.is_sampleable_with(pos, oldest) {
                return pos;
            }
        }
        // Almost never reached (a ring full of episodes that ended at once): pick the j-th
        // sampleable transition exactly.
        let j = rng.random_range(0..self.sampleable);
        (oldest..oldest + span)
            .filter(|&pos| self.is_sampleable_with(pos, oldest))
            .nth(j)
            .unwrap_or(oldest)
    }

    /// Writes the transition at `pos` (which must be sampleable) as item `b` of `out`, which
    /// must already hold at least `b + 1` items: stacked observation, action, feedback, the
    /// n-step return and discount, the bootstrap observation. Leaves `weights` alone.
    pub(crate) fn write_transition(&self, pos: u64, n_step: NStep, b: usize, out: &mut Batch) {
        debug_assert!(self.is_sampleable(pos), "position {pos} is not sampleable");
        let obs_len = self.config.obs_len();
        let slot = self.slot(pos);
        self.write_stack(pos, &mut out.obs[b * obs_len..(b + 1) * obs_len]);
        let (acc, end, terminated) = self.n_step_window(pos, n_step);
        self.write_stack(end, &mut out.next_obs[b * obs_len..(b + 1) * obs_len]);
        out.actions[b] = self.actions[slot];
        out.rejected[b] = self.flags[slot] & REJECTED != 0;
        out.rewards[b] = acc.reward;
        out.discounts[b] = acc.discount;
        out.terminated[b] = terminated;
        out.indices[b] = pos as usize;
    }

    /// The n-step window from the transition at `pos`: the discounted rewards and the
    /// bootstrap discount, the position of the frame to bootstrap from, and whether the
    /// episode terminated inside the window. The window stops after n steps, at a terminated
    /// or truncated step, or at the newest frame of an episode still going on (then it holds
    /// m < n steps and the discount is gamma^m: a shorter but valid return).
    fn n_step_window(&self, pos: u64, n_step: NStep) -> (NStepAccumulator, u64, bool) {
        let mut acc = NStepAccumulator::new();
        let (mut q, mut slot) = (pos, self.slot(pos));
        for _ in 0..n_step.n {
            let flags = self.flags[slot];
            let terminated = flags & TERMINATED != 0;
            acc.push(
                self.rewards[slot],
                if terminated { 0.0 } else { n_step.gamma },
            );
            q += 1;
            slot = self.next_slot(slot);
            if terminated {
                return (acc, q, true);
            }
            // Stop where the episode was truncated or has no later frame yet.
            let continues = q + 1 < self.written && self.step[self.next_slot(slot)] != 0;
            if flags & TRUNCATED != 0 || !continues {
                break;
            }
        }
        (acc, q, false)
    }

    /// Writes the observation of position `pos`: frames `pos - k + 1 ..= pos`, oldest first,
    /// those before the episode's first frame replaced by it.
    fn write_stack(&self, pos: u64, out: &mut [u8]) {
        let (k, f, c) = (
            self.config.frame_stack,
            self.config.frame_len,
            self.config.capacity,
        );
        let slot = self.slot(pos);
        let back_to_start = self.step[slot] as usize;
        for (i, dst) in out.chunks_exact_mut(f).enumerate() {
            // back < k < capacity, so the ring wraps at most once (and no division is needed:
            // this is the inner loop of sampling).
            let back = (k - 1 - i).min(back_to_start);
            let src = if back <= slot {
                slot - back
            } else {
                slot + c - back
            };
            dst.copy_from_slice(&self.frames[src * f..(src + 1) * f]);
        }
    }

    /// The slot after `slot`, wrapping.
    fn next_slot(&self, slot: usize) -> usize {
        if slot + 1 == self.config.capacity {
            0
        } else {
            slot + 1
        }
    }

    fn capacity_u64(&self) -> u64 {
        self.config.capacity as u64
    }

    /// The oldest position still in the ring.
    fn oldest(&self) -> u64 {
        self.written.saturating_sub(self.capacity_u64())
    }

    /// Whether the frame at `pos` (stored) has a transition: the next frame is stored and
    /// continues its episode.
    fn has_successor(&self, pos: u64) -> bool {
        pos + 1 < self.written && self.step[self.slot(pos + 1)] != 0
    }

    /// Whether the transition at `pos` could be sampled from a ring whose oldest position is
    /// `oldest`: it exists and all the frames of its stack are at or after `oldest`.
    fn is_sampleable_with(&self, pos: u64, oldest: u64) -> bool {
        if pos < oldest || pos >= self.written || !self.has_successor(pos) {
            return false;
        }
        let back = (self.config.frame_stack as u64 - 1).min(u64::from(self.step[self.slot(pos)]));
        pos - back >= oldest
    }

    /// Writes the frame at the next position, overwriting the oldest when the ring is full,
    /// and records which transitions this made or unmade.
    fn write_frame(&mut self, frame: &[u8], step: u32) {
        let pos = self.written;
        let c = self.capacity_u64();
        if pos >= c {
            // The frame at `oldest` goes. It takes its own transition with it, and those of
            // the next k - 1 frames whose stack reaches back to it. The newest frame is not
            // among them: capacity > k.
            let oldest = pos - c;
            let last = (oldest + self.config.frame_stack as u64).min(pos - 1);
            for q in oldest..last {
                if self.is_sampleable_with(q, oldest) && !self.is_sampleable_with(q, oldest + 1) {
                    self.changes.push(Change::Removed(q));
                    self.sampleable -= 1;
                }
            }
        }
        let slot = self.slot(pos);
        self.frame_mut(slot).copy_from_slice(frame);
        self.step[slot] = step;
        self.actions[slot] = 0;
        self.rewards[slot] = 0.0;
        self.flags[slot] = 0;
        self.written += 1;
        if step > 0 && self.is_sampleable(pos - 1) {
            self.changes.push(Change::Added(pos - 1));
            self.sampleable += 1;
        }
    }

    fn frame_mut(&mut self, slot: usize) -> &mut [u8] {
        let f = self.config.frame_len;
        &mut self.frames[slot * f..(slot + 1) * f]
    }

    fn check_frame(&self, frame: &[u8]) -> Result<(), ReplayError> {
        if frame.len() == self.config.frame_len {
            Ok(())
        } else {
            Err(ReplayError::FrameLen {
                expected: self.config.frame_len,
                got: frame.len(),
            })
        }
    }
}

/// Equal when they hold the same frames, transitions and position, so would sample alike; the
/// log of the last write's changes does not count.
impl PartialEq for FrameStore {
    fn eq(&self, other: &FrameStore) -> bool {
        self.config == other.config
            && self.written == other.written
            && self.in_episode == other.in_episode
            && self.sampleable == other.sampleable
            && self.frames == other.frames
            && self.step == other.step
            && self.actions == other.actions
            && self.rewards == other.rewards
            && self.flags == other.flags
    }
}

impl TryFrom<FrameStoreState> for FrameStore {
    type Error = ReplayError;

    fn try_from(s: FrameStoreState) -> Result<FrameStore, ReplayError> {
        let corrupt = |what: String| Err(ReplayError::Corrupt(what));
        s.config.validate()?;
        let c = s.config.capacity;
        if s.frames.len() != c * s.config.frame_len {
            return corrupt(format!(
                "{} frame bytes for {c} frames of {} bytes",
                s.frames.len(),
                s.config.frame_len
            ));
        }
        for (name, len) in [
            ("step", s.step.len()),
            ("actions", s.actions.len()),
            ("rewards", s.rewards.len()),
            ("flags", s.flags.len()),
        ] {
            if len != c {
                return corrupt(format!("{len} {name} for a capacity of {c}"));
            }
        }
        if s.in_episode && s.written == 0 {
            return corrupt("an episode in progress in an empty buffer".into());
        }
        if s.flags
            .iter()
            .any(|&f| f > TERMINATED | TRUNCATED | REJECTED)
        {
            return corrupt("unknown transition flags".into());
        }
        if s.rewards.iter().any(|r| !r.is_finite()) {
            return corrupt("a reward is not finite".into());
        }
        let mut store = FrameStore {
            config: s.config,
            frames: s.frames,
            step: s.step,
            actions: s.actions,
            rewards: s.rewards,
            flags: s.flags,
            written: s.written,
            in_episode: s.in_episode,
            sampleable: 0,
            changes: Vec::with_capacity(s.config.frame_stack + 1),
        };
        let oldest = store.oldest();
        for pos in oldest..store.written.saturating_sub(1) {
            let (this, next) = (store.slot(pos), store.slot(pos + 1));
            // A frame either starts an episode or follows the frame before it; stacks rely on
            // it.
            let next_step = store.step[next];
            if next_step != 0 && next_step != store.step[this].saturating_add(1) {
                return corrupt(format!("frame {} does not follow frame {pos}", pos + 1));
            }
        }
        store.sampleable = (oldest..store.written)
            .filter(|&pos| store.is_sampleable(pos))
            .count();
        Ok(store)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn store(capacity: usize, frame_stack: usize) -> FrameStore {
        FrameStore::new(ReplayConfig {
            capacity,
            frame_len: 2,
            frame_stack,
            n_step: NStep::one_step(0.5),
        })
        .unwrap()
    }

    /// Frame `[episode, step]`.
    fn frame(episode: u8, step: u8) -> [u8; 2] {
        [episode, step]
    }

    /// Plays an episode of `steps` steps, terminated at the end when `terminated`.
    fn episode(s: &mut FrameStore, episode: u8, steps: u8, terminated: bool) {
        s.start_episode(&frame(episode, 0)).unwrap();
        for t in 1..=steps {
            let done = terminated && t == steps;
            s.push(
                u32::from(t),
                f32::from(t),
                done,
                false,
                t % 2 == 0,
                &frame(episode, t),
            )
            .unwrap();
        }
    }

    fn stack(s: &FrameStore, pos: u64) -> Vec<u8> {
        let mut out = vec![0; s.config.obs_len()];
        s.write_stack(pos, &mut out);
        out
    }

    #[test]
    fn stacks_pad_with_the_first_frame_of_the_episode() {
        let mut s = store(20, 3);
        episode(&mut s, 1, 2, true);
        episode(&mut s, 2, 3, false);
        // Positions: 0..=2 episode 1, 3..=6 episode 2.
        assert_eq!(stack(&s, 0), [1, 0, 1, 0, 1, 0]);
        assert_eq!(stack(&s, 2), [1, 0, 1, 1, 1, 2]);
        assert_eq!(stack(&s, 3), [2, 0, 2, 0, 2, 0]);
        assert_eq!(stack(&s, 4), [2, 0, 2, 0, 2, 1]);
        assert_eq!(stack(&s, 6), [2, 1, 2, 2, 2, 3]);
    }

    #[test]
    fn sampleable_transitions_skip_last_frames_and_the_newest() {
        let mut s = store(20, 3);
        episode(&mut s, 1, 2, true);
        episode(&mut s, 2, 3, false);
        let sampleable: Vec<u64> = (0..8).filter(|&p| s.is_sampleable(p)).collect();
        assert_eq!(sampleable, [0, 1, 3, 4, 5]);
        assert_eq!(s.sampleable(), 5);
    }

    #[test]
    fn overwriting_removes_the_transitions_whose_stack_reached_the_old_frame() {
        let mut s = store(6, 3);
        episode(&mut s, 1, 5, false); // positions 0..=5, ring full
        assert_eq!(s.sampleable(), 5);
        s.push(6, 6.0, false, false, false, &frame(1, 6)).unwrap();
        // Position 0 is gone, and with it the stacks of 1 and 2 (they padded back to 0);
        // position 5 became a transition.
        assert_eq!(
            s.changes(),
            [
                Change::Removed(0),
                Change::Removed(1),
                Change::Removed(2),
                Change::Added(5)
            ]
        );
        let sampleable: Vec<u64> = (0..7).filter(|&p| s.is_sampleable(p)).collect();
        assert_eq!(sampleable, [3, 4, 5]);
        assert_eq!(s.sampleable(), 3);
    }

    #[test]
    fn slots_and_positions_agree_after_wrap_around() {
        let mut s = store(5, 1);
        episode(&mut s, 1, 7, false); // positions 0..=7, ring holds 3..=7
        for pos in 3..8 {
            assert_eq!(s.position_of_slot(s.slot(pos)), pos);
        }
    }

    #[test]
    fn n_step_window_stops_at_termination_truncation_and_the_newest_frame() {
        let mut s = store(30, 1);
        episode(&mut s, 1, 3, true); // 0..=3, rewards 1, 2, 3, terminated at the third
        s.start_episode(&frame(2, 0)).unwrap(); // 4
        s.push(0, 1.0, false, true, false, &frame(2, 1)).unwrap(); // 5, truncated
        episode(&mut s, 3, 2, false); // 6..=8, still going on
        let n3 = NStep { n: 3, gamma: 0.5 };
        let (acc, end, terminated) = s.n_step_window(0, n3);
        assert_eq!(
            (acc.reward, acc.discount, end, terminated),
            (2.75, 0.0, 3, true)
        );
        let (acc, end, terminated) = s.n_step_window(1, NStep { n: 1, gamma: 0.5 });
        assert_eq!(
            (acc.reward, acc.discount, end, terminated),
            (2.0, 0.5, 2, false)
        );
        let (acc, end, terminated) = s.n_step_window(4, n3);
        assert_eq!(
            (acc.reward, acc.discount, end, terminated),
            (1.0, 0.5, 5, false)
        );
        let (acc, end, terminated) = s.n_step_window(6, n3);
        assert_eq!(
            (acc.reward, acc.discount, end, terminated),
            (2.0, 0.25, 8, false)
        );
    }

    #[test]
    fn restarting_an_empty_episode_replaces_its_first_frame() {
        let mut s = store(10, 2);
        s.start_episode(&frame(1, 0)).unwrap();
        s.start_episode(&frame(2, 0)).unwrap();
        assert_eq!(s.len(), 1);
        s.push(0, 0.0, false, false, false, &frame(2, 1)).unwrap();
        assert_eq!(stack(&s, 1), [2, 0, 2, 1]);
    }

    #[test]
    fn push_outside_an_episode_is_an_error() {
        let mut s = store(10, 2);
        assert_eq!(
            s.push(0, 0.0, false, false, false, &frame(0, 1)),
            Err(ReplayError::NoEpisode)
        );
        episode(&mut s, 1, 1, true);
        assert_eq!(
            s.push(0, 0.0, false, false, false, &frame(1, 2)),
            Err(ReplayError::EpisodeOver)
        );
        assert!(matches!(
            s.push(0, f32::NAN, false, false, false, &frame(1, 2)),
            Err(ReplayError::NonFiniteReward { .. })
        ));
        assert_eq!(
            s.start_episode(&[1, 2, 3]),
            Err(ReplayError::FrameLen {
                expected: 2,
                got: 3
            })
        );
    }

    #[test]
    fn uniform_draws_only_sampleable_positions() {
        let mut s = store(7, 3);
        for e in 0..5 {
            episode(&mut s, e, 2, e % 2 == 0);
        }
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        for _ in 0..1000 {
            assert!(s.is_sampleable(s.draw_uniform(&mut rng)));
        }
    }

    #[test]
    fn checkpoints_recount_and_check_the_ring() {
        let mut s = store(7, 3);
        for e in 0..5 {
            episode(&mut s, e, 3, e % 2 == 0);
        }
        let json = serde_json::to_string(&s).unwrap();
        let back: FrameStore = serde_json::from_str(&json).unwrap();
        assert_eq!(back.sampleable(), s.sampleable());
        assert_eq!(back.frames, s.frames);
        let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
        value["step"][0] = serde_json::json!(100);
        assert!(matches!(
            serde_json::from_value::<FrameStore>(value),
            Err(e) if e.to_string().contains("does not follow")
        ));
    }
}
