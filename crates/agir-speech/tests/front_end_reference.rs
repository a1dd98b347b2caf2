//! The front end against values computed by python_speech_features 0.6 and scipy 1.17's
//! `resample_poly` on committed waveforms (`scripts/speech/make_mfcc_fixtures.py` wrote them):
//! MFCC and CMN to 1e-9, resampling to 1e-9, SPHERE and RIFF reading to the sample.

use agir_speech::{
    read_audio, sliding_cmn, CmnConfig, Features, FrontEnd, Mfcc, MfccConfig, Resampler,
};
use serde_json::Value;

mod common;
use common::{fixture, floats as vector, gz_json};

fn reference() -> Value {
    gz_json("mfcc-reference.json.gz")["values"].clone()
}

fn matrix(v: &Value) -> Features {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vector).collect();
    Features::from_rows(rows[0].len(), &rows).unwrap()
}

fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let (i, err) = got
        .iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
        .enumerate()
        .fold((0, 0.0), |m, (i, e)| if e > m.1 { (i, e) } else { m });
    assert!(
        err < tol,
        "{what}: value {i} differs by {err:e} (got {}, want {})",
        got[i],
        want[i]
    );
}

#[test]
fn mfcc_at_8khz_equals_python_speech_features() {
    let r = reference();
    let audio = read_audio(&fixture("voice8k.wav")).unwrap();
    assert_eq!(audio.sample_rate, 8000);
    let mfcc = Mfcc::new(MfccConfig::default()).unwrap();
    let got = mfcc.compute(&audio.to_f64()).unwrap();
    let want = matrix(&r["voice8k"]["mfcc"]);
    assert_eq!((got.frames(), got.dim()), (want.frames(), 20));
    assert_close("mfcc", got.as_slice(), want.as_slice(), 1e-9);
    for (key, window) in [("cmn300", 300), ("cmn30", 30)] {
        let cfg = CmnConfig {
            window,
            ..CmnConfig::default()
        };
        let got = sliding_cmn(&got, &cfg);
        assert_close(
            key,
            got.as_slice(),
            matrix(&r["voice8k"][key]).as_slice(),
            1e-9,
        );
    }
}

#[test]
fn resampling_equals_scipy_resample_poly() {
    let r = reference();
    let audio = read_audio(&fixture("voice16k.wav")).unwrap();
    let got = Resampler::new(16000, 8000)
        .unwrap()
        .process(&audio.to_f64());
    assert_close("16k->8k", &got, &vector(&r["voice16k"]["resampled"]), 1e-9);
    let input = vector(&r["voice22k_to_16k"]["input"]);
    let got = Resampler::new(22050, 16000).unwrap().process(&input);
    assert_close(
        "22050->16k",
        &got,
        &vector(&r["voice22k_to_16k"]["resampled"]),
        1e-9,
    );
}

#[test]
fn the_whole_front_end_at_16khz_equals_scipy_then_python_speech_features() {
    let r = reference();
    let audio = read_audio(&fixture("voice16k.wav")).unwrap();
    let got = FrontEnd::thesis(false).unwrap().features(&audio).unwrap();
    assert_close(
        "mfcc",
        got.as_slice(),
        matrix(&r["voice16k"]["mfcc"]).as_slice(),
        1e-9,
    );
    let got = FrontEnd::thesis(true).unwrap().features(&audio).unwrap();
    assert_close(
        "cmn",
        got.as_slice(),
        matrix(&r["voice16k"]["cmn300"]).as_slice(),
        1e-9,
    );
}

#[test]
fn sphere_and_riff_copies_read_to_the_same_samples() {
    // The SPHERE copy is big-endian, written by the Python script, not by agir.
    let sph = read_audio(&fixture("voice16k.sph")).unwrap();
    let wav = read_audio(&fixture("voice16k.wav")).unwrap();
    assert_eq!(sph, wav);
    assert_eq!(sph.samples.len(), 8000);
}
