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
