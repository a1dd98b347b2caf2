//! The synthetic corpus end to end: generated with espeak-ng, read back by the TIMIT loader,
//! every speaker's 20 words found, the same seed giving the same bytes.
//!
//! espeak-ng is optional: without it these tests say so and pass, unless
//! `AGIR_REQUIRE_ESPEAK=1` (set by `.ci/run`, which installs it) makes its absence a failure.

use std::path::{Path, PathBuf};

use agir_speech::corpus::{read_words, vocabulary_spans};
use agir_speech::synth::{generate_corpus, CorpusSpec};
use agir_speech::{read_audio, Corpus, Split};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("agir-synth-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn generate(out: &Path, spec: &CorpusSpec) -> bool {
    match generate_corpus(out, spec, |_, _| {}) {
        Ok(_) => true,
        Err(agir_speech::SpeechError::Espeak(e))
            if std::env::var("AGIR_REQUIRE_ESPEAK").as_deref() != Ok("1") =>
        {
            eprintln!("skipped: espeak-ng is not available here ({e})");
            false
        }
        Err(e) => panic!("{e}"),
    }
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                ));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn a_generated_corpus_reads_back_with_every_word_and_is_byte_reproducible() {
    let spec = CorpusSpec {
        speakers: Some(3),
        seed: 7,
        ..CorpusSpec::default()
    };
    let (a, b) = (tmp("a"), tmp("b"));
    if !generate(&a, &spec) {
        return;
    }
    let corpus = Corpus::open(&a).unwrap();
    assert_eq!(corpus.speakers.len(), 3);
    assert!(corpus.split(Split::Test).count() >= 1);
    for s in &corpus.speakers {
        assert_eq!(s.utterances.len(), 10, "{}", s.id);
        assert_eq!(s.voice_print_utterances().count(), 8);
        let spans = vocabulary_spans(s).unwrap();
        for (sentence, span) in &spans {
            let audio = read_audio(&s.utterance(sentence).unwrap().audio).unwrap();
            assert_eq!(audio.sample_rate, 16000);
            assert!(
                span.begin < span.end && span.end <= audio.samples.len(),
                "{} {sentence} {}: {}..{} of {} samples",
                s.id,
                span.word,
                span.begin,
                span.end,
                audio.samples.len()
            );
            // A word lasts between 40 ms and 1.5 s.
            let ms = (span.end - span.begin) as f64 / 16.0;
            assert!(
                (40.0..1500.0).contains(&ms),
                "{} {}: {ms} ms",
                s.id,
                span.word
            );
        }
        let words = read_words(s.utterance("SA1").unwrap().words.as_ref().unwrap()).unwrap();
        assert!(words.windows(2).all(|w| w[0].end <= w[1].begin));
    }
    assert!(generate(&b, &spec));
    assert_eq!(files(&a), files(&b), "the same seed wrote different files");
    let other = tmp("c");
    assert!(generate(
        &other,
        &CorpusSpec {
            seed: 8,
            ..spec.clone()
        }
    ));
    assert_ne!(files(&a), files(&other));
    // A second generation into a full directory is refused before it writes anything.
    let e = generate_corpus(&a, &spec, |_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("already holds files"), "{e}");
    for d in [a, b, other] {
        let _ = std::fs::remove_dir_all(d);
    }
}
