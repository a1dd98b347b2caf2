//! Recurrent cells, sequence encoder and attention pooling: shapes, the gate equations against
//! hand computations, unrolls with resets, gradient flow and a tiny learning task.

use agir_learn::nn::{
    cpu, to_vec, AttentionPoolingConfig, GruCell, LstmCell, LstmState, RecurrentConfig,
    SequenceEncoder, SequenceEncoderConfig,
};
use burn::module::{Module, ModuleVisitor, Param};
use burn::nn::{Linear, LinearConfig};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};

// ---------- helpers ----------

fn t1(v: Vec<f32>, dev: &Device) -> Tensor<1> {
    let n = v.len();
    Tensor::from_data(TensorData::new(v, [n]), dev)
}

fn t2(v: Vec<f32>, shape: [usize; 2], dev: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v, shape), dev)
}

fn t3(v: Vec<f32>, shape: [usize; 3], dev: &Device) -> Tensor<3> {
    Tensor::from_data(TensorData::new(v, shape), dev)
}

fn ints(v: Vec<i64>, shape: [usize; 2], dev: &Device) -> Tensor<2, Int> {
    Tensor::from_data(TensorData::new(v, shape), dev)
}

/// A small deterministic generator (no dependence on rand's API).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn uniform(&mut self) -> f32 {
        (self.next() % 1_000_000) as f32 / 1_000_000.0 * 2.0 - 1.0
    }
    fn vec(&mut self, n: usize) -> Vec<f32> {
        (0..n).map(|_| self.uniform()).collect()
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn assert_close(got: &[f32], want: &[f32], tol: f32, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol,
            "{what}[{i}]: got {g}, want {w}\n got {got:?}\nwant {want:?}"
        );
    }
}

/// Weight `[in, out]` and bias `[out]` of a Linear, as vectors.
fn linear_params(l: &Linear) -> (Vec<f32>, Vec<f32>) {
    let w = to_vec(l.weight.val());
    let b = l.bias.as_ref().map(|b| to_vec(b.val())).unwrap();
    (w, b)
}

/// `x W + b` for row-major `x` `[batch, inp]`, `w` `[inp, out]`.
fn affine(x: &[f32], w: &[f32], b: &[f32], batch: usize, inp: usize, out: usize) -> Vec<f32> {
    let mut y = vec![0.0; batch * out];
    for r in 0..batch {
        for o in 0..out {
            let mut s = b[o];
            for k in 0..inp {
                s += x[r * inp + k] * w[k * out + o];
            }
            y[r * out + o] = s;
        }
    }
    y
}

fn sig(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// The PyTorch LSTM step computed by hand from the cell's own weights.
fn manual_lstm(
    cell: &LstmCell,
    x: &[f32],
    h: &[f32],
    c: &[f32],
    batch: usize,
) -> (Vec<f32>, Vec<f32>) {
    let n = cell.hidden_size();
    let inp = x.len() / batch;
    let (wi, bi) = linear_params(&cell.input);
    let (wh, bh) = linear_params(&cell.hidden);
    let gx = affine(x, &wi, &bi, batch, inp, 4 * n);
    let gh = affine(h, &wh, &bh, batch, n, 4 * n);
    let (mut h2, mut c2) = (vec![0.0; batch * n], vec![0.0; batch * n]);
    for r in 0..batch {
        for j in 0..n {
            let z = |k: usize| gx[r * 4 * n + k * n + j] + gh[r * 4 * n + k * n + j];
            let (i, f, g, o) = (sig(z(0)), sig(z(1)), z(2).tanh(), sig(z(3)));
            let cn = f * c[r * n + j] + i * g;
            c2[r * n + j] = cn;
            h2[r * n + j] = o * cn.tanh();
        }
    }
    (h2, c2)
}

/// The PyTorch GRU step computed by hand from the cell's own weights.
fn manual_gru(cell: &GruCell, x: &[f32], h: &[f32], batch: usize) -> Vec<f32> {
    let n = cell.hidden_size();
    let inp = x.len() / batch;
    let (wi, bi) = linear_params(&cell.input);
    let (wh, bh) = linear_params(&cell.hidden);
    let gx = affine(x, &wi, &bi, batch, inp, 3 * n);
    let gh = affine(h, &wh, &bh, batch, n, 3 * n);
    let mut out = vec![0.0; batch * n];
    for row in 0..batch {
        for j in 0..n {
            let at = |g: &[f32], k: usize| g[row * 3 * n + k * n + j];
            let r = sig(at(&gx, 0) + at(&gh, 0));
            let z = sig(at(&gx, 1) + at(&gh, 1));
            let cand = (at(&gx, 2) + r * at(&gh, 2)).tanh();
            out[row * n + j] = (1.0 - z) * cand + z * h[row * n + j];
        }
    }
    out
}

/// Step `t` of `[B, T, F]` as `[B, F]`.
fn step(xs: &Tensor<3>, t: usize) -> Tensor<2> {
    xs.clone().narrow(1, t, 1).squeeze_dim::<2>(1)
}

/// Every float parameter of a module has a gradient with a non-zero entry, except, with
/// `shift_invariant`, a scalar bias feeding a softmax: shifting every score by one constant
/// leaves the softmax unchanged, so that bias's gradient is zero up to rounding (exactly zero
/// or a few ulps, depending on the initialisation), and it is checked to be that.
struct AllGrads<'a> {
    grads: &'a GradientsParams,
    seen: usize,
    missing: Vec<String>,
    shift_invariant: bool,
}

impl ModuleVisitor for AllGrads<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.seen += 1;
        match self.grads.get::<D>(param.id) {
            Some(g) => {
                let max = to_vec(g.abs().max()).first().copied().unwrap_or(0.0);
                if self.shift_invariant && param.shape().num_elements() == 1 {
                    if max >= 1e-5 || !max.is_finite() {
                        self.missing
                            .push(format!("softmax-shift bias has gradient {max}, not ~0"));
                    }
                } else if max <= 0.0 || !max.is_finite() {
                    self.missing
                        .push(format!("{:?}: zero or non-finite grad", param.shape()));
                }
            }
            None if self.shift_invariant && param.shape().num_elements() == 1 => {}
            None => self.missing.push(format!("{:?}: no grad", param.shape())),
        }
    }
}

fn assert_all_grads<M: Module>(module: &M, grads: &GradientsParams, expected: usize) {
    check_grads(module, grads, expected, false);
}

fn check_grads<M: Module>(
    module: &M,
    grads: &GradientsParams,
    expected: usize,
    shift_invariant: bool,
) {
    let mut v = AllGrads {
        grads,
        seen: 0,
        missing: Vec::new(),
        shift_invariant,
    };
    module.visit(&mut v);
    assert_eq!(v.seen, expected, "number of parameter tensors");
    assert!(
        v.missing.is_empty(),
        "parameters without gradient: {:?}",
        v.missing
    );
}

// ---------- shapes ----------

#[test]
fn shapes() {
    let dev = cpu(false);
    let (b, t, inp, h) = (3, 5, 4, 6);
    let xs = Tensor::<3>::ones([b, t, inp], &dev);

    let lstm = RecurrentConfig::new(inp, h).init_lstm(&dev);
    let s = lstm.forward(step(&xs, 0), lstm.zero_state(b));
    assert_eq!((s.h.dims(), s.c.dims()), ([b, h], [b, h]));
    let (out, last) = lstm.forward_sequence(xs.clone(), LstmState::zeros(b, h, &dev), None);
    assert_eq!(
        (out.dims(), last.h.dims(), last.c.dims()),
        ([b, t, h], [b, h], [b, h])
    );
    assert_eq!(lstm.input.weight.dims(), [inp, 4 * h]);
    assert_eq!(lstm.hidden.weight.dims(), [h, 4 * h]);

    let gru = RecurrentConfig::new(inp, h).init_gru(&dev);
    assert_eq!(gru.forward(step(&xs, 0), gru.zero_state(b)).dims(), [b, h]);
    let (out, last) = gru.forward_sequence(xs, gru.zero_state(b), None);
    assert_eq!((out.dims(), last.dims()), ([b, t, h], [b, h]));
    assert_eq!(gru.input.weight.dims(), [inp, 3 * h]);

    let enc = SequenceEncoderConfig {
        vocab: 10,
        embed: 4,
        hidden: h,
        padding: Some(0),
    }
    .init(&dev);
    let tokens = ints(vec![1, 2, 3, 0, 4, 0, 0, 0], [2, 4], &dev);
    assert_eq!(enc.forward(tokens.clone()).dims(), [2, h]);
    assert_eq!(enc.embed(tokens).dims(), [2, 4, 4]);
    assert_eq!(enc.output_dim(), h);

    let pool = AttentionPoolingConfig {
        item: 5,
        cond: 3,
        hidden: vec![8],
    }
    .init(&dev);
    let (pooled, w) = pool.forward(
        Tensor::ones([2, 7, 5], &dev),
        None,
        Tensor::ones([2, 3], &dev),
    );
    assert_eq!((pooled.dims(), w.dims()), ([2, 5], [2, 7]));
}

// ---------- gate equations ----------

/// Weights set by hand on a 1-unit LSTM: the gate order is i, f, g, o.
#[test]
fn lstm_step_with_hand_set_weights() {
    let dev = cpu(false);
    let mut cell = RecurrentConfig::new(1, 1).init_lstm(&dev);
    // Columns: i, f, g, o.
    cell.input.weight = Param::from_tensor(t2(vec![0.5, -1.0, 2.0, 0.25], [1, 4], &dev));
    cell.input.bias = Some(Param::from_tensor(t1(vec![0.1, 0.2, -0.3, 0.4], &dev)));
    cell.hidden.weight = Param::from_tensor(t2(vec![-0.7, 0.3, 0.6, 1.5], [1, 4], &dev));
    cell.hidden.bias = Some(Param::from_tensor(t1(vec![0.0, 1.0, 0.0, -0.5], &dev)));
    let (x, h, c) = (0.8f32, -0.4f32, 0.9f32);
    let s = cell.forward(
        t2(vec![x], [1, 1], &dev),
        LstmState {
            h: t2(vec![h], [1, 1], &dev),
            c: t2(vec![c], [1, 1], &dev),
        },
    );
    let i = sig(0.5 * x + 0.1 - 0.7 * h);
    let f = sig(-x + 0.2 + 0.3 * h + 1.0);
    let g = (2.0 * x - 0.3 + 0.6 * h).tanh();
    let o = sig(0.25 * x + 0.4 + 1.5 * h - 0.5);
    let c2 = f * c + i * g;
    let h2 = o * c2.tanh();
    assert_close(&to_vec(s.c), &[c2], 1e-6, "c'");
    assert_close(&to_vec(s.h), &[h2], 1e-6, "h'");
}

/// Weights set by hand on a 1-unit GRU: the gate order is r, z, n, and `b_hn` sits inside `r *`.
#[test]
fn gru_step_with_hand_set_weights() {
    let dev = cpu(false);
    let mut cell = RecurrentConfig::new(1, 1).init_gru(&dev);
    cell.input.weight = Param::from_tensor(t2(vec![0.5, -1.0, 2.0], [1, 3], &dev));
    cell.input.bias = Some(Param::from_tensor(t1(vec![0.1, 0.2, -0.3], &dev)));
    cell.hidden.weight = Param::from_tensor(t2(vec![-0.7, 0.3, 0.6], [1, 3], &dev));
    cell.hidden.bias = Some(Param::from_tensor(t1(vec![0.0, 1.0, 0.8], &dev)));
    let (x, h) = (0.8f32, -0.4f32);
    let got = cell.forward(t2(vec![x], [1, 1], &dev), t2(vec![h], [1, 1], &dev));
    let r = sig(0.5 * x + 0.1 - 0.7 * h);
    let z = sig(-x + 0.2 + 0.3 * h + 1.0);
    let n = (2.0 * x - 0.3 + r * (0.6 * h + 0.8)).tanh();
    let want = (1.0 - z) * n + z * h;
    assert_close(&to_vec(got), &[want], 1e-6, "h'");
}

#[test]
fn lstm_step_matches_manual_computation_from_its_weights() {
    let dev = cpu(false);
    let (b, inp, n) = (2, 3, 4);
    let cell = RecurrentConfig::new(inp, n).init_lstm(&dev);
    let mut rng = Lcg(7);
    let (x, h, c) = (rng.vec(b * inp), rng.vec(b * n), rng.vec(b * n));
    let s = cell.forward(
        t2(x.clone(), [b, inp], &dev),
        LstmState {
            h: t2(h.clone(), [b, n], &dev),
            c: t2(c.clone(), [b, n], &dev),
        },
    );
    let (h2, c2) = manual_lstm(&cell, &x, &h, &c, b);
    assert_close(&to_vec(s.h), &h2, 1e-5, "h'");
    assert_close(&to_vec(s.c), &c2, 1e-5, "c'");
}

#[test]
fn gru_step_matches_manual_computation_from_its_weights() {
    let dev = cpu(false);
    let (b, inp, n) = (2, 3, 4);
    let cell = RecurrentConfig::new(inp, n).init_gru(&dev);
    let mut rng = Lcg(11);
    let (x, h) = (rng.vec(b * inp), rng.vec(b * n));
    let got = cell.forward(t2(x.clone(), [b, inp], &dev), t2(h.clone(), [b, n], &dev));
    assert_close(&to_vec(got), &manual_gru(&cell, &x, &h, b), 1e-5, "h'");
}

// ---------- unrolls ----------

#[test]
fn lstm_sequence_equals_repeated_steps() {
    let dev = cpu(false);
    let (b, t, inp, n) = (3, 6, 2, 5);
    let cell = RecurrentConfig::new(inp, n).init_lstm(&dev);
    let mut rng = Lcg(3);
    let xs = t3(rng.vec(b * t * inp), [b, t, inp], &dev);
    let init = LstmState {
        h: t2(rng.vec(b * n), [b, n], &dev),
        c: t2(rng.vec(b * n), [b, n], &dev),
    };
    let (out, last) = cell.forward_sequence(xs.clone(), init.clone(), None);
    let mut s = init;
    for k in 0..t {
        s = cell.forward(step(&xs, k), s);
        assert_close(&to_vec(step(&out, k)), &to_vec(s.h.clone()), 1e-6, "output");
    }
    assert_close(&to_vec(last.h), &to_vec(s.h), 1e-6, "final h");
    assert_close(&to_vec(last.c), &to_vec(s.c), 1e-6, "final c");
}

#[test]
fn gru_sequence_equals_repeated_steps() {
    let dev = cpu(false);
    let (b, t, inp, n) = (3, 6, 2, 5);
    let cell = RecurrentConfig::new(inp, n).init_gru(&dev);
    let mut rng = Lcg(5);
    let xs = t3(rng.vec(b * t * inp), [b, t, inp], &dev);
    let init = t2(rng.vec(b * n), [b, n], &dev);
    let (out, last) = cell.forward_sequence(xs.clone(), init.clone(), None);
    let mut h = init;
    for k in 0..t {
        h = cell.forward(step(&xs, k), h);
        assert_close(&to_vec(step(&out, k)), &to_vec(h.clone()), 1e-6, "output");
    }
    assert_close(&to_vec(last), &to_vec(h), 1e-6, "final h");
}

/// Row 0 resets at t = 2, row 1 at t = 0, row 2 never: a reset step's output is the output
/// from a zero state, the steps after it follow a fresh unroll, and other rows are untouched.
#[test]
fn reset_mask_zeroes_the_state_exactly() {
    let dev = cpu(false);
    let (b, t, inp, n) = (3, 5, 2, 4);
    let lstm = RecurrentConfig::new(inp, n).init_lstm(&dev);
    let gru = RecurrentConfig::new(inp, n).init_gru(&dev);
    let mut rng = Lcg(9);
    let xs = t3(rng.vec(b * t * inp), [b, t, inp], &dev);
    let h0 = t2(rng.vec(b * n), [b, n], &dev);
    let init = LstmState {
        h: h0.clone(),
        c: t2(rng.vec(b * n), [b, n], &dev),
    };
    let mut mask = vec![0.0; b * t];
    mask[2] = 1.0; // row 0, t = 2
    mask[t] = 1.0; // row 1, t = 0
    let mask = t2(mask, [b, t], &dev);

    let row = |x: Tensor<3>, r: usize, from: usize| -> Tensor<3> {
        let steps = x.dims()[1] - from;
        x.narrow(0, r, 1).narrow(1, from, steps)
    };
    let tol = 1e-6;

    // LSTM
    let (out, _) = lstm.forward_sequence(xs.clone(), init.clone(), Some(mask.clone()));
    let (plain, _) = lstm.forward_sequence(xs.clone(), init.clone(), None);
    for (r, at) in [(0usize, 2usize), (1, 0)] {
        let zero = lstm.zero_state(1);
        let x_at = step(&row(xs.clone(), r, at), 0);
        let fresh = lstm.forward(x_at, zero.clone());
        assert_close(
            &to_vec(step(&row(out.clone(), r, at), 0)),
            &to_vec(fresh.h),
            tol,
            "LSTM output at a reset step",
        );
        let (fresh_seq, _) = lstm.forward_sequence(row(xs.clone(), r, at), zero, None);
        assert_close(
            &to_vec(row(out.clone(), r, at)),
            &to_vec(fresh_seq),
            tol,
            "LSTM steps after a reset",
        );
        // Before the reset the row follows the plain unroll.
        if at > 0 {
            let before = |x: Tensor<3>| x.narrow(0, r, 1).narrow(1, 0, at);
            assert_close(
                &to_vec(before(out.clone())),
                &to_vec(before(plain.clone())),
                tol,
                "LSTM steps before a reset",
            );
        }
    }
    assert_close(
        &to_vec(row(out, 2, 0)),
        &to_vec(row(plain, 2, 0)),
        tol,
        "LSTM row without reset",
    );

    // GRU
    let (out, _) = gru.forward_sequence(xs.clone(), h0.clone(), Some(mask));
    let (plain, _) = gru.forward_sequence(xs.clone(), h0, None);
    for (r, at) in [(0usize, 2usize), (1, 0)] {
        let x_at = step(&row(xs.clone(), r, at), 0);
        let fresh = gru.forward(x_at, gru.zero_state(1));
        assert_close(
            &to_vec(step(&row(out.clone(), r, at), 0)),
            &to_vec(fresh),
            tol,
            "GRU output at a reset step",
        );
        let (fresh_seq, _) = gru.forward_sequence(row(xs.clone(), r, at), gru.zero_state(1), None);
        assert_close(
            &to_vec(row(out.clone(), r, at)),
            &to_vec(fresh_seq),
            tol,
            "GRU steps after a reset",
        );
    }
    assert_close(
        &to_vec(row(out, 2, 0)),
        &to_vec(row(plain, 2, 0)),
        tol,
        "GRU row without reset",
    );
}

#[test]
fn state_reset_and_detach() {
    let dev = cpu(false);
    let s = LstmState {
        h: t2(vec![1.0, 2.0, 3.0, 4.0], [2, 2], &dev),
        c: t2(vec![5.0, 6.0, 7.0, 8.0], [2, 2], &dev),
    };
    let r = s.reset(t1(vec![0.0, 1.0], &dev)).detach();
    assert_eq!(to_vec(r.h), vec![1.0, 2.0, 0.0, 0.0]);
    assert_eq!(to_vec(r.c), vec![5.0, 6.0, 0.0, 0.0]);
    let h = agir_learn::nn::reset_rows(
        t2(vec![1.0, 2.0, 3.0, 4.0], [2, 2], &dev),
        t1(vec![1.0, 0.0], &dev),
    );
    assert_eq!(to_vec(h), vec![0.0, 0.0, 3.0, 4.0]);
}

// ---------- sequence encoder ----------

/// The encoding is the hidden state after the last valid token, whether validity comes from a
/// padding id or from lengths, and padding does not change it.
#[test]
fn sequence_encoder_returns_the_last_valid_state() {
    let dev = cpu(false);
    let enc = SequenceEncoderConfig {
        vocab: 6,
        embed: 3,
        hidden: 4,
        padding: Some(0),
    }
    .init(&dev);
    let padded = ints(vec![1, 2, 3, 0, 0, 4, 5, 0, 0, 0], [2, 5], &dev);
    let got = to_vec(enc.forward(padded.clone()));
    let lengths: Tensor<1, Int> = Tensor::from_data(TensorData::new(vec![3i64, 2], [2]), &dev);
    let by_len = to_vec(enc.forward_with_lengths(padded, lengths));
    let alone = |toks: Vec<i64>| {
        let n = toks.len();
        let xs = enc.embed(ints(toks, [1, n], &dev));
        let (out, last) = enc.lstm.forward_sequence(xs, enc.lstm.zero_state(1), None);
        assert_close(
            &to_vec(step(&out, n - 1)),
            &to_vec(last.h.clone()),
            1e-6,
            "last output",
        );
        to_vec(last.h)
    };
    let want: Vec<f32> = [alone(vec![1, 2, 3]), alone(vec![4, 5])].concat();
    assert_close(&got, &want, 1e-5, "padding id");
    assert_close(&by_len, &want, 1e-5, "lengths");

    // Without a padding id every position counts.
    let plain = SequenceEncoder {
        embedding: enc.embedding.clone(),
        lstm: enc.lstm.clone(),
        padding: None,
    };
    let full = to_vec(plain.forward(ints(vec![1, 2, 3, 0, 0], [1, 5], &dev)));
    assert_close(&full, &alone(vec![1, 2, 3, 0, 0]), 1e-5, "no padding id");
    // An empty sequence encodes to zero.
    let empty = to_vec(enc.forward(ints(vec![0, 0, 0], [1, 3], &dev)));
    assert_eq!(empty, vec![0.0; 4]);
}

// ---------- gradients ----------

#[test]
fn gradients_reach_every_parameter() {
    let dev = cpu(true);
    let mut rng = Lcg(13);
    let (b, t, inp, n) = (2, 4, 3, 5);
    let xs = t3(rng.vec(b * t * inp), [b, t, inp], &dev);
    let w = t3(rng.vec(b * t * n), [b, t, n], &dev);
    let mut mask = vec![0.0; b * t];
    mask[t + 2] = 1.0;
    let mask = t2(mask, [b, t], &dev);

    let lstm = RecurrentConfig::new(inp, n).init_lstm(&dev);
    let (out, last) = lstm.forward_sequence(xs.clone(), lstm.zero_state(b), Some(mask.clone()));
    let loss = (out * w.clone()).sum() + last.c.sum();
    assert_all_grads(
        &lstm,
        &GradientsParams::from_grads(loss.backward(), &lstm),
        4,
    );

    let gru = RecurrentConfig::new(inp, n).init_gru(&dev);
    let (out, _) = gru.forward_sequence(xs, gru.zero_state(b), Some(mask));
    let loss = (out * w).sum();
    assert_all_grads(&gru, &GradientsParams::from_grads(loss.backward(), &gru), 4);

    let enc = SequenceEncoderConfig {
        vocab: 5,
        embed: 3,
        hidden: 4,
        padding: Some(0),
    }
    .init(&dev);
    let code = enc.forward(ints(vec![1, 2, 3, 0, 4, 1, 0, 0], [2, 4], &dev));
    let loss = (code * t2(rng.vec(8), [2, 4], &dev)).sum();
    assert_all_grads(&enc, &GradientsParams::from_grads(loss.backward(), &enc), 5);

    let pool = AttentionPoolingConfig {
        item: 3,
        cond: 2,
        hidden: vec![6],
    }
    .init(&dev);
    let items = t3(rng.vec(2 * 4 * 3), [2, 4, 3], &dev);
    let cond = t2(rng.vec(4), [2, 2], &dev);
    let (pooled, _) = pool.forward(items, None, cond);
    let loss = (pooled * t2(rng.vec(6), [2, 3], &dev)).sum();
    // The score MLP's output bias shifts every item's score alike: no gradient by construction.
    check_grads(
        &pool,
        &GradientsParams::from_grads(loss.backward(), &pool),
        4,
        true,
    );
}

// ---------- attention ----------

#[test]
fn attention_weights_are_a_distribution_over_valid_items() {
    let dev = cpu(false);
    let mut rng = Lcg(17);
    let (b, n, d, c) = (3, 5, 4, 2);
    let pool = AttentionPoolingConfig {
        item: d,
        cond: c,
        hidden: vec![8],
    }
    .init(&dev);
    let items_v = rng.vec(b * n * d);
    let items = t3(items_v.clone(), [b, n, d], &dev);
    let cond = t2(rng.vec(b * c), [b, c], &dev);
    let valid = vec![
        true, false, true, true, false, // row 0
        true, true, true, true, true, // row 1
        false, false, false, false, false, // row 2: nothing valid
    ];
    let mask: Tensor<2, Bool> = Tensor::from_data(TensorData::new(valid.clone(), [b, n]), &dev);
    let (pooled, w) = pool.forward(items, Some(mask), cond);
    let (w, pooled) = (to_vec(w), to_vec(pooled));
    for r in 0..2 {
        let row = &w[r * n..(r + 1) * n];
        let sum: f32 = row.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "row {r} sums to {sum}: {row:?}");
        for (k, &wk) in row.iter().enumerate() {
            if valid[r * n + k] {
                assert!(wk > 0.0, "valid item {k} of row {r} has weight {wk}");
            } else {
                assert_eq!(wk, 0.0, "masked item {k} of row {r}");
            }
        }
        // The output is the weighted sum of the items.
        for j in 0..d {
            let want: f32 = (0..n).map(|k| row[k] * items_v[(r * n + k) * d + j]).sum();
            assert!((pooled[r * d + j] - want).abs() < 1e-5, "pooled[{r}, {j}]");
        }
    }
    assert_eq!(&w[2 * n..], &[0.0; 5], "a row with no valid item");
    assert_eq!(&pooled[2 * d..], &[0.0; 4]);
}

#[test]
fn pooling_identical_items_returns_that_item() {
    let dev = cpu(false);
    let pool = AttentionPoolingConfig {
        item: 3,
        cond: 2,
        hidden: vec![],
    }
    .init(&dev);
    let item = [0.3f32, -1.2, 2.5];
    let items: Vec<f32> = (0..2 * 4).flat_map(|_| item).collect();
    let mask: Tensor<2, Bool> = Tensor::from_data(
        TensorData::new(
            vec![true, true, true, true, true, false, true, false],
            [2, 4],
        ),
        &dev,
    );
    let (pooled, w) = pool.forward(
        t3(items, [2, 4, 3], &dev),
        Some(mask),
        t2(vec![1.0, -1.0, 0.5, 2.0], [2, 2], &dev),
    );
    assert_close(&to_vec(pooled), &[item, item].concat(), 1e-5, "pooled");
    let w = to_vec(w);
    assert_close(&w[..4], &[0.25; 4], 1e-6, "uniform weights");
    assert_close(&w[4..], &[0.5, 0.0, 0.5, 0.0], 1e-6, "uniform over valid");
}

/// The conditioning vector changes the weights (the scorer sees it).
#[test]
fn attention_depends_on_the_condition() {
    let dev = cpu(false);
    let mut rng = Lcg(19);
    let pool = AttentionPoolingConfig {
        item: 3,
        cond: 2,
        hidden: vec![8],
    }
    .init(&dev);
    let items = t3(rng.vec(12), [1, 4, 3], &dev);
    let (_, w1) = pool.forward(items.clone(), None, t2(vec![1.0, 0.0], [1, 2], &dev));
    let (_, w2) = pool.forward(items, None, t2(vec![-3.0, 2.0], [1, 2], &dev));
    let diff: f32 = to_vec(w1)
        .iter()
        .zip(to_vec(w2))
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(diff > 1e-4, "weights ignore the condition");
}

// ---------- learning ----------

#[derive(Module, Debug)]
struct FirstToken {
    enc: SequenceEncoder,
    head: Linear,
}

/// An embedding + LSTM encoder learns to output the first token of variable-length padded
/// sequences (which it must carry through up to 5 later tokens).
#[test]
fn lstm_learns_to_recall_the_first_token() {
    let dev = cpu(true);
    dev.seed(1);
    let (vocab, batch, max_len) = (4usize, 32usize, 6usize);
    let mut net = FirstToken {
        enc: SequenceEncoderConfig {
            vocab: vocab + 1,
            embed: 8,
            hidden: 24,
            padding: Some(0),
        }
        .init(&dev),
        head: LinearConfig::new(24, vocab).init(&dev),
    };
    let mut optim = AdamConfig::new().init();
    let mut rng = Lcg(23);
    let batch_of = |rng: &mut Lcg| {
        let mut toks = vec![0i64; batch * max_len];
        let mut target = vec![0.0f32; batch * vocab];
        for b in 0..batch {
            let len = 2 + rng.below((max_len - 1) as u64) as usize;
            for t in 0..len {
                toks[b * max_len + t] = 1 + rng.below(vocab as u64) as i64;
            }
            target[b * vocab + (toks[b * max_len] - 1) as usize] = 1.0;
        }
        (
            ints(toks, [batch, max_len], &dev),
            t2(target, [batch, vocab], &dev),
        )
    };
    let mut losses = Vec::new();
    for _ in 0..300 {
        let (toks, target) = batch_of(&mut rng);
        let logits = net.head.forward(net.enc.forward(toks));
        let loss = (log_softmax(logits, 1) * target).sum_dim(1).mean().neg();
        losses.push(to_vec(loss.clone())[0]);
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(1e-2, net, grads);
    }
    let start = losses[..10].iter().sum::<f32>() / 10.0;
    let end = losses[losses.len() - 20..].iter().sum::<f32>() / 20.0;
    assert!(
        end < 0.1 * start,
        "cross-entropy should drop well below its start: {start:.3} -> {end:.3}"
    );
}
