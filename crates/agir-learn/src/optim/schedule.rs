//! Learning-rate schedules as pure functions of training progress.

use serde::{Deserialize, Serialize};

/// How the learning rate moves from its base value over a run.
///
/// In TOML: `lr_schedule = { kind = "constant" }`, `{ kind = "linear", end = 0.0 }` (IMPALA's
/// decay to 0 over the frame budget), `{ kind = "cosine", end = 1e-5 }`; any of them may add
/// `warmup = 0.05`, a share of the run over which the rate rises linearly from 0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum LrSchedule {
    /// The base rate throughout (after the warm-up).
    Constant {
        /// Share of the run spent warming up.
        #[serde(default)]
        warmup: f64,
    },
    /// Linear from the base rate to `end` at the end of the run.
    Linear {
        /// The final rate.
        #[serde(default)]
        end: f64,
        /// Share of the run spent warming up.
        #[serde(default)]
        warmup: f64,
    },
    /// Half a cosine from the base rate to `end`.
    Cosine {
        /// The final rate.
        #[serde(default)]
        end: f64,
        /// Share of the run spent warming up.
        #[serde(default)]
        warmup: f64,
    },
}

impl Default for LrSchedule {
    fn default() -> Self {
        LrSchedule::Constant { warmup: 0.0 }
    }
}

impl LrSchedule {
    fn warmup(&self) -> f64 {
        match *self {
            LrSchedule::Constant { warmup }
            | LrSchedule::Linear { warmup, .. }
            | LrSchedule::Cosine { warmup, .. } => warmup,
        }
    }

    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), crate::config::ConfigError> {
        use crate::config::ConfigError;
        let w = self.warmup();
        if !(0.0..1.0).contains(&w) {
            return Err(ConfigError::new(format!(
                "lr_schedule.warmup must be in [0, 1), got {w}"
            )));
        }
        match *self {
            LrSchedule::Linear { end, .. } | LrSchedule::Cosine { end, .. } if end < 0.0 => Err(
                ConfigError::new(format!("lr_schedule.end must be >= 0, got {end}")),
            ),
            _ => Ok(()),
        }
    }

    /// The rate at `progress` (0 at the first step, 1 at the end of the run; clamped) for base
    /// rate `base`.
    pub fn lr(&self, base: f64, progress: f64) -> f64 {
        let p = progress.clamp(0.0, 1.0);
        let w = self.warmup();
        if w > 0.0 && p < w {
            return base * p / w;
        }
        // Progress of the decay phase, after the warm-up.
        let d = if w > 0.0 { (p - w) / (1.0 - w) } else { p };
        match *self {
            LrSchedule::Constant { .. } => base,
            LrSchedule::Linear { end, .. } => base + (end - base) * d,
            LrSchedule::Cosine { end, .. } => {
                end + (base - end) * 0.5 * (1.0 + (std::f64::consts::PI * d).cos())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_linear_and_cosine_hit_their_ends() {
        let c = LrSchedule::default();
        assert_eq!(c.lr(1e-3, 0.0), 1e-3);
        assert_eq!(c.lr(1e-3, 1.0), 1e-3);
        let l = LrSchedule::Linear {
            end: 0.0,
            warmup: 0.0,
        };
        assert_eq!(l.lr(1e-4, 0.0), 1e-4);
        assert!((l.lr(1e-4, 0.25) - 0.75e-4).abs() < 1e-15);
        assert_eq!(l.lr(1e-4, 1.0), 0.0);
        assert_eq!(l.lr(1e-4, 7.0), 0.0, "progress is clamped");
        let cos = LrSchedule::Cosine {
            end: 1e-5,
            warmup: 0.0,
        };
        assert!((cos.lr(1e-3, 0.5) - (1e-5 + (1e-3 - 1e-5) * 0.5)).abs() < 1e-15);
        assert!((cos.lr(1e-3, 1.0) - 1e-5).abs() < 1e-15);
    }

    #[test]
    fn warmup_rises_then_the_decay_starts() {
        let l = LrSchedule::Linear {
            end: 0.0,
            warmup: 0.2,
        };
        assert_eq!(l.lr(1.0, 0.0), 0.0);
        assert!((l.lr(1.0, 0.1) - 0.5).abs() < 1e-12);
        assert!((l.lr(1.0, 0.2) - 1.0).abs() < 1e-12);
        assert!((l.lr(1.0, 0.6) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn bad_values_are_named() {
        let bad = LrSchedule::Linear {
            end: -1.0,
            warmup: 0.0,
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("lr_schedule.end"));
        let bad = LrSchedule::Constant { warmup: 1.0 };
        assert!(bad.validate().unwrap_err().to_string().contains("warmup"));
    }

    #[test]
    fn toml_forms_parse() {
        #[derive(Deserialize)]
        struct W {
            lr_schedule: LrSchedule,
        }
        let w: W = toml::from_str("lr_schedule = { kind = \"linear\", end = 0.0 }").unwrap();
        assert_eq!(
            w.lr_schedule,
            LrSchedule::Linear {
                end: 0.0,
                warmup: 0.0
            }
        );
        assert!(toml::from_str::<W>("lr_schedule = { kind = \"step\" }").is_err());
    }
}
