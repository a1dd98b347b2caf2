//! The LSTM recurrence over a whole sequence as one forward and one backward pass over plain
//! slices (PyTorch's equations, gate order `i, f, g, o`), with episode resets and padding.
//!
//! Layouts are batch-major and row-major: `gx [B, T, 4H]` (the input projections of every step,
//! both biases included), `h0, c0 [B, H]`, `w_h [H, 4H]` (burn's `Linear` weight), `keep` and
//! `valid [B, T]`. The output is `[B, T + 1, H]`: the hidden state after each step, then the
//! final cell state.

use super::gemm::{matmul, View};

/// The sizes of one unroll.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    /// Sequences in the batch (`B`).
    pub batch: usize,
    /// Steps of each sequence (`T`).
    pub steps: usize,
    /// Size of the hidden state (`H`).
    pub hidden: usize,
}

/// What the forward pass keeps for the backward pass.
#[derive(Clone, Debug, Default)]
pub struct LstmTape {
    /// The gates after their non-linearities, `[B, T, 4H]`.
    gates: Vec<f32>,
    /// `tanh` of each step's new cell state, `[B, T, H]`.
    tanh_c: Vec<f32>,
    /// The hidden state each step started from (after its reset), `[B, T, H]`.
    h_prev: Vec<f32>,
    /// The cell state each step started from (after its reset), `[B, T, H]`.
    c_prev: Vec<f32>,
}

/// The gradients of an unroll's inputs.
#[derive(Clone, Debug)]
pub struct LstmGrads {
    /// `[B, T, 4H]`.
    pub gx: Vec<f32>,
    /// `[B, H]`.
    pub h0: Vec<f32>,
    /// `[B, H]`.
    pub c0: Vec<f32>,
    /// `[H, 4H]`.
    pub w_h: Vec<f32>,
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Runs the recurrence: before step `t` the state is multiplied by `keep[b, t]` (0 where an
/// episode starts), then
///
/// ```text
/// [i f g o] = gx_t + h W_h;   c' = σ(f) c + σ(i) tanh(g);   h' = σ(o) tanh(c')
/// ```
///
/// and the state becomes `valid * (h', c') + (1 - valid) * (h, c)` (padding leaves it as it
/// was). Returns `[B, T + 1, H]`, and fills `tape` for [`lstm_backward`] when given.
#[allow(clippy::too_many_arguments)]
pub fn lstm_forward(
    d: Dims,
    gx: &[f32],
    h0: &[f32],
    c0: &[f32],
    w_h: &[f32],
    keep: &[f32],
    valid: &[f32],
    mut tape: Option<&mut LstmTape>,
) -> Vec<f32> {
    let Dims {
        batch: nb,
        steps: nt,
        hidden: nh,
    } = d;
    let g4 = 4 * nh;
    assert_eq!(gx.len(), nb * nt * g4, "lstm: gx is not [B, T, 4H]");
    assert_eq!(h0.len(), nb * nh, "lstm: h0 is not [B, H]");
    assert_eq!(c0.len(), nb * nh, "lstm: c0 is not [B, H]");
    assert_eq!(w_h.len(), nh * g4, "lstm: w_h is not [H, 4H]");
    assert_eq!(keep.len(), nb * nt, "lstm: keep is not [B, T]");
    assert_eq!(valid.len(), nb * nt, "lstm: valid is not [B, T]");

    let mut out = vec![0.0f32; nb * (nt + 1) * nh];
    let mut h = h0.to_vec();
    let mut c = c0.to_vec();
    let mut hp = vec![0.0f32; nb * nh];
    let mut cp = vec![0.0f32; nb * nh];
    // Gate pre-activations, then activations, in place.
    let mut z = gx.to_vec();
    if let Some(tape) = tape.as_deref_mut() {
        tape.tanh_c = vec![0.0; nb * nt * nh];
        tape.h_prev = vec![0.0; nb * nt * nh];
        tape.c_prev = vec![0.0; nb * nt * nh];
    }
    let w = View::rows(w_h, nh, g4);
    for t in 0..nt {
        for b in 0..nb {
            let k = keep[b * nt + t];
            for j in 0..nh {
                hp[b * nh + j] = h[b * nh + j] * k;
                cp[b * nh + j] = c[b * nh + j] * k;
            }
        }
        // z[:, t, :] += hp W_h
        let z_t = &mut z[t * g4..];
        matmul(z_t, nt * g4, View::rows(&hp, nb, nh), w, true);
        for b in 0..nb {
            let v = valid[b * nt + t];
            let zg = &mut z[(b * nt + t) * g4..][..g4];
            let at = (b * nt + t) * nh;
            for j in 0..nh {
                let i = sigmoid(zg[j]);
                let f = sigmoid(zg[nh + j]);
                let g = zg[2 * nh + j].tanh();
                let o = sigmoid(zg[3 * nh + j]);
                zg[j] = i;
                zg[nh + j] = f;
                zg[2 * nh + j] = g;
                zg[3 * nh + j] = o;
                let (h_was, c_was) = (hp[b * nh + j], cp[b * nh + j]);
                let c_new = f * c_was + i * g;
                let tc = c_new.tanh();
                let h_new = o * tc;
                let stay = 1.0 - v;
                h[b * nh + j] = h_new * v + h_was * stay;
                c[b * nh + j] = c_new * v + c_was * stay;
                if let Some(tape) = tape.as_deref_mut() {
                    tape.tanh_c[at + j] = tc;
                    tape.h_prev[at + j] = h_was;
                    tape.c_prev[at + j] = c_was;
                }
            }
            out[(b * (nt + 1) + t) * nh..][..nh].copy_from_slice(&h[b * nh..][..nh]);
        }
    }
    for b in 0..nb {
        out[(b * (nt + 1) + nt) * nh..][..nh].copy_from_slice(&c[b * nh..][..nh]);
    }
    if let Some(tape) = tape {
        tape.gates = z;
    }
    out
}

/// Backpropagation through time of [`lstm_forward`]: from the gradient of its output
/// `d_out [B, T + 1, H]` to the gradients of `gx`, `h0`, `c0` and `w_h`.
pub fn lstm_backward(
    d: Dims,
    tape: &LstmTape,
    w_h: &[f32],
    keep: &[f32],
    valid: &[f32],
    d_out: &[f32],
) -> LstmGrads {
    let Dims {
        batch: nb,
        steps: nt,
        hidden: nh,
    } = d;
    let g4 = 4 * nh;
    assert_eq!(
        d_out.len(),
        nb * (nt + 1) * nh,
        "lstm: d_out is not [B, T + 1, H]"
    );
    assert_eq!(
        tape.gates.len(),
        nb * nt * g4,
        "lstm: tape of another unroll"
    );

    let mut dz = vec![0.0f32; nb * nt * g4];
    // Gradients with respect to the state after the current step.
    let mut dh = vec![0.0f32; nb * nh];
    let mut dc = vec![0.0f32; nb * nh];
    for b in 0..nb {
        dc[b * nh..][..nh].copy_from_slice(&d_out[(b * (nt + 1) + nt) * nh..][..nh]);
    }
    let mut dh_prev = vec![0.0f32; nb * nh];
    // W_hᵀ as a [4H, H] view of the [H, 4H] weight.
    let w_t = View::rows(w_h, nh, g4).t();
    for t in (0..nt).rev() {
        for b in 0..nb {
            let v = valid[b * nt + t];
            let stay = 1.0 - v;
            let at = (b * nt + t) * nh;
            let gates = &tape.gates[(b * nt + t) * g4..][..g4];
            let dzg = &mut dz[(b * nt + t) * g4..][..g4];
            let d_at = &d_out[(b * (nt + 1) + t) * nh..][..nh];
            for j in 0..nh {
                let dh_s = d_at[j] + dh[b * nh + j];
                let dc_s = dc[b * nh + j];
                let (dh_new, dc_new) = (dh_s * v, dc_s * v);
                let (i, f, g, o) = (
                    gates[j],
                    gates[nh + j],
                    gates[2 * nh + j],
                    gates[3 * nh + j],
                );
                let tc = tape.tanh_c[at + j];
                let dct = dc_new + dh_new * o * (1.0 - tc * tc);
                dzg[j] = dct * g * i * (1.0 - i);
                dzg[nh + j] = dct * tape.c_prev[at + j] * f * (1.0 - f);
                dzg[2 * nh + j] = dct * i * (1.0 - g * g);
                dzg[3 * nh + j] = dh_new * tc * o * (1.0 - o);
                dc[b * nh + j] = dct * f + dc_s * stay;
                dh_prev[b * nh + j] = dh_s * stay;
            }
        }
        // dh_prev += dz_t W_hᵀ
        matmul(
            &mut dh_prev,
            nh,
            View {
                data: &dz[t * g4..],
                rows: nb,
                cols: g4,
                row_stride: nt * g4,
                col_stride: 1,
            },
            w_t,
            true,
        );
        for b in 0..nb {
            let k = keep[b * nt + t];
            for j in 0..nh {
                dh[b * nh + j] = dh_prev[b * nh + j] * k;
                dc[b * nh + j] *= k;
            }
        }
    }
    // dW_h = Σ_t h_prevᵀ dz_t, one product over all B·T rows.
    let mut dw = vec![0.0f32; nh * g4];
    matmul(
        &mut dw,
        g4,
        View::rows(&tape.h_prev, nb * nt, nh).t(),
        View::rows(&dz, nb * nt, g4),
        false,
    );
    LstmGrads {
        gx: dz,
        h0: dh,
        c0: dc,
        w_h: dw,
    }
}
