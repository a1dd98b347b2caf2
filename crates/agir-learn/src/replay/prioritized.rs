//! Proportional prioritised experience replay (Schaul et al. 2016, "Prioritized Experience
//! Replay", sec. 3.3-3.4 and Algorithm 1).
//!
//! Transition i is drawn with probability `P(i) = p_i / sum_j p_j`, where
//! `p_i = (|delta_i| + eps)^alpha` and delta_i is its last TD error; a new transition gets the
//! largest priority seen so far, so that it is replayed at least once. The bias this brings is
//! corrected by importance weights `w_i = (N P(i))^-beta / max_j w_j`, with beta annealed
//! linearly to 1. Sampling is stratified: the total mass is cut into `batch` equal segments
//! and one transition is drawn from each.

use super::storage::{Change, FrameStore};
use super::{Batch, NStep, ReplayConfig, ReplayError, SumTree};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// The hyper-parameters of prioritised replay.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PriorityConfig {
    /// How much prioritisation is used, in [0, 1] (0 = uniform). Schaul et al. use 0.6 for
    /// proportional prioritisation (Table 3); Rainbow uses 0.5.
    pub alpha: f64,
    /// The importance-sampling exponent at step 0, in [0, 1]; 0.4 in Schaul et al.
    pub beta0: f64,
    /// Steps over which beta is annealed linearly from `beta0` to 1 (0 = 1 from the start).
    pub beta_steps: u64,
    /// Added to |delta| so that no transition has zero probability, > 0.
    pub eps: f64,
}

impl Default for PriorityConfig {
    /// The proportional variant of Schaul et al. (alpha 0.6, beta0 0.4, eps 1e-6), annealed over
    /// 1M steps.
    fn default() -> PriorityConfig {
        PriorityConfig {
            alpha: 0.6,
            beta0: 0.4,
            beta_steps: 1_000_000,
            eps: 1e-6,
        }
    }
}

impl PriorityConfig {
    /// Checks alpha and beta0 in [0, 1] and eps finite and > 0.
    pub fn validate(&self) -> Result<(), ReplayError> {
        check_unit("alpha", self.alpha)?;
        check_unit("beta0", self.beta0)?;
        if !(self.eps.is_finite() && self.eps > 0.0) {
            return Err(ReplayError::InvalidPriorityConfig {
                name: "eps",
                value: self.eps,
                expected: "a finite number > 0",
            });
        }
        Ok(())
    }

    /// The importance-sampling exponent at `step`: `beta0 + (1 - beta0) * min(1, step /
    /// beta_steps)`.
    pub fn beta_at(&self, step: u64) -> f64 {
        if step >= self.beta_steps {
            return 1.0;
        }
        let fraction = step as f64 / self.beta_steps as f64;
        self.beta0 + (1.0 - self.beta0) * fraction
    }

    /// The priority of a transition whose TD error is `td_error`: `(|delta| + eps)^alpha`, kept
    /// positive where it would underflow.
    pub fn priority(&self, td_error: f32) -> f64 {
        (f64::from(td_error).abs() + self.eps)
            .powf(self.alpha)
            .max(f64::MIN_POSITIVE)
    }
}

/// The importance weight of a transition of priority `p` in a buffer whose smallest priority is
/// `p_min`: `(N P(i))^-beta / max_j (N P(j))^-beta = (p / p_min)^-beta`, at most 1.
pub fn importance_weight(p: f64, p_min: f64, beta: f64) -> f32 {
    (p / p_min).powf(-beta) as f32
}

/// A replay memory of u8 frames that samples transitions in proportion to their priority.
///
/// Same storage and same agent-facing calls as [`super::ReplayBuffer`]; besides, the learner
/// gives back the TD errors of each batch with
/// [`update_priorities`](Self::update_priorities).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PrioritizedState")]
pub struct PrioritizedReplay {
    store: FrameStore,
    priority: PriorityConfig,
    /// One leaf per slot: the priority of its transition, 0 where none can be sampled.
    tree: SumTree,
    /// The largest priority given so far, that of new transitions.
    max_priority: f64,
}

/// A checkpoint's [`PrioritizedReplay`] before it has been checked.
#[derive(Deserialize)]
struct PrioritizedState {
    store: FrameStore,
    priority: PriorityConfig,
    tree: SumTree,
    max_priority: f64,
}

impl PrioritizedReplay {
    /// An empty buffer; fails when either config does not validate.
    pub fn new(
        config: ReplayConfig,
        priority: PriorityConfig,
    ) -> Result<PrioritizedReplay, ReplayError> {
        priority.validate()?;
        let store = FrameStore::new(config)?;
        Ok(PrioritizedReplay {
            tree: SumTree::new(config.capacity)?,
            store,
            priority,
            max_priority: 1.0,
        })
    }

    /// What the buffer stores and samples.
    pub fn config(&self) -> &ReplayConfig {
        self.store.config()
    }

    /// The prioritisation hyper-parameters.
    pub fn priority_config(&self) -> &PriorityConfig {
        &self.priority
    }

    /// The most frames the ring holds.
    pub fn capacity(&self) -> usize {
        self.config().capacity
    }

    /// The frames held now.
    pub fn len(&self) -> usize {
        self.store.len()
    }

    /// Whether no frame has been stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The transitions that can be sampled now.
    pub fn transitions(&self) -> usize {
        self.store.sampleable()
    }

    /// The priority of the transition `index` (an id from [`Batch::indices`]), or `None` when
    /// it cannot be sampled (never stored, overwritten, or a frame of its stack overwritten).
    pub fn priority_of(&self, index: usize) -> Option<f64> {
        let pos = index as u64;
        self.store
            .is_sampleable(pos)
            .then(|| self.tree.get(self.store.slot(pos)))
            .flatten()
    }

    /// The sum of the priorities of all sampleable transitions.
    pub fn total_priority(&self) -> f64 {
        self.tree.total()
    }

    /// The priority new transitions get: the largest seen so far (1 at the start).
    pub fn max_priority(&self) -> f64 {
        self.max_priority
    }

    /// Starts an episode; see [`super::ReplayBuffer::start_episode`].
    pub fn start_episode(&mut self, first_frame: &[u8]) -> Result<(), ReplayError> {
        self.store.start_episode(first_frame)?;
        self.mirror_changes();
        Ok(())
    }

    /// Records one step; see [`super::ReplayBuffer::push`]. The new transition gets the
    /// largest priority seen so far.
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
            .push(action, reward, terminated, truncated, rejected, next_frame)?;
        self.mirror_changes();
        Ok(())
    }

    /// Draws `batch` transitions, one from each of `batch` equal segments of the total
    /// priority, with the config's n-step returns and beta at `step` of its annealing
    /// schedule; importance weights go to [`Batch::weights`].
    pub fn sample<R: Rng + ?Sized>(
        &self,
        batch: usize,
        step: u64,
        rng: &mut R,
        out: &mut Batch,
    ) -> Result<(), ReplayError> {
        let beta = self.priority.beta_at(step);
        self.sample_with(batch, self.config().n_step, beta, rng, out)
    }

    /// [`sample`](Self::sample) with given n-step returns and importance exponent `beta` in
    /// [0, 1].
    pub fn sample_with<R: Rng + ?Sized>(
        &self,
        batch: usize,
        n_step: NStep,
        beta: f64,
        rng: &mut R,
        out: &mut Batch,
    ) -> Result<(), ReplayError> {
        n_step.validate()?;
        check_unit("beta", beta)?;
        self.store.check_batch(batch)?;
        // A sampleable transition exists, so the tree has positive leaves.
        let (total, p_min) = match self.tree.min() {
            Some(p_min) => (self.tree.total(), p_min),
            None => {
                return Err(ReplayError::Corrupt(
                    "sampleable transitions without priority".into(),
                ))
            }
        };
        out.resize(batch, self.config().obs_len());
        let segment = total / batch as f64;
        for b in 0..batch {
            let mass = (b as f64 + rng.random::<f64>()) * segment;
            let slot = self.tree.find_prefix_sum(mass).unwrap_or(0);
            let pos = self.store.position_of_slot(slot);
            self.store.write_transition(pos, n_step, b, out);
            let p = self.tree.get(slot).unwrap_or(p_min);
            out.weights[b] = importance_weight(p, p_min, beta);
        }
        Ok(())
    }

    /// Sets the priority of each transition `indices[i]` (ids from [`Batch::indices`]) to
    /// `(|td_errors[i]| + eps)^alpha`. Ids that can no longer be sampled (overwritten since)
    /// are skipped; returns the number of priorities set. Nothing is set when an argument is
    /// wrong.
    pub fn update_priorities(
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
        if let Some(position) = td_errors.iter().position(|d| !d.is_finite()) {
            return Err(ReplayError::NonFiniteTdError {
                position,
                td_error: td_errors[position],
            });
        }
        let mut set = 0;
        for (&index, &td_error) in indices.iter().zip(td_errors) {
            let pos = index as u64;
            if !self.store.is_sampleable(pos) {
                continue;
            }
            let p = self.priority.priority(td_error);
            self.tree.update(self.store.slot(pos), p)?;
            self.max_priority = self.max_priority.max(p);
            set += 1;
        }
        Ok(set)
    }

    /// Mirrors in the tree the transitions the last write made or unmade.
    fn mirror_changes(&mut self) {
        for &change in self.store.changes() {
            let (pos, p) = match change {
                Change::Added(pos) => (pos, self.max_priority),
                Change::Removed(pos) => (pos, 0.0),
            };
            // Slots are inside the tree and priorities are finite and >= 0: this cannot fail.
            let updated = self.tree.update(self.store.slot(pos), p);
            debug_assert!(updated.is_ok(), "{updated:?}");
        }
    }
}

impl TryFrom<PrioritizedState> for PrioritizedReplay {
    type Error = ReplayError;

    fn try_from(s: PrioritizedState) -> Result<PrioritizedReplay, ReplayError> {
        s.priority.validate()?;
        if !(s.max_priority.is_finite() && s.max_priority > 0.0) {
            return Err(ReplayError::Corrupt(format!(
                "max priority {} is not finite and positive",
                s.max_priority
            )));
        }
        if s.tree.len() != s.store.config().capacity {
            return Err(ReplayError::Corrupt(format!(
                "{} priorities for a capacity of {}",
                s.tree.len(),
                s.store.config().capacity
            )));
        }
        for (slot, &p) in s.tree.leaves().iter().enumerate() {
            if (p > 0.0) != s.store.is_sampleable(s.store.position_of_slot(slot)) {
                return Err(ReplayError::Corrupt(format!(
                    "slot {slot} has priority {p} but is{} sampleable",
                    if p > 0.0 { " not" } else { "" }
                )));
            }
        }
        Ok(PrioritizedReplay {
            store: s.store,
            priority: s.priority,
            tree: s.tree,
            max_priority: s.max_priority,
        })
    }
}

fn check_unit(name: &'static str, value: f64) -> Result<(), ReplayError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ReplayError::InvalidPriorityConfig {
            name,
            value,
            expected: "a number in [0, 1]",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_is_annealed_linearly_to_one() {
        let c = PriorityConfig {
            beta0: 0.4,
            beta_steps: 100,
            ..PriorityConfig::default()
        };
        assert_eq!(c.beta_at(0), 0.4);
        assert!((c.beta_at(50) - 0.7).abs() < 1e-12);
        assert_eq!(c.beta_at(100), 1.0);
        assert_eq!(c.beta_at(u64::MAX), 1.0);
        let now = PriorityConfig { beta_steps: 0, ..c };
        assert_eq!(now.beta_at(0), 1.0);
    }

    #[test]
    fn priority_is_the_shifted_power_of_the_td_error() {
        let c = PriorityConfig {
            alpha: 0.5,
            eps: 0.25,
            ..PriorityConfig::default()
        };
        assert_eq!(c.priority(-3.75), 2.0);
        assert_eq!(c.priority(0.0), 0.5);
        let uniform = PriorityConfig { alpha: 0.0, ..c };
        assert_eq!(uniform.priority(123.0), 1.0);
    }

    #[test]
    fn importance_weights_are_one_for_the_rarest_and_shrink_with_priority() {
        assert_eq!(importance_weight(0.5, 0.5, 0.7), 1.0);
        assert!((importance_weight(4.0, 1.0, 0.5) - 0.5).abs() < 1e-7);
        assert_eq!(importance_weight(4.0, 1.0, 0.0), 1.0);
    }

    #[test]
    fn hyper_parameters_are_checked() {
        let ok = PriorityConfig::default();
        assert_eq!(ok.validate(), Ok(()));
        for bad in [
            PriorityConfig { alpha: 1.5, ..ok },
            PriorityConfig {
                alpha: f64::NAN,
                ..ok
            },
            PriorityConfig { beta0: -0.1, ..ok },
            PriorityConfig { eps: 0.0, ..ok },
            PriorityConfig {
                eps: f64::INFINITY,
                ..ok
            },
        ] {
            assert!(matches!(
                bad.validate(),
                Err(ReplayError::InvalidPriorityConfig { .. })
            ));
        }
    }
}
