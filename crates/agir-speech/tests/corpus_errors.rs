//! A TIMIT-layout corpus written by hand (no espeak-ng): it reads back, and its defects (a
//! missing SA1, a missing .WRD, audio at another rate than its word boundaries, a truncated
//! file) are refused with errors that name the file.

use std::path::{Path, PathBuf};

use agir_speech::audio::{read_audio, riff_bytes};
use agir_speech::{embed_corpus, Corpus, EncoderConfig};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("agir-corpus-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A speaker folder with SA1, SA2 and one SX: a second of tone each, words 800 samples long.
fn speaker(root: &Path, split: &str, id: &str, rate: u32, pitch: f64) -> PathBuf {
    agir_speech::tones::write_tone_speaker(root, split, id, rate, pitch).unwrap()
}

/// Twelve speakers (9 TRAIN, 3 TEST) at `rate`, speaker `i` at `pitch(i)` Hz.
fn corpus(name: &str, rate: u32, pitch: impl Fn(usize) -> f64) -> PathBuf {
    let root = tmp(name);
    agir_speech::tones::write_tone_corpus(&root, 9, 3, rate, pitch).unwrap();
    root
}

/// The error embedding the corpus at `root` gives.
fn embed_error(root: &Path) -> String {
    let c = Corpus::open(root).unwrap();
    let small = EncoderConfig::MfccLda {
        dim: 4,
        shrinkage: 0.1,
    };
    embed_corpus(&c, &small).unwrap_err().to_string()
}

#[test]
fn a_hand_written_corpus_reads_and_embeds() {
    let root = corpus("ok", 16000, |i| 100.0 + 10.0 * i as f64);
    // Lower-case names and a RIFF copy named `.WAV.wav` are read too.
    let d0 = root.join("TRAIN/DR1/MABC0");
    std::fs::rename(d0.join("SA1.WAV"), d0.join("sa1.wav")).unwrap();
    std::fs::rename(d0.join("SA1.WRD"), d0.join("sa1.wrd")).unwrap();
    let d1 = root.join("TRAIN/DR1/MABC1");
    let sx = read_audio(&d1.join("SX1.WAV")).unwrap();
    std::fs::remove_file(d1.join("SX1.WAV")).unwrap();
    std::fs::write(d1.join("SX1.WAV.wav"), riff_bytes(&sx)).unwrap();
    let c = Corpus::open(&root).unwrap();
    assert_eq!(c.speakers.len(), 12);
    let e = embed_corpus(
        &c,
        &EncoderConfig::MfccLda {
            dim: 4,
            shrinkage: 0.1,
        },
    )
    .unwrap();
    assert_eq!(e.speakers[0].words.len(), 20);
    assert_eq!(e.speakers[0].voice_print.len(), 4);
    // The GE2E encoder too, where its weights are (ge2e_reference.rs requires them in CI).
    let ge2e = EncoderConfig::from_name("ge2e").unwrap().with_dim(4);
    if ge2e.weights_path().is_some_and(|p| p.exists()) {
        let g = embed_corpus(&c, &ge2e).unwrap();
        assert_eq!(g.speakers.len(), 12);
        assert_eq!(g.speakers[3].words.len(), 20);
        let norm: f32 = g.speakers[3].voice_print.iter().map(|v| v * v).sum::<f32>();
        assert!(
            norm > 0.1,
            "a voice print of mean unit-norm vectors: {norm}"
        );
        // Too many dimensions for 12 speakers is refused before anything is embedded.
        let err = embed_corpus(&c, &ge2e.with_dim(20))
            .unwrap_err()
            .to_string();
        assert!(err.contains("TRAIN speakers"), "{err}");
    }
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn defects_are_refused_naming_the_file() {
    // No SA1.
    let root = tmp("nosa1");
    let dir = speaker(&root, "TRAIN", "FXYZ0", 16000, 120.0);
    std::fs::remove_file(dir.join("SA1.WAV")).unwrap();
    let e = Corpus::open(&root).unwrap_err().to_string();
    assert!(e.contains("FXYZ0") && e.contains("SA1.WAV"), "{e}");
    // No SA2.WRD.
    let root = tmp("nowrd");
    let dir = speaker(&root, "TRAIN", "FXYZ0", 16000, 120.0);
    std::fs::remove_file(dir.join("SA2.WRD")).unwrap();
    let e = Corpus::open(&root).unwrap_err().to_string();
    assert!(e.contains("SA2.WRD"), "{e}");
    // Audio at 8 kHz under 16 kHz word boundaries: the last words end past the audio.
    let root = corpus("rate", 8000, |_| 130.0);
    let e = embed_error(&root);
    assert!(e.contains("SA1.WAV") && e.contains("8000 Hz"), "{e}");
    // A truncated waveform.
    let root = corpus("trunc", 16000, |_| 130.0);
    let sx = root.join("TRAIN/DR1/MABC3/SX1.WAV");
    let bytes = std::fs::read(&sx).unwrap();
    std::fs::write(&sx, &bytes[..2000]).unwrap();
    let e = embed_error(&root);
    assert!(
        e.contains("MABC3/SX1.WAV") && e.contains("truncated"),
        "{e}"
    );
    for d in ["nosa1", "nowrd", "rate", "trunc"] {
        let _ = std::fs::remove_dir_all(tmp(d));
    }
}
