//! Multi-step return targets of actor-critic learners as pure functions over plain slices
//! (time index in the name: `r_t` is the reward of step `t`, `v_t` the value of the state the
//! step starts from, `discount_t` the discount applied after step `t`, 0 where an episode ends):
//!
//! - [`vtrace`]: IMPALA's off-policy corrected targets and policy-gradient advantages
//!   (Espeholt et al. 2018, "IMPALA", sec. 4.1, eq. 1 and the remark after Remark 1).
//! - [`gae`]: generalised advantage estimation (Schulman et al. 2016, "High-Dimensional
//!   Continuous Control Using Generalized Advantage Estimation", eq. 16), as PPO uses it.
//!
//! Every function checks the lengths of its inputs first and says which is wrong.

use thiserror::Error;

/// Inputs of a return computation that do not fit together.
#[derive(Debug, Error, PartialEq)]
pub enum ReturnsError {
    /// A slice has a different length from the rewards.
    #[error("`{name}` has {got} steps but `r_t` has {expected}: give one value per time step")]
    Length {
        /// Which input.
        name: &'static str,
        /// Its length.
        got: usize,
        /// The length of `r_t`.
        expected: usize,
    },
    /// A hyper-parameter is out of range.
    #[error("{0}")]
    Parameter(String),
}

fn check(name: &'static str, got: usize, expected: usize) -> Result<(), ReturnsError> {
    if got == expected {
        Ok(())
    } else {
        Err(ReturnsError::Length {
            name,
            got,
            expected,
        })
    }
}

/// The truncation levels of V-trace's importance weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VtraceClip {
    /// rho-bar: truncates the weight of the TD error (the fixed point's policy; 1 in IMPALA).
    pub rho_bar: f32,
    /// c-bar: truncates the trace (the contraction speed; 1 in IMPALA).
    pub c_bar: f32,
    /// Truncation of the weight of the policy-gradient advantage (IMPALA uses rho-bar again).
    pub pg_rho_bar: f32,
}

impl Default for VtraceClip {
    fn default() -> Self {
        VtraceClip {
            rho_bar: 1.0,
            c_bar: 1.0,
            pg_rho_bar: 1.0,
        }
    }
}

/// What [`vtrace`] returns, one value per time step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VtraceOutput {
    /// The value targets `v_s` (regress `V(x_s)` towards them).
    pub vs: Vec<f32>,
    /// The policy-gradient advantages `rho_s (r_s + gamma_s v_{s+1} - V(x_s))` with the
    /// truncated `rho_s = min(pg_rho_bar, pi/mu)`; multiply by `grad log pi(a_s|x_s)`.
    pub pg_advantages: Vec<f32>,
}

/// V-trace targets from log importance ratios `log_rho_t = log pi(a_t|x_t) - log mu(a_t|x_t)`
/// (target policy pi, behaviour policy mu), IMPALA (Espeholt et al. 2018) eq. 1:
///
/// ```text
/// delta_t = rho_t (r_t + discount_t V(x_{t+1}) - V(x_t)),   rho_t = min(rho_bar, e^log_rho_t)
/// v_t     = V(x_t) + delta_t + discount_t c_t (v_{t+1} - V(x_{t+1})),   c_t = min(c_bar, ...)
/// ```
///
/// computed backwards from `v_T = V(x_T) = bootstrap_value`. `v_t` holds `V(x_t)` for the `T`
/// steps, `bootstrap_value` the value of the state after the last one. The policy-gradient
/// advantage of step `t` is `min(pg_rho_bar, e^log_rho_t) (r_t + discount_t v_{t+1} - V(x_t))`
/// (sec. 4.2). With on-policy ratios (`log_rho = 0`) and `rho_bar, c_bar >= 1`, `v_t` is the
/// n-step bootstrapped return (TD(1)).
pub fn vtrace(
    log_rho_t: &[f32],
    discount_t: &[f32],
    r_t: &[f32],
    v_t: &[f32],
    bootstrap_value: f32,
    clip: VtraceClip,
) -> Result<VtraceOutput, ReturnsError> {
    let n = r_t.len();
    check("log_rho_t", log_rho_t.len(), n)?;
    check("discount_t", discount_t.len(), n)?;
    check("v_t", v_t.len(), n)?;
    if clip.rho_bar <= 0.0 || clip.c_bar <= 0.0 || clip.pg_rho_bar <= 0.0 {
        return Err(ReturnsError::Parameter(format!(
            "V-trace truncation levels must be > 0, got rho_bar {}, c_bar {}, pg_rho_bar {}",
            clip.rho_bar, clip.c_bar, clip.pg_rho_bar
        )));
    }
    let mut vs = vec![0.0f32; n];
    let mut pg = vec![0.0f32; n];
    // `acc` is v_{t+1} - V(x_{t+1}), zero beyond the unroll.
    let mut acc = 0.0f32;
    let mut v_tp1 = bootstrap_value;
    let mut vs_tp1 = bootstrap_value;
    for t in (0..n).rev() {
        let ratio = log_rho_t[t].exp();
        let rho = ratio.min(clip.rho_bar);
        let c = ratio.min(clip.c_bar);
        let delta = rho * (r_t[t] + discount_t[t] * v_tp1 - v_t[t]);
        acc = delta + discount_t[t] * c * acc;
        vs[t] = v_t[t] + acc;
        pg[t] = ratio.min(clip.pg_rho_bar) * (r_t[t] + discount_t[t] * vs_tp1 - v_t[t]);
        v_tp1 = v_t[t];
        vs_tp1 = vs[t];
    }
    Ok(VtraceOutput {
        vs,
        pg_advantages: pg,
    })
}

/// [`vtrace`] from the log-probabilities of the taken actions under the behaviour policy
/// (`mu`, what the actor sampled from) and the target policy (`pi`, the learner's current one).
pub fn vtrace_from_log_probs(
    behaviour_log_prob_t: &[f32],
    target_log_prob_t: &[f32],
    discount_t: &[f32],
    r_t: &[f32],
    v_t: &[f32],
    bootstrap_value: f32,
    clip: VtraceClip,
) -> Result<VtraceOutput, ReturnsError> {
    check(
        "behaviour_log_prob_t",
        behaviour_log_prob_t.len(),
        r_t.len(),
    )?;
    check("target_log_prob_t", target_log_prob_t.len(), r_t.len())?;
    let log_rho: Vec<f32> = target_log_prob_t
        .iter()
        .zip(behaviour_log_prob_t)
        .map(|(p, m)| p - m)
        .collect();
    vtrace(&log_rho, discount_t, r_t, v_t, bootstrap_value, clip)
}

/// What [`gae`] returns, one value per time step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GaeOutput {
    /// The advantages `A_t`.
    pub advantages: Vec<f32>,
    /// The value targets `A_t + V(x_t)` (PPO's returns).
    pub returns: Vec<f32>,
}

/// Generalised advantage estimation, Schulman et al. 2016 eq. 16:
///
/// ```text
/// delta_t = r_t + discount_t V(x_{t+1}) - V(x_t)
/// A_t     = delta_t + discount_t lambda A_{t+1}
/// ```
///
/// backwards from `A_T = 0` and `V(x_T) = bootstrap_value`; `discount_t` is `gamma` inside an
/// episode and 0 on the step that terminates it, which both cuts the bootstrap and the trace
/// there. `lambda = 1` gives the discounted return minus the value, `lambda = 0` the TD error.
pub fn gae(
    r_t: &[f32],
    discount_t: &[f32],
    v_t: &[f32],
    bootstrap_value: f32,
    lambda: f32,
) -> Result<GaeOutput, ReturnsError> {
    let n = r_t.len();
    check("discount_t", discount_t.len(), n)?;
    check("v_t", v_t.len(), n)?;
    if !(0.0..=1.0).contains(&lambda) {
        return Err(ReturnsError::Parameter(format!(
            "GAE lambda must be in [0, 1], got {lambda}"
        )));
    }
    let mut adv = vec![0.0f32; n];
    let mut acc = 0.0f32;
    let mut v_tp1 = bootstrap_value;
    for t in (0..n).rev() {
        let delta = r_t[t] + discount_t[t] * v_tp1 - v_t[t];
        acc = delta + discount_t[t] * lambda * acc;
        adv[t] = acc;
        v_tp1 = v_t[t];
    }
    let returns = adv.iter().zip(v_t).map(|(a, v)| a + v).collect();
    Ok(GaeOutput {
        advantages: adv,
        returns,
    })
}

/// The discounted bootstrapped return `G_t = r_t + discount_t G_{t+1}`, `G_T = bootstrap_value`
/// (the n-step return of every step to the end of the unroll).
pub fn discounted_returns(
    r_t: &[f32],
    discount_t: &[f32],
    bootstrap_value: f32,
) -> Result<Vec<f32>, ReturnsError> {
    check("discount_t", discount_t.len(), r_t.len())?;
    let mut g = bootstrap_value;
    let mut out = vec![0.0; r_t.len()];
    for t in (0..r_t.len()).rev() {
        g = r_t[t] + discount_t[t] * g;
        out[t] = g;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: &[f32], b: &[f32]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-4, "{a:?} != {b:?}");
        }
    }

    #[test]
    fn vtrace_by_hand() {
        // Two steps, gamma 0.9 throughout, r = [1, 2], V = [0.5, 1], bootstrap 2.
        // Ratios: e^0 = 1 at t=0; e^ln2 = 2 at t=1, truncated to rho = c = 1.
        // t=1: delta = 1 * (2 + 0.9*2 - 1) = 2.8; acc = 2.8; vs_1 = 1 + 2.8 = 3.8
        //      pg_1 = 1 * (2 + 0.9*2 - 1) = 2.8
        // t=0: delta = 1 * (1 + 0.9*1 - 0.5) = 1.4; acc = 1.4 + 0.9*1*2.8 = 3.92
        //      vs_0 = 0.5 + 3.92 = 4.42; pg_0 = 1 * (1 + 0.9*3.8 - 0.5) = 3.92
        let out = vtrace(
            &[0.0, 2f32.ln()],
            &[0.9, 0.9],
            &[1.0, 2.0],
            &[0.5, 1.0],
            2.0,
            VtraceClip::default(),
        )
        .unwrap();
        close(&out.vs, &[4.42, 3.8]);
        close(&out.pg_advantages, &[3.92, 2.8]);
    }

    #[test]
    fn vtrace_truncates_small_ratios_and_cuts_at_episode_ends() {
        // t=0 ratio 0.5 (rho = c = 0.5), episode ends after t=0 (discount 0).
        // r = [1, 1], V = [0, 0], bootstrap 10, gamma 0.5 at t=1.
        // t=1: delta = 1 * (1 + 0.5*10 - 0) = 6; vs_1 = 6; pg_1 = 6
        // t=0: delta = 0.5 * (1 + 0*0 - 0) = 0.5; acc = 0.5 + 0 = 0.5; vs_0 = 0.5
        //      pg_0 = 0.5 * (1 + 0 - 0) = 0.5
        let out = vtrace(
            &[0.5f32.ln(), 0.0],
            &[0.0, 0.5],
            &[1.0, 1.0],
            &[0.0, 0.0],
            10.0,
            VtraceClip::default(),
        )
        .unwrap();
        close(&out.vs, &[0.5, 6.0]);
        close(&out.pg_advantages, &[0.5, 6.0]);
    }

    #[test]
    fn gae_by_hand() {
        // r = [1, 0, 1], gamma 0.5, episode ends after t=1, V = [1, 2, 3], bootstrap 4,
        // lambda 0.5.
        // t=2: delta = 1 + 0.5*4 - 3 = 0; A_2 = 0
        // t=1: delta = 0 + 0*3 - 2 = -2; A_1 = -2 + 0 = -2
        // t=0: delta = 1 + 0.5*2 - 1 = 1; A_0 = 1 + 0.5*0.5*(-2) = 0.5
        let out = gae(
            &[1.0, 0.0, 1.0],
            &[0.5, 0.0, 0.5],
            &[1.0, 2.0, 3.0],
            4.0,
            0.5,
        )
        .unwrap();
        close(&out.advantages, &[0.5, -2.0, 0.0]);
        close(&out.returns, &[1.5, 0.0, 3.0]);
    }

    #[test]
    fn shape_and_parameter_errors() {
        let e = vtrace(
            &[0.0],
            &[0.9, 0.9],
            &[1.0, 1.0],
            &[0.0, 0.0],
            0.0,
            VtraceClip::default(),
        );
        assert_eq!(
            e.unwrap_err(),
            ReturnsError::Length {
                name: "log_rho_t",
                got: 1,
                expected: 2
            }
        );
        assert!(gae(&[1.0], &[0.9], &[0.0, 1.0], 0.0, 0.95).is_err());
        assert!(gae(&[1.0], &[0.9], &[0.0], 0.0, 1.5).is_err());
        let bad = VtraceClip {
            rho_bar: 0.0,
            ..VtraceClip::default()
        };
        assert!(vtrace(&[0.0], &[0.9], &[1.0], &[0.0], 0.0, bad).is_err());
    }

    fn steps() -> impl Strategy<Value = Vec<(f32, f32, f32, bool)>> {
        prop::collection::vec((-1f32..1.0, -2f32..2.0, -1f32..1.0, any::<bool>()), 1..20)
    }

    proptest! {
        #[test]
        fn on_policy_vtrace_is_the_n_step_return(s in steps(), boot in -2f32..2.0) {
            let r: Vec<f32> = s.iter().map(|x| x.0).collect();
            let v: Vec<f32> = s.iter().map(|x| x.1).collect();
            let d: Vec<f32> = s.iter().map(|x| if x.3 { 0.0 } else { 0.99 }).collect();
            let out = vtrace(&vec![0.0; r.len()], &d, &r, &v, boot, VtraceClip::default())
                .unwrap();
            let g = discounted_returns(&r, &d, boot).unwrap();
            for (a, b) in out.vs.iter().zip(&g) {
                prop_assert!((a - b).abs() < 1e-3, "{:?} vs {:?}", out.vs, g);
            }
            // The pg advantage is the one-step target on v_{s+1} minus the value.
            for t in 0..r.len() {
                let next = if t + 1 < r.len() { out.vs[t + 1] } else { boot };
                let want = r[t] + d[t] * next - v[t];
                prop_assert!((out.pg_advantages[t] - want).abs() < 1e-3);
            }
        }

        #[test]
        fn gae_lambda_one_is_return_minus_value(s in steps(), boot in -2f32..2.0) {
            let r: Vec<f32> = s.iter().map(|x| x.0).collect();
            let v: Vec<f32> = s.iter().map(|x| x.1).collect();
            let d: Vec<f32> = s.iter().map(|x| if x.3 { 0.0 } else { 0.9 }).collect();
            let out = gae(&r, &d, &v, boot, 1.0).unwrap();
            let g = discounted_returns(&r, &d, boot).unwrap();
            for t in 0..r.len() {
                prop_assert!((out.advantages[t] - (g[t] - v[t])).abs() < 1e-3);
                prop_assert!((out.returns[t] - g[t]).abs() < 1e-3);
            }
        }

        #[test]
        fn gae_lambda_zero_is_the_td_error(s in steps(), boot in -2f32..2.0) {
            let r: Vec<f32> = s.iter().map(|x| x.0).collect();
            let v: Vec<f32> = s.iter().map(|x| x.1).collect();
            let d: Vec<f32> = s.iter().map(|x| if x.3 { 0.0 } else { 0.9 }).collect();
            let out = gae(&r, &d, &v, boot, 0.0).unwrap();
            for t in 0..r.len() {
                let next = if t + 1 < r.len() { v[t + 1] } else { boot };
                prop_assert!((out.advantages[t] - (r[t] + d[t] * next - v[t])).abs() < 1e-4);
            }
        }

        #[test]
        fn vtrace_targets_shrink_towards_values_when_ratios_are_tiny(
            s in steps(), boot in -2f32..2.0
        ) {
            // rho -> 0: no TD error is applied, so v_s = V(x_s).
            let r: Vec<f32> = s.iter().map(|x| x.0).collect();
            let v: Vec<f32> = s.iter().map(|x| x.1).collect();
            let d = vec![0.99; r.len()];
            let out = vtrace(&vec![-30.0; r.len()], &d, &r, &v, boot, VtraceClip::default())
                .unwrap();
            for (a, b) in out.vs.iter().zip(&v) {
                prop_assert!((a - b).abs() < 1e-3);
            }
        }
    }
}
