//! The GE2E speaker encoder (Wan et al. 2018) with Resemblyzer 0.1.4's pretrained weights: a
//! three-layer LSTM (40 mel bands in, 256 units) whose last hidden state goes through a
//! linear layer 256 -> 256, a ReLU and L2 normalisation (a d-vector: non-negative, unit norm).
//!
//! The weights are not in the repository: `scripts/speech/fetch_ge2e.py` takes them from
//! Resemblyzer's PyPI wheel (Apache-2.0) and writes them as safetensors, by default at
//! [`default_weights_path`]. Inference only, on the CPU, with `matrixmultiply`'s products (this
//! crate stays free of the deep-learning backend, like the environments).
//!
//! An utterance longer than a partial is embedded as Resemblyzer's `embed_utterance` does:
//! 160-frame (1.6 s) partials every 77 frames (1.3 per second), the last kept when it covers at
//! least 75 % of a partial (the waveform padded with silence to fill it), their d-vectors
//! averaged and renormalised ([`partial_slices`]). A segment of at most a partial (a word)
//! goes through the LSTM over its own frames.

use std::path::{Path, PathBuf};

use crate::error::{Result, SpeechError};
use crate::mel::{HOP, N_MELS, SAMPLE_RATE};

/// Units of each LSTM layer and of the d-vector.
pub const HIDDEN: usize = 256;
/// LSTM layers.
pub const LAYERS: usize = 3;
/// Frames of a partial utterance (1.6 s).
pub const PARTIAL_FRAMES: usize = 160;

/// Where agir looks for the converted weights: `$AGIR_GE2E_WEIGHTS`, else
/// `~/.cache/agir/ge2e-resemblyzer-0.1.4.safetensors` (what the fetch script writes).
pub fn default_weights_path() -> PathBuf {
    if let Some(p) = std::env::var_os("AGIR_GE2E_WEIGHTS") {
        return PathBuf::from(p);
    }
    let home = std::env::var_os("HOME").map_or_else(|| PathBuf::from("."), PathBuf::from);
    home.join(".cache/agir/ge2e-resemblyzer-0.1.4.safetensors")
}

/// `c = a b` (or `c += a b` when `accumulate`), row-major: `a` is `m x k`, `b` is `k x n`.
fn matmul(a: &[f32], b: &[f32], c: &mut [f32], (m, k, n): (usize, usize, usize), accumulate: bool) {
    assert!(a.len() == m * k && b.len() == k * n && c.len() == m * n);
    let beta = if accumulate { 1.0 } else { 0.0 };
    // SAFETY: the slices hold exactly the m x k, k x n and m x n row-major matrices the
    // strides describe (checked above), and `c` does not alias `a` or `b` (a `&mut`).
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            k as isize,
            1,
            b.as_ptr(),
            n as isize,
            1,
            beta,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// PyTorch's `[out, in]` row-major weight as `[in, out]` row-major.
fn transpose(w: &[f32], out: usize, inp: usize) -> Vec<f32> {
    let mut t = vec![0.0; w.len()];
    for o in 0..out {
        for i in 0..inp {
            t[i * out + o] = w[o * inp + i];
        }
    }
    t
}

/// One LSTM layer, in PyTorch's gate order (input, forget, cell, output).
struct Layer {
    input: usize,
    /// `[input, 4 * HIDDEN]`: `weight_ih` transposed.
    w_ih: Vec<f32>,
    /// `[HIDDEN, 4 * HIDDEN]`: `weight_hh` transposed.
    w_hh: Vec<f32>,
    /// `bias_ih + bias_hh`, `[4 * HIDDEN]`.
    bias: Vec<f32>,
}

/// The pretrained encoder.
pub struct Ge2e {
    layers: Vec<Layer>,
    /// `[HIDDEN, HIDDEN]`: `linear.weight` transposed.
    linear_w: Vec<f32>,
    linear_b: Vec<f32>,
}

impl std::fmt::Debug for Ge2e {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ge2e").finish_non_exhaustive()
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// `tanh` through one `exp` (the C library's `tanhf` took a third of the encoder's time);
/// exact to a few ulps, and -1 or 1 where `exp` overflows.
fn tanh(x: f32) -> f32 {
    2.0 / (1.0 + (-2.0 * x).exp()) - 1.0
}

impl Ge2e {
    /// Loads the converted weights, checking every tensor's name and shape.
    pub fn load(path: &Path) -> Result<Ge2e> {
        let bytes = std::fs::read(path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                SpeechError::format(
                    path,
                    "no GE2E weights here: run `python3 scripts/speech/fetch_ge2e.py` (it \
                     downloads Resemblyzer 0.1.4 from PyPI and converts its weights to this \
                     path), or set AGIR_GE2E_WEIGHTS to where they are",
                )
            } else {
                SpeechError::io(path, e)
            }
        })?;
        let file = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| {
            SpeechError::format(
                path,
                format!("not a safetensors file ({e}): rerun scripts/speech/fetch_ge2e.py"),
            )
        })?;
        let tensor = |name: &str, shape: &[usize]| -> Result<Vec<f32>> {
            let t = file.tensor(name).map_err(|_| {
                SpeechError::format(
                    path,
                    format!("no tensor {name}: not Resemblyzer's GE2E weights"),
                )
            })?;
            if t.dtype() != safetensors::Dtype::F32 || t.shape() != shape {
                return Err(SpeechError::format(
                    path,
                    format!(
                        "{name} is {:?} {:?}, expected F32 {shape:?}",
                        t.dtype(),
                        t.shape()
                    ),
                ));
            }
            Ok(t.data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect())
        };
        let g = 4 * HIDDEN;
        let mut layers = Vec::with_capacity(LAYERS);
        for l in 0..LAYERS {
            let input = if l == 0 { N_MELS } else { HIDDEN };
            let w_ih = tensor(&format!("lstm.weight_ih_l{l}"), &[g, input])?;
            let w_hh = tensor(&format!("lstm.weight_hh_l{l}"), &[g, HIDDEN])?;
            let b_ih = tensor(&format!("lstm.bias_ih_l{l}"), &[g])?;
            let b_hh = tensor(&format!("lstm.bias_hh_l{l}"), &[g])?;
            layers.push(Layer {
                input,
                w_ih: transpose(&w_ih, g, input),
                w_hh: transpose(&w_hh, g, HIDDEN),
                bias: b_ih.iter().zip(&b_hh).map(|(a, b)| a + b).collect(),
            });
        }
        Ok(Ge2e {
            layers,
            linear_w: transpose(&tensor("linear.weight", &[HIDDEN, HIDDEN])?, HIDDEN, HIDDEN),
            linear_b: tensor("linear.bias", &[HIDDEN])?,
        })
    }

    /// The d-vectors of a batch of mel sequences (each at least one frame): the LSTM over
    /// each sequence's own frames, its last hidden state through the linear layer, ReLU and
    /// L2 normalisation. Sequences of different lengths are padded at the end, which leaves
    /// each one's last state unchanged.
    pub fn embed_sequences(&self, seqs: &[&[[f32; N_MELS]]]) -> Vec<Vec<f32>> {
        let b = seqs.len();
        let steps = seqs.iter().map(|s| s.len()).max().unwrap_or(0);
        if b == 0 || steps == 0 {
            return vec![vec![0.0; HIDDEN]; b];
        }
        // Rows t * b + i: sequence i at step t.
        let mut x = vec![0.0f32; steps * b * N_MELS];
        for (i, s) in seqs.iter().enumerate() {
            for (t, frame) in s.iter().enumerate() {
                x[(t * b + i) * N_MELS..][..N_MELS].copy_from_slice(frame);
            }
        }
        for layer in &self.layers {
            x = layer.forward(&x, b, steps);
        }
        let mut last = vec![0.0f32; b * HIDDEN];
        for (i, s) in seqs.iter().enumerate() {
            let t = s.len().max(1) - 1;
            last[i * HIDDEN..][..HIDDEN].copy_from_slice(&x[(t * b + i) * HIDDEN..][..HIDDEN]);
        }
        let mut out = vec![0.0f32; b * HIDDEN];
        matmul(&last, &self.linear_w, &mut out, (b, HIDDEN, HIDDEN), false);
        out.chunks_exact(HIDDEN)
            .map(|row| {
                let v: Vec<f32> = row
                    .iter()
                    .zip(&self.linear_b)
                    .map(|(a, c)| (a + c).max(0.0))
                    .collect();
                let norm = v.iter().map(|a| a * a).sum::<f32>().sqrt().max(1e-12);
                v.into_iter().map(|a| a / norm).collect()
            })
            .collect()
    }

    /// The d-vectors of many sequences, in their order: batches of similar lengths (sorted,
    /// [`BATCH`] at a time, on rayon's threads), so that each matrix product is large. A
    /// sequence's d-vector does not depend on the others.
    pub fn embed_many(&self, seqs: &[&[[f32; N_MELS]]]) -> Vec<Vec<f32>> {
        use rayon::prelude::*;
        let mut order: Vec<usize> = (0..seqs.len()).collect();
        order.sort_by_key(|&i| (seqs[i].len(), i));
        let batches: Vec<Vec<Vec<f32>>> = order
            .par_chunks(BATCH)
            .map(|chunk| {
                let batch: Vec<&[[f32; N_MELS]]> = chunk.iter().map(|&i| seqs[i]).collect();
                self.embed_sequences(&batch)
            })
            .collect();
        let mut out = vec![Vec::new(); seqs.len()];
        for (i, v) in order.into_iter().zip(batches.into_iter().flatten()) {
            out[i] = v;
        }
        out
    }

    /// The d-vector of an utterance of `samples` samples whose mel spectrogram (of the
    /// unpadded waveform) is `mel`: its partials' d-vectors averaged and renormalised.
    pub fn embed_utterance(&self, mel: &[[f32; N_MELS]], samples: usize) -> Vec<f32> {
        let parts = partials(mel, samples);
        let parts: Vec<&[[f32; N_MELS]]> = parts.iter().map(Vec::as_slice).collect();
        mean_direction(&self.embed_sequences(&parts))
    }
}

/// Sequences per batch of [`Ge2e::embed_many`].
pub const BATCH: usize = 256;

/// The partials of an utterance of `samples` samples whose mel spectrogram (of the unpadded
/// waveform) is `mel` ([`partial_slices`]). Padding the waveform with silence, as Resemblyzer
/// does to fill the last one, adds silent frames at the end: the centred spectrogram's frames
/// only see zeros past the end either way.
pub fn partials(mel: &[[f32; N_MELS]], samples: usize) -> Vec<Vec<[f32; N_MELS]>> {
    partial_slices(samples)
        .into_iter()
        .map(|r| {
            r.map(|t| mel.get(t).copied().unwrap_or([0.0; N_MELS]))
                .collect()
        })
        .collect()
}

/// The mean of unit vectors, renormalised (an utterance's d-vector from its partials').
pub fn mean_direction(vectors: &[Vec<f32>]) -> Vec<f32> {
    let mut mean = vec![0.0f32; HIDDEN];
    for p in vectors {
        for (m, v) in mean.iter_mut().zip(p) {
            *m += v / vectors.len() as f32;
        }
    }
    let norm = mean.iter().map(|a| a * a).sum::<f32>().sqrt().max(1e-12);
    mean.into_iter().map(|a| a / norm).collect()
}

impl Layer {
    /// The layer's hidden states `[steps * b, HIDDEN]` for inputs `x` `[steps * b, input]`
    /// (rows `t * b + i`).
    fn forward(&self, x: &[f32], b: usize, steps: usize) -> Vec<f32> {
        let g4 = 4 * HIDDEN;
        // The input projection of every step at once, biases included.
        let mut gates: Vec<f32> = self.bias.repeat(steps * b);
        matmul(x, &self.w_ih, &mut gates, (steps * b, self.input, g4), true);
        let mut h = vec![0.0f32; b * HIDDEN];
        let mut c = vec![0.0f32; b * HIDDEN];
        let mut out = vec![0.0f32; steps * b * HIDDEN];
        for t in 0..steps {
            let step = &mut gates[t * b * g4..(t + 1) * b * g4];
            matmul(&h, &self.w_hh, step, (b, HIDDEN, g4), true);
            for i in 0..b {
                let gate = &step[i * g4..(i + 1) * g4];
                let (ci, hi) = (
                    &mut c[i * HIDDEN..][..HIDDEN],
                    &mut h[i * HIDDEN..][..HIDDEN],
                );
                for k in 0..HIDDEN {
                    let ig = sigmoid(gate[k]);
                    let fg = sigmoid(gate[HIDDEN + k]);
                    let cg = tanh(gate[2 * HIDDEN + k]);
                    let og = sigmoid(gate[3 * HIDDEN + k]);
                    ci[k] = fg * ci[k] + ig * cg;
                    hi[k] = og * tanh(ci[k]);
                }
            }
            out[t * b * HIDDEN..(t + 1) * b * HIDDEN].copy_from_slice(&h);
        }
        out
    }
}

/// Resemblyzer's `compute_partial_slices(n_samples, rate=1.3, min_coverage=0.75)`: the frame
/// ranges of the partials of an utterance of `samples` samples at 16 kHz.
pub fn partial_slices(samples: usize) -> Vec<std::ops::Range<usize>> {
    let frames = (samples + 1).div_ceil(HOP);
    let step = (f64::from(SAMPLE_RATE) / 1.3 / HOP as f64).round() as usize; // 77
    let count = (frames + step + 1).saturating_sub(PARTIAL_FRAMES).max(1);
    let mut slices: Vec<std::ops::Range<usize>> = (0..count)
        .step_by(step)
        .map(|i| i..i + PARTIAL_FRAMES)
        .collect();
    let last = slices.last().map_or(0, |r| r.start) * HOP;
    let coverage = (samples as f64 - last as f64) / (PARTIAL_FRAMES * HOP) as f64;
    if coverage < 0.75 && slices.len() > 1 {
        slices.pop();
    }
    slices
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_one_exp_tanh_is_tanh() {
        for i in -400..=400 {
            let x = i as f32 / 20.0;
            assert!((tanh(x) - x.tanh()).abs() < 1e-6, "{x}");
        }
        assert_eq!((tanh(-1e4), tanh(1e4)), (-1.0, 1.0));
    }

    #[test]
    fn partials_follow_resemblyzer() {
        // compute_partial_slices for these lengths: 0.5 s is one partial; at 2 s the second
        // covers (32000 - 12320) / 25600 = 77 % and is kept.
        assert_eq!(partial_slices(8000), vec![0..160]);
        assert_eq!(partial_slices(16_000 * 2), vec![0..160, 77..237]);
        assert_eq!(partial_slices(16_000 * 3), vec![0..160, 77..237, 154..314]);
        // 4 s: frames 401, starts 0, 77, 154, 231; the last covers (64000 - 36960) / 25600.
        assert_eq!(
            partial_slices(64_000),
            vec![0..160, 77..237, 154..314, 231..391]
        );
    }
}
