//! HIGhER's instruction generator (thesis 4.4, Table 4.1; the later code's
//! `InstructionGenerator`): from the state where an object was picked to a sentence describing
//! what was achieved. A convolutional encoder of the `7 x 7 x 4` view gives the initial hidden
//! state of a GRU decoder over word embeddings; each step's hidden state goes through an MLP
//! with dropout to the vocabulary. Trained with teacher forcing and cross-entropy over the
//! non-padding tokens; decoded greedily from `BEG` until `END` or `max_len` tokens.
//!
//! The thesis' sizes are the defaults (word embedding 32, GRU 256, MLP 256, dropout 0.5; conv
//! 32, 64, 128 with kernel 2 and a max-pool, as the Q-network's encoder).

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{Dropout, DropoutConfig, Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::tensor::activation::{log_softmax, relu};
use burn::tensor::{Device, Int, Tensor, TensorData};
use thiserror::Error;

use crate::nn::{to_vec, GruCell, RecurrentConfig};

/// The sizes of an [`InstructionGenerator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneratorConfig {
    /// Channels of the view (4).
    pub channels: usize,
    /// Side of the view (7).
    pub view: usize,
    /// Token ids (27).
    pub vocab: usize,
    /// Word embedding size (32).
    pub embed: usize,
    /// GRU size (256).
    pub hidden: usize,
    /// Hidden units of the output MLP (256).
    pub mlp: usize,
    /// Dropout on the MLP's hidden layer while training (0.5).
    pub dropout: f64,
    /// The start token (25 in FetchAttr's vocabulary).
    pub beg: u32,
    /// The end token (26).
    pub end: u32,
    /// The padding token (0): never a target.
    pub pad: u32,
    /// Most tokens a decoded sentence has, `END` included (10).
    pub max_len: usize,
}

impl Default for GeneratorConfig {
    fn default() -> Self {
        GeneratorConfig {
            channels: 4,
            view: 7,
            vocab: 27,
            embed: 32,
            hidden: 256,
            mlp: 256,
            dropout: 0.5,
            beg: 25,
            end: 26,
            pad: 0,
            max_len: 10,
        }
    }
}

/// A generator configuration that cannot be built.
#[derive(Debug, Error, PartialEq)]
pub enum GeneratorError {
    /// A size of zero.
    #[error("generator sizes must be > 0 (channels, embed, hidden, mlp, vocab, max_len)")]
    Size,
    /// A view too small for the encoder.
    #[error(
        "the generator's view must be at least 7 (three 2x2 convolutions and a max-pool), got {0}"
    )]
    View(usize),
    /// A dropout outside [0, 1).
    #[error("generator dropout must be in [0, 1) (0.5), got {0}")]
    Dropout(f64),
    /// A special token outside the vocabulary.
    #[error("the BEG, END and PAD tokens must be ids of the {0}-word vocabulary")]
    Token(usize),
}

impl GeneratorConfig {
    /// Checks the sizes, saying which is wrong.
    pub fn validate(&self) -> Result<(), GeneratorError> {
        if [
            self.channels,
            self.embed,
            self.hidden,
            self.mlp,
            self.vocab,
            self.max_len,
        ]
        .contains(&0)
        {
            return Err(GeneratorError::Size);
        }
        if self.view < 7 {
            return Err(GeneratorError::View(self.view));
        }
        if !(self.dropout.is_finite() && (0.0..1.0).contains(&self.dropout)) {
            return Err(GeneratorError::Dropout(self.dropout));
        }
        if [self.beg, self.end, self.pad]
            .iter()
            .any(|&t| t as usize >= self.vocab)
        {
            return Err(GeneratorError::Token(self.vocab));
        }
        Ok(())
    }

    /// A freshly initialised generator.
    pub fn init(&self, device: &Device) -> Result<InstructionGenerator, GeneratorError> {
        self.validate()?;
        let conv = |from: usize, to: usize| Conv2dConfig::new([from, to], [2, 2]).init(device);
        let side = (self.view - 1) / 2 - 2;
        Ok(InstructionGenerator {
            conv1: conv(self.channels, 32),
            conv2: conv(32, 64),
            conv3: conv(64, 128),
            pool: MaxPool2dConfig::new([2, 2]).init(),
            to_hidden: LinearConfig::new(128 * side * side, self.hidden).init(device),
            embedding: EmbeddingConfig::new(self.vocab, self.embed).init(device),
            gru: RecurrentConfig::new(self.embed, self.hidden).init_gru(device),
            mlp: LinearConfig::new(self.hidden, self.mlp).init(device),
            dropout: DropoutConfig::new(self.dropout).init(),
            out: LinearConfig::new(self.mlp, self.vocab).init(device),
            beg: self.beg,
            end: self.end,
            pad: self.pad,
            max_len: self.max_len,
        })
    }
}

/// The instruction generator.
#[derive(Module, Debug)]
pub struct InstructionGenerator {
    conv1: Conv2d,
    conv2: Conv2d,
    conv3: Conv2d,
    pool: MaxPool2d,
    to_hidden: Linear,
    embedding: Embedding,
    gru: GruCell,
    mlp: Linear,
    dropout: Dropout,
    out: Linear,
    beg: u32,
    end: u32,
    pad: u32,
    max_len: usize,
}

impl InstructionGenerator {
    /// The decoder's initial hidden state from views `[B, C, V, V]`: `[B, hidden]`.
    fn encode(&self, views: Tensor<4>) -> Tensor<2> {
        let x = relu(self.conv1.forward(views));
        let x = self.pool.forward(x);
        let x = relu(self.conv2.forward(x));
        let x = relu(self.conv3.forward(x));
        self.to_hidden.forward(x.flatten(1, 3))
    }

    /// Vocabulary log-probabilities `[B, T, vocab]` of the next token after each of `inputs`
    /// `[B, T]`, from the views' initial state; dropout on the MLP's hidden layer drawn from
    /// `dropout` when one is given (training).
    fn next_token_log_probs(
        &self,
        views: Tensor<4>,
        inputs: Tensor<2, Int>,
        dropout: Option<&mut rand_pcg::Pcg64Mcg>,
    ) -> Tensor<3> {
        let h0 = self.encode(views);
        let (hs, _) = self
            .gru
            .forward_sequence(self.embedding.forward(inputs), h0, None);
        let hidden = relu(self.mlp.forward(hs));
        let [b, t, m] = hidden.dims();
        let hidden = hidden.reshape([b * t, m]);
        let x = crate::nn::seeded_dropout(hidden, self.dropout.prob, dropout).reshape([b, t, m]);
        log_softmax(self.out.forward(x), 2)
    }

    /// The teacher-forced cross-entropy of `sentences` `[B, L]` (`BEG words END PAD...`) given
    /// the views: the mean over the non-padding targets of `-log p(token_t | tokens_<t, view)`.
    /// Dropout masks are drawn from `dropout` (the generator's own stream, so that training
    /// is the same whatever else the process runs); `None` trains without dropout.
    pub fn loss(
        &self,
        views: Tensor<4>,
        sentences: Tensor<2, Int>,
        dropout: Option<&mut rand_pcg::Pcg64Mcg>,
    ) -> Tensor<1> {
        let [batch, len] = sentences.dims();
        let inputs = sentences.clone().narrow(1, 0, len - 1);
        let targets = sentences.narrow(1, 1, len - 1);
        let log_p = self.next_token_log_probs(views, inputs, dropout);
        let picked = log_p
            .gather(2, targets.clone().unsqueeze_dim::<3>(2))
            .reshape([batch, len - 1]);
        let mask = targets.not_equal_elem(i64::from(self.pad)).float();
        let n = mask.clone().sum().clamp_min(1.0);
        (picked * mask).sum().neg() / n
    }

    /// The same generator without autodiff (for decoding only).
    pub fn without_autodiff(self) -> InstructionGenerator {
        Module::valid(&self)
    }

    /// Greedy decoding from `BEG`: the tokens of each view's sentence, `END` excluded, at most
    /// `max_len - 1` words.
    pub fn generate(&self, views: Tensor<4>) -> Vec<Vec<u32>> {
        let batch = views.dims()[0];
        let device = views.device();
        let mut h = self.encode(views);
        let mut last = vec![self.beg; batch];
        let mut out = vec![Vec::new(); batch];
        let mut done = vec![false; batch];
        for _ in 0..self.max_len {
            let x = Tensor::<2, Int>::from_data(
                TensorData::new(last.iter().map(|&t| i64::from(t)).collect(), [batch, 1]),
                &device,
            );
            let e = self.embedding.forward(x).squeeze_dim::<2>(1);
            h = self.gru.forward(e, h);
            let logits = self.out.forward(relu(self.mlp.forward(h.clone())));
            let values = to_vec(logits);
            let vocab = values.len() / batch.max(1);
            for b in 0..batch {
                let row = &values[b * vocab..(b + 1) * vocab];
                let best = row
                    .iter()
                    .enumerate()
                    .max_by(|x, y| x.1.total_cmp(y.1))
                    .map_or(self.end, |(i, _)| i as u32);
                if !done[b] {
                    if best == self.end {
                        done[b] = true;
                    } else {
                        out[b].push(best);
                    }
                }
                last[b] = best;
            }
            if done.iter().all(|&d| d) {
                break;
            }
        }
        out
    }
}

/// A training pair of the generator: the view where an object was picked (`[V, V, C]` bytes,
/// `[x][y][channel]` as the environment writes it) and the sentence describing it (`BEG`,
/// words, `END`, padding).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pair {
    /// The view, `V * V * C` bytes.
    pub view: Vec<u8>,
    /// The sentence's tokens.
    pub sentence: Vec<u32>,
}

/// Views `[V, V, C]` bytes to a `[B, C, V, V]` float tensor (raw codes, as the reference).
pub fn views_tensor(views: &[&[u8]], channels: usize, view: usize, device: &Device) -> Tensor<4> {
    let cell = view * view;
    let mut v = vec![0.0f32; views.len() * channels * cell];
    for (b, bytes) in views.iter().enumerate() {
        for (i, px) in bytes.chunks_exact(channels).take(cell).enumerate() {
            for (c, &x) in px.iter().enumerate() {
                v[(b * channels + c) * cell + i] = f32::from(x);
            }
        }
    }
    Tensor::from_data(
        TensorData::new(v, [views.len(), channels, view, view]),
        device,
    )
}

/// How a generator is trained on a set of pairs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneratorTraining {
    /// Adam steps.
    pub steps: usize,
    /// Pairs per step, drawn uniformly with replacement (128).
    pub batch: usize,
    /// Adam's learning rate (3e-4, the thesis').
    pub lr: f64,
    /// Seeds the initialisation, the batches and the dropout.
    pub seed: u64,
}

/// Trains a fresh generator of `cfg` on `pairs` (which must all have sentences of one length,
/// at least 2 tokens).
pub fn train_generator(
    cfg: &GeneratorConfig,
    pairs: &[Pair],
    t: &GeneratorTraining,
) -> Result<InstructionGenerator, GeneratorError> {
    use burn::optim::{AdamConfig, GradientsParams};
    use rand::{Rng, SeedableRng};
    let mut g = crate::nn::seeded(t.seed, |d| cfg.init(d).map(crate::nn::materialised))?;
    let device = crate::nn::cpu(true);
    let len = pairs.first().map_or(0, |p| p.sentence.len());
    if pairs.is_empty() || len < 2 || pairs.iter().any(|p| p.sentence.len() != len) {
        return Err(GeneratorError::Size);
    }
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(t.seed ^ 0x6e6e_7261_7465);
    let mut dropout = rand_pcg::Pcg64Mcg::seed_from_u64(t.seed ^ 0x64_726f_706f_7574);
    let mut optim = AdamConfig::new().init();
    for _ in 0..t.steps {
        let batch: Vec<&Pair> = (0..t.batch.max(1))
            .map(|_| &pairs[rng.random_range(0..pairs.len())])
            .collect();
        let views: Vec<&[u8]> = batch.iter().map(|p| p.view.as_slice()).collect();
        let toks: Vec<i64> = batch
            .iter()
            .flat_map(|p| p.sentence.iter().map(|&x| i64::from(x)))
            .collect();
        let toks = Tensor::<2, Int>::from_data(TensorData::new(toks, [batch.len(), len]), &device);
        let loss = g.loss(
            views_tensor(&views, cfg.channels, cfg.view, &device),
            toks,
            Some(&mut dropout),
        );
        let grads = GradientsParams::from_grads(loss.backward(), &g);
        g = optim.step(t.lr, g, grads);
    }
    Ok(g)
}
