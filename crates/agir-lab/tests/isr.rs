//! `agir repro isr`'s core on embeddings made by hand (no audio, no espeak-ng): every method
//! is evaluated, the enquirer beats random words where only some words tell speakers apart,
//! and a fixed policy's diversity is 1.

use agir_lab::experiments::isr::{run_seed, IsrScale};
use agir_speech::{EmbeddedCorpus, EncoderConfig, SpeakerEmbedding, Split};
use rand::{Rng, SeedableRng};

/// 60 training and 20 test speakers of 8-d embeddings: words 0-2 are close to the voice,
/// the other 17 mostly noise.
fn toy() -> EmbeddedCorpus {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let speakers = (0..80)
        .map(|i| {
            let centre: Vec<f32> = (0..8).map(|_| rng.random_range(-1.0..1.0)).collect();
            let words = (0..20)
                .map(|w| {
                    let noise = if w < 3 { 0.3 } else { 2.5 };
                    centre
                        .iter()
                        .map(|c| c + noise * rng.random_range(-1.0..1.0f32))
                        .collect()
                })
                .collect();
            SpeakerEmbedding {
                id: format!("S{i}"),
                split: if i < 60 { Split::Train } else { Split::Test },
                region: 1,
                voice_print: centre,
                words,
            }
        })
        .collect();
    EmbeddedCorpus {
        encoder: EncoderConfig::MfccLda {
            dim: 8,
            shrinkage: 0.1,
        },
        dim: 8,
        speakers,
    }
}

#[test]
fn the_enquirer_asks_better_words_than_random_and_every_method_is_measured() {
    let r = run_seed(&toy(), IsrScale::Smoke, 0).unwrap();
    let [random, heuristic, fixed, rl] = r.accuracy;
    assert!(rl > random + 0.05, "rl {rl:.3} vs random {random:.3}");
    assert!(heuristic > random && fixed > random, "{:?}", r.accuracy);
    assert_eq!(r.jaccard[2], 1.0);
    assert!(
        r.jaccard[0] < 0.2,
        "random words' diversity {}",
        r.jaccard[0]
    );
    assert_eq!(r.by_words.len(), 20);
    assert_eq!(r.by_turns.len(), 4);
    assert!(!r.curve.is_empty());
    // More words help the guesser.
    assert!(r.by_words[19] > r.by_words[0]);
}

/// `agir repro isr` end to end on a corpus on disk (tones, one pitch per speaker: no
/// espeak-ng): the guesser tells the speakers apart far above chance (1 in 5), and the same
/// command run again reuses the finished seed.
#[test]
fn repro_isr_runs_on_a_corpus_on_disk_and_reuses_finished_seeds() {
    use agir_lab::experiments::isr::Isr;
    let root = std::env::temp_dir().join(format!("agir-isr-e2e-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let corpus = root.join("corpus");
    // 48 TRAIN speakers: 39 after the validation split, enough for the smoke scale's LDA to 32.
    agir_speech::tones::write_tone_corpus(&corpus, 48, 12, 16000, |i| 90.0 + 7.0 * i as f64)
        .unwrap();
    let isr = Isr {
        corpus: Some(corpus),
        scale: IsrScale::Smoke,
        encoder: EncoderConfig::default(),
        seeds: 1,
        out: root.join("out"),
        command: "test".into(),
    };
    let lines = isr.run().unwrap();
    assert!(root.join("out/seeds/0.json").exists());
    let summary = agir_lab::summary::Summary::read(root.join("out/summary.json")).unwrap();
    let random = summary.methods["random"].metrics["accuracy"].mean;
    assert!(random > 0.5, "random words, 5 guests: {random}");
    assert_eq!(isr.run().unwrap(), lines);
    // Reused, not retrained: a value written into the seed's file is what the summary reports.
    let path = root.join("out/seeds/0.json");
    let mut seed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    seed["result"]["accuracy"][0] = serde_json::json!(0.125);
    std::fs::write(&path, seed.to_string()).unwrap();
    isr.run().unwrap();
    let summary = agir_lab::summary::Summary::read(root.join("out/summary.json")).unwrap();
    assert_eq!(summary.methods["random"].metrics["accuracy"].mean, 0.125);
    let _ = std::fs::remove_dir_all(&root);
}
