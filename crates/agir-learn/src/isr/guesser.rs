//! The guesser (thesis 5.6.3): the words heard are pooled by attention conditioned on the
//! guests' mean voice print, `e_t = MLP([z_t ; m̂])`, `ẑ = Σ softmax(e)_t z_t`; each guest is
//! scored by `MLP([m_u ; ẑ])`; a softmax over the guests names the speaker. Both MLPs have one
//! hidden layer (2e -> 256 -> 1 and 2e -> 512 -> 1 at e = 128), ReLU and dropout 0.5. Trained
//! with cross-entropy and Adam on games with random words, early-stopped on validation
//! speakers.

use burn::module::Module;
use burn::nn::{Dropout, DropoutConfig, Linear, LinearConfig};
use burn::tensor::activation::{log_softmax, relu, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::SeedableRng;

use super::game::{Game, GameSampler, Speakers};
use crate::config::ConfigError;
use crate::nn::to_vec;
use crate::TrainError;

/// The guesser's sizes (the thesis' defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct GuesserConfig {
    /// Embedding size `e` of the voice prints and words.
    pub dim: usize,
    /// Hidden width of the attention MLP (256).
    pub attention_hidden: usize,
    /// Hidden width of the scoring MLP (512).
    pub score_hidden: usize,
    /// Dropout in both MLPs (0.5).
    pub dropout: f64,
}

impl GuesserConfig {
    /// The thesis' guesser for embeddings of size `dim`.
    pub fn thesis(dim: usize) -> Self {
        GuesserConfig {
            dim,
            attention_hidden: 256,
            score_hidden: 512,
            dropout: 0.5,
        }
    }

    /// A freshly initialised guesser.
    pub fn init(&self, device: &Device) -> Guesser {
        Guesser {
            attention_in: LinearConfig::new(2 * self.dim, self.attention_hidden).init(device),
            attention_out: LinearConfig::new(self.attention_hidden, 1).init(device),
            score_in: LinearConfig::new(2 * self.dim, self.score_hidden).init(device),
            score_out: LinearConfig::new(self.score_hidden, 1).init(device),
            dropout: DropoutConfig::new(self.dropout).init(),
        }
    }
}

/// The guesser network.
#[derive(Module, Debug)]
pub struct Guesser {
    attention_in: Linear,
    attention_out: Linear,
    score_in: Linear,
    score_out: Linear,
    dropout: Dropout,
}

impl Guesser {
    /// The guests' logits `[B, G]` from their voice prints `[B, G, e]` and the words heard
    /// `[B, T, e]` (evaluation: no dropout).
    pub fn forward(&self, guests: Tensor<3>, words: Tensor<3>) -> Tensor<2> {
        self.forward_with(guests, words, None)
    }

    /// [`Guesser::forward`] with dropout drawn from `rng` when one is given (training).
    pub fn forward_with(
        &self,
        guests: Tensor<3>,
        words: Tensor<3>,
        mut rng: Option<&mut rand_pcg::Pcg64Mcg>,
    ) -> Tensor<2> {
        let p = self.dropout.prob;
        let [b, g, e] = guests.dims();
        let t = words.dims()[1];
        let mean = guests.clone().mean_dim(1); // [B, 1, e]
        let joint =
            Tensor::cat(vec![words.clone(), mean.expand([b, t, e])], 2).reshape([b * t, 2 * e]);
        let hidden = crate::nn::seeded_dropout(
            relu(self.attention_in.forward(joint)),
            p,
            rng.as_deref_mut(),
        );
        let scores = self.attention_out.forward(hidden).reshape([b, t]);
        let alpha = softmax(scores, 1).unsqueeze_dim::<3>(2); // [B, T, 1]
        let pooled = (words * alpha).sum_dim(1); // [B, 1, e]
        let joint = Tensor::cat(vec![guests, pooled.expand([b, g, e])], 2).reshape([b * g, 2 * e]);
        let hidden = crate::nn::seeded_dropout(relu(self.score_in.forward(joint)), p, rng);
        self.score_out.forward(hidden).reshape([b, g])
    }

    /// Mean cross-entropy of the logits (dropout from `rng`) against the speakers' positions.
    pub fn loss(
        &self,
        guests: Tensor<3>,
        words: Tensor<3>,
        targets: Tensor<1, Int>,
        rng: &mut rand_pcg::Pcg64Mcg,
    ) -> Tensor<1> {
        let logits = self.forward_with(guests, words, Some(rng));
        let b = logits.dims()[0];
        log_softmax(logits, 1)
            .gather(1, targets.unsqueeze_dim::<2>(1))
            .reshape([b])
            .mean()
            .neg()
    }
}

/// A batch of games as tensors: guests `[B, G, e]`, words `[B, T, e]`, targets `[B]`.
pub fn batch_tensors(
    speakers: &Speakers,
    games: &[Game],
    device: &Device,
) -> (Tensor<3>, Tensor<3>, Tensor<1, Int>) {
    let (b, e) = (games.len(), speakers.dim);
    let g = games.first().map_or(0, |x| x.guests.len());
    let t = games.first().map_or(0, |x| x.words.len());
    let mut guests = Vec::with_capacity(b * g * e);
    let mut words = Vec::with_capacity(b * t * e);
    let mut targets = Vec::with_capacity(b);
    for game in games {
        for &s in &game.guests {
            guests.extend_from_slice(speakers.voice_print(s));
        }
        let speaker = game.guests[game.target];
        for &w in &game.words {
            words.extend_from_slice(speakers.word(speaker, w));
        }
        targets.push(game.target as i64);
    }
    (
        Tensor::from_data(TensorData::new(guests, [b, g, e]), device),
        Tensor::from_data(TensorData::new(words, [b, t, e]), device),
        Tensor::from_data(TensorData::new(targets, [b]), device),
    )
}

/// How the guesser is trained.
#[derive(Clone, Debug, PartialEq)]
pub struct GuesserTraining {
    /// The game it is trained on (5 guests, 3 random words).
    pub games: GameSampler,
    /// Games per Adam step (thesis: 1024).
    pub batch: usize,
    /// Adam's learning rate (thesis: 3e-4).
    pub lr: f64,
    /// At most this many steps.
    pub max_steps: usize,
    /// Validation every this many steps.
    pub eval_every: usize,
    /// Validation games (fixed, drawn once).
    pub eval_games: usize,
    /// Stop after this many validations without improvement; the best guesser is kept.
    pub patience: usize,
    /// Seeds the initialisation, the games and the dropout.
    pub seed: u64,
}

impl Default for GuesserTraining {
    fn default() -> Self {
        GuesserTraining {
            games: GameSampler {
                guests: 5,
                words: 3,
            },
            batch: 1024,
            lr: 3e-4,
            max_steps: 3000,
            eval_every: 50,
            eval_games: 4000,
            patience: 6,
            seed: 0,
        }
    }
}

/// A trained guesser and how its training went.
#[derive(Debug)]
pub struct TrainedGuesser {
    /// The best guesser on validation, without autodiff.
    pub guesser: Guesser,
    /// Validation accuracy at each evaluation: (step, accuracy).
    pub curve: Vec<(usize, f64)>,
    /// The step of the kept guesser.
    pub best_step: usize,
}

/// For each of `games`, whether the guesser's best-scored guest is the speaker.
pub fn correct(guesser: &Guesser, speakers: &Speakers, games: &[Game]) -> Vec<bool> {
    let device = crate::nn::cpu(false);
    let mut out = Vec::with_capacity(games.len());
    for chunk in games.chunks(2048) {
        let (g, w, _) = batch_tensors(speakers, chunk, &device);
        let logits = to_vec(guesser.forward(g, w));
        let n = chunk[0].guests.len();
        for (game, row) in chunk.iter().zip(logits.chunks(n)) {
            let best = row
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(i, _)| i);
            out.push(best == Some(game.target));
        }
    }
    out
}

/// The share of `games` in which the guesser's best-scored guest is the speaker.
pub fn accuracy(guesser: &Guesser, speakers: &Speakers, games: &[Game]) -> f64 {
    let right = correct(guesser, speakers, games);
    right.iter().filter(|&&r| r).count() as f64 / games.len().max(1) as f64
}

/// Trains a guesser on random-word games among `train`, early-stopped on games among
/// `validation`.
pub fn train_guesser(
    cfg: &GuesserConfig,
    train: &Speakers,
    validation: &Speakers,
    t: &GuesserTraining,
) -> Result<TrainedGuesser, TrainError> {
    use burn::optim::{AdamConfig, GradientsParams};
    if train.len() < t.games.guests || validation.len() < t.games.guests {
        return Err(TrainError::Config(ConfigError::new(format!(
            "the guesser needs at least {} training and validation speakers (guests per game), \
             got {} and {}",
            t.games.guests,
            train.len(),
            validation.len()
        ))));
    }
    if train.dim != cfg.dim || t.games.words == 0 || t.games.words > train.vocabulary {
        return Err(TrainError::Config(ConfigError::new(format!(
            "guesser of dim {} on embeddings of dim {} with {} words of {}",
            cfg.dim, train.dim, t.games.words, train.vocabulary
        ))));
    }
    let mut net = crate::nn::seeded(t.seed, |d| crate::nn::materialised(cfg.init(d)));
    let device = crate::nn::cpu(true);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(t.seed ^ 0x0067_7565_7373_6572);
    let val_games: Vec<Game> = (0..t.eval_games)
        .map(|_| {
            t.games
                .random_words(&mut rng, validation.len(), validation.vocabulary)
        })
        .collect();
    let mut optim = AdamConfig::new().init();
    let mut dropout_rng = rand_pcg::Pcg64Mcg::seed_from_u64(t.seed ^ 0x0064_726f_706f_7574);
    let mut curve = Vec::new();
    let mut best: Option<(f64, usize, Guesser)> = None;
    let mut since_best = 0;
    for step in 1..=t.max_steps {
        let games: Vec<Game> = (0..t.batch)
            .map(|_| {
                t.games
                    .random_words(&mut rng, train.len(), train.vocabulary)
            })
            .collect();
        let (g, w, y) = batch_tensors(train, &games, &device);
        let loss = net.loss(g, w, y, &mut dropout_rng);
        crate::losses::check_finite_at(
            &[("guesser", to_vec(loss.clone())[0])],
            &format!("guesser step {step}"),
        )?;
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(t.lr, net, grads);
        if step % t.eval_every.max(1) == 0 || step == t.max_steps {
            let valid = net.valid();
            let a = accuracy(&valid, validation, &val_games);
            curve.push((step, a));
            if best.as_ref().is_none_or(|(b, _, _)| a > *b) {
                best = Some((a, step, valid));
                since_best = 0;
            } else {
                since_best += 1;
                if since_best >= t.patience {
                    break;
                }
            }
        }
    }
    let (_, best_step, guesser) = best.expect("at least one validation");
    Ok(TrainedGuesser {
        guesser,
        curve,
        best_step,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Speakers whose voice print and words are noisy copies of a speaker vector.
    fn toy(n: usize, dim: usize, noise: f32, seed: u64) -> Speakers {
        crate::isr::game::toy_speakers(n, dim, seed, Some(noise), |_| noise)
    }

    #[test]
    fn the_guesser_learns_toy_speakers_far_above_chance() {
        let (train, val) = (toy(60, 16, 1.5, 0), toy(20, 16, 1.5, 1));
        let t = GuesserTraining {
            batch: 128,
            lr: 1e-3,
            max_steps: 300,
            eval_every: 50,
            eval_games: 500,
            ..GuesserTraining::default()
        };
        let cfg = GuesserConfig {
            attention_hidden: 32,
            score_hidden: 64,
            ..GuesserConfig::thesis(16)
        };
        let g = train_guesser(&cfg, &train, &val, &t).unwrap();
        let first = g.curve.first().unwrap().1;
        let best = g.curve.iter().map(|c| c.1).fold(0.0, f64::max);
        assert!(
            best > 0.6,
            "validation accuracy {best} (chance 0.2), curve {:?}",
            g.curve
        );
        assert!(best >= first);
        // Seeded: the same training gives the same curve.
        let again = train_guesser(&cfg, &train, &val, &t).unwrap();
        assert_eq!(g.curve, again.curve);
    }

    #[test]
    fn too_few_speakers_are_refused() {
        let s = toy(3, 4, 1.0, 0);
        let e = train_guesser(
            &GuesserConfig::thesis(4),
            &s,
            &s,
            &GuesserTraining::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("at least 5"), "{e}");
    }
}
