//! A TIMIT-layout corpus written by hand (no espeak-ng): it reads back, and its defects (a
//! missing SA1, a missing .WRD, audio at another rate than its word boundaries, a truncated
//! file) are refused with errors that name the file.

use std::path::{Path, PathBuf};

use agir_speech::audio::{read_audio, riff_bytes, sphere_bytes, Audio};
use agir_speech::corpus::VOCABULARY;
use agir_speech::{embed_corpus, Corpus, EncoderConfig};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("agir-corpus-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A speaker folder with SA1, SA2 and one SX: a second of tone each, words 800 samples long.
fn speaker(root: &Path, split: &str, id: &str, rate: u32, pitch: f64) -> PathBuf {
    let dir = root.join(split).join("DR1").join(id);
    std::fs::create_dir_all(&dir).unwrap();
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
        std::fs::write(dir.join(format!("{name}.WAV")), sphere_bytes(&audio, name)).unwrap();
        let wrd: String = words
            .iter()
            .enumerate()
            .map(|(i, w)| format!("{} {} {w}\n", 400 + i * 1200, 1200 + i * 1200))
            .collect();
        std::fs::write(dir.join(format!("{name}.WRD")), wrd).unwrap();
    }
    dir
}

/// Twelve speakers (9 TRAIN, 3 TEST) at `rate`, speaker `i` at `pitch(i)` Hz.
fn corpus(name: &str, rate: u32, pitch: impl Fn(usize) -> f64) -> PathBuf {
    let root = tmp(name);
    for i in 0..12 {
        let split = if i < 9 { "TRAIN" } else { "TEST" };
        speaker(&root, split, &format!("MABC{i}"), rate, pitch(i));
    }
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
