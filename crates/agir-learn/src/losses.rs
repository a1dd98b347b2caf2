//! Losses as small functions over tensors: Huber and MSE for TD errors, masked binary
//! cross-entropy for the validity classifier, and the frontier loss of DQN-F (thesis eq. 2.1) with
//! the authors' batch variant.

use burn::tensor::activation::{log_sigmoid, relu};
use burn::tensor::{Bool, Tensor};

/// Huber (smooth L1) of `x` with threshold `delta`, elementwise.
pub fn huber<const D: usize>(x: Tensor<D>, delta: f32) -> Tensor<D> {
    let abs = x.clone().abs();
    let quadratic = abs.clone().clamp_max(delta);
    let linear = abs - quadratic.clone();
    quadratic.powf_scalar(2.0) * 0.5 + linear * delta
}

/// Squared error `x^2 / 2`, elementwise.
pub fn mse<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    x.powf_scalar(2.0) * 0.5
}

/// Binary cross-entropy with logits, elementwise: `-(y log s(z) + (1 - y) log(1 - s(z)))`.
pub fn bce_with_logits<const D: usize>(logits_t: Tensor<D>, labels_t: Tensor<D>) -> Tensor<D> {
    let log_p = log_sigmoid(logits_t.clone());
    let log_not_p = log_sigmoid(logits_t.neg());
    (labels_t.clone() * log_p + (labels_t.neg() + 1.0) * log_not_p).neg()
}

/// The frontier loss of DQN-F (thesis eq. 2.1 and Algorithm 1), per transition.
///
/// - `q_t`: Q-values `[B, A]` of the states;
/// - `q_taken_t`: `Q(s_t, a_t)`, `[B]`;
/// - `valid_t`: `[B, A]`, the actions the validity classifier considers valid (confident);
/// - `rejected_t`: `[B]`, 1 where the environment rejected `a_t` (then `a_t` is `a^-`), else 0.
///
/// For a rejected transition with a non-empty valid set, the loss is the squared hinge
/// `max(0, Q(s, a^-) - (min_{a valid} Q(s, a) - m))^2`: zero once the rejected action's value is
/// at least `m` below every valid action's. Algorithm 1 writes the condition as
/// `minQ_valid < Q(s, a^-) - m`, which would let violations smaller than `2m` pass; the hinge
/// applies the rule the text states ("below the one of each valid action, within a margin").
///
/// The gradient always pushes `Q(s, a^-)` down. With `raise_valid` it also pushes the smallest
/// valid value up, as the squared difference of Algorithm 1 does when differentiated through
/// both terms; without it the valid side is a constant and only the TD loss moves valid values
/// (agir's default: raising them feeds back through bootstrapped targets and inflates every
/// Q-value, measured on ForbiddenRooms as mean Q climbing to 1.0 with rewards at most 1).
pub fn frontier(
    q_t: Tensor<2>,
    q_taken_t: Tensor<1>,
    valid_t: Tensor<2, Bool>,
    rejected_t: Tensor<1>,
    margin: f32,
    raise_valid: bool,
) -> Tensor<1> {
    let q_t = if raise_valid { q_t } else { q_t.detach() };
    // Invalid actions never count as the smallest valid one; a row with no valid action gives
    // a huge minimum, hence no violation.
    let min_valid = q_t
        .mask_fill(valid_t.bool_not(), 1.0e9)
        .min_dim(1)
        .squeeze_dim::<1>(1);
    let violation = relu(q_taken_t - min_valid + margin);
    violation.powf_scalar(2.0) * rejected_t
}

/// The authors' batch variant of the frontier loss (`feedback_frontier_margin` in their code),
/// per transition, without a classifier.
///
/// Over a batch, the "good" transitions are those without feedback and the "bad" ones those
/// the environment rejected. Each bad `Q(s, a^-)` is pushed down to `min_good - m` and each good
/// `Q(s, a)` up to `max_bad + m`, where `min_good` and `max_bad` are the smallest good and the
/// largest bad taken-action values of the batch (constants, as targets). The authors regress
/// with smooth-L1; here the regression is one-sided (Huber of the hinge, threshold 1), so that
/// values already on the right side of the frontier are left to the TD loss. A batch with no
/// good or no bad transition gives zero.
///
/// - `q_taken_t`: `Q(s_t, a_t)`, `[B]`;
/// - `rejected_t`: `[B]`, 1 where the environment rejected `a_t`, else 0.
pub fn frontier_batch(q_taken_t: Tensor<1>, rejected_t: Tensor<1>, margin: f32) -> Tensor<1> {
    let q = q_taken_t.clone().detach();
    let bad = rejected_t.clone().greater_elem(0.5);
    let good_t = rejected_t.clone().neg() + 1.0;
    let min_good = q.clone().mask_fill(bad.clone(), 1.0e9).min();
    let max_bad = q.mask_fill(bad.bool_not(), -1.0e9).max();
    let down = huber(relu(q_taken_t.clone() - (min_good - margin)), 1.0) * rejected_t;
    let up = huber(relu((max_bad + margin) - q_taken_t), 1.0) * good_t;
    down + up
}

/// Stops a run whose loss is no longer a number: names the loss and the frame, and says what
/// usually causes it, instead of training on NaN for the rest of the budget.
pub fn check_finite(losses: &[(&str, f32)], frame: u64) -> Result<(), crate::TrainError> {
    check_finite_at(losses, &format!("frame {frame}"))
}

/// [`check_finite`] for learners counted in steps or games rather than frames: `at` says where
/// (`"step 120"`).
pub fn check_finite_at(losses: &[(&str, f32)], at: &str) -> Result<(), crate::TrainError> {
    match losses.iter().find(|(_, v)| !v.is_finite()) {
        None => Ok(()),
        Some((name, v)) => Err(crate::TrainError::Diverged {
            loss: name.to_string(),
            value: *v,
            at: at.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{cpu, to_vec};
    use burn::tensor::TensorData;

    fn t2(v: Vec<f32>, shape: [usize; 2], train: bool) -> Tensor<2> {
        Tensor::from_data(TensorData::new(v, shape), &cpu(train))
    }

    fn t1(v: Vec<f32>) -> Tensor<1> {
        let n = v.len();
        Tensor::from_data(TensorData::new(v, [n]), &cpu(true))
    }

    #[test]
    fn huber_is_quadratic_then_linear() {
        let x = t1(vec![-3.0, -0.5, 0.0, 0.5, 2.0]);
        let got = to_vec(huber(x, 1.0));
        let want = [2.5, 0.125, 0.0, 0.125, 1.5];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-6, "{got:?}");
        }
    }

    #[test]
    fn bce_matches_the_formula() {
        let got = to_vec(bce_with_logits(
            t1(vec![0.0, 2.0, -1.0]),
            t1(vec![1.0, 0.0, 1.0]),
        ));
        let s = |z: f32| 1.0 / (1.0 + (-z).exp());
        let want = [-(s(0.0).ln()), -((1.0 - s(2.0)).ln()), -(s(-1.0).ln())];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn frontier_values_on_a_hand_made_batch() {
        // Row 0: rejected a=2 with Q 0.9, valid {0, 1} with min 0.5: violation 0.9 - 0.5 + 0.1.
        // Row 1: rejected a=2 with Q 0.1, valid min 0.5: already 0.4 below, no loss.
        // Row 2: not rejected: no loss whatever the values.
        // Row 3: rejected but no action predicted valid: no loss.
        let q = t2(
            vec![0.5, 0.7, 0.9, 0.5, 0.8, 0.1, 0.0, 0.0, 5.0, 0.2, 0.3, 0.9],
            [4, 3],
            true,
        );
        let taken = t1(vec![0.9, 0.1, 5.0, 0.9]);
        let valid = t2(
            vec![1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            [4, 3],
            false,
        )
        .greater_elem(0.5);
        let rejected = t1(vec![1.0, 1.0, 0.0, 1.0]);
        let got = to_vec(frontier(q, taken, valid, rejected, 0.1, false));
        let want = [0.5f32 * 0.5, 0.0, 0.0, 0.0];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-5, "{got:?}");
        }
    }

    #[test]
    fn frontier_gradients_push_the_rejected_value_down_and_the_valid_minimum_up() {
        for raise_valid in [true, false] {
            let q = t2(vec![0.5, 0.7, 0.9], [1, 3], true).require_grad();
            let taken = q.clone().slice([0..1, 2..3]).reshape([1]);
            let valid = t2(vec![1.0, 1.0, 0.0], [1, 3], false).greater_elem(0.5);
            let loss = frontier(q.clone(), taken, valid, t1(vec![1.0]), 0.1, raise_valid).sum();
            let grads = loss.backward();
            let g = to_vec(q.grad(&grads).expect("q has a gradient"));
            assert!(g[2] > 0.0, "descending lowers Q(s, a-): {g:?}");
            if raise_valid {
                assert!(g[0] < 0.0, "descending raises the smallest valid Q: {g:?}");
            } else {
                assert_eq!(g[0], 0.0, "the valid side is a constant: {g:?}");
            }
            assert_eq!(g[1], 0.0, "other valid actions are untouched: {g:?}");
        }
    }

    #[test]
    fn batch_frontier_pushes_bad_below_good_and_good_above_bad() {
        // Good (no feedback) values 0.2 and 0.6, bad values 0.5 and 0.0; margin 0.1.
        let q = t1(vec![0.2, 0.6, 0.5, 0.0]).require_grad();
        let rejected = t1(vec![0.0, 0.0, 1.0, 1.0]);
        let per = frontier_batch(q.clone(), rejected, 0.1);
        let got = to_vec(per.clone());
        // min_good = 0.2: the bad 0.5 sits 0.4 above 0.2 - 0.1, the bad 0.0 is below it.
        // max_bad = 0.5: the good 0.2 sits 0.4 below 0.5 + 0.1, the good 0.6 is not.
        let want = [0.5f32 * 0.16, 0.0, 0.5 * 0.16, 0.0];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-5, "{got:?}");
        }
        let g = to_vec(q.grad(&per.sum().backward()).unwrap());
        assert!(g[0] < 0.0, "descending raises the low good value: {g:?}");
        assert!(g[2] > 0.0, "descending lowers the high bad value: {g:?}");
        assert_eq!((g[1], g[3]), (0.0, 0.0), "{g:?}");
    }

    #[test]
    fn batch_frontier_is_zero_without_both_kinds() {
        for rejected in [vec![0.0, 0.0], vec![1.0, 1.0]] {
            let got = to_vec(frontier_batch(t1(vec![0.3, -0.2]), t1(rejected), 0.1));
            assert_eq!(got, vec![0.0, 0.0]);
        }
    }
}
