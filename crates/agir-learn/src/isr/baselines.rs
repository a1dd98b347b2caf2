//! The enquirer's baselines (thesis 5.7.2) and the diversity of the words asked (5.8):
//!
//! - random: T words without replacement (the guesser's own training regime);
//! - heuristic: each word valued by the guesser's accuracy over random games in which it was
//!   asked; T words sampled without replacement from the `k` best;
//! - fixed best: always the T best words (the heuristic with `k = T`), which the community
//!   reimplementation found to tie the RL enquirer with strong embeddings;
//! - Jaccard diversity: the mean Jaccard index of the word sets asked in one game per speaker,
//!   over all pairs of speakers (1 for a fixed policy).

use rand::seq::index::sample;
use rand::Rng;

use super::game::{Game, GameSampler, Speakers};
use super::guesser::{accuracy, correct, Guesser};

/// How words are chosen for a game.
#[derive(Clone, Debug, PartialEq)]
pub enum WordPolicy {
    /// T words uniformly without replacement.
    Random,
    /// T words uniformly without replacement from these (the heuristic's top k).
    AmongBest(Vec<usize>),
    /// These words, in this order, every game.
    Fixed(Vec<usize>),
}

impl WordPolicy {
    /// The words of one game of `words` words over a vocabulary of `vocabulary`.
    pub fn choose(&self, rng: &mut impl Rng, words: usize, vocabulary: usize) -> Vec<usize> {
        match self {
            WordPolicy::Random => sample(rng, vocabulary, words).into_vec(),
            WordPolicy::AmongBest(best) => sample(rng, best.len(), words.min(best.len()))
                .into_iter()
                .map(|i| best[i])
                .collect(),
            WordPolicy::Fixed(w) => w.iter().copied().take(words).collect(),
        }
    }
}

/// The guesser's accuracy over the random games in which each word was asked: `games` games
/// of `sampler` among `speakers`, every word credited with each game it was part of.
pub fn word_scores(
    guesser: &Guesser,
    speakers: &Speakers,
    sampler: GameSampler,
    games: usize,
    rng: &mut impl Rng,
) -> Vec<f64> {
    let v = speakers.vocabulary;
    let mut hits = vec![0.0; v];
    let mut asked = vec![0.0; v];
    let played: Vec<Game> = (0..games)
        .map(|_| sampler.random_words(rng, speakers.len(), v))
        .collect();
    for (game, right) in played.iter().zip(correct(guesser, speakers, &played)) {
        for &w in &game.words {
            hits[w] += f64::from(u8::from(right));
            asked[w] += 1.0;
        }
    }
    hits.iter()
        .zip(&asked)
        .map(|(h, a)| if *a > 0.0 { h / a } else { 0.0 })
        .collect()
}

/// The `k` best words by score, best first (ties to the lower index).
pub fn best_words(scores: &[f64], k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    order.truncate(k);
    order
}

/// The guesser's accuracy on `games` games of `sampler` among `speakers` with words chosen by
/// `policy`.
pub fn policy_accuracy(
    guesser: &Guesser,
    speakers: &Speakers,
    sampler: GameSampler,
    policy: &WordPolicy,
    games: usize,
    rng: &mut impl Rng,
) -> f64 {
    let played: Vec<Game> = (0..games)
        .map(|_| {
            let mut g = sampler.guests_only(rng, speakers.len());
            g.words = policy.choose(rng, sampler.words, speakers.vocabulary);
            g
        })
        .collect();
    accuracy(guesser, speakers, &played)
}

/// Mean Jaccard index `|A ∩ B| / |A ∪ B|` over all pairs of the word sets `asked` (thesis
/// 5.8's Ω); 1 when fewer than two sets are given.
pub fn jaccard_diversity(asked: &[Vec<usize>]) -> f64 {
    let n = asked.len();
    if n < 2 {
        return 1.0;
    }
    let sets: Vec<std::collections::BTreeSet<usize>> =
        asked.iter().map(|a| a.iter().copied().collect()).collect();
    let mut sum = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            let inter = sets[i].intersection(&sets[j]).count() as f64;
            let union = sets[i].union(&sets[j]).count() as f64;
            sum += if union > 0.0 { inter / union } else { 1.0 };
        }
    }
    sum / (n * (n - 1) / 2) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn jaccard_of_hand_computed_sets() {
        assert_eq!(jaccard_diversity(&[vec![1, 2, 3], vec![1, 2, 3]]), 1.0);
        assert_eq!(jaccard_diversity(&[vec![1, 2, 3], vec![4, 5, 6]]), 0.0);
        // {1,2,3} vs {2,3,4}: 2 / 4; {1,2,3} vs {1,5,6}: 1 / 5; {2,3,4} vs {1,5,6}: 0.
        let j = jaccard_diversity(&[vec![1, 2, 3], vec![2, 3, 4], vec![1, 5, 6]]);
        assert!((j - (0.5 + 0.2) / 3.0).abs() < 1e-12);
    }

    #[test]
    fn random_triples_of_twenty_overlap_as_expected() {
        // Two independent uniform 3-of-20 draws: E[J] is about 0.095 (isr-details 6).
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
        let sets: Vec<Vec<usize>> = (0..400)
            .map(|_| WordPolicy::Random.choose(&mut rng, 3, 20))
            .collect();
        let j = jaccard_diversity(&sets);
        assert!((j - 0.095).abs() < 0.01, "{j}");
    }

    #[test]
    fn best_words_rank_by_score_and_policies_choose_from_them() {
        let scores = [0.1, 0.9, 0.5, 0.9, 0.2];
        assert_eq!(best_words(&scores, 3), vec![1, 3, 2]);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let among = WordPolicy::AmongBest(vec![1, 3, 2]);
        for _ in 0..20 {
            let mut w = among.choose(&mut rng, 2, 5);
            w.sort_unstable();
            w.dedup();
            assert_eq!(w.len(), 2);
            assert!(w.iter().all(|x| [1, 2, 3].contains(x)));
        }
        assert_eq!(
            WordPolicy::Fixed(vec![1, 3]).choose(&mut rng, 2, 5),
            vec![1, 3]
        );
    }
}
