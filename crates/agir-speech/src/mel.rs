//! The GE2E encoder's front end: a linear-power mel spectrogram of 16 kHz audio, as
//! Resemblyzer 0.1.4 computes it with `librosa.feature.melspectrogram(sr=16000, n_fft=400,
//! hop_length=160, n_mels=40)` (librosa 0.10 and later): a periodic Hann window of 400
//! samples, frames centred every 160 samples on a signal padded with 200 zeros on each side,
//! the power spectrum `|X|^2` of 201 bins, and 40 Slaney-scale triangles (linear below
//! 1 kHz, logarithmic above) normalised to unit area (`norm="slaney"`). Not a log-mel.
//!
//! Before it, Resemblyzer raises an utterance's loudness to -30 dBFS (never lowers it):
//! [`normalise_volume`]. Its voice-activity trimming (webrtcvad) is not reproduced: the words
//! are cut by their `.WRD` boundaries and the corpus' sentences have short silences only.

use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};

use crate::error::{Result, SpeechError};

/// Samples per second the encoder reads.
pub const SAMPLE_RATE: u32 = 16_000;
/// Samples per analysis window (25 ms).
pub const N_FFT: usize = 400;
/// Samples between frames (10 ms).
pub const HOP: usize = 160;
/// Mel bands.
pub const N_MELS: usize = 40;

/// The mel spectrogram of the GE2E encoder (see the module documentation).
pub struct MelSpectrogram {
    window: Vec<f64>,
    /// `[N_MELS][N_FFT / 2 + 1]`.
    filters: Vec<Vec<f64>>,
    fft: Arc<dyn RealToComplex<f64>>,
}

impl std::fmt::Debug for MelSpectrogram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MelSpectrogram").finish_non_exhaustive()
    }
}

/// Hz to Slaney's mel: linear below 1 kHz (3 mels per 200 Hz), logarithmic above.
fn hz_to_mel(f: f64) -> f64 {
    let (min_log_hz, min_log_mel, step) = (1000.0, 15.0, (6.4f64).ln() / 27.0);
    if f >= min_log_hz {
        min_log_mel + (f / min_log_hz).ln() / step
    } else {
        f / (200.0 / 3.0)
    }
}

fn mel_to_hz(m: f64) -> f64 {
    let (min_log_hz, min_log_mel, step) = (1000.0, 15.0, (6.4f64).ln() / 27.0);
    if m >= min_log_mel {
        min_log_hz * (step * (m - min_log_mel)).exp()
    } else {
        m * (200.0 / 3.0)
    }
}

/// librosa's `filters.mel(sr, n_fft, n_mels, fmin=0, fmax=sr/2, htk=False, norm="slaney")`.
fn slaney_filters(rate: f64, n_fft: usize, n_mels: usize) -> Vec<Vec<f64>> {
    let bins = n_fft / 2 + 1;
    let freqs: Vec<f64> = (0..bins)
        .map(|k| k as f64 * rate / 2.0 / (bins - 1) as f64)
        .collect();
    let (lo, hi) = (hz_to_mel(0.0), hz_to_mel(rate / 2.0));
    let edges: Vec<f64> = (0..n_mels + 2)
        .map(|i| mel_to_hz(lo + (hi - lo) * i as f64 / (n_mels + 1) as f64))
        .collect();
    (0..n_mels)
        .map(|i| {
            let area = 2.0 / (edges[i + 2] - edges[i]);
            freqs
                .iter()
                .map(|&f| {
                    let lower = (f - edges[i]) / (edges[i + 1] - edges[i]);
                    let upper = (edges[i + 2] - f) / (edges[i + 2] - edges[i + 1]);
                    lower.min(upper).max(0.0) * area
                })
                .collect()
        })
        .collect()
}

/// Raises `samples` (scaled to [-1, 1]) to `target_dbfs` when they are quieter, as
/// Resemblyzer's `normalize_volume(wav, -30, increase_only=True)`; silence stays silence.
pub fn normalise_volume(samples: &mut [f64], target_dbfs: f64) {
    let n = samples.len().max(1) as f64;
    let power = samples.iter().map(|x| x * x).sum::<f64>() / n;
    if power <= 0.0 {
        return;
    }
    let change = target_dbfs - 10.0 * power.log10();
    if change > 0.0 {
        let gain = 10f64.powf(change / 20.0);
        samples.iter_mut().for_each(|x| *x *= gain);
    }
}

impl MelSpectrogram {
    /// The encoder's front end.
    pub fn new() -> Self {
        let window = (0..N_FFT)
            .map(|n| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * n as f64 / N_FFT as f64).cos())
            .collect();
        MelSpectrogram {
            window,
            filters: slaney_filters(f64::from(SAMPLE_RATE), N_FFT, N_MELS),
            fft: RealFftPlanner::<f64>::new().plan_fft_forward(N_FFT),
        }
    }

    /// Frames of a signal of `n` samples: `1 + n / HOP`.
    pub fn frame_count(n: usize) -> usize {
        1 + n / HOP
    }

    /// The mel spectrogram of `signal` (16 kHz, scaled to [-1, 1]): `frame_count(len)`
    /// frames of [`N_MELS`] powers. Frame `t` is centred on sample `t * HOP`.
    pub fn compute(&self, signal: &[f64]) -> Vec<[f32; N_MELS]> {
        let frames = Self::frame_count(signal.len());
        let half = (N_FFT / 2) as isize;
        let mut input = self.fft.make_input_vec();
        let mut spectrum = self.fft.make_output_vec();
        let mut scratch = self.fft.make_scratch_vec();
        let mut power = vec![0.0f64; N_FFT / 2 + 1];
        let mut out = Vec::with_capacity(frames);
        for t in 0..frames {
            let start = (t * HOP) as isize - half;
            for (i, x) in input.iter_mut().enumerate() {
                let s = start + i as isize;
                *x = if s >= 0 && (s as usize) < signal.len() {
                    signal[s as usize] * self.window[i]
                } else {
                    0.0
                };
            }
            self.fft
                .process_with_scratch(&mut input, &mut spectrum, &mut scratch)
                .expect("buffers made by the plan");
            for (p, c) in power.iter_mut().zip(&spectrum) {
                *p = c.norm_sqr();
            }
            let mut row = [0.0f32; N_MELS];
            for (r, f) in row.iter_mut().zip(&self.filters) {
                *r = f.iter().zip(&power).map(|(w, p)| w * p).sum::<f64>() as f32;
            }
            out.push(row);
        }
        out
    }
}

impl Default for MelSpectrogram {
    fn default() -> Self {
        Self::new()
    }
}

/// The samples of a 16 kHz waveform scaled to [-1, 1] (librosa's `load`), raised to -30 dBFS
/// as Resemblyzer's preprocessing does; another rate is an error naming `path`.
pub fn encoder_signal(audio: &crate::Audio, path: &std::path::Path) -> Result<Vec<f64>> {
    if audio.sample_rate != SAMPLE_RATE {
        return Err(SpeechError::format(
            path,
            format!(
                "the GE2E encoder reads 16 kHz audio, this file is at {} Hz (TIMIT and \
                 `agir speech corpus` write 16 kHz)",
                audio.sample_rate
            ),
        ));
    }
    let mut x: Vec<f64> = audio
        .samples
        .iter()
        .map(|&s| f64::from(s) / 32768.0)
        .collect();
    normalise_volume(&mut x, -30.0);
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slaney_scale_is_linear_below_1_khz_and_inverts() {
        assert!((hz_to_mel(1000.0) - 15.0).abs() < 1e-12);
        assert!((hz_to_mel(500.0) - 7.5).abs() < 1e-12);
        for f in [0.0, 300.0, 999.0, 1000.0, 4321.0, 8000.0] {
            assert!((mel_to_hz(hz_to_mel(f)) - f).abs() < 1e-9);
        }
    }

    #[test]
    fn each_filter_has_unit_area_in_hz_and_frames_are_centred() {
        let m = MelSpectrogram::new();
        assert_eq!(m.filters.len(), N_MELS);
        // Slaney's norm: a triangle of height 2 / width, so area 1 in Hz (bins 40 Hz apart);
        // the wide upper filters span enough bins for the sum to show it.
        for f in &m.filters[20..] {
            let area = f.iter().sum::<f64>() * 40.0;
            assert!((area - 1.0).abs() < 0.02, "{area}");
        }
        assert_eq!(MelSpectrogram::frame_count(16_000), 101);
        // A silent signal has silent frames; a constant one has power only near 0 Hz.
        assert!(m.compute(&[0.0; 1000]).iter().flatten().all(|&v| v == 0.0));
        let dc = m.compute(&[0.5; 4000]);
        assert!(
            dc[10][0] > 0.0 && dc[10][N_MELS - 1] < dc[10][0] * 1e-12,
            "{:?}",
            dc[10]
        );
    }

    #[test]
    fn quiet_audio_is_raised_to_minus_30_dbfs_and_loud_audio_kept() {
        let mut quiet = vec![0.001, -0.001, 0.001, -0.001];
        normalise_volume(&mut quiet, -30.0);
        let db = 10.0 * (quiet.iter().map(|x| x * x).sum::<f64>() / 4.0).log10();
        assert!((db + 30.0).abs() < 1e-9, "{db}");
        let mut loud = vec![0.5, -0.5];
        normalise_volume(&mut loud, -30.0);
        assert_eq!(loud, vec![0.5, -0.5]);
    }
}
