//! A TIMIT-layout corpus of tones, written without espeak-ng: each speaker is a pitch, with SA1,
//! SA2 and one SX sentence of a second each (NIST SPHERE) and their `.WRD` word boundaries. For
//! tests and examples that need a corpus on disk (the reader, the front end, `agir repro isr`
//! end to end) on a machine without espeak-ng; its speakers are told apart by their pitch.

use std::path::{Path, PathBuf};

use crate::audio::{sphere_bytes, Audio};
use crate::corpus::VOCABULARY;
use crate::error::{Result, SpeechError};

/// Writes speaker `id` of `split` (`TRAIN` or `TEST`, dialect region 1) under `root`: a second
/// of a `pitch` Hz tone (with a faint 977 Hz one) at `rate` Hz for SA1, SA2 and SX1, the 20
/// words of the game (and SA2's "an") 800 samples apart. Returns the speaker's folder.
pub fn write_tone_speaker(
    root: &Path,
    split: &str,
    id: &str,
    rate: u32,
    pitch: f64,
) -> Result<PathBuf> {
    let dir = root.join(split).join("DR1").join(id);
    std::fs::create_dir_all(&dir).map_err(|e| SpeechError::io(&dir, e))?;
    let audio = Audio {
        sample_rate: rate,
        samples: (0..rate as usize)
            .map(|i| {
                let t = i as f64 / f64::from(rate);
                ((t * pitch * std::f64::consts::TAU).sin() * 8000.0 + (t * 977.0).sin() * 500.0)
                    as i16
            })
            .collect(),
    };
    let sa1: Vec<&str> = VOCABULARY[..11].to_vec();
    let mut sa2: Vec<&str> = VOCABULARY[11..15].to_vec();
    sa2.push("an");
    sa2.extend(&VOCABULARY[15..]);
    for (name, words) in [("SA1", sa1), ("SA2", sa2), ("SX1", vec!["hello"])] {
        let wav = dir.join(format!("{name}.WAV"));
        std::fs::write(&wav, sphere_bytes(&audio, name)).map_err(|e| SpeechError::io(&wav, e))?;
        let wrd: String = words
            .iter()
            .enumerate()
            .map(|(i, w)| format!("{} {} {w}\n", 400 + i * 1200, 1200 + i * 1200))
            .collect();
        let path = dir.join(format!("{name}.WRD"));
        std::fs::write(&path, wrd).map_err(|e| SpeechError::io(&path, e))?;
    }
    Ok(dir)
}

/// Writes `train` TRAIN and `test` TEST speakers under `root` (`MABC0`, `MABC1`, ... in that
/// order), speaker `i` at `pitch(i)` Hz.
pub fn write_tone_corpus(
    root: &Path,
    train: usize,
    test: usize,
    rate: u32,
    pitch: impl Fn(usize) -> f64,
) -> Result<()> {
    for i in 0..train + test {
        let split = if i < train { "TRAIN" } else { "TEST" };
        write_tone_speaker(root, split, &format!("MABC{i}"), rate, pitch(i))?;
    }
    Ok(())
}
