//! The thesis' front end in one call (5.6.1): a waveform at any rate, resampled to 8 kHz
//! ([`Resampler`], as scipy's `resample_poly`), 20 MFCC ([`Mfcc`]), then sliding CMN
//! ([`sliding_cmn`]) over the whole utterance.

use crate::audio::Audio;
use crate::cmn::{sliding_cmn, CmnConfig};
use crate::error::Result;
use crate::features::Features;
use crate::mfcc::{Mfcc, MfccConfig};
use crate::resample::Resampler;

/// Resampling, MFCC and (optionally) CMN, built once and applied to many utterances.
#[derive(Debug)]
pub struct FrontEnd {
    mfcc: Mfcc,
    cmn: Option<CmnConfig>,
    resamplers: std::sync::Mutex<Vec<(u32, std::sync::Arc<Resampler>)>>,
}

impl FrontEnd {
    /// The thesis' front end: 8 kHz MFCC of [`MfccConfig::default`], CMN of
    /// [`CmnConfig::default`] when `cmn`.
    pub fn thesis(cmn: bool) -> Result<Self> {
        Self::new(MfccConfig::default(), cmn.then(CmnConfig::default))
    }

    /// A front end of the given settings.
    pub fn new(mfcc: MfccConfig, cmn: Option<CmnConfig>) -> Result<Self> {
        Ok(FrontEnd {
            mfcc: Mfcc::new(mfcc)?,
            cmn,
            resamplers: std::sync::Mutex::new(Vec::new()),
        })
    }

    /// The MFCC settings.
    pub fn mfcc(&self) -> &Mfcc {
        &self.mfcc
    }

    fn resampler(&self, from: u32) -> Result<std::sync::Arc<Resampler>> {
        let mut cache = self.resamplers.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, r)) = cache.iter().find(|(rate, _)| *rate == from) {
            return Ok(r.clone());
        }
        let r = std::sync::Arc::new(Resampler::new(from, self.mfcc.config().sample_rate)?);
        cache.push((from, r.clone()));
        Ok(r)
    }

    /// The samples of `audio` at the front end's rate (as they are when the rates agree).
    pub fn resampled(&self, audio: &Audio) -> Result<Vec<f64>> {
        let x = audio.to_f64();
        if audio.sample_rate == self.mfcc.config().sample_rate {
            return Ok(x);
        }
        Ok(self.resampler(audio.sample_rate)?.process(&x))
    }

    /// The features of a whole utterance.
    pub fn features(&self, audio: &Audio) -> Result<Features> {
        let mfcc = self.mfcc.compute(&self.resampled(audio)?)?;
        Ok(match &self.cmn {
            Some(c) => sliding_cmn(&mfcc, c),
            None => mfcc,
        })
    }
}
