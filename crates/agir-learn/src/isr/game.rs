//! The game (thesis 5.4): `guests` voice prints, one of them the speaker's; the enquirer asks
//! for `words` of the vocabulary, one at a time, and hears the speaker say them; the guesser
//! names the speaker. Reward 1 at the end if it is right.

use rand::seq::index::sample;
use rand::Rng;

/// Embedded speakers: a voice print and one embedding per vocabulary word each.
#[derive(Clone, Debug, PartialEq)]
pub struct Speakers {
    /// Embedding size.
    pub dim: usize,
    /// Words in the vocabulary (20).
    pub vocabulary: usize,
    /// `n x dim`, row-major.
    pub voice_prints: Vec<f32>,
    /// `n x vocabulary x dim`, row-major.
    pub words: Vec<f32>,
}

impl Speakers {
    /// Number of speakers.
    pub fn len(&self) -> usize {
        self.voice_prints.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Speaker `s`'s voice print.
    pub fn voice_print(&self, s: usize) -> &[f32] {
        &self.voice_prints[s * self.dim..(s + 1) * self.dim]
    }

    /// Speaker `s` saying word `w`.
    pub fn word(&self, s: usize, w: usize) -> &[f32] {
        let at = (s * self.vocabulary + w) * self.dim;
        &self.words[at..at + self.dim]
    }

    /// The speakers `ids`, in that order (a split).
    pub fn subset(&self, ids: &[usize]) -> Speakers {
        let mut out = Speakers {
            dim: self.dim,
            vocabulary: self.vocabulary,
            voice_prints: Vec::with_capacity(ids.len() * self.dim),
            words: Vec::with_capacity(ids.len() * self.vocabulary * self.dim),
        };
        for &s in ids {
            out.voice_prints.extend_from_slice(self.voice_print(s));
            for w in 0..self.vocabulary {
                out.words.extend_from_slice(self.word(s, w));
            }
        }
        out
    }
}

/// One game: the guests (speaker indices), which of them speaks, and the words asked.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Game {
    /// The guests' speaker indices.
    pub guests: Vec<usize>,
    /// The position of the speaker among the guests.
    pub target: usize,
    /// The words requested, in order.
    pub words: Vec<usize>,
}

/// Draws games: guests without replacement, the speaker uniform among them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GameSampler {
    /// Guests per game (5).
    pub guests: usize,
    /// Words per game (3).
    pub words: usize,
}

impl GameSampler {
    /// A game among `speakers` speakers with words drawn at random without replacement
    /// from `vocabulary` (the random enquirer, and the guesser's training regime).
    pub fn random_words(&self, rng: &mut impl Rng, speakers: usize, vocabulary: usize) -> Game {
        let mut g = self.guests_only(rng, speakers);
        g.words = sample(rng, vocabulary, self.words).into_vec();
        g
    }

    /// A game's guests and target, no word asked yet.
    pub fn guests_only(&self, rng: &mut impl Rng, speakers: usize) -> Game {
        Game {
            guests: sample(rng, speakers, self.guests).into_vec(),
            target: rng.random_range(0..self.guests),
            words: Vec::new(),
        }
    }
}

/// Toy speakers for the tests of the agents: each a random centre in [-1, 1]^dim; its voice
/// print the centre, or the centre plus `print_noise` x U(-0.3, 0.3) per dimension; its word
/// `w` the centre plus `word_noise(w)` x U(-1, 1) per dimension.
#[cfg(test)]
pub(crate) fn toy_speakers(
    n: usize,
    dim: usize,
    seed: u64,
    print_noise: Option<f32>,
    word_noise: impl Fn(usize) -> f32,
) -> Speakers {
    use rand::SeedableRng;
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut s = Speakers {
        dim,
        vocabulary: 20,
        voice_prints: Vec::new(),
        words: Vec::new(),
    };
    for _ in 0..n {
        let centre: Vec<f32> = (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect();
        match print_noise {
            Some(p) => s.voice_prints.extend(
                centre
                    .iter()
                    .map(|c| c + p * rng.random_range(-0.3..0.3f32)),
            ),
            None => s.voice_prints.extend(centre.iter().copied()),
        }
        for w in 0..20 {
            let noise = word_noise(w);
            s.words.extend(
                centre
                    .iter()
                    .map(|c| c + noise * rng.random_range(-1.0..1.0f32)),
            );
        }
    }
    s
}
