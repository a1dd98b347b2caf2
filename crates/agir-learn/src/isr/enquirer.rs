//! The enquirer (thesis 5.6.3) and its PPO training (5.7.1): which word to ask next, given the
//! words heard so far and the guests.
//!
//! The sequence `[start ; z_1 ; ... ; z_t]` (a learnt start vector, then the embeddings of the
//! words heard) goes through a bidirectional LSTM (128 per direction); its output at the last
//! position (the forward state after the sequence, the backward state after the last element)
//! and the guests' mean voice print feed an MLP (256) to 20 logits, a softmax over the words.
//! The critic is a second network of the same shape with one sigmoid output (rewards lie in
//! [0, 1]; the thesis does not describe its critic, this is the community code's). Words
//! already asked are masked, in training as at evaluation, so the policy and its ratio are
//! over the words it can still ask (the community code samples repeats while training and
//! applies a second softmax in its loss: neither is copied).
//!
//! PPO: a rollout of `games` games of T words, reward 1 at the last word when the guesser
//! names the speaker; GAE (gamma 0.9, lambda 0.95); advantages normalised per minibatch;
//! clipped surrogate (0.2) with an entropy bonus (0.01) for the actor, MSE for the critic,
//! separate Adam optimisers, global gradient norm clipped at 1 for each.

use burn::module::Module;
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::{log_softmax, relu, sigmoid};
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};

use super::game::{Game, GameSampler, Speakers};
use super::guesser::{correct, Guesser};
use crate::config::ConfigError;
use crate::nn::{to_vec, LstmCell, RecurrentConfig};
use crate::TrainError;

/// Logit given to words already asked: their probability underflows to 0.
const ASKED: f32 = -1.0e9;

/// The enquirer's sizes (the thesis').
#[derive(Clone, Debug, PartialEq)]
pub struct EnquirerConfig {
    /// Embedding size `e`.
    pub dim: usize,
    /// LSTM hidden size per direction (128).
    pub hidden: usize,
    /// MLP hidden width (256).
    pub mlp: usize,
    /// Words to choose from (20).
    pub vocabulary: usize,
}

impl EnquirerConfig {
    /// The thesis' enquirer for embeddings of size `dim` and 20 words.
    pub fn thesis(dim: usize) -> Self {
        EnquirerConfig {
            dim,
            hidden: 128,
            mlp: 256,
            vocabulary: 20,
        }
    }

    fn init(&self, outputs: usize, device: &Device) -> EnquirerNet {
        let cell = || RecurrentConfig::new(self.dim, self.hidden).init_lstm(device);
        EnquirerNet {
            start: EmbeddingConfig::new(1, self.dim).init(device),
            forward_lstm: cell(),
            backward_lstm: cell(),
            mlp: LinearConfig::new(2 * self.hidden + self.dim, self.mlp).init(device),
            out: LinearConfig::new(self.mlp, outputs).init(device),
        }
    }
}

/// The policy (or, with one output, the critic) network.
#[derive(Module, Debug)]
pub struct EnquirerNet {
    start: Embedding,
    forward_lstm: LstmCell,
    backward_lstm: LstmCell,
    mlp: Linear,
    out: Linear,
}

impl EnquirerNet {
    /// Outputs `[B, outputs]` for the words heard `[B, t, e]` (`t` may be 0) and the guests'
    /// mean voice prints `[B, e]`.
    pub fn forward(&self, heard: Option<Tensor<3>>, mean_print: Tensor<2>) -> Tensor<2> {
        let b = mean_print.dims()[0];
        let device = mean_print.device();
        let zero = Tensor::<2, Int>::zeros([b, 1], &device);
        let start = self.start.forward(zero); // [B, 1, e]
        let seq = match heard {
            Some(h) => Tensor::cat(vec![start, h], 1),
            None => start,
        };
        let steps = seq.dims()[1];
        let mut state = self.forward_lstm.zero_state(b);
        for t in 0..steps {
            let x = seq.clone().narrow(1, t, 1).squeeze_dim::<2>(1);
            state = self.forward_lstm.forward(x, state);
        }
        let last = seq.narrow(1, steps - 1, 1).squeeze_dim::<2>(1);
        let back = self
            .backward_lstm
            .forward(last, self.backward_lstm.zero_state(b));
        let x = Tensor::cat(vec![state.h, back.h, mean_print], 1);
        self.out.forward(relu(self.mlp.forward(x)))
    }
}

/// PPO's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct EnquirerTraining {
    /// The game (5 guests, 3 words).
    pub games: GameSampler,
    /// Games per rollout (341: 1,023 transitions at 3 words, the thesis' 1,024 rounded to whole
    /// games).
    pub games_per_update: usize,
    /// Games in all (the thesis: 80,000).
    pub total_games: usize,
    /// Passes over each rollout.
    pub epochs: usize,
    /// Transitions per minibatch (512: the thesis' "4 batches of 512" per 1,024 transitions
    /// as 2 epochs of 2).
    pub minibatch: usize,
    /// Adam's learning rate, actor and critic (the thesis: 5e-3; the community code, tuned:
    /// 1e-4).
    pub lr: f64,
    /// Discount (0.9).
    pub gamma: f32,
    /// GAE's lambda (0.95).
    pub lambda: f32,
    /// PPO's clip (0.2).
    pub clip: f32,
    /// Entropy bonus (0.01).
    pub entropy: f32,
    /// Global gradient norm clip of each network (1).
    pub grad_clip: f32,
    /// Seeds the networks, the games and the sampling.
    pub seed: u64,
}

impl Default for EnquirerTraining {
    fn default() -> Self {
        EnquirerTraining {
            games: GameSampler {
                guests: 5,
                words: 3,
            },
            games_per_update: 341,
            total_games: 80_000,
            epochs: 2,
            minibatch: 512,
            lr: 5e-4,
            gamma: 0.9,
            lambda: 0.95,
            clip: 0.2,
            entropy: 0.01,
            grad_clip: 1.0,
            seed: 0,
        }
    }
}

/// A trained enquirer and its training curve.
#[derive(Debug)]
pub struct TrainedEnquirer {
    /// The policy network, without autodiff.
    pub policy: EnquirerNet,
    /// (games played, mean reward of the rollout) per update.
    pub curve: Vec<(usize, f64)>,
}

/// The inputs of step `t` of `games`: the words heard so far `[B, t, e]` (none at `t = 0`),
/// the mean voice prints `[B, e]` and the mask of words already asked `[B, V]`.
fn step_inputs(
    speakers: &Speakers,
    games: &[&Game],
    t: usize,
    device: &Device,
) -> (Option<Tensor<3>>, Tensor<2>, Tensor<2, Bool>) {
    let (b, e, v) = (games.len(), speakers.dim, speakers.vocabulary);
    let mut mean = vec![0.0f32; b * e];
    let mut heard = Vec::with_capacity(b * t * e);
    let mut asked = vec![false; b * v];
    for (i, g) in games.iter().enumerate() {
        let row = &mut mean[i * e..(i + 1) * e];
        for &s in &g.guests {
            for (m, x) in row.iter_mut().zip(speakers.voice_print(s)) {
                *m += x / g.guests.len() as f32;
            }
        }
        let speaker = g.guests[g.target];
        for &w in &g.words[..t] {
            heard.extend_from_slice(speakers.word(speaker, w));
            asked[i * v + w] = true;
        }
    }
    let heard = (t > 0).then(|| Tensor::from_data(TensorData::new(heard, [b, t, e]), device));
    (
        heard,
        Tensor::from_data(TensorData::new(mean, [b, e]), device),
        Tensor::<2, Bool>::from_data(TensorData::new(asked, [b, v]), device),
    )
}

/// Picks each game's next word: the most probable word not yet asked (`greedy`) or a sample.
/// Returns the words' log-probabilities and, when a `critic` is given, its values of the
/// states the words were chosen in (the inputs are built once for both).
fn choose(
    policy: &EnquirerNet,
    critic: Option<&EnquirerNet>,
    speakers: &Speakers,
    games: &mut [Game],
    t: usize,
    greedy: bool,
    rng: &mut impl Rng,
) -> (Vec<f32>, Option<Vec<f32>>) {
    let device = crate::nn::cpu(false);
    let refs: Vec<&Game> = games.iter().collect();
    let (heard, mean, asked) = step_inputs(speakers, &refs, t, &device);
    let values = critic.map(|c| to_vec(sigmoid(c.forward(heard.clone(), mean.clone()))));
    let logits = to_vec(policy.forward(heard, mean).mask_fill(asked, ASKED));
    let v = speakers.vocabulary;
    let mut log_probs = Vec::with_capacity(games.len());
    for (g, row) in games.iter_mut().zip(logits.chunks(v)) {
        let (w, lp) = if greedy {
            let best = row
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map_or(0, |(i, _)| i);
            (best as u32, 0.0)
        } else {
            crate::rollout::sample(row, rng)
        };
        g.words.push(w as usize);
        log_probs.push(lp);
    }
    (log_probs, values)
}

/// Plays `games` with the policy choosing every word greedily (no repeats); returns them.
pub fn play_greedy(
    policy: &EnquirerNet,
    speakers: &Speakers,
    sampler: GameSampler,
    games: usize,
    rng: &mut impl Rng,
) -> Vec<Game> {
    let mut played: Vec<Game> = (0..games)
        .map(|_| sampler.guests_only(rng, speakers.len()))
        .collect();
    for t in 0..sampler.words {
        choose(policy, None, speakers, &mut played, t, true, rng);
    }
    played
}

/// Trains an enquirer with PPO against a trained `guesser` on games among `speakers`.
pub fn train_enquirer(
    cfg: &EnquirerConfig,
    guesser: &Guesser,
    speakers: &Speakers,
    t: &EnquirerTraining,
) -> Result<TrainedEnquirer, TrainError> {
    let words = t.games.words;
    if speakers.len() < t.games.guests || words == 0 || words > speakers.vocabulary {
        return Err(TrainError::Config(ConfigError::new(format!(
            "the enquirer needs at least {} speakers and 1 to {} words, got {} and {words}",
            t.games.guests,
            speakers.vocabulary,
            speakers.len()
        ))));
    }
    if speakers.dim != cfg.dim || speakers.vocabulary != cfg.vocabulary {
        return Err(TrainError::Config(ConfigError::new(format!(
            "enquirer of dim {} over {} words on embeddings of dim {} over {} words",
            cfg.dim, cfg.vocabulary, speakers.dim, speakers.vocabulary
        ))));
    }
    let (mut policy, mut critic) = crate::nn::seeded(t.seed, |d| {
        (
            crate::nn::materialised(cfg.init(cfg.vocabulary, d)),
            crate::nn::materialised(cfg.init(1, d)),
        )
    });
    let device = crate::nn::cpu(true);
    let mut actor_optim = AdamConfig::new().init();
    let mut critic_optim = AdamConfig::new().init();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(t.seed ^ 0x0065_6e71_7569_7265);
    let mut curve = Vec::new();
    let mut played = 0;
    while played < t.total_games {
        let n = t.games_per_update.min(t.total_games - played);
        let mut games: Vec<Game> = (0..n)
            .map(|_| t.games.guests_only(&mut rng, speakers.len()))
            .collect();
        // Rollout: every game's words, sampled with their log-probabilities, and the critic's
        // values of the states they were chosen in.
        let (acting, critic_now) = (policy.valid(), critic.valid());
        let mut old_log_probs = vec![0.0f32; n * words];
        let mut values = vec![0.0f32; n * words];
        for step in 0..words {
            let (lp, v) = choose(
                &acting,
                Some(&critic_now),
                speakers,
                &mut games,
                step,
                false,
                &mut rng,
            );
            for (i, (l, x)) in lp.into_iter().zip(v.unwrap_or_default()).enumerate() {
                old_log_probs[i * words + step] = l;
                values[i * words + step] = x;
            }
        }
        let right = correct(guesser, speakers, &games);
        let reward_mean = right.iter().filter(|&&r| r).count() as f64 / n as f64;
        curve.push((played + n, reward_mean));
        // GAE per game (reward only at the last word).
        let mut advantages = vec![0.0f32; n * words];
        let mut returns = vec![0.0f32; n * words];
        for i in 0..n {
            let mut r = vec![0.0f32; words];
            r[words - 1] = f32::from(u8::from(right[i]));
            let mut discount = vec![t.gamma; words];
            discount[words - 1] = 0.0;
            let out = crate::returns::gae(
                &r,
                &discount,
                &values[i * words..(i + 1) * words],
                0.0,
                t.lambda,
            )?;
            advantages[i * words..(i + 1) * words].copy_from_slice(&out.advantages);
            returns[i * words..(i + 1) * words].copy_from_slice(&out.returns);
        }
        // Updates over minibatches of transitions, each split by step (one sequence length).
        let transitions = n * words;
        for _ in 0..t.epochs {
            let mut order: Vec<usize> = (0..transitions).collect();
            rand::seq::SliceRandom::shuffle(order.as_mut_slice(), &mut rng);
            for batch in order.chunks(t.minibatch.max(1)) {
                let adv: Vec<f32> = batch.iter().map(|&k| advantages[k]).collect();
                let mean = adv.iter().sum::<f32>() / adv.len() as f32;
                let std = (adv.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / adv.len() as f32)
                    .sqrt()
                    .max(1e-8);
                let mut actor_terms = Vec::new();
                let mut critic_terms = Vec::new();
                for step in 0..words {
                    let members: Vec<usize> = batch
                        .iter()
                        .copied()
                        .filter(|k| k % words == step)
                        .collect();
                    if members.is_empty() {
                        continue;
                    }
                    let group: Vec<&Game> = members.iter().map(|k| &games[k / words]).collect();
                    let (heard, mean_print, asked) = step_inputs(speakers, &group, step, &device);
                    let logits = policy
                        .forward(heard.clone(), mean_print.clone())
                        .mask_fill(asked, ASKED);
                    let log_p = log_softmax(logits, 1);
                    let taken: Vec<i64> = members
                        .iter()
                        .map(|k| games[k / words].words[step] as i64)
                        .collect();
                    let m = members.len();
                    let taken =
                        Tensor::<2, Int>::from_data(TensorData::new(taken, [m, 1]), &device);
                    let new_lp = log_p.clone().gather(1, taken).reshape([m]);
                    let entropy = (log_p.clone().exp() * log_p).sum_dim(1).reshape([m]).neg();
                    let old: Vec<f32> = members.iter().map(|&k| old_log_probs[k]).collect();
                    let a: Vec<f32> = members
                        .iter()
                        .map(|&k| (advantages[k] - mean) / std)
                        .collect();
                    let old = Tensor::<1>::from_data(TensorData::new(old, [m]), &device);
                    let a = Tensor::<1>::from_data(TensorData::new(a, [m]), &device);
                    let ratio = (new_lp - old).exp();
                    let clipped = ratio.clone().clamp(1.0 - t.clip, 1.0 + t.clip);
                    let surrogate = (ratio * a.clone()).min_pair(clipped * a);
                    actor_terms.push(surrogate.neg() - entropy * t.entropy);
                    let g: Vec<f32> = members.iter().map(|&k| returns[k]).collect();
                    let g = Tensor::<1>::from_data(TensorData::new(g, [m]), &device);
                    let v = sigmoid(critic.forward(heard, mean_print)).reshape([m]);
                    critic_terms.push((v - g).powf_scalar(2.0));
                }
                let actor_loss = Tensor::cat(actor_terms, 0).mean();
                let critic_loss = Tensor::cat(critic_terms, 0).mean();
                crate::losses::check_finite_at(
                    &[
                        ("enquirer policy", to_vec(actor_loss.clone())[0]),
                        ("enquirer critic", to_vec(critic_loss.clone())[0]),
                    ],
                    &format!("enquirer game {played}"),
                )?;
                let mut grads = GradientsParams::from_grads(actor_loss.backward(), &policy);
                crate::optim::clip_global_norm(&policy, &mut grads, t.grad_clip);
                policy = actor_optim.step(t.lr, policy, grads);
                let mut grads = GradientsParams::from_grads(critic_loss.backward(), &critic);
                crate::optim::clip_global_norm(&critic, &mut grads, t.grad_clip);
                critic = critic_optim.step(t.lr, critic, grads);
            }
        }
        played += n;
    }
    Ok(TrainedEnquirer {
        policy: policy.valid(),
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::isr::guesser::{accuracy, train_guesser, GuesserConfig, GuesserTraining};

    /// Speakers whose first 3 words carry their identity and whose other 17 are noise.
    fn toy(n: usize, dim: usize, seed: u64) -> Speakers {
        crate::isr::game::toy_speakers(n, dim, seed, None, |w| if w < 3 { 0.2 } else { 3.0 })
    }

    #[test]
    fn ppo_learns_to_ask_the_informative_words() {
        let (train, val) = (toy(60, 8, 0), toy(30, 8, 1));
        let gcfg = GuesserConfig {
            attention_hidden: 32,
            score_hidden: 64,
            ..GuesserConfig::thesis(8)
        };
        let gt = GuesserTraining {
            batch: 128,
            lr: 1e-3,
            max_steps: 300,
            eval_games: 300,
            ..GuesserTraining::default()
        };
        let guesser = train_guesser(&gcfg, &train, &val, &gt).unwrap().guesser;
        let ecfg = EnquirerConfig {
            hidden: 16,
            mlp: 32,
            ..EnquirerConfig::thesis(8)
        };
        let et = EnquirerTraining {
            games_per_update: 100,
            total_games: 6000,
            minibatch: 150,
            lr: 3e-3,
            ..EnquirerTraining::default()
        };
        let trained = train_enquirer(&ecfg, &guesser, &val, &et).unwrap();
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let sampler = et.games;
        let random: Vec<Game> = (0..1000)
            .map(|_| sampler.random_words(&mut rng, val.len(), 20))
            .collect();
        let greedy = play_greedy(&trained.policy, &val, sampler, 1000, &mut rng);
        let (r, g) = (
            accuracy(&guesser, &val, &random),
            accuracy(&guesser, &val, &greedy),
        );
        let informative = greedy
            .iter()
            .flat_map(|x| x.words.iter())
            .filter(|&&w| w < 3)
            .count() as f64
            / 3000.0;
        eprintln!("enquirer {g:.3}, random {r:.3}, informative words {informative:.2}");
        assert!(
            g > r + 0.1 && informative > 0.6,
            "enquirer {g:.3} vs random {r:.3}; informative share {informative:.2}; curve {:?}",
            trained.curve
        );
        // No word is asked twice in a game.
        assert!(greedy.iter().all(|x| {
            let mut w = x.words.clone();
            w.sort_unstable();
            w.dedup();
            w.len() == 3
        }));
    }
}
