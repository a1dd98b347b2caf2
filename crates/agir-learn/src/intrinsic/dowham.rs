//! DoWhaM, "Don't Do What Doesn't Matter" (Seurin et al. IJCAI'21; thesis 3.4, eq. 3.1-3.4).
//!
//! Global counts over all of training of how often each action was used, `U(a)` (eq. 3.1), and
//! how often it changed the state, `I(a)` (eq. 3.2). The usefulness bonus of an action,
//! `B(a)` (eq. 3.3), is 1 for an action that has never been effective and falls to 0 for one
//! that always is; it is paid only on effective steps and divided by the square root of the
//! episodic count of the state reached (eq. 3.4):
//!
//! ```text
//! r^i(s_t, a_t, s_{t+1}) = B(a_t) / sqrt(N^tau(s_{t+1}))   if s_{t+1} != s_t, else 0
//! ```
//!
//! Decisions where the thesis and the authors' code (`action_shift.py`, prior-art table A2)
//! differ:
//!
//! - **Decay.** [`UsefulnessDecay::Thesis`] is eq. 3.3, `(eta^(1 - I/U) - 1) / (eta - 1)`;
//!   [`UsefulnessDecay::Code`] is the code's `exp(-kappa I/U)`, forced to 0 when `I = U`. With
//!   `eta = e^kappa` the two coincide up to `O(e^-kappa)`:
//!   `(e^kappa e^(-kappa r) - 1)/(e^kappa - 1) = (e^(-kappa r) - e^-kappa)/(1 - e^-kappa)`.
//!   The default preset is the thesis form with `eta = e^4 ~= 54.6`, i.e. the code's
//!   `kappa = 4`: the same curve, continuous at `I = U` without the special case.
//! - **Alignment.** The code indexed the action histogram by `batch["action"][:-1]` (the action
//!   that led *into* `s_t`) but multiplied by the count of `s_{t+1}`, crediting the transition
//!   after the useful one. Here the bonus goes to the transition `(s_t, a_t, s_{t+1})` itself,
//!   as eq. 3.4 writes it; no `legacy_lag` flag is offered.
//! - **Effective test.** The environment's `effective` feedback (agent position, direction,
//!   carried object or a grid cell changed), the code's oracle (`change_treshold = -1`).
//! - **Count order.** A batch's transitions are added to `U` and `I` before its bonuses are
//!   computed (so `U(a_t) >= 1` whenever `a_t` is scored). By default the counts never forget
//!   (the code's `FlatHisto`); `window > 0` keeps only the last `window` transitions (its
//!   `WindowedHisto`, `--histogram_length`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{IntrinsicError, IntrinsicReward, TransitionBatch};
use crate::checkpoint::{Checkpoint, CheckpointError};

/// The shape of the usefulness bonus `B` as a function of the ratio `I(a)/U(a)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "form", rename_all = "lowercase", deny_unknown_fields)]
pub enum UsefulnessDecay {
    /// Thesis eq. 3.3: `(eta^(1 - r) - 1) / (eta - 1)`, `eta > 0`, `eta != 1` (small eta:
    /// nearly `1 - r`; large eta: only rarely effective actions pay).
    Thesis {
        /// eta (xi in the thesis' typeset equation); `e^4` reproduces the code's kappa = 4.
        eta: f64,
    },
    /// The authors' code: `exp(-kappa r)`, and 0 when `r = 1`; `kappa = 0` gives `1 - r`.
    Code {
        /// kappa (`action_dist_decay_coef`, 4 in the code).
        kappa: f64,
    },
}

impl Default for UsefulnessDecay {
    fn default() -> Self {
        UsefulnessDecay::Thesis { eta: 4f64.exp() }
    }
}

impl UsefulnessDecay {
    /// `B` at ratio `r = I/U` in `[0, 1]`.
    pub fn bonus(&self, r: f64) -> f64 {
        let r = r.clamp(0.0, 1.0);
        match *self {
            UsefulnessDecay::Thesis { eta } => (eta.powf(1.0 - r) - 1.0) / (eta - 1.0),
            UsefulnessDecay::Code { kappa } => {
                if r >= 1.0 {
                    0.0
                } else if kappa == 0.0 {
                    1.0 - r
                } else {
                    (-kappa * r).exp()
                }
            }
        }
    }
}

/// DoWhaM's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DowhamConfig {
    /// beta, the weight of the bonus (0.05: the authors' MR-N12S10 runs).
    pub coef: f32,
    /// The shape of `B`.
    pub decay: UsefulnessDecay,
    /// Count only the last `window` transitions (0: all of training, the authors' setting).
    pub window: usize,
}

impl Default for DowhamConfig {
    fn default() -> Self {
        DowhamConfig {
            coef: 0.05,
            decay: UsefulnessDecay::default(),
            window: 0,
        }
    }
}

impl DowhamConfig {
    /// Checks the values, saying which is wrong.
    pub fn validate(&self) -> Result<(), IntrinsicError> {
        match self.decay {
            UsefulnessDecay::Thesis { eta }
                if !(eta.is_finite() && eta > 0.0 && (eta - 1.0).abs() > 1e-9) =>
            {
                Err(IntrinsicError::Config(format!(
                    "dowham eta must be > 0 and != 1 (e^4 ~= 54.6 matches the code), got {eta}"
                )))
            }
            UsefulnessDecay::Code { kappa } if !(kappa.is_finite() && kappa >= 0.0) => {
                Err(IntrinsicError::Config(format!(
                    "dowham kappa must be >= 0 (4 in the code), got {kappa}"
                )))
            }
            _ => Ok(()),
        }
    }
}

/// The usage and effectiveness counts of eq. 3.1-3.2, per action.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ActionCounts {
    /// `U(a)`: times each action was used.
    pub used: Vec<u64>,
    /// `I(a)`: times each action changed the state.
    pub effective: Vec<u64>,
}

impl ActionCounts {
    /// `I(a) / U(a)`, 0 for an action never used.
    pub fn ratio(&self, a: usize) -> f64 {
        match self.used[a] {
            0 => 0.0,
            u => self.effective[a] as f64 / u as f64,
        }
    }
}

/// The DoWhaM bonus of one transition (eq. 3.4), from the counts already including it:
/// `B(I/U) / sqrt(N^tau(s_{t+1}))` when `effective`, else 0.
pub fn dowham_bonus(
    decay: &UsefulnessDecay,
    used: u64,
    effective_uses: u64,
    effective: bool,
    episodic_count: u32,
) -> f64 {
    if !effective || used == 0 {
        return 0.0;
    }
    let b = decay.bonus(effective_uses as f64 / used as f64);
    b / f64::from(episodic_count.max(1)).sqrt()
}

/// DoWhaM: the counts and the bonus.
#[derive(Clone, Debug)]
pub struct Dowham {
    cfg: DowhamConfig,
    counts: ActionCounts,
    /// The transitions inside the window, oldest first (empty without a window).
    recent: std::collections::VecDeque<(u32, bool)>,
}

impl Dowham {
    /// DoWhaM over `actions` discrete actions, with zero counts.
    pub fn new(cfg: DowhamConfig, actions: usize) -> Result<Dowham, IntrinsicError> {
        cfg.validate()?;
        Ok(Dowham {
            cfg,
            counts: ActionCounts {
                used: vec![0; actions],
                effective: vec![0; actions],
            },
            recent: std::collections::VecDeque::new(),
        })
    }

    /// The counts so far (for the U/I bar charts of thesis Fig. 3.9).
    pub fn counts(&self) -> &ActionCounts {
        &self.counts
    }
}

impl IntrinsicReward for Dowham {
    fn name(&self) -> &'static str {
        "dowham"
    }

    fn rewards(&mut self, batch: &TransitionBatch<'_>) -> Result<Vec<f32>, IntrinsicError> {
        batch.check()?;
        let actions = self.counts.used.len();
        if let Some(&a) = batch.actions.iter().find(|&&a| a as usize >= actions) {
            return Err(IntrinsicError::Action { action: a, actions });
        }
        for (&a, &e) in batch.actions.iter().zip(batch.effective) {
            self.counts.used[a as usize] += 1;
            self.counts.effective[a as usize] += u64::from(e);
            if self.cfg.window > 0 {
                self.recent.push_back((a, e));
                if self.recent.len() > self.cfg.window {
                    if let Some((old, was)) = self.recent.pop_front() {
                        self.counts.used[old as usize] -= 1;
                        self.counts.effective[old as usize] -= u64::from(was);
                    }
                }
            }
        }
        Ok((0..batch.len())
            .map(|i| {
                let a = batch.actions[i] as usize;
                dowham_bonus(
                    &self.cfg.decay,
                    self.counts.used[a],
                    self.counts.effective[a],
                    batch.effective[i],
                    batch.episodic_count[i],
                ) as f32
            })
            .collect())
    }
}

/// DoWhaM's checkpoint (`dowham.json`): the action counts and the recent uses.
#[derive(Serialize, Deserialize)]
struct Saved {
    used: Vec<u64>,
    effective: Vec<u64>,
    #[serde(default)]
    recent: std::collections::VecDeque<(u32, bool)>,
}

impl Checkpoint for Dowham {
    fn save_checkpoint(&self, dir: &Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|e| CheckpointError::io("create", dir, e))?;
        let saved = Saved {
            used: self.counts.used.clone(),
            effective: self.counts.effective.clone(),
            recent: self.recent.clone(),
        };
        crate::checkpoint::write_json(&dir.join("dowham.json"), &saved)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        let p = dir.join("dowham.json");
        let saved: Saved = crate::checkpoint::read_json(&p)?;
        let counts = ActionCounts {
            used: saved.used,
            effective: saved.effective,
        };
        if counts.used.len() != self.counts.used.len() {
            return Err(CheckpointError::Mismatch(format!(
                "{} counts {} actions, this run has {}: resume with the same environment",
                p.display(),
                counts.used.len(),
                self.counts.used.len()
            )));
        }
        self.counts = counts;
        self.recent = saved.recent;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::Owned;
    use super::*;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-6, "{a} != {b}");
    }

    #[test]
    fn usefulness_bonus_by_hand() {
        // eta = 4: B(r) = (4^(1-r) - 1) / 3.
        let d = UsefulnessDecay::Thesis { eta: 4.0 };
        close(d.bonus(0.0), 1.0); // (4 - 1) / 3
        close(d.bonus(0.5), 1.0 / 3.0); // (2 - 1) / 3
        close(d.bonus(1.0), 0.0); // (1 - 1) / 3
                                  // The code's form: exp(-kappa r), 0 at r = 1.
        let c = UsefulnessDecay::Code { kappa: 4.0 };
        close(c.bonus(0.0), 1.0);
        close(c.bonus(0.25), (-1f64).exp());
        close(c.bonus(1.0), 0.0);
        close(UsefulnessDecay::Code { kappa: 0.0 }.bonus(0.25), 0.75);
    }

    #[test]
    fn eta_e_to_the_kappa_matches_the_code_form() {
        let t = UsefulnessDecay::Thesis { eta: 4f64.exp() };
        let c = UsefulnessDecay::Code { kappa: 4.0 };
        for i in 0..=100 {
            let r = f64::from(i) / 100.0;
            // They differ by at most e^-4 / (1 - e^-4) ~ 0.019.
            assert!((t.bonus(r) - c.bonus(r)).abs() < 0.02, "r = {r}");
        }
    }

    #[test]
    fn bonus_from_counts_is_zero_on_ineffective_steps_and_decays_episodically() {
        let d = UsefulnessDecay::Thesis { eta: 4.0 };
        // U = 4, I = 2: r = 0.5, B = 1/3.
        close(dowham_bonus(&d, 4, 2, true, 1), 1.0 / 3.0);
        close(dowham_bonus(&d, 4, 2, false, 1), 0.0);
        // Fourth visit of s_{t+1} in the episode: B / sqrt(4) = 1/6.
        close(dowham_bonus(&d, 4, 2, true, 4), 1.0 / 6.0);
        // An action that always changes the state earns nothing.
        close(dowham_bonus(&d, 10, 10, true, 1), 0.0);
    }

    #[test]
    fn batch_updates_counts_before_scoring() {
        let cfg = DowhamConfig {
            coef: 0.05,
            decay: UsefulnessDecay::Thesis { eta: 4.0 },
            window: 0,
        };
        let mut m = Dowham::new(cfg, 7).unwrap();
        // Action 3 (pickup) used 4 times, effective once; action 2 (forward) effective twice.
        let o = Owned::new(
            &[3, 3, 3, 3, 2, 2],
            &[false, false, false, true, true, true],
            &[1, 1, 1, 2, 3, 4],
            &[1, 2, 3, 1, 1, 4],
        );
        let r = m.rewards(&o.batch()).unwrap();
        assert_eq!(m.counts().used[3], 4);
        assert_eq!(m.counts().effective[3], 1);
        // Pickup: r = 1/4, B = (4^0.75 - 1)/3 ~= 0.60947; N = 1.
        let b = (4f64.powf(0.75) - 1.0) / 3.0;
        let want = [0.0, 0.0, 0.0, b, 0.0, 0.0];
        for (x, y) in r.iter().zip(want) {
            close(f64::from(*x), y);
        }
        // A rarely effective action now pays more than forward did.
        let o2 = Owned::new(&[3], &[true], &[5], &[1]);
        let r2 = m.rewards(&o2.batch()).unwrap();
        assert!(r2[0] > 0.3, "{r2:?}");
    }

    #[test]
    fn a_window_forgets_the_oldest_transitions() {
        let cfg = DowhamConfig {
            window: 3,
            ..DowhamConfig::default()
        };
        let mut m = Dowham::new(cfg, 7).unwrap();
        // Pickup ineffective three times, then effective twice: the window holds the last 3.
        let o = Owned::new(
            &[3, 3, 3, 3, 3],
            &[false, false, false, true, true],
            &[1; 5],
            &[1; 5],
        );
        m.rewards(&o.batch()).unwrap();
        assert_eq!((m.counts().used[3], m.counts().effective[3]), (3, 2));
        let dir = std::env::temp_dir().join(format!("agir-dowham-w-{}", std::process::id()));
        m.save_checkpoint(&dir).unwrap();
        let mut n = Dowham::new(m.cfg.clone(), 7).unwrap();
        n.load_checkpoint(&dir).unwrap();
        let one = Owned::new(&[3], &[true], &[1], &[1]);
        // Both forget the same oldest (ineffective) use: U = 3, I = 3.
        n.rewards(&one.batch()).unwrap();
        m.rewards(&one.batch()).unwrap();
        assert_eq!(n.counts(), m.counts());
        assert_eq!((n.counts().used[3], n.counts().effective[3]), (3, 3));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn rejects_bad_actions_and_bad_eta() {
        let mut m = Dowham::new(DowhamConfig::default(), 3).unwrap();
        let o = Owned::new(&[5], &[true], &[1], &[1]);
        assert!(matches!(
            m.rewards(&o.batch()),
            Err(IntrinsicError::Action { action: 5, .. })
        ));
        let bad = DowhamConfig {
            decay: UsefulnessDecay::Thesis { eta: 1.0 },
            ..DowhamConfig::default()
        };
        assert!(Dowham::new(bad, 3).is_err());
    }

    #[test]
    fn counts_survive_a_checkpoint() {
        let dir = std::env::temp_dir().join(format!("agir-dowham-{}", std::process::id()));
        let mut m = Dowham::new(DowhamConfig::default(), 7).unwrap();
        let o = Owned::new(&[3, 2], &[true, false], &[1, 2], &[1, 1]);
        m.rewards(&o.batch()).unwrap();
        m.save_checkpoint(&dir).unwrap();
        let mut n = Dowham::new(DowhamConfig::default(), 7).unwrap();
        n.load_checkpoint(&dir).unwrap();
        assert_eq!(n.counts(), m.counts());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
