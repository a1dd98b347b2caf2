//! Kaldi's sliding-window cepstral mean normalisation (`apply-cmvn-sliding --norm-vars=false
//! --center=true --cmn-window=300`, thesis 5.6.1: "mean-normalised over a sliding window of 3
//! seconds"): each frame minus the mean of a window of `window` frames around it, the window
//! shifted inside the utterance at its ends, or the whole utterance when it is shorter.

use crate::features::Features;

/// The settings of [`sliding_cmn`]; the default is the thesis' (Kaldi's x-vector recipe).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CmnConfig {
    /// Window length in frames (`--cmn-window`).
    pub window: usize,
    /// Centre the window on the frame (`--center=true`); else it ends at the frame.
    pub center: bool,
    /// Minimum window at the start when not centred (`--min-cmn-window`, Kaldi's default 100).
    pub min_window: usize,
}

impl Default for CmnConfig {
    fn default() -> Self {
        CmnConfig {
            window: 300,
            center: true,
            min_window: 100,
        }
    }
}

/// The frames `[begin, end)` whose mean is subtracted from frame `t` of `n`, as Kaldi's
/// `SlidingWindowCmn` chooses them.
pub fn cmn_window(t: usize, n: usize, cfg: &CmnConfig) -> (usize, usize) {
    let (t, n, w) = (t as i64, n as i64, cfg.window as i64);
    let (mut begin, mut end) = if cfg.center {
        let begin = t - w / 2;
        let end = begin + w;
        let shift = if begin < 0 {
            -begin
        } else if end > n {
            n - end
        } else {
            0
        };
        (begin + shift, end + shift)
    } else {
        (t - w, (t + 1).max(cfg.min_window as i64))
    };
    begin = begin.max(0);
    end = end.min(n);
    (begin as usize, end as usize)
}

/// Subtracts from each frame the mean of its window ([`cmn_window`]); variances untouched.
pub fn sliding_cmn(features: &Features, cfg: &CmnConfig) -> Features {
    let (n, dim) = (features.frames(), features.dim());
    let mut out = features.clone();
    if n == 0 || cfg.window == 0 {
        return out;
    }
    // Running sums over the current window, moved one frame at a time as Kaldi does.
    let mut sum = vec![0.0f64; dim];
    let (mut lo, mut hi) = (0, 0);
    for t in 0..n {
        let (begin, end) = cmn_window(t, n, cfg);
        while hi < end {
            sum.iter_mut()
                .zip(features.frame(hi))
                .for_each(|(s, v)| *s += v);
            hi += 1;
        }
        while lo < begin {
            sum.iter_mut()
                .zip(features.frame(lo))
                .for_each(|(s, v)| *s -= v);
            lo += 1;
        }
        let size = (end - begin) as f64;
        out.frame_mut(t)
            .iter_mut()
            .zip(&sum)
            .for_each(|(v, s)| *v -= s / size);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_shift_inside_the_utterance() {
        let c = CmnConfig {
            window: 4,
            ..CmnConfig::default()
        };
        assert_eq!(cmn_window(0, 10, &c), (0, 4));
        assert_eq!(cmn_window(2, 10, &c), (0, 4));
        assert_eq!(cmn_window(3, 10, &c), (1, 5));
        assert_eq!(cmn_window(9, 10, &c), (6, 10));
        assert_eq!(cmn_window(1, 3, &c), (0, 3));
        let c = CmnConfig {
            window: 4,
            center: false,
            min_window: 2,
        };
        assert_eq!(cmn_window(0, 10, &c), (0, 2));
        assert_eq!(cmn_window(6, 10, &c), (2, 7));
    }

    #[test]
    fn matches_the_direct_mean_over_each_window() {
        let rows: Vec<Vec<f64>> = (0..37)
            .map(|t| vec![(t as f64 * 0.7).sin() * 5.0, t as f64])
            .collect();
        let f = Features::from_rows(2, &rows).unwrap();
        let c = CmnConfig {
            window: 9,
            ..CmnConfig::default()
        };
        let out = sliding_cmn(&f, &c);
        for t in 0..37 {
            let (b, e) = cmn_window(t, 37, &c);
            for (d, got) in out.frame(t).iter().enumerate() {
                let mean = (b..e).map(|u| rows[u][d]).sum::<f64>() / (e - b) as f64;
                assert!((got - (rows[t][d] - mean)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_short_utterance_loses_its_whole_mean() {
        let f = Features::from_rows(1, &[vec![1.0], vec![2.0], vec![6.0]]).unwrap();
        let out = sliding_cmn(&f, &CmnConfig::default());
        assert_eq!(out.as_slice(), &[-2.0, -1.0, 3.0]);
    }
}
