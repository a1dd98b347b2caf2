//! HIGhER's relabelling variants (thesis 4.4-4.6.3) as pure decisions: what an episode's end
//! turns into. Relabelling happens at the end of episodes that ended by picking a wrong object
//! (a goal was achieved), never after a time-out, and the original episode is always stored
//! too; the relabelled copy gets reward 1 on its final transition and 0 elsewhere.
//!
//! - `dqn`: no relabelling.
//! - `her`: the oracle's sentence for the picked object.
//! - `noisy:P`: the oracle goal with each of the four attributes, independently with
//!   probability `P`, redrawn uniformly from its whole value set (it may redraw the same value,
//!   as the prototype's `noisy_mission_one_threshold_text`), then rendered.
//! - `higher`: the learnt generator's sentence from the final state.
//! - `reward`: no relabelling; any pickup pays 0.25 per attribute the picked object shares with
//!   the instruction's (so the right object pays 1; thesis 4.6.3.1).
//!
//! Attributes are the environment's codes `[type, colour, shade, size]`; the environment
//! renders goals into sentences, the learner never needs the words.

use rand::Rng;
use thiserror::Error;

/// A relabelling method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// No relabelling (plain goal-conditioned DQN).
    Dqn,
    /// The oracle's description of the picked object (HER).
    Her,
    /// The oracle's description with each attribute redrawn with probability `p`.
    Noisy {
        /// Probability of redrawing each attribute, in [0, 1].
        p: f64,
    },
    /// The learnt instruction generator's sentence (HIGhER).
    Higher,
    /// Reward shaping by shared attributes, no relabelling.
    Reward,
}

/// A method name that is not one.
#[derive(Debug, Error, PartialEq, Eq)]
pub enum MethodError {
    /// An unknown name.
    #[error(
        "unknown method `{0}`: dqn, her, noisy:P (P in [0, 1], e.g. noisy:0.2), higher or reward"
    )]
    Unknown(String),
    /// `noisy:` with something other than a probability.
    #[error("noisy:{0}: the noise must be a probability in [0, 1], e.g. noisy:0.2")]
    Noise(String),
}

impl std::str::FromStr for Method {
    type Err = MethodError;

    fn from_str(s: &str) -> Result<Method, MethodError> {
        match s {
            "dqn" => Ok(Method::Dqn),
            "her" => Ok(Method::Her),
            "higher" => Ok(Method::Higher),
            "reward" => Ok(Method::Reward),
            _ => match s.strip_prefix("noisy:") {
                Some(p) => match p.parse::<f64>() {
                    Ok(v) if (0.0..=1.0).contains(&v) => Ok(Method::Noisy { p: v }),
                    _ => Err(MethodError::Noise(p.to_string())),
                },
                None => Err(MethodError::Unknown(s.to_string())),
            },
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Method::Dqn => f.write_str("dqn"),
            Method::Her => f.write_str("her"),
            Method::Noisy { p } => write!(f, "noisy:{p}"),
            Method::Higher => f.write_str("higher"),
            Method::Reward => f.write_str("reward"),
        }
    }
}

/// How an episode ended, as relabelling sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The instructed object (or an identical one) was picked.
    Success,
    /// Another object was picked: its attributes `[type, colour, shade, size]`.
    WrongPickup([u8; 4]),
    /// The step limit came first: nothing was achieved.
    TimeOut,
}

/// The goal a relabelled copy of the episode gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relabel {
    /// Attributes for the environment to render (`her`, `noisy:P`).
    Attributes([u8; 4]),
    /// The generator's sentence from the episode's final state (`higher`).
    Generated,
}

/// Values each attribute takes: 2 types (key 5, ball 6), 6 colours, 5 shades, 5 sizes.
pub const ATTRIBUTE_VALUES: [&[u8]; 4] = [
    &[5, 6],
    &[0, 1, 2, 3, 4, 5],
    &[0, 1, 2, 3, 4],
    &[0, 1, 2, 3, 4],
];

/// Whether and how `method` relabels an episode that ended as `ending`: `None` for successes,
/// time-outs, and the methods that never relabel.
pub fn relabel(method: Method, ending: Ending, rng: &mut impl Rng) -> Option<Relabel> {
    let Ending::WrongPickup(picked) = ending else {
        return None;
    };
    match method {
        Method::Dqn | Method::Reward => None,
        Method::Her => Some(Relabel::Attributes(picked)),
        Method::Noisy { p } => Some(Relabel::Attributes(noisy(picked, p, rng))),
        Method::Higher => Some(Relabel::Generated),
    }
}

/// `attributes` with each one, with probability `p`, redrawn uniformly from its value set.
pub fn noisy(attributes: [u8; 4], p: f64, rng: &mut impl Rng) -> [u8; 4] {
    let mut out = attributes;
    for (k, values) in ATTRIBUTE_VALUES.iter().enumerate() {
        if rng.random::<f64>() < p {
            out[k] = values[rng.random_range(0..values.len())];
        }
    }
    out
}

/// The `reward` method's pay for a pickup: 0.25 per attribute the picked object shares with
/// the instruction's target.
pub fn shared_attribute_reward(picked: [u8; 4], target: [u8; 4]) -> f64 {
    0.25 * picked.iter().zip(&target).filter(|(a, b)| a == b).count() as f64
}

/// The rewards of a relabelled copy of an episode of `len` transitions: 1 on the last, 0
/// before (the episode's terminal flags are unchanged).
pub fn relabelled_rewards(len: usize) -> Vec<f32> {
    let mut r = vec![0.0; len];
    if let Some(last) = r.last_mut() {
        *last = 1.0;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn only_wrong_pickups_are_relabelled_and_never_by_dqn_or_reward() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let picked = [6, 2, 1, 4];
        for m in [
            Method::Dqn,
            Method::Her,
            Method::Noisy { p: 0.5 },
            Method::Higher,
            Method::Reward,
        ] {
            assert_eq!(relabel(m, Ending::Success, &mut rng), None, "{m}");
            assert_eq!(
                relabel(m, Ending::TimeOut, &mut rng),
                None,
                "{m}: time-outs never"
            );
        }
        let wrong = Ending::WrongPickup(picked);
        assert_eq!(relabel(Method::Dqn, wrong, &mut rng), None);
        assert_eq!(relabel(Method::Reward, wrong, &mut rng), None);
        assert_eq!(
            relabel(Method::Her, wrong, &mut rng),
            Some(Relabel::Attributes(picked))
        );
        assert_eq!(
            relabel(Method::Higher, wrong, &mut rng),
            Some(Relabel::Generated)
        );
        assert_eq!(
            relabel(Method::Noisy { p: 0.0 }, wrong, &mut rng),
            Some(Relabel::Attributes(picked))
        );
        assert_eq!(relabelled_rewards(3), vec![0.0, 0.0, 1.0]);
        assert!(relabelled_rewards(0).is_empty());
    }

    #[test]
    fn noise_redraws_each_attribute_with_its_probability() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let picked = [5, 3, 2, 1];
        let n = 20_000;
        let mut changed = [0u32; 4];
        let mut whole_right = 0;
        for _ in 0..n {
            let o = noisy(picked, 0.2, &mut rng);
            for k in 0..4 {
                assert!(ATTRIBUTE_VALUES[k].contains(&o[k]));
                changed[k] += u32::from(o[k] != picked[k]);
            }
            whole_right += u32::from(o == picked);
        }
        // Redrawn with p = 0.2, a redraw keeps the value with probability 1/|values|.
        for (k, c) in changed.iter().enumerate() {
            let m = ATTRIBUTE_VALUES[k].len() as f64;
            let want = 0.2 * (1.0 - 1.0 / m);
            let got = f64::from(*c) / f64::from(n);
            assert!((got - want).abs() < 0.012, "attribute {k}: {got} vs {want}");
        }
        // At least the thesis' 0.8^4 = 0.41 of instructions stay whole (more: redraws repeat).
        assert!(f64::from(whole_right) / f64::from(n) > 0.41);
        assert_eq!(noisy(picked, 0.0, &mut rng), picked);
    }

    #[test]
    fn shared_attributes_pay_a_quarter_each() {
        assert_eq!(shared_attribute_reward([5, 1, 2, 3], [5, 1, 2, 3]), 1.0);
        assert_eq!(shared_attribute_reward([6, 1, 0, 3], [5, 1, 2, 3]), 0.5);
        assert_eq!(shared_attribute_reward([6, 0, 0, 0], [5, 1, 2, 3]), 0.0);
    }

    #[test]
    fn methods_parse_and_bad_names_say_what_is_accepted() {
        assert_eq!("noisy:0.2".parse::<Method>(), Ok(Method::Noisy { p: 0.2 }));
        assert_eq!("higher".parse::<Method>(), Ok(Method::Higher));
        assert_eq!(Method::Noisy { p: 0.4 }.to_string(), "noisy:0.4");
        let e = "hindsight".parse::<Method>().unwrap_err().to_string();
        assert!(
            e.contains("unknown method `hindsight`") && e.contains("noisy:P"),
            "{e}"
        );
        for bad in ["noisy:1.5", "noisy:x", "noisy:", "noisy:NaN"] {
            let e = bad.parse::<Method>().unwrap_err().to_string();
            assert!(e.contains("probability in [0, 1]"), "{bad}: {e}");
        }
    }
}
