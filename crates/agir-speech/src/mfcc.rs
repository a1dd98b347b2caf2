//! Mel-frequency cepstral coefficients exactly as `python_speech_features.mfcc` 0.6 computes
//! them (thesis 5.6.1: 8 kHz, 20 coefficients, 25 ms frames every 10 ms): pre-emphasis,
//! framing with zero padding of the last frame, a Hamming window, the power spectrum
//! `|FFT|^2 / nfft`, triangular mel filters on FFT bins, the log, an orthonormal DCT-II, the
//! sinusoidal lifter, and coefficient 0 replaced by the log frame energy.

use std::sync::Arc;

use realfft::{RealFftPlanner, RealToComplex};

use crate::error::{Result, SpeechError};
use crate::features::Features;

/// The settings of the front end; the default is the thesis' (and the issue's) call:
/// `mfcc(x, samplerate=8000, winlen=0.025, winstep=0.01, numcep=20, nfilt=23, nfft=256,
/// lowfreq=20, highfreq=3700, preemph=0.97, ceplifter=22, appendEnergy=True,
/// winfunc=numpy.hamming)`.
#[derive(Clone, Debug, PartialEq)]
pub struct MfccConfig {
    /// Samples per second of the input.
    pub sample_rate: u32,
    /// Frame length in seconds.
    pub winlen: f64,
    /// Frame step in seconds.
    pub winstep: f64,
    /// Coefficients kept.
    pub numcep: usize,
    /// Mel filters.
    pub nfilt: usize,
    /// FFT size (at least the frame length).
    pub nfft: usize,
    /// Lowest filter edge, Hz.
    pub lowfreq: f64,
    /// Highest filter edge, Hz (at most half the sample rate).
    pub highfreq: f64,
    /// Pre-emphasis coefficient (0: none).
    pub preemph: f64,
    /// Lifter coefficient (0: none).
    pub ceplifter: f64,
    /// Replace coefficient 0 by the log of the frame's energy.
    pub append_energy: bool,
}

impl Default for MfccConfig {
    fn default() -> Self {
        MfccConfig {
            sample_rate: 8000,
            winlen: 0.025,
            winstep: 0.01,
            numcep: 20,
            nfilt: 23,
            nfft: 256,
            lowfreq: 20.0,
            highfreq: 3700.0,
            preemph: 0.97,
            ceplifter: 22.0,
            append_energy: true,
        }
    }
}

/// A ready front end: window, filters, DCT and lifter built once for a configuration.
pub struct Mfcc {
    cfg: MfccConfig,
    frame_len: usize,
    frame_step: usize,
    window: Vec<f64>,
    /// `nfilt x (nfft / 2 + 1)`, row-major.
    filters: Vec<f64>,
    /// `numcep x nfilt`, row-major, lifter folded in.
    dct: Vec<f64>,
    fft: Arc<dyn RealToComplex<f64>>,
}

impl std::fmt::Debug for Mfcc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mfcc").field("cfg", &self.cfg).finish()
    }
}

fn hz_to_mel(hz: f64) -> f64 {
    2595.0 * (1.0 + hz / 700.0).log10()
}

fn mel_to_hz(mel: f64) -> f64 {
    700.0 * (10f64.powf(mel / 2595.0) - 1.0)
}

impl Mfcc {
    /// Builds the front end, refusing settings python_speech_features would not run
    /// faithfully (a frame longer than the FFT is truncated there, with a warning).
    pub fn new(cfg: MfccConfig) -> Result<Self> {
        let invalid = |m: String| Err(SpeechError::Invalid(m));
        if cfg.sample_rate == 0 {
            return invalid("MFCC: sample_rate must be positive".into());
        }
        let rate = f64::from(cfg.sample_rate);
        // python_speech_features rounds half up (decimal); lengths are positive here.
        let frame_len = (cfg.winlen * rate).round() as usize;
        let frame_step = (cfg.winstep * rate).round() as usize;
        if !(cfg.winlen.is_finite() && cfg.winstep.is_finite()) || frame_len == 0 || frame_step == 0
        {
            return invalid(format!(
                "MFCC: winlen {} s and winstep {} s must each be at least one sample at {} Hz",
                cfg.winlen, cfg.winstep, cfg.sample_rate
            ));
        }
        if cfg.nfft < frame_len {
            return invalid(format!(
                "MFCC: nfft {} is shorter than a frame ({frame_len} samples): raise nfft",
                cfg.nfft
            ));
        }
        if cfg.nfilt == 0 || cfg.numcep == 0 || cfg.numcep > cfg.nfilt {
            return invalid(format!(
                "MFCC: numcep {} must be between 1 and nfilt {}",
                cfg.numcep, cfg.nfilt
            ));
        }
        if !(0.0 <= cfg.lowfreq && cfg.lowfreq < cfg.highfreq && cfg.highfreq <= rate / 2.0) {
            return invalid(format!(
                "MFCC: need 0 <= lowfreq ({}) < highfreq ({}) <= sample_rate / 2 ({})",
                cfg.lowfreq,
                cfg.highfreq,
                rate / 2.0
            ));
        }
        let window = (0..frame_len)
            .map(|n| {
                if frame_len == 1 {
                    1.0
                } else {
                    0.54 - 0.46
                        * (2.0 * std::f64::consts::PI * n as f64 / (frame_len - 1) as f64).cos()
                }
            })
            .collect();
        let bins = cfg.nfft / 2 + 1;
        let (low, high) = (hz_to_mel(cfg.lowfreq), hz_to_mel(cfg.highfreq));
        let points: Vec<f64> = (0..cfg.nfilt + 2)
            .map(|i| {
                let mel = low + (high - low) * i as f64 / (cfg.nfilt + 1) as f64;
                ((cfg.nfft + 1) as f64 * mel_to_hz(mel) / rate).floor()
            })
            .collect();
        let mut filters = vec![0.0; cfg.nfilt * bins];
        for j in 0..cfg.nfilt {
            let (a, b, c) = (points[j], points[j + 1], points[j + 2]);
            for i in a as usize..b as usize {
                filters[j * bins + i] = (i as f64 - a) / (b - a);
            }
            for i in b as usize..c as usize {
                filters[j * bins + i] = (c - i as f64) / (c - b);
            }
        }
        let n = cfg.nfilt as f64;
        let dct = (0..cfg.numcep)
            .flat_map(|k| {
                let scale = if k == 0 {
                    (1.0 / n).sqrt()
                } else {
                    (2.0 / n).sqrt()
                };
                let lift = if cfg.ceplifter > 0.0 {
                    1.0 + cfg.ceplifter / 2.0
                        * (std::f64::consts::PI * k as f64 / cfg.ceplifter).sin()
                } else {
                    1.0
                };
                (0..cfg.nfilt).map(move |m| {
                    scale
                        * lift
                        * (std::f64::consts::PI * k as f64 * (2 * m + 1) as f64 / (2.0 * n)).cos()
                })
            })
            .collect();
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(cfg.nfft);
        Ok(Mfcc {
            cfg,
            frame_len,
            frame_step,
            window,
            filters,
            dct,
            fft,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MfccConfig {
        &self.cfg
    }

    /// Samples per frame and between frame starts.
    pub fn frame_geometry(&self) -> (usize, usize) {
        (self.frame_len, self.frame_step)
    }

    /// The number of frames python_speech_features makes of `n` samples: one if `n` fits in a
    /// frame, else enough for the last frame to reach past the end (zero-padded).
    pub fn frame_count(&self, n: usize) -> usize {
        if n <= self.frame_len {
            1
        } else {
            1 + (n - self.frame_len).div_ceil(self.frame_step)
        }
    }

    /// The coefficients of `signal` (in any scale: TIMIT's integers, as python_speech_features
    /// is given them by `scipy.io.wavfile`), one row per frame.
    pub fn compute(&self, signal: &[f64]) -> Result<Features> {
        if signal.is_empty() {
            return Err(SpeechError::Invalid(
                "MFCC of an empty signal: there is no frame to compute".into(),
            ));
        }
        if let Some(i) = signal.iter().position(|v| !v.is_finite()) {
            return Err(SpeechError::Invalid(format!(
                "MFCC: sample {i} is {}, not a finite number",
                signal[i]
            )));
        }
        let cfg = &self.cfg;
        let frames = self.frame_count(signal.len());
        let bins = cfg.nfft / 2 + 1;
        let mut out = Features::zeros(frames, cfg.numcep);
        let mut input = self.fft.make_input_vec();
        let mut spectrum = self.fft.make_output_vec();
        let mut scratch = self.fft.make_scratch_vec();
        let mut power = vec![0.0; bins];
        let mut log_mel = vec![0.0; cfg.nfilt];
        let emphasised = |i: usize| -> f64 {
            match i {
                0 => signal[0],
                i if i < signal.len() => signal[i] - cfg.preemph * signal[i - 1],
                _ => 0.0,
            }
        };
        for t in 0..frames {
            let start = t * self.frame_step;
            input.iter_mut().for_each(|v| *v = 0.0);
            for (n, w) in self.window.iter().enumerate() {
                input[n] = emphasised(start + n) * w;
            }
            self.fft
                .process_with_scratch(&mut input, &mut spectrum, &mut scratch)
                .map_err(|e| SpeechError::Invalid(format!("MFCC FFT: {e}")))?;
            let mut energy = 0.0;
            for (p, c) in power.iter_mut().zip(&spectrum) {
                *p = c.norm_sqr() / cfg.nfft as f64;
                energy += *p;
            }
            for (j, m) in log_mel.iter_mut().enumerate() {
                let row = &self.filters[j * bins..(j + 1) * bins];
                let e: f64 = row.iter().zip(&power).map(|(f, p)| f * p).sum();
                *m = if e == 0.0 { f64::EPSILON } else { e }.ln();
            }
            let row = out.frame_mut(t);
            for (k, c) in row.iter_mut().enumerate() {
                let d = &self.dct[k * cfg.nfilt..(k + 1) * cfg.nfilt];
                *c = d.iter().zip(&log_mel).map(|(a, b)| a * b).sum();
            }
            if cfg.append_energy {
                row[0] = if energy == 0.0 { f64::EPSILON } else { energy }.ln();
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_counts_follow_python_speech_features() {
        let m = Mfcc::new(MfccConfig::default()).unwrap();
        assert_eq!(m.frame_geometry(), (200, 80));
        assert_eq!(m.frame_count(1), 1);
        assert_eq!(m.frame_count(200), 1);
        assert_eq!(m.frame_count(201), 2);
        assert_eq!(m.frame_count(280), 2);
        assert_eq!(m.frame_count(281), 3);
    }

    #[test]
    fn silence_gives_the_log_of_machine_epsilon() {
        let m = Mfcc::new(MfccConfig::default()).unwrap();
        let f = m.compute(&[0.0; 400]).unwrap();
        assert_eq!(f.frames(), 4);
        assert_eq!(f.frame(0)[0], f64::EPSILON.ln());
    }

    #[test]
    fn bad_settings_and_input_are_refused() {
        let cfg = MfccConfig {
            nfft: 128,
            ..MfccConfig::default()
        };
        assert!(Mfcc::new(cfg).unwrap_err().to_string().contains("nfft"));
        let cfg = MfccConfig {
            highfreq: 5000.0,
            ..MfccConfig::default()
        };
        assert!(Mfcc::new(cfg).is_err());
        let m = Mfcc::new(MfccConfig::default()).unwrap();
        assert!(m.compute(&[]).is_err());
        assert!(m.compute(&[0.0, f64::NAN]).is_err());
    }
}
