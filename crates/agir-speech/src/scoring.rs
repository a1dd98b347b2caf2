//! The learning-free check of an embedded corpus: random-word games scored by cosine
//! similarity between the mean of the requested words' embeddings and each guest's voice
//! print (`shared/reference/speech-pipeline.md` 2). It says how discriminable a corpus is
//! through an encoder before any guesser is trained: the calibration of the synthetic corpus.

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use serde::Serialize;

use crate::corpus::Split;
use crate::encoder::EmbeddedCorpus;
use crate::error::{Result, SpeechError};

/// The accuracy of cosine scoring at one game size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CosineAccuracy {
    /// Guests per game.
    pub guests: usize,
    /// Words requested per game.
    pub words: usize,
    /// Games played.
    pub games: usize,
    /// Share of games where the speaker's voice print scored highest.
    pub accuracy: f64,
    /// Chance: 1 / guests.
    pub chance: f64,
}

fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let (mut ab, mut aa, mut bb) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        let (x, y) = (f64::from(*x), f64::from(*y));
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    ab / (aa.sqrt() * bb.sqrt()).max(1e-12)
}

/// Plays `games` random games of `guests` guests and `words` words among the speakers of
/// `split`, seeded by `seed`.
pub fn cosine_accuracy(
    corpus: &EmbeddedCorpus,
    split: Split,
    guests: usize,
    words: usize,
    games: usize,
    seed: u64,
) -> Result<CosineAccuracy> {
    let pool: Vec<usize> = (0..corpus.speakers.len())
        .filter(|&i| corpus.speakers[i].split == split)
        .collect();
    if guests < 2 || guests > pool.len() {
        return Err(SpeechError::Invalid(format!(
            "{guests} guests: need 2 to {} (the {split:?} speakers)",
            pool.len()
        )));
    }
    let vocabulary = corpus.speakers[pool[0]].words.len();
    if words == 0 || words > vocabulary {
        return Err(SpeechError::Invalid(format!(
            "{words} words: need 1 to {vocabulary}"
        )));
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut hits = 0;
    let mut query = vec![0.0f32; corpus.dim];
    for _ in 0..games {
        let chosen: Vec<usize> = sample(&mut rng, pool.len(), guests)
            .into_iter()
            .map(|i| pool[i])
            .collect();
        let target = rng.random_range(0..guests);
        let speaker = &corpus.speakers[chosen[target]];
        query.iter_mut().for_each(|q| *q = 0.0);
        for w in sample(&mut rng, vocabulary, words) {
            for (q, v) in query.iter_mut().zip(&speaker.words[w]) {
                *q += v;
            }
        }
        let best = chosen
            .iter()
            .enumerate()
            .map(|(g, &s)| (g, cosine(&query, &corpus.speakers[s].voice_print)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(g, _)| g);
        hits += usize::from(best == Some(target));
    }
    Ok(CosineAccuracy {
        guests,
        words,
        games,
        accuracy: hits as f64 / games.max(1) as f64,
        chance: 1.0 / guests as f64,
    })
}
