//! What every algorithm's config check shares: every problem reported at once (linfa's
//! `check()`), and the size limits that keep a typo from becoming a 70 GB allocation.

/// The widest layer a config may ask for: a 4096-wide LSTM core already needs about 2.5 GiB
/// with its gradients and optimiser state; the papers use 1024.
pub const MAX_WIDTH: usize = 4096;

/// GiB a network of layers `width` wide needs, roughly: an LSTM core (8 w^2 weights) and two
/// fully connected layers (2 w^2), with gradients and two optimiser moments (x 4), in f32.
pub fn width_gib(width: usize) -> f64 {
    let w = width as f64;
    10.0 * w * w * 4.0 * 4.0 / f64::from(1u32 << 30)
}

/// The most transitions one learner batch may hold (IMPALA's `unroll_length x batch_size`,
/// PPO's `num_steps x num_envs`): the papers' are 3,200 and 2,048; 2^20 with a 1024-wide
/// network already keeps several GiB of activations for the backward pass.
pub const MAX_BATCH_TRANSITIONS: usize = 1 << 20;

/// The check of a learner batch of `steps x envs` transitions (`what` names the two fields),
/// with its overflow-free product.
pub fn batch_fits(steps: usize, envs: usize, what: &str) -> Result<(), String> {
    match steps.checked_mul(envs) {
        Some(n) if n <= MAX_BATCH_TRANSITIONS => Ok(()),
        _ => Err(format!(
            "{what} = {steps} x {envs} transitions per learner batch is above the limit of \
             {MAX_BATCH_TRANSITIONS} (the papers': 3,200): make one of them smaller"
        )),
    }
}

/// The problems found in a config, in the order they were checked.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Problems(Vec<String>);

impl Problems {
    /// Records `problem` unless `ok`.
    pub fn require(&mut self, ok: bool, problem: &str) {
        if !ok {
            self.0.push(problem.to_string());
        }
    }

    /// Every problem, one per line (`Ok` when there is none).
    pub fn finish(self) -> Result<(), String> {
        match self.0.len() {
            0 => Ok(()),
            1 => Err(self.0[0].clone()),
            n => Err(format!("{n} problems:\n  - {}", self.0.join("\n  - "))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_batch_too_large_to_hold_is_refused_without_overflow() {
        assert_eq!(batch_fits(100, 32, "x"), Ok(()));
        let e = batch_fits(100_000, 100_000, "unroll_length x batch_size").unwrap_err();
        assert!(
            e.contains("unroll_length x batch_size = 100000 x 100000"),
            "{e}"
        );
        assert!(batch_fits(usize::MAX, 2, "x").is_err());
    }

    #[test]
    fn every_problem_is_reported() {
        let mut p = Problems::default();
        p.require(true, "fine");
        assert_eq!(p.clone().finish(), Ok(()));
        p.require(false, "lr must be > 0");
        assert_eq!(p.clone().finish(), Err("lr must be > 0".into()));
        p.require(false, "gamma must be in [0, 1]");
        let e = p.finish().unwrap_err();
        assert!(
            e.starts_with("2 problems") && e.contains("gamma") && e.contains("lr"),
            "{e}"
        );
        assert!(width_gib(MAX_WIDTH) < 3.0 && width_gib(100_000) > 1000.0);
    }
}
