//! The learnt instruction generator inside a HIGhER run (thesis Algorithm 2): the positive
//! pairs collected from successful episodes, (re)training at the schedule's dataset sizes
//! from the current weights, the validation split and gate, and greedy relabelling sentences.
//!
//! A round's batches and dropout masks draw from streams of (seed, round) only, never from
//! the backend's global stream, so a run's generator is the same whatever other runs train
//! beside it (`--jobs`) and after a resume.

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::agent::GoalLayout;
use super::config::{GeneratorSchedule, HigherConfig};
use super::generator::{views_tensor, GeneratorConfig, InstructionGenerator};
use crate::checkpoint::{Checkpoint, CheckpointError};
use crate::optim::{ClipMode, OptimizerConfig, OptimizerKind};
use crate::TrainError;

/// A positive pair: the view where the instructed object was picked, the instruction's
/// tokens, and the tokens of the goal's four attribute words (for the accuracy).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PositivePair {
    /// The single view, `V * V * C` bytes.
    pub view: Vec<u8>,
    /// The instruction (`BEG words END PAD...`).
    pub sentence: Vec<u8>,
    /// The attribute words' tokens.
    pub words: [u8; 4],
}

/// The generator's data and schedule state (checkpointed beside its weights).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct State {
    pairs: Vec<PositivePair>,
    rounds: u64,
    accuracy: Option<f64>,
    /// The last round's scores on the probe's held-out goals (none without a probe).
    #[serde(default)]
    heldout: Option<LanguageScores>,
}

/// Held-out goals the generator is scored on after every training round (thesis Fig. 4.6,
/// right): the final views of pickups of objects the training episodes never hold, with their
/// instructions, and the words to score sentences with.
#[derive(Clone, Debug, Default)]
pub struct LanguageProbe {
    /// The pairs (their `words` are the goal's four attribute tokens).
    pub pairs: Vec<PositivePair>,
    /// The word of each token id of the instruction vocabulary.
    pub vocabulary: Vec<String>,
    /// Every attribute word (colours, shades, sizes, types): what irrelevant words and
    /// repeated attributes count.
    pub attributes: Vec<String>,
}

/// The generator's greedy sentences on a probe's pairs, mean per sentence (thesis 4.6.5).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LanguageScores {
    /// Share of sentences naming all four attributes of their goal.
    pub accuracy: f64,
    /// Attributes of the goal the sentence names (0 to 4).
    pub correct_attributes: f64,
    /// Attribute words that do not describe the goal.
    pub irrelevant_words: f64,
    /// Attribute words said more than once.
    pub repeated_attributes: f64,
}

impl LanguageProbe {
    /// Scores `net`'s greedy sentences on the probe's pairs (`None` without pairs).
    fn score(&self, net: &InstructionGenerator, cfg: &GeneratorConfig) -> Option<LanguageScores> {
        if self.pairs.is_empty() {
            return None;
        }
        use super::language;
        let device = crate::nn::cpu(false);
        let word = |t: u32| self.vocabulary.get(t as usize).map_or("?", String::as_str);
        let attributes: Vec<&str> = self.attributes.iter().map(String::as_str).collect();
        let mut sums = [0.0f64; 4];
        for chunk in self.pairs.chunks(256) {
            let views: Vec<&[u8]> = chunk.iter().map(|p| p.view.as_slice()).collect();
            let out = net.generate(views_tensor(&views, cfg.channels, cfg.view, &device));
            for (p, words) in chunk.iter().zip(&out) {
                let sentence: Vec<&str> = words.iter().map(|&t| word(t)).collect();
                let target: Vec<&str> = p.words.iter().map(|&t| word(u32::from(t))).collect();
                // Accuracy as the validation's: every attribute word somewhere in the sentence.
                let named = p.words.iter().all(|&t| words.contains(&u32::from(t)));
                sums[0] += f64::from(u8::from(named));
                sums[1] += language::attribute_fidelity(&sentence, &target) as f64;
                sums[2] += language::irrelevant_words(&sentence, &target, &attributes) as f64;
                sums[3] += language::repeated_attributes(&sentence, &attributes) as f64;
            }
        }
        let n = self.pairs.len() as f64;
        Some(LanguageScores {
            accuracy: sums[0] / n,
            correct_attributes: sums[1] / n,
            irrelevant_words: sums[2] / n,
            repeated_attributes: sums[3] / n,
        })
    }
}

/// The learnt generator of a `higher` run.
pub struct LearntGenerator {
    schedule: GeneratorSchedule,
    cfg: GeneratorConfig,
    seed: u64,
    net: InstructionGenerator,
    optim: ModuleOptimizer,
    state: State,
    probe: LanguageProbe,
}

fn adam() -> ModuleOptimizer {
    OptimizerConfig {
        kind: OptimizerKind::Adam,
        ..OptimizerConfig::default()
    }
    .build(0.0, ClipMode::PerTensor)
}

impl LearntGenerator {
    /// A fresh generator for views of `layout` and a vocabulary of `vocab` tokens with
    /// `[start, end, padding]` tokens `special`.
    pub fn new(
        cfg: &HigherConfig,
        layout: GoalLayout,
        vocab: usize,
        special: [u8; 3],
    ) -> Result<LearntGenerator, TrainError> {
        let g = GeneratorConfig {
            channels: layout.channels,
            view: layout.view,
            vocab,
            beg: u32::from(special[0]),
            end: u32::from(special[1]),
            pad: u32::from(special[2]),
            max_len: layout.mission_len,
            ..GeneratorConfig::default()
        };
        let seed = cfg.seed ^ 0x6E0E_7A70;
        let net = crate::nn::seeded(seed, |d| g.init(d).map(crate::nn::materialised))?;
        Ok(LearntGenerator {
            schedule: cfg.generator.clone(),
            cfg: g,
            seed,
            net,
            optim: adam(),
            state: State::default(),
            probe: LanguageProbe::default(),
        })
    }

    /// Scores the generator on `probe`'s held-out goals after every round from now on.
    pub fn set_probe(&mut self, probe: LanguageProbe) {
        self.probe = probe;
    }

    /// The last round's scores on the probe's held-out goals (`None` before the first round
    /// or without a probe).
    pub fn heldout(&self) -> Option<LanguageScores> {
        self.state.heldout
    }

    /// Positive pairs collected.
    pub fn pairs(&self) -> usize {
        self.state.pairs.len()
    }

    /// The validation accuracy of the last round (`None` before the first).
    pub fn accuracy(&self) -> Option<f64> {
        self.state.accuracy
    }

    /// Whether its sentences relabel episodes now: after `switch_on` positive pairs, and while
    /// the validation accuracy passes the gate (with a gate of 0, even untrained).
    pub fn active(&self) -> bool {
        self.pairs() >= self.schedule.switch_on
            && (self.schedule.gate <= 0.0
                || self.state.accuracy.is_some_and(|a| a >= self.schedule.gate))
    }

    /// Adds a pair from a successful episode.
    pub fn add_pair(
        &mut self,
        view: &[u8],
        sentence: &[u8],
        _goal: agir_core::Attributes,
        words: [u8; 4],
    ) -> Result<(), TrainError> {
        self.state.pairs.push(PositivePair {
            view: view.to_vec(),
            sentence: sentence.to_vec(),
            words,
        });
        Ok(())
    }

    /// The dataset size of round `k` (0-based): the schedule's list, then every
    /// `retrain_every` pairs after its last size.
    fn size_of_round(&self, k: u64) -> Option<usize> {
        let list = &self.schedule.retrain_at;
        match list.get(k as usize) {
            Some(&n) => Some(n),
            None if self.schedule.retrain_every == 0 => None,
            None => {
                let last = list.last().copied().unwrap_or(0);
                let extra = k as usize + 1 - list.len();
                Some(last + extra * self.schedule.retrain_every)
            }
        }
    }

    /// Trains a round when the dataset has reached the next size of the schedule.
    pub fn maybe_retrain(&mut self, _frame: u64) -> Result<(), TrainError> {
        while self
            .size_of_round(self.state.rounds)
            .is_some_and(|n| self.pairs() >= n)
        {
            self.round()?;
        }
        Ok(())
    }

    /// One round: `steps_per_round` Adam steps on D_train (the first pairs), then the accuracy
    /// on D_val (the last `val_share`).
    fn round(&mut self) -> Result<(), TrainError> {
        let n = self.pairs();
        let n_val = ((n as f64 * self.schedule.val_share).round() as usize).min(n - 1);
        let n_train = n - n_val;
        let round = self.state.rounds;
        let seed = self.seed ^ round.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        let mut dropout = rand_pcg::Pcg64Mcg::seed_from_u64(seed ^ 0x64_726f_706f_7574);
        let (cfg, sched) = (self.cfg, self.schedule.clone());
        let len = self.state.pairs[0].sentence.len();
        let mut net = self.net.clone();
        let mut optim = std::mem::replace(&mut self.optim, adam());
        let pairs = &self.state.pairs[..n_train];
        let device = &crate::nn::cpu(true);
        for _ in 0..sched.steps_per_round {
            let batch: Vec<&PositivePair> = (0..sched.batch)
                .map(|_| &pairs[rng.random_range(0..pairs.len())])
                .collect();
            let views: Vec<&[u8]> = batch.iter().map(|p| p.view.as_slice()).collect();
            let tokens: Vec<i64> = batch
                .iter()
                .flat_map(|p| p.sentence.iter().map(|&t| i64::from(t)))
                .collect();
            let tokens =
                Tensor::<2, Int>::from_data(TensorData::new(tokens, [batch.len(), len]), device);
            let loss = net.loss(
                views_tensor(&views, cfg.channels, cfg.view, device),
                tokens,
                Some(&mut dropout),
            );
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optim.step(sched.lr, net.clone(), grads);
        }
        self.net = net;
        self.optim = optim;
        self.state.rounds += 1;
        let val = &self.state.pairs[n_train..];
        self.state.accuracy = Some(if val.is_empty() {
            0.0
        } else {
            accuracy(&self.net.valid(), &cfg, val)
        });
        self.state.heldout = self.probe.score(&self.net.valid(), &cfg);
        Ok(())
    }

    /// The greedy sentence for `view`, as instruction tokens `BEG words END PAD...` of
    /// `len` tokens.
    pub fn generate(&self, view: &[u8], len: usize) -> Vec<u8> {
        let device = crate::nn::cpu(false);
        let words = self.net.valid().generate(views_tensor(
            &[view],
            self.cfg.channels,
            self.cfg.view,
            &device,
        ));
        sentence(&words[0], &self.cfg, len)
    }
}

/// The generator's weights, optimiser and pairs (`generator.bpk`, `generator_optim.bin`,
/// `generator.json.gz`).
impl Checkpoint for LearntGenerator {
    fn save_checkpoint(&self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        crate::checkpoint::save_trained(&self.net, &self.optim, dir, "generator")?;
        crate::checkpoint::write_json_gz(&dir.join("generator.json.gz"), &self.state)
    }

    fn load_checkpoint(&mut self, dir: &std::path::Path) -> Result<(), CheckpointError> {
        crate::checkpoint::load_trained(&mut self.net, &mut self.optim, dir, "generator")?;
        self.state = crate::checkpoint::read_json_gz(&dir.join("generator.json.gz"))?;
        Ok(())
    }
}

/// Decoded words as instruction tokens: `BEG words END`, padded or cut to `len`.
fn sentence(words: &[u32], cfg: &GeneratorConfig, len: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(len);
    out.push(cfg.beg as u8);
    out.extend(words.iter().take(len.saturating_sub(2)).map(|&w| w as u8));
    out.push(cfg.end as u8);
    out.resize(len, cfg.pad as u8);
    out.truncate(len);
    out
}

/// The share of `pairs` whose greedy sentence names all four attribute words.
pub fn accuracy(net: &InstructionGenerator, cfg: &GeneratorConfig, pairs: &[PositivePair]) -> f64 {
    let device = crate::nn::cpu(false);
    let mut hits = 0usize;
    for chunk in pairs.chunks(256) {
        let views: Vec<&[u8]> = chunk.iter().map(|p| p.view.as_slice()).collect();
        let out = net.generate(views_tensor(&views, cfg.channels, cfg.view, &device));
        hits += chunk
            .iter()
            .zip(&out)
            .filter(|(p, words)| p.words.iter().all(|&w| words.contains(&u32::from(w))))
            .count();
    }
    hits as f64 / pairs.len().max(1) as f64
}
