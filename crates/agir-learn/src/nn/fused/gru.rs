//! The GRU recurrence over a whole sequence as one forward and one backward pass over plain
//! slices (PyTorch's equations, gate order `r, z, n`), with episode resets.
//!
//! Layouts are batch-major and row-major: `gx [B, T, 3H]` (the input projections of every step,
//! the input bias included), `h0 [B, H]`, `w_h [H, 3H]` (burn's `Linear` weight), `b_h [3H]`,
//! `keep [B, T]`. The output is `[B, T, H]`, the hidden state after each step.

use super::gemm::{matmul, View};
use super::lstm::Dims;

/// What the forward pass keeps for the backward pass.
#[derive(Clone, Debug, Default)]
pub struct GruTape {
    /// `r, z, n` after their non-linearities, `[B, T, 3H]`.
    gates: Vec<f32>,
    /// The hidden projection of the `n` gate, `W_hn h + b_hn`, `[B, T, H]`.
    gh_n: Vec<f32>,
    /// The hidden state each step started from (after its reset), `[B, T, H]`.
    h_prev: Vec<f32>,
}

/// The gradients of an unroll's inputs.
#[derive(Clone, Debug)]
pub struct GruGrads {
    /// `[B, T, 3H]`.
    pub gx: Vec<f32>,
    /// `[B, H]`.
    pub h0: Vec<f32>,
    /// `[H, 3H]`.
    pub w_h: Vec<f32>,
    /// `[3H]`.
    pub b_h: Vec<f32>,
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Runs the recurrence: before step `t` the state is multiplied by `keep[b, t]` (0 where an
/// episode starts), then, with `gh = h W_h + b_h`,
///
/// ```text
/// r = σ(gx_r + gh_r);  z = σ(gx_z + gh_z);  n = tanh(gx_n + r gh_n);  h' = (1 - z) n + z h
/// ```
///
/// Returns `[B, T, H]`, and fills `tape` for [`gru_backward`] when given.
#[allow(clippy::too_many_arguments)]
pub fn gru_forward(
    d: Dims,
    gx: &[f32],
    h0: &[f32],
    w_h: &[f32],
    b_h: &[f32],
    keep: &[f32],
    mut tape: Option<&mut GruTape>,
) -> Vec<f32> {
    let Dims {
        batch: nb,
        steps: nt,
        hidden: nh,
    } = d;
    let g3 = 3 * nh;
    assert_eq!(gx.len(), nb * nt * g3, "gru: gx is not [B, T, 3H]");
    assert_eq!(h0.len(), nb * nh, "gru: h0 is not [B, H]");
    assert_eq!(w_h.len(), nh * g3, "gru: w_h is not [H, 3H]");
    assert_eq!(b_h.len(), g3, "gru: b_h is not [3H]");
    assert_eq!(keep.len(), nb * nt, "gru: keep is not [B, T]");

    let mut out = vec![0.0f32; nb * nt * nh];
    let mut h = h0.to_vec();
    let mut hp = vec![0.0f32; nb * nh];
    let mut gh = vec![0.0f32; nb * g3];
    if let Some(tape) = tape.as_deref_mut() {
        tape.gates = vec![0.0; nb * nt * g3];
        tape.gh_n = vec![0.0; nb * nt * nh];
        tape.h_prev = vec![0.0; nb * nt * nh];
    }
    let w = View::rows(w_h, nh, g3);
    for t in 0..nt {
        for b in 0..nb {
            let k = keep[b * nt + t];
            for j in 0..nh {
                hp[b * nh + j] = h[b * nh + j] * k;
            }
            gh[b * g3..][..g3].copy_from_slice(b_h);
        }
        matmul(&mut gh, g3, View::rows(&hp, nb, nh), w, true);
        for b in 0..nb {
            let x = &gx[(b * nt + t) * g3..][..g3];
            let ghb = &gh[b * g3..][..g3];
            let at = (b * nt + t) * nh;
            for j in 0..nh {
                let r = sigmoid(x[j] + ghb[j]);
                let z = sigmoid(x[nh + j] + ghb[nh + j]);
                let ghn = ghb[2 * nh + j];
                let n = (x[2 * nh + j] + r * ghn).tanh();
                let h_was = hp[b * nh + j];
                let h_new = (1.0 - z) * n + z * h_was;
                h[b * nh + j] = h_new;
                out[at + j] = h_new;
                if let Some(tape) = tape.as_deref_mut() {
                    let gates = &mut tape.gates[(b * nt + t) * g3..][..g3];
                    gates[j] = r;
                    gates[nh + j] = z;
                    gates[2 * nh + j] = n;
                    tape.gh_n[at + j] = ghn;
                    tape.h_prev[at + j] = h_was;
                }
            }
        }
    }
    out
}

/// Backpropagation through time of [`gru_forward`]: from the gradient of its output
/// `d_out [B, T, H]` to the gradients of `gx`, `h0`, `w_h` and `b_h`.
pub fn gru_backward(d: Dims, tape: &GruTape, w_h: &[f32], keep: &[f32], d_out: &[f32]) -> GruGrads {
    let Dims {
        batch: nb,
        steps: nt,
        hidden: nh,
    } = d;
    let g3 = 3 * nh;
    assert_eq!(d_out.len(), nb * nt * nh, "gru: d_out is not [B, T, H]");
    assert_eq!(
        tape.gates.len(),
        nb * nt * g3,
        "gru: tape of another unroll"
    );

    let mut dgx = vec![0.0f32; nb * nt * g3];
    // Gradients of the hidden projections `gh`, kept for dW_h and db_h.
    let mut dgh = vec![0.0f32; nb * nt * g3];
    let mut dh = vec![0.0f32; nb * nh];
    let mut dh_prev = vec![0.0f32; nb * nh];
    let w_t = View::rows(w_h, nh, g3).t();
    for t in (0..nt).rev() {
        for b in 0..nb {
            let at = (b * nt + t) * nh;
            let gates = &tape.gates[(b * nt + t) * g3..][..g3];
            let dx = &mut dgx[(b * nt + t) * g3..][..g3];
            let dg = &mut dgh[(b * nt + t) * g3..][..g3];
            for j in 0..nh {
                let dh_s = d_out[at + j] + dh[b * nh + j];
                let (r, z, n) = (gates[j], gates[nh + j], gates[2 * nh + j]);
                let h_was = tape.h_prev[at + j];
                let dan = dh_s * (1.0 - z) * (1.0 - n * n);
                let dar = dan * tape.gh_n[at + j] * r * (1.0 - r);
                let daz = dh_s * (h_was - n) * z * (1.0 - z);
                dx[j] = dar;
                dx[nh + j] = daz;
                dx[2 * nh + j] = dan;
                dg[j] = dar;
                dg[nh + j] = daz;
                dg[2 * nh + j] = dan * r;
                dh_prev[b * nh + j] = dh_s * z;
            }
        }
        matmul(
            &mut dh_prev,
            nh,
            View {
                data: &dgh[t * g3..],
                rows: nb,
                cols: g3,
                row_stride: nt * g3,
                col_stride: 1,
            },
            w_t,
            true,
        );
        for b in 0..nb {
            let k = keep[b * nt + t];
            for j in 0..nh {
                dh[b * nh + j] = dh_prev[b * nh + j] * k;
            }
        }
    }
    let mut dw = vec![0.0f32; nh * g3];
    matmul(
        &mut dw,
        g3,
        View::rows(&tape.h_prev, nb * nt, nh).t(),
        View::rows(&dgh, nb * nt, g3),
        false,
    );
    let mut db = vec![0.0f32; g3];
    for row in dgh.chunks_exact(g3.max(1)) {
        for (acc, x) in db.iter_mut().zip(row) {
            *acc += x;
        }
    }
    GruGrads {
        gx: dgx,
        h0: dh,
        w_h: dw,
        b_h: db,
    }
}
