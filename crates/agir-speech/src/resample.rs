//! Rational resampling by polyphase FIR filtering, with the filter and the alignment of
//! `scipy.signal.resample_poly(x, up, down)` (a Kaiser-windowed sinc, beta 5, of
//! `2 * 10 * max(up, down) + 1` taps, zero padding at both ends, the output centred on the
//! input), so the whole front end can be checked against scipy + python_speech_features.
//!
//! Used for TIMIT's 16 kHz to the thesis' 8 kHz, and for espeak-ng's 22,050 Hz to 16 kHz in
//! the corpus generator.

use crate::error::{Result, SpeechError};

/// A resampler from one rate to another, its filter built once.
#[derive(Clone, Debug)]
pub struct Resampler {
    up: usize,
    down: usize,
    /// The filter, zero-padded in front so output sample 0 is centred (scipy's `n_pre_pad`).
    taps: Vec<f64>,
    /// Outputs of the padded filtering dropped at the start (scipy's `n_pre_remove`).
    skip: usize,
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The modified Bessel function of the first kind, order 0, by its power series (which
/// converges quickly for the Kaiser window's arguments, at most beta = 5 here).
fn bessel_i0(x: f64) -> f64 {
    let quarter = x * x / 4.0;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > sum * 1e-18 {
        term *= quarter / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

impl Resampler {
    /// A resampler from `from` Hz to `to` Hz.
    pub fn new(from: u32, to: u32) -> Result<Self> {
        if from == 0 || to == 0 {
            return Err(SpeechError::Invalid(format!(
                "cannot resample from {from} Hz to {to} Hz: rates must be positive"
            )));
        }
        let g = gcd(from as usize, to as usize);
        let (up, down) = (to as usize / g, from as usize / g);
        if up == 1 && down == 1 {
            return Ok(Resampler {
                up,
                down,
                taps: vec![1.0],
                skip: 0,
            });
        }
        let max_rate = up.max(down);
        let half_len = 10 * max_rate;
        let n = 2 * half_len + 1;
        let cutoff = 1.0 / max_rate as f64;
        let alpha = half_len as f64;
        let beta = 5.0;
        let i0_beta = bessel_i0(beta);
        let mut h: Vec<f64> = (0..n)
            .map(|i| {
                let m = i as f64 - alpha;
                let r = m / alpha;
                let window = bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / i0_beta;
                cutoff * sinc(cutoff * m) * window
            })
            .collect();
        let sum: f64 = h.iter().sum();
        for v in &mut h {
            *v = *v / sum * up as f64;
        }
        let pre_pad = down - half_len % down;
        let skip = (half_len + pre_pad) / down;
        let mut taps = vec![0.0; pre_pad];
        taps.extend(h);
        Ok(Resampler {
            up,
            down,
            taps,
            skip,
        })
    }

    /// The number of output samples for `n` input samples: `ceil(n * up / down)`.
    pub fn output_len(&self, n: usize) -> usize {
        (n * self.up).div_ceil(self.down)
    }

    /// Resamples `x`.
    pub fn process(&self, x: &[f64]) -> Vec<f64> {
        if self.up == 1 && self.down == 1 {
            return x.to_vec();
        }
        let n_out = self.output_len(x.len());
        let mut y = Vec::with_capacity(n_out);
        for j in 0..n_out {
            // Output j is sample `(j + skip) * down` of the input upsampled by `up` (zeros
            // between the samples) and filtered: only the taps that fall on real samples count.
            let t = (j + self.skip) * self.down;
            let first_tap = t % self.up;
            let mut acc = 0.0;
            let mut k = first_tap;
            while k < self.taps.len() && k <= t {
                let i = (t - k) / self.up;
                if i < x.len() {
                    acc += self.taps[k] * x[i];
                }
                k += self.up;
            }
            y.push(acc);
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_i0_matches_known_values() {
        // scipy.special.i0(1.0), i0(5.0)
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008_4).abs() < 1e-15);
        assert!((bessel_i0(5.0) - 27.239_871_823_604_442).abs() < 1e-12);
    }

    #[test]
    fn lengths_follow_scipy() {
        let r = Resampler::new(16000, 8000).unwrap();
        assert_eq!(r.output_len(16000), 8000);
        assert_eq!(r.output_len(16001), 8001);
        assert_eq!(r.process(&vec![0.0; 16001]).len(), 8001);
        let r = Resampler::new(22050, 16000).unwrap();
        assert_eq!(r.output_len(22050), 16000);
        assert_eq!(r.output_len(1), 1);
    }

    #[test]
    fn a_constant_stays_constant_away_from_the_edges() {
        let r = Resampler::new(16000, 8000).unwrap();
        let y = r.process(&vec![1000.0; 4000]);
        for v in &y[20..y.len() - 20] {
            assert!((v - 1000.0).abs() < 1e-6, "{v}");
        }
    }

    #[test]
    fn a_low_tone_passes_and_a_tone_above_the_new_nyquist_is_removed() {
        let r = Resampler::new(16000, 8000).unwrap();
        let tone = |f: f64| -> Vec<f64> {
            (0..16000)
                .map(|i| (2.0 * std::f64::consts::PI * f * i as f64 / 16000.0).sin())
                .collect()
        };
        let rms = |y: &[f64]| (y[200..7800].iter().map(|v| v * v).sum::<f64>() / 7600.0).sqrt();
        assert!((rms(&r.process(&tone(500.0))) - 0.5f64.sqrt()).abs() < 0.01);
        assert!(rms(&r.process(&tone(6000.0))) < 0.01);
    }

    #[test]
    fn zero_rates_are_refused() {
        assert!(Resampler::new(0, 8000).is_err());
    }
}
