//! HIGhER's goal-conditioned Q-network (thesis Table 4.1 and Fig. 4.2; the later code's
//! `MinigridConvPolicy`): a convolutional encoder of the stacked `7 x 7 x 4` views, an
//! instruction encoder (word embedding 32, GRU 128 over the tokens, a linear projection to 32
//! with ReLU), their fusion by concatenation (the thesis) or gated attention (the later code:
//! a sigmoid gate from the instruction on each of the 128 visual channels), and a dueling head
//! with one hidden layer on each stream.
//!
//! The encoder follows the later code, which matches the thesis' "3 layers [32, 64, 128],
//! kernel 2, stride 1": conv 2x2 to 32, max-pool 2, conv 2x2 to 64, conv 2x2 to 128 (a 7 x 7
//! view shrinks to 6, 3, 2 and 1), ReLU after each convolution.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Int, Tensor, TensorData};

use crate::nn::{GruCell, RecurrentConfig};

/// How the visual and the instruction codes are combined.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fusion {
    /// `[visual, instruction]` (the thesis, Fig. 4.2).
    #[default]
    Concat,
    /// `visual * sigmoid(W instruction)` (the later code's gated attention).
    GatedAttention,
}

/// The sizes of a [`GoalNet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GoalNetConfig {
    /// Input channels: frames x channels per frame (4 frames of 4 channels: 16).
    pub channels: usize,
    /// Side of the view (7).
    pub view: usize,
    /// Token ids (27).
    pub vocab: usize,
    /// Word embedding size (32).
    pub embed: usize,
    /// GRU size of the instruction encoder (128).
    pub gru: usize,
    /// Size of the instruction code after its projection (32).
    pub instruction: usize,
    /// The fusion.
    pub fusion: Fusion,
    /// Hidden units of each dueling stream (128; the prototype: 64).
    pub head_hidden: usize,
    /// Actions (4).
    pub actions: usize,
}

impl Default for GoalNetConfig {
    fn default() -> Self {
        GoalNetConfig {
            channels: 16,
            view: 7,
            vocab: 27,
            embed: 32,
            gru: 128,
            instruction: 32,
            fusion: Fusion::Concat,
            head_hidden: 128,
            actions: 4,
        }
    }
}

/// Channels of the encoder's convolutions.
const FILTERS: [usize; 3] = [32, 64, 128];

impl GoalNetConfig {
    /// The side of the visual code: `((view - 1) / 2 - 1) - 1`.
    pub fn visual_side(&self) -> usize {
        ((self.view.saturating_sub(1)) / 2).saturating_sub(2)
    }

    /// Features of the visual code.
    pub fn visual_dim(&self) -> usize {
        FILTERS[2] * self.visual_side().pow(2)
    }

    /// Features the head reads.
    pub fn fused_dim(&self) -> usize {
        match self.fusion {
            Fusion::Concat => self.visual_dim() + self.instruction,
            Fusion::GatedAttention => self.visual_dim(),
        }
    }

    /// A freshly initialised network. The view must be at least 7 (three convolutions and a
    /// pooling need it).
    pub fn init(&self, device: &Device) -> GoalNet {
        let conv = |from: usize, to: usize| Conv2dConfig::new([from, to], [2, 2]).init(device);
        let f = self.fused_dim();
        let h = self.head_hidden;
        GoalNet {
            conv1: conv(self.channels, FILTERS[0]),
            conv2: conv(FILTERS[0], FILTERS[1]),
            conv3: conv(FILTERS[1], FILTERS[2]),
            pool: MaxPool2dConfig::new([2, 2]).init(),
            embedding: EmbeddingConfig::new(self.vocab, self.embed).init(device),
            gru: RecurrentConfig::new(self.embed, self.gru).init_gru(device),
            project: LinearConfig::new(self.gru, self.instruction).init(device),
            gate: (self.fusion == Fusion::GatedAttention)
                .then(|| LinearConfig::new(self.instruction, FILTERS[2]).init(device)),
            value: [
                LinearConfig::new(f, h).init(device),
                LinearConfig::new(h, 1).init(device),
            ],
            advantage: [
                LinearConfig::new(f, h).init(device),
                LinearConfig::new(h, self.actions).init(device),
            ],
        }
    }
}

/// The goal-conditioned dueling Q-network.
#[derive(Module, Debug)]
pub struct GoalNet {
    conv1: Conv2d,
    conv2: Conv2d,
    conv3: Conv2d,
    pool: MaxPool2d,
    embedding: Embedding,
    gru: GruCell,
    project: Linear,
    gate: Option<Linear>,
    value: [Linear; 2],
    advantage: [Linear; 2],
}

impl GoalNet {
    /// The visual feature maps of `[B, channels, V, V]` views: `[B, 128, side, side]`.
    pub fn encode_views(&self, views: Tensor<4>) -> Tensor<4> {
        let x = relu(self.conv1.forward(views));
        let x = self.pool.forward(x);
        let x = relu(self.conv2.forward(x));
        relu(self.conv3.forward(x))
    }

    /// The instruction code of `tokens` `[B, L]` whose first `lengths[b]` are the words:
    /// the GRU's hidden state after the last of them, projected, ReLU. `[B, instruction]`.
    pub fn encode_instructions(&self, tokens: Tensor<2, Int>, lengths: &[usize]) -> Tensor<2> {
        let [batch, steps] = tokens.dims();
        let device = tokens.device();
        let xs = self.embedding.forward(tokens);
        let (out, _) = self
            .gru
            .forward_sequence(xs, self.gru.zero_state(batch), None);
        let hidden = self.gru.hidden_size();
        let last: Vec<i64> = lengths
            .iter()
            .flat_map(|&l| std::iter::repeat_n(l.clamp(1, steps.max(1)) as i64 - 1, hidden))
            .collect();
        let index = Tensor::<3, Int>::from_data(TensorData::new(last, [batch, 1, hidden]), &device);
        let h = out.gather(1, index).squeeze_dim::<2>(1);
        relu(self.project.forward(h))
    }

    /// Q-values `[B, actions]` of views `[B, channels, V, V]` under instructions `tokens`
    /// `[B, L]` of `lengths` words.
    pub fn forward(
        &self,
        views: Tensor<4>,
        tokens: Tensor<2, Int>,
        lengths: &[usize],
    ) -> Tensor<2> {
        let instruction = self.encode_instructions(tokens, lengths);
        self.forward_encoded(views, instruction)
    }

    /// Q-values `[B, actions]` of views `[B, channels, V, V]` under instruction codes
    /// `[B, instruction]` from [`GoalNet::encode_instructions`] (for states that share an
    /// instruction, it is encoded once).
    pub fn forward_encoded(&self, views: Tensor<4>, instruction: Tensor<2>) -> Tensor<2> {
        let visual = self.encode_views(views);
        let fused = match &self.gate {
            None => Tensor::cat(vec![visual.flatten(1, 3), instruction], 1),
            // One gate per visual channel, over all its positions.
            Some(g) => {
                let gate = sigmoid(g.forward(instruction))
                    .unsqueeze_dim::<3>(2)
                    .unsqueeze_dim::<4>(3);
                (visual * gate).flatten(1, 3)
            }
        };
        let v = self.value[1].forward(relu(self.value[0].forward(fused.clone())));
        let a = self.advantage[1].forward(relu(self.advantage[0].forward(fused)));
        let mean = a.clone().mean_dim(1);
        v + a - mean
    }
}
