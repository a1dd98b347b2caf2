//! The GE2E encoder against Resemblyzer 0.1.4 itself (librosa 0.11's mel spectrogram, its torch
//! `VoiceEncoder` with the pretrained weights) on the committed waveform voice16k.wav
//! (`scripts/speech/make_ge2e_fixtures.py` wrote the values): the mel spectrogram and the
//! partial slices always; the d-vectors when the converted weights are present
//! (`python3 scripts/speech/fetch_ge2e.py`; `AGIR_REQUIRE_GE2E=1` makes their absence a
//! failure, as CI sets it).

use std::path::Path;

use agir_speech::ge2e::{default_weights_path, partial_slices, Ge2e};
use agir_speech::mel::{encoder_signal, MelSpectrogram, N_MELS};
use agir_speech::{read_audio, Audio};
use serde_json::Value;

mod common;
use common::{fixture, floats, gz_json};

fn reference() -> Value {
    gz_json("ge2e-reference.json.gz")
}

fn clip() -> Audio {
    read_audio(&fixture("voice16k.wav")).unwrap()
}

fn mel_of(audio: &Audio) -> (Vec<[f32; N_MELS]>, usize) {
    let signal = encoder_signal(audio, &fixture("voice16k.wav")).unwrap();
    (MelSpectrogram::new().compute(&signal), signal.len())
}

#[test]
fn the_mel_spectrogram_is_librosas() {
    let r = reference();
    let want: Vec<Vec<f64>> = r["mel"].as_array().unwrap().iter().map(floats).collect();
    let (got, _) = mel_of(&clip());
    assert_eq!(got.len(), want.len(), "frames");
    // librosa computes in float32: compare relative to each frame's largest band.
    for (t, (g, w)) in got.iter().zip(&want).enumerate() {
        let scale = w.iter().cloned().fold(0.0, f64::max).max(1e-12);
        for (k, (a, b)) in g.iter().zip(w).enumerate() {
            let err = (f64::from(*a) - b).abs() / scale;
            assert!(err < 1e-5, "frame {t} band {k}: {a} vs {b}");
        }
    }
}

#[test]
fn partials_are_resemblyzers() {
    let r = reference();
    let tiles = r["tiles"].as_u64().unwrap() as usize;
    let want: Vec<std::ops::Range<usize>> = r["partials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_u64().unwrap() as usize..p[1].as_u64().unwrap() as usize)
        .collect();
    assert_eq!(partial_slices(clip().samples.len() * tiles), want);
}

fn weights() -> Option<Ge2e> {
    let path = default_weights_path();
    if !path.exists() {
        assert!(
            std::env::var("AGIR_REQUIRE_GE2E").is_err(),
            "AGIR_REQUIRE_GE2E is set but {} is missing: run python3 scripts/speech/fetch_ge2e.py",
            path.display()
        );
        eprintln!(
            "skipped: no GE2E weights at {} (python3 scripts/speech/fetch_ge2e.py)",
            path.display()
        );
        return None;
    }
    Some(Ge2e::load(&path).unwrap())
}

fn assert_close(got: &[f32], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len());
    let dot: f64 = got.iter().zip(want).map(|(a, b)| f64::from(*a) * b).sum();
    let worst = got
        .iter()
        .zip(want)
        .map(|(a, b)| (f64::from(*a) - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 2e-5 && dot > 0.99999,
        "{what}: max |diff| {worst}, cosine {dot}"
    );
}

#[test]
fn a_segment_and_an_utterance_embed_as_resemblyzer_embeds_them() {
    let Some(net) = weights() else { return };
    let r = reference();
    let (mel, _) = mel_of(&clip());
    let seg = &r["segment"];
    let (a, b) = (
        seg[0].as_u64().unwrap() as usize,
        seg[1].as_u64().unwrap() as usize,
    );
    let got = net.embed_sequences(&[&mel[a..b]]);
    assert_close(&got[0], &floats(&r["segment_embedding"]), "segment");
    // A batch pads shorter sequences: each keeps its own embedding.
    let both = net.embed_sequences(&[&mel[a..a + 5], &mel[a..b]]);
    assert_close(&both[1], &floats(&r["segment_embedding"]), "padded batch");
    let tiles = r["tiles"].as_u64().unwrap() as usize;
    let long = Audio {
        sample_rate: 16_000,
        samples: clip().samples.repeat(tiles),
    };
    let (mel, samples) = mel_of(&long);
    let got = net.embed_utterance(&mel, samples);
    assert_close(&got, &floats(&r["utterance_embedding"]), "utterance");
    // Batched with others, in any order, a sequence keeps its d-vector.
    let many = net.embed_many(&[&mel[..150], &mel[3..4], &mel[a..b], &mel[..60]]);
    assert_close(&many[2], &floats(&r["segment_embedding"]), "embed_many");
    assert_eq!(many[0], net.embed_sequences(&[&mel[..150]])[0]);
}

#[test]
fn missing_or_foreign_weights_say_what_to_do() {
    let dir = std::env::temp_dir().join(format!("agir-ge2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = Ge2e::load(&dir.join("none.safetensors")).unwrap_err();
    assert!(missing.to_string().contains("fetch_ge2e.py"), "{missing}");
    std::fs::write(dir.join("junk.safetensors"), b"not a tensor file").unwrap();
    let junk = Ge2e::load(&dir.join("junk.safetensors")).unwrap_err();
    assert!(
        junk.to_string().contains("not a safetensors file"),
        "{junk}"
    );
    // A valid safetensors file without the encoder's tensors.
    let header = br#"{"x":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}}"#;
    let mut bytes = (header.len() as u64).to_le_bytes().to_vec();
    bytes.extend_from_slice(header);
    bytes.extend_from_slice(&1.0f32.to_le_bytes());
    std::fs::write(dir.join("other.safetensors"), bytes).unwrap();
    let other = Ge2e::load(&dir.join("other.safetensors")).unwrap_err();
    assert!(other.to_string().contains("not Resemblyzer's"), "{other}");
    // Audio at another rate is refused, naming the rate.
    let eight = Audio {
        sample_rate: 8000,
        samples: vec![0; 800],
    };
    let err = encoder_signal(&eight, Path::new("x.wav")).unwrap_err();
    assert!(err.to_string().contains("16 kHz"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
