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
pub fn batch_fits(steps: usize, envs: usize, what: &str) -> Result<(), ConfigError> {
    match steps.checked_mul(envs) {
        Some(n) if n <= MAX_BATCH_TRANSITIONS => Ok(()),
        _ => Err(ConfigError::new(format!(
            "{what} = {steps} x {envs} transitions per learner batch is above the limit of \
             {MAX_BATCH_TRANSITIONS} (the papers': 3,200): make one of them smaller"
        ))),
    }
}

/// Why a config was refused: every problem found, in the order they were checked, each saying
/// what the value should be.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", render(.problems))]
pub struct ConfigError {
    /// The problems, one sentence each.
    pub problems: Vec<String>,
}

impl ConfigError {
    /// A config refused for one reason.
    pub fn new(problem: impl Into<String>) -> ConfigError {
        ConfigError {
            problems: vec![problem.into()],
        }
    }

    /// A config file that is not valid TOML for the config's type (`what` names the type).
    pub fn toml(what: &str, e: impl std::fmt::Display) -> ConfigError {
        ConfigError::new(format!("not a valid {what} config: {e}"))
    }
}

/// One problem as it is, several as a count and one per line.
fn render(problems: &[String]) -> String {
    match problems.len() {
        1 => problems[0].clone(),
        n => format!("{n} problems:\n  - {}", problems.join("\n  - ")),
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

    /// Records the problem of a check that returned one (`batch_fits`, a part's `validate`).
    pub fn merge(&mut self, result: Result<(), ConfigError>) {
        if let Err(e) = result {
            self.0.extend(e.problems);
        }
    }

    /// Every problem at once (`Ok` when there is none).
    pub fn finish(self) -> Result<(), ConfigError> {
        match self.0.is_empty() {
            true => Ok(()),
            false => Err(ConfigError { problems: self.0 }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_batch_too_large_to_hold_is_refused_without_overflow() {
        assert_eq!(batch_fits(100, 32, "x"), Ok(()));
        let e = batch_fits(100_000, 100_000, "unroll_length x batch_size")
            .unwrap_err()
            .to_string();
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
        assert_eq!(p.clone().finish(), Err(ConfigError::new("lr must be > 0")));
        p.require(false, "gamma must be in [0, 1]");
        let e = p.finish().unwrap_err().to_string();
        assert!(
            e.starts_with("2 problems") && e.contains("gamma") && e.contains("lr"),
            "{e}"
        );
        assert!(width_gib(MAX_WIDTH) < 3.0 && width_gib(100_000) > 1000.0);
    }
}
