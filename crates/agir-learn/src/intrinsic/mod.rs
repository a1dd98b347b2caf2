//! Intrinsic rewards (thesis ch. 3.3: `R = r^e + beta r^i(s_t, a_t, s_{t+1})`) behind one
//! interface, [`IntrinsicReward`], one module per method:
//!
//! - [`dowham`]: DoWhaM (thesis 3.4, eq. 3.1-3.4), rare and effective actions.
//! - [`count`]: COUNT, `1 / sqrt(N(s'))` over training (Strehl & Littman 2008).
//! - [`rnd`]: random network distillation (Burda et al. 2019).
//! - [`ride`]: RIDE, impact in a learnt embedding (Raileanu & Rocktaschel 2020).
//! - [`amigo`]: AMIGo (Campero et al. 2021): a teacher proposing goal cells with the threshold
//!   reward schedule, the student paid for reaching them (the environments ask the teacher for
//!   goals through [`agir_core::GoalTeacher`]; the grid's `AmigoEnv` sets and marks them).
//!
//! A learner hands a method a [`TransitionBatch`] (the steps of its unrolls) and gets one
//! unscaled bonus per transition; the coefficient `beta` of [`IntrinsicConfig::coef`] is applied
//! by the caller. Counts live in the method and are updated by [`IntrinsicReward::rewards`]
//! (so they are **global over all actors**, a deliberate deviation from RIDE's COUNT, whose
//! counts were per actor process: shared counts are what eq. 3.1-3.2 define); learnt methods
//! train in [`IntrinsicReward::update`]. Episodic counts `N^tau(s_{t+1})` belong to an episode
//! and so to the actor that plays it ([`EpisodicCounts`]); they arrive in the batch.

pub mod amigo;
pub mod count;
pub mod dowham;
pub mod forced;
mod nets;
pub mod ride;
pub mod rnd;

use std::collections::HashMap;

pub use agir_core::FullState;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::checkpoint::Checkpoint;
use crate::nn::GridView;

pub use amigo::{Amigo, AmigoConfig, SharedTeacher};
pub use count::{Count, CountConfig};
pub use dowham::{Dowham, DowhamConfig, UsefulnessDecay};
pub use nets::RunningStats;
pub use ride::{Ride, RideConfig};
pub use rnd::{Rnd, RndConfig};

/// Why a method could not score or learn from a batch.
#[derive(Debug, Error, PartialEq)]
pub enum IntrinsicError {
    /// A field of the batch has the wrong length.
    #[error("transition batch: `{name}` has {got} entries, expected {expected} ({hint})")]
    Shape {
        /// Which field.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The length it should have.
        expected: usize,
        /// How the length is derived.
        hint: &'static str,
    },
    /// An action index outside the method's action space.
    #[error("action {action} is outside the {actions} actions this bonus was built for")]
    Action {
        /// The action.
        action: u32,
        /// The number of actions.
        actions: usize,
    },
    /// A configuration value is out of range.
    #[error("intrinsic reward config: {0}")]
    Config(String),
}

/// `N` transitions `(s_t, a_t, s_{t+1})`, field by field. Observations are grid views,
/// `[N, V, V, C]` u8 (MiniGrid's egocentric 7 x 7 x 3); `next_obs` of the step that ends an episode is that
/// episode's last observation (not the first of the next one).
#[derive(Clone, Copy, Debug)]
pub struct TransitionBatch<'a> {
    /// The views (MiniGrid's 7 x 7 x 3).
    pub grid: GridView,
    /// `s_t`, `[N, V, V, C]`.
    pub obs: &'a [u8],
    /// `a_t`, `[N]`.
    pub actions: &'a [u32],
    /// `s_{t+1}`, `[N, V, V, C]`.
    pub next_obs: &'a [u8],
    /// The environment's `effective` feedback: the full state changed, `s_{t+1} != s_t`.
    pub effective: &'a [bool],
    /// A key of the full state `s_{t+1}` (grid, agent position and direction, carried object;
    /// see [`FullState`]), for counts over training.
    pub next_state_key: &'a [u64],
    /// `N^tau(s_{t+1})`: visits of `s_{t+1}` in the current episode, this one included (so at
    /// least 1), from [`EpisodicCounts`].
    pub episodic_count: &'a [u32],
    /// The episode ended with this step (terminated or truncated).
    pub done: &'a [bool],
    /// The step reached the goal the environment had set the agent (AMIGo's teacher goals,
    /// [`FullState::goal_reached`]); empty when no environment sets goals.
    pub goal_reached: &'a [bool],
    /// How many unrolls of equal length the transitions are, one after another (IMPALA's B;
    /// 1 for a single sequence). The learnt bonuses' losses are summed over an unroll's steps
    /// and averaged over unrolls, as the RIDE code's (and TorchBeast's policy losses).
    pub unrolls: usize,
}

impl TransitionBatch<'_> {
    /// The number of transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Steps per unroll, `len / unrolls` (at least 1): the factor that turns a mean over the
    /// transitions into RIDE's sum over steps of the mean over unrolls.
    pub fn steps_per_unroll(&self) -> usize {
        (self.len() / self.unrolls.max(1)).max(1)
    }

    /// Bytes of one observation.
    pub fn obs_len(&self) -> usize {
        self.grid.len()
    }

    /// Checks that every field has one entry per transition.
    pub fn check(&self) -> Result<(), IntrinsicError> {
        let n = self.len();
        let shape = |name, got, expected, hint| {
            if got == expected {
                Ok(())
            } else {
                Err(IntrinsicError::Shape {
                    name,
                    got,
                    expected,
                    hint,
                })
            }
        };
        if n > 0 && !n.is_multiple_of(self.unrolls) {
            return Err(IntrinsicError::Config(format!(
                "a transition batch of {n} transitions cannot be {} unrolls of equal length \
                 (set unrolls to the number of unrolls, 1 for one sequence)",
                self.unrolls
            )));
        }
        let per_obs = "transitions x view x view x channels";
        shape("obs", self.obs.len(), n * self.obs_len(), per_obs)?;
        shape("next_obs", self.next_obs.len(), n * self.obs_len(), per_obs)?;
        shape("effective", self.effective.len(), n, "one per action")?;
        shape(
            "next_state_key",
            self.next_state_key.len(),
            n,
            "one per action",
        )?;
        shape(
            "episodic_count",
            self.episodic_count.len(),
            n,
            "one per action",
        )?;
        shape("done", self.done.len(), n, "one per action")?;
        if self.goal_reached.is_empty() {
            return Ok(());
        }
        shape(
            "goal_reached",
            self.goal_reached.len(),
            n,
            "one per action, or none",
        )
    }
}

/// Losses of a learnt method's last [`IntrinsicReward::update`] (absent for counts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntrinsicLosses {
    /// RIDE's forward-model loss, RND's predictor loss.
    pub forward: Option<f32>,
    /// RIDE's inverse-model loss.
    pub inverse: Option<f32>,
}

/// An intrinsic reward `r^i(s_t, a_t, s_{t+1})` (thesis 3.3).
pub trait IntrinsicReward: Checkpoint + Send {
    /// The method's name (`dowham`, `count`, `rnd`, `ride`).
    fn name(&self) -> &'static str;

    /// Observes the batch (updating counts over training) and returns one unscaled bonus per
    /// transition.
    fn rewards(&mut self, batch: &TransitionBatch<'_>) -> Result<Vec<f32>, IntrinsicError>;

    /// Trains the method's models on the batch (no-op for counts).
    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<IntrinsicLosses, IntrinsicError> {
        batch.check()?;
        Ok(IntrinsicLosses::default())
    }
}

/// Which intrinsic reward a run uses, with its coefficient. In TOML:
/// `[intrinsic] method = "dowham"` plus the method's fields (`coef = 0.05`, ...).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase")]
pub enum IntrinsicConfig {
    /// No intrinsic reward (plain IMPALA).
    #[default]
    None,
    /// DoWhaM (thesis 3.4).
    Dowham(DowhamConfig),
    /// COUNT.
    Count(CountConfig),
    /// RND.
    Rnd(RndConfig),
    /// RIDE.
    Ride(RideConfig),
    /// AMIGo (teacher goals; the environments ask a [`SharedTeacher`] for them).
    Amigo(AmigoConfig),
}

impl IntrinsicConfig {
    /// `beta`, the weight of the bonus in the reward (0 for none).
    pub fn coef(&self) -> f32 {
        match self {
            IntrinsicConfig::None => 0.0,
            IntrinsicConfig::Dowham(c) => c.coef,
            IntrinsicConfig::Count(c) => c.coef,
            IntrinsicConfig::Rnd(c) => c.coef,
            IntrinsicConfig::Ride(c) => c.coef,
            IntrinsicConfig::Amigo(c) => c.student_coef,
        }
    }

    /// The method's name, `none` for none.
    pub fn name(&self) -> &'static str {
        match self {
            IntrinsicConfig::None => "none",
            IntrinsicConfig::Dowham(_) => "dowham",
            IntrinsicConfig::Count(_) => "count",
            IntrinsicConfig::Rnd(_) => "rnd",
            IntrinsicConfig::Ride(_) => "ride",
            IntrinsicConfig::Amigo(_) => "amigo",
        }
    }

    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), IntrinsicError> {
        let c = self.coef();
        if !c.is_finite() || c < 0.0 {
            return Err(IntrinsicError::Config(format!(
                "coef must be a finite number >= 0, got {c}"
            )));
        }
        match self {
            IntrinsicConfig::Dowham(d) => d.validate(),
            IntrinsicConfig::Rnd(r) => r.validate(),
            IntrinsicConfig::Ride(r) => r.validate(),
            IntrinsicConfig::Amigo(a) => a.validate(),
            _ => Ok(()),
        }
    }

    /// The method for `actions` discrete actions and `grid` views, its
    /// networks (if any) initialised from `seed`; `None` for [`IntrinsicConfig::None`].
    pub fn build(
        &self,
        actions: usize,
        grid: GridView,
        seed: u64,
    ) -> Result<Option<Box<dyn IntrinsicReward>>, IntrinsicError> {
        self.validate()?;
        Ok(match self {
            IntrinsicConfig::None => None,
            IntrinsicConfig::Dowham(c) => Some(Box::new(Dowham::new(c.clone(), actions)?)),
            IntrinsicConfig::Count(_) => Some(Box::new(Count::new())),
            IntrinsicConfig::Rnd(c) => Some(Box::new(Rnd::new(c.clone(), grid, seed)?)),
            IntrinsicConfig::Ride(c) => Some(Box::new(Ride::new(c.clone(), actions, grid, seed)?)),
            IntrinsicConfig::Amigo(c) => {
                Some(Box::new(Amigo::new(SharedTeacher::new(c.clone(), seed)?)))
            }
        })
    }
}

/// The episodic state count `N^tau(s)` of one episode (thesis eq. 3.4; RIDE's `1/sqrt(N_ep)`):
/// visits of each full state since the episode began, the first state included.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodicCounts {
    counts: HashMap<u64, u32>,
}

impl EpisodicCounts {
    /// Starts a new episode whose first state has key `first`.
    pub fn reset(&mut self, first: u64) {
        self.counts.clear();
        self.counts.insert(first, 1);
    }

    /// Counts a visit of `key` and returns its visits so far, this one included.
    pub fn visit(&mut self, key: u64) -> u32 {
        let n = self.counts.entry(key).or_insert(0);
        *n += 1;
        *n
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Owned storage for a hand-made [`TransitionBatch`] of 7x7 views.
    pub(crate) struct Owned {
        pub obs: Vec<u8>,
        pub actions: Vec<u32>,
        pub next_obs: Vec<u8>,
        pub effective: Vec<bool>,
        pub keys: Vec<u64>,
        pub episodic: Vec<u32>,
        pub done: Vec<bool>,
    }

    impl Owned {
        /// Transitions with blank views, given actions, effective flags, keys and episodic
        /// counts.
        pub fn new(actions: &[u32], effective: &[bool], keys: &[u64], episodic: &[u32]) -> Owned {
            let n = actions.len();
            Owned {
                obs: vec![0; n * 147],
                actions: actions.to_vec(),
                next_obs: vec![0; n * 147],
                effective: effective.to_vec(),
                keys: keys.to_vec(),
                episodic: episodic.to_vec(),
                done: vec![false; n],
            }
        }

        pub fn batch(&self) -> TransitionBatch<'_> {
            TransitionBatch {
                grid: GridView::MINIGRID,
                obs: &self.obs,
                actions: &self.actions,
                next_obs: &self.next_obs,
                effective: &self.effective,
                next_state_key: &self.keys,
                episodic_count: &self.episodic,
                done: &self.done,
                goal_reached: &[],
                unrolls: 1,
            }
        }
    }

    #[test]
    fn batch_shape_errors_name_the_field() {
        let mut o = Owned::new(&[0, 1], &[true, false], &[1, 2], &[1, 1]);
        o.keys.pop();
        let e = o.batch().check().unwrap_err();
        assert!(e.to_string().contains("next_state_key"), "{e}");
    }

    #[test]
    fn a_batch_is_whole_unrolls_and_the_losses_scale_by_their_length() {
        let o = Owned::new(&[0, 1, 2, 3], &[true; 4], &[1, 2, 3, 4], &[1; 4]);
        let b = TransitionBatch {
            unrolls: 2,
            ..o.batch()
        };
        assert!(b.check().is_ok());
        assert_eq!(b.steps_per_unroll(), 2);
        assert_eq!(o.batch().steps_per_unroll(), 4);
        for unrolls in [0, 3] {
            let e = TransitionBatch {
                unrolls,
                ..o.batch()
            }
            .check()
            .unwrap_err();
            assert!(e.to_string().contains("unrolls of equal length"), "{e}");
        }
    }

    #[test]
    fn episodic_counts_include_the_first_state_and_reset() {
        let mut c = EpisodicCounts::default();
        c.reset(7);
        assert_eq!(c.visit(7), 2);
        assert_eq!(c.visit(8), 1);
        c.reset(8);
        assert_eq!(c.visit(7), 1);
        assert_eq!(c.visit(8), 2);
    }

    #[test]
    fn config_reads_toml_with_defaults_and_rejects_unknown_fields() {
        let c: IntrinsicConfig = toml::from_str("method = \"dowham\"").unwrap();
        assert_eq!(c.coef(), 0.05);
        let c: IntrinsicConfig = toml::from_str("method = \"ride\"\ncoef = 0.1").unwrap();
        assert_eq!(c.coef(), 0.1);
        assert!(toml::from_str::<IntrinsicConfig>("method = \"count\"\ncoeff = 1.0").is_err());
        assert!(toml::from_str::<IntrinsicConfig>("method = \"nope\"").is_err());
    }
}
