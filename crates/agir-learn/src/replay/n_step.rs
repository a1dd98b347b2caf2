//! n-step returns (Sutton 1988; Watkins 1989; used by Rainbow, Hessel et al. 2018, sec. 2).
//!
//! The n-step target of a transition at time t is
//! `G_t = r_t + d_t r_{t+1} + d_t d_{t+1} r_{t+2} + ... + (d_t ... d_{t+n-1}) v_{t+n}`
//! where `d_t = gamma` while the episode goes on and `d_t = 0` on a terminated step. A truncated
//! step (time limit) ends the window without zeroing the discount: the state after it still has
//! a value, so the target bootstraps from it.

use super::ReplayError;
use serde::{Deserialize, Serialize};

/// The horizon and discount of the returns a buffer samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NStep {
    /// Number of rewards summed before bootstrapping (1 = the one-step DQN target; Rainbow
    /// uses 3).
    pub n: usize,
    /// Discount per step, in [0, 1].
    pub gamma: f32,
}

impl NStep {
    /// The one-step target with discount `gamma`.
    pub const fn one_step(gamma: f32) -> NStep {
        NStep { n: 1, gamma }
    }

    /// Checks `n >= 1` and `gamma` in [0, 1].
    pub fn validate(&self) -> Result<(), ReplayError> {
        if self.n == 0 {
            return Err(ReplayError::ZeroNStep);
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(ReplayError::InvalidGamma { gamma: self.gamma });
        }
        Ok(())
    }
}

/// The n-step return `r_0 + d_0 (r_1 + d_1 (... (r_{n-1} + d_{n-1} bootstrap)))`, with
/// `rewards_t[i] = r_{t+i}`, `discounts_t[i] = d_{t+i}` (gamma, or 0 where the episode
/// terminated) and `bootstrap` the value estimate of the state after the last reward.
///
/// This is rlax's `n_step_bootstrapped_returns` for one time step. The two slices must have the
/// same length, at least 1; the window length is that of the slices.
pub fn n_step_return(
    rewards_t: &[f32],
    discounts_t: &[f32],
    bootstrap: f32,
) -> Result<f32, ReplayError> {
    if rewards_t.len() != discounts_t.len() {
        return Err(ReplayError::WindowMismatch {
            rewards: rewards_t.len(),
            discounts: discounts_t.len(),
        });
    }
    if rewards_t.is_empty() {
        return Err(ReplayError::ZeroNStep);
    }
    Ok(rewards_t
        .iter()
        .zip(discounts_t)
        .rev()
        .fold(bootstrap, |g, (&r, &d)| r + d * g))
}

/// Accumulates an n-step window forward in time, one step at a time, without storing it:
/// after pushing `r_0, d_0, ..., r_{m-1}, d_{m-1}`, `reward` is the return without bootstrap and
/// `discount` the product `d_0 ... d_{m-1}` that multiplies the bootstrap value, so that
/// `reward + discount * bootstrap == n_step_return(rewards, discounts, bootstrap)` (up to
/// rounding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct NStepAccumulator {
    /// The discounted sum of the rewards pushed so far.
    pub reward: f32,
    /// The product of the discounts pushed so far.
    pub discount: f32,
}

impl NStepAccumulator {
    /// An empty window: no reward, discount 1.
    pub(crate) fn new() -> NStepAccumulator {
        NStepAccumulator {
            reward: 0.0,
            discount: 1.0,
        }
    }

    /// Adds one step: its reward, discounted by the steps before, then its own discount.
    pub(crate) fn push(&mut self, reward_t: f32, discount_t: f32) {
        self.reward += self.discount * reward_t;
        self.discount *= discount_t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hand_computed_three_step_return() {
        // 1 + 0.9 * (2 + 0.9 * (3 + 0.9 * 10)) = 1 + 0.9 * (2 + 0.9 * 12) = 1 + 0.9 * 12.8
        let g = n_step_return(&[1.0, 2.0, 3.0], &[0.9, 0.9, 0.9], 10.0).unwrap();
        assert!((g - 12.52).abs() < 1e-5, "{g}");
    }

    #[test]
    fn termination_cuts_the_bootstrap() {
        let g = n_step_return(&[1.0, 2.0], &[0.5, 0.0], 100.0).unwrap();
        assert_eq!(g, 2.0);
    }

    #[test]
    fn one_step_is_the_dqn_target() {
        assert_eq!(n_step_return(&[1.0], &[0.5], 4.0).unwrap(), 3.0);
    }

    #[test]
    fn shape_checks() {
        assert!(matches!(
            n_step_return(&[1.0, 2.0], &[0.5], 0.0),
            Err(ReplayError::WindowMismatch { .. })
        ));
        assert_eq!(n_step_return(&[], &[], 0.0), Err(ReplayError::ZeroNStep));
    }

    #[test]
    fn n_step_config_is_validated() {
        assert_eq!(
            NStep { n: 0, gamma: 0.9 }.validate(),
            Err(ReplayError::ZeroNStep)
        );
        for gamma in [-0.1, 1.5, f32::NAN] {
            assert!(matches!(
                NStep { n: 1, gamma }.validate(),
                Err(ReplayError::InvalidGamma { .. })
            ));
        }
        assert!(NStep { n: 3, gamma: 1.0 }.validate().is_ok());
    }

    proptest! {
        // Failures are reported, not saved beside the sources.
        #![proptest_config(ProptestConfig {
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        #[test]
        fn forward_accumulation_matches_the_backward_recursion(
            steps in proptest::collection::vec((-10.0f32..10.0, 0.0f32..=1.0), 1..12),
            bootstrap in -10.0f32..10.0,
        ) {
            let (rewards, discounts): (Vec<f32>, Vec<f32>) = steps.into_iter().unzip();
            let mut acc = NStepAccumulator::new();
            for (&r, &d) in rewards.iter().zip(&discounts) {
                acc.push(r, d);
            }
            let g = n_step_return(&rewards, &discounts, bootstrap).unwrap();
            prop_assert!((acc.reward + acc.discount * bootstrap - g).abs() < 1e-3);
        }
    }
}
