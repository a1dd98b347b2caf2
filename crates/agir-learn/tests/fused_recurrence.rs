//! The fused LSTM and GRU operations against the cells composed from burn's tensor ops: equal
//! within 1e-5 on outputs, final states and every gradient (inputs, initial states, weights,
//! biases), over shapes, episode resets and padding masks.

use agir_learn::nn::{cpu, to_vec, LstmState, RecurrentConfig};
use burn::tensor::{Device, Tensor, TensorData};
use proptest::prelude::*;

fn t2(v: Vec<f32>, shape: [usize; 2], dev: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, shape), dev)
}

fn t3(v: Vec<f32>, shape: [usize; 3], dev: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(v, shape), dev)
}

/// Deterministic values in [-1.5, 1.5).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32 / (1u64 << 24) as f32) * 3.0 - 1.5
    }
    fn vec(&mut self, n: usize) -> Vec<f32> {
        (0..n).map(|_| self.next()).collect()
    }
    fn mask(&mut self, n: usize, p_one: f32) -> Vec<f32> {
        (0..n)
            .map(|_| {
                if (self.next() + 1.5) / 3.0 < p_one {
                    1.0
                } else {
                    0.0
                }
            })
            .collect()
    }
}

fn assert_close(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        let tol = 1e-5 * (1.0 + y.abs());
        assert!(
            (x - y).abs() <= tol,
            "{what}[{i}]: fused {x} vs composed {y}"
        );
    }
}

fn grad<const D: usize>(t: &Tensor<D>, grads: &burn::tensor::Gradients) -> Vec<f32> {
    t.grad(grads).map(to_vec).unwrap_or_default()
}

#[derive(Clone, Debug)]
struct Case {
    batch: usize,
    steps: usize,
    input: usize,
    hidden: usize,
    seed: u64,
    resets: bool,
    padding: bool,
}

fn cases() -> impl Strategy<Value = Case> {
    (
        1usize..5,
        1usize..9,
        1usize..6,
        1usize..9,
        any::<u64>(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(batch, steps, input, hidden, seed, resets, padding)| Case {
                batch,
                steps,
                input,
                hidden,
                seed,
                resets,
                padding,
            },
        )
}

fn check_lstm(c: &Case) {
    let dev = cpu(true);
    let cell = RecurrentConfig::new(c.input, c.hidden).init_lstm(&dev);
    let (b, t, n) = (c.batch, c.steps, c.hidden);
    let mut rng = Lcg(c.seed);
    let xs = rng.vec(b * t * c.input);
    let h0 = rng.vec(b * n);
    let c0 = rng.vec(b * n);
    let reset = c.resets.then(|| rng.mask(b * t, 0.3));
    let valid = c.padding.then(|| rng.mask(b * t, 0.7));
    // Weights of a loss reading every output and both final states.
    let w_out = rng.vec(b * t * n);
    let w_h = rng.vec(b * n);
    let w_c = rng.vec(b * n);

    let run = |fused: bool| {
        let x = t3(xs.clone(), [b, t, c.input], &dev).require_grad();
        let s = LstmState {
            h: t2(h0.clone(), [b, n], &dev).require_grad(),
            c: t2(c0.clone(), [b, n], &dev).require_grad(),
        };
        let r = reset.clone().map(|m| t2(m, [b, t], &dev));
        let v = valid.clone().map(|m| t2(m, [b, t], &dev));
        let (out, last) = if fused {
            match v {
                Some(v) => cell.forward_sequence_masked(x.clone(), s.clone(), r, v),
                None => cell.forward_sequence(x.clone(), s.clone(), r),
            }
        } else {
            cell.forward_sequence_composed(x.clone(), s.clone(), r, v)
        };
        let loss = (out.clone() * t3(w_out.clone(), [b, t, n], &dev)).sum()
            + (last.h.clone() * t2(w_h.clone(), [b, n], &dev)).sum()
            + (last.c.clone() * t2(w_c.clone(), [b, n], &dev)).sum();
        let grads = loss.backward();
        let mut values = vec![to_vec(out), to_vec(last.h), to_vec(last.c)];
        values.extend([
            grad(&x, &grads),
            grad(&s.h, &grads),
            grad(&s.c, &grads),
            grad(&cell.input.weight.val(), &grads),
            grad(&cell.input.bias.as_ref().unwrap().val(), &grads),
            grad(&cell.hidden.weight.val(), &grads),
            grad(&cell.hidden.bias.as_ref().unwrap().val(), &grads),
        ]);
        values
    };
    let names = [
        "outputs", "final h", "final c", "d xs", "d h0", "d c0", "d W_i", "d b_i", "d W_h", "d b_h",
    ];
    for ((f, r), name) in run(true).iter().zip(run(false)).zip(names) {
        assert!(!r.is_empty(), "{name}: composed reference has no value");
        assert_close(f, &r, name);
    }
}

fn check_gru(c: &Case) {
    let dev = cpu(true);
    let cell = RecurrentConfig::new(c.input, c.hidden).init_gru(&dev);
    let (b, t, n) = (c.batch, c.steps, c.hidden);
    let mut rng = Lcg(c.seed);
    let xs = rng.vec(b * t * c.input);
    let h0 = rng.vec(b * n);
    let reset = c.resets.then(|| rng.mask(b * t, 0.3));
    let w_out = rng.vec(b * t * n);
    let w_h = rng.vec(b * n);

    let run = |fused: bool| {
        let x = t3(xs.clone(), [b, t, c.input], &dev).require_grad();
        let h = t2(h0.clone(), [b, n], &dev).require_grad();
        let r = reset.clone().map(|m| t2(m, [b, t], &dev));
        let (out, last) = if fused {
            cell.forward_sequence(x.clone(), h.clone(), r)
        } else {
            cell.forward_sequence_composed(x.clone(), h.clone(), r)
        };
        let loss = (out.clone() * t3(w_out.clone(), [b, t, n], &dev)).sum()
            + (last.clone() * t2(w_h.clone(), [b, n], &dev)).sum();
        let grads = loss.backward();
        vec![
            to_vec(out),
            to_vec(last),
            grad(&x, &grads),
            grad(&h, &grads),
            grad(&cell.input.weight.val(), &grads),
            grad(&cell.input.bias.as_ref().unwrap().val(), &grads),
            grad(&cell.hidden.weight.val(), &grads),
            grad(&cell.hidden.bias.as_ref().unwrap().val(), &grads),
        ]
    };
    let names = [
        "outputs", "final h", "d xs", "d h0", "d W_i", "d b_i", "d W_h", "d b_h",
    ];
    for ((f, r), name) in run(true).iter().zip(run(false)).zip(names) {
        assert!(!r.is_empty(), "{name}: composed reference has no value");
        assert_close(f, &r, name);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn fused_lstm_equals_the_composed_cell(c in cases()) {
        check_lstm(&c);
    }

    #[test]
    fn fused_gru_equals_the_composed_cell(c in cases()) {
        check_gru(&c);
    }
}

#[test]
fn fused_lstm_at_impala_size_equals_the_composed_cell() {
    check_lstm(&Case {
        batch: 4,
        steps: 100,
        input: 16,
        hidden: 32,
        seed: 11,
        resets: true,
        padding: false,
    });
}

#[test]
fn fused_cells_run_without_autodiff() {
    // Actors and target networks use the plain backend: the fused op's Flex arm.
    let dev = cpu(false);
    let lstm = RecurrentConfig::new(3, 4).init_lstm(&dev);
    let xs = t3(Lcg(2).vec(2 * 5 * 3), [2, 5, 3], &dev);
    let s = lstm.zero_state(2);
    let (a, la) = lstm.forward_sequence(xs.clone(), s.clone(), None);
    let (b, lb) = lstm.forward_sequence_composed(xs.clone(), s, None, None);
    assert_close(&to_vec(a), &to_vec(b), "plain outputs");
    assert_close(&to_vec(la.c), &to_vec(lb.c), "plain final c");
    let gru = RecurrentConfig::new(3, 4).init_gru(&dev);
    let (a, _) = gru.forward_sequence(xs.clone(), gru.zero_state(2), None);
    let (b, _) = gru.forward_sequence_composed(xs, gru.zero_state(2), None);
    assert_close(&to_vec(a), &to_vec(b), "plain gru outputs");
}
