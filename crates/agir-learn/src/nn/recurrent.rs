//! Recurrent cells with fused gate matmuls, their unrolls over sequences with episode resets
//! (one fused operation each, see [`fused`]), and an embedding + LSTM encoder of token
//! sequences.

use burn::module::Module;
use burn::nn::{Embedding, EmbeddingConfig, Initializer, Linear, LinearConfig};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Int, Tensor};

use super::fused;

/// Sizes of a recurrent cell ([`LstmCell`] or [`GruCell`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecurrentConfig {
    /// Features of each input step.
    pub input: usize,
    /// Size of the hidden state.
    pub hidden: usize,
}

impl RecurrentConfig {
    /// Sizes `input` to `hidden`.
    pub fn new(input: usize, hidden: usize) -> RecurrentConfig {
        RecurrentConfig { input, hidden }
    }

    /// A freshly initialised LSTM cell.
    pub fn init_lstm(&self, device: &Device) -> LstmCell {
        LstmCell {
            input: self.fused(self.input, 4, device),
            hidden: self.fused(self.hidden, 4, device),
            hidden_size: self.hidden,
        }
    }

    /// A freshly initialised GRU cell.
    pub fn init_gru(&self, device: &Device) -> GruCell {
        GruCell {
            input: self.fused(self.input, 3, device),
            hidden: self.fused(self.hidden, 3, device),
            hidden_size: self.hidden,
        }
    }

    /// `from -> gates * hidden`, weights and biases `U(-k, k)` with `k = 1/sqrt(hidden)` as in
    /// PyTorch's `nn.LSTM`/`nn.GRU`.
    fn fused(&self, from: usize, gates: usize, device: &Device) -> Linear {
        let k = 1.0 / (self.hidden.max(1) as f64).sqrt();
        LinearConfig::new(from, gates * self.hidden)
            .with_initializer(Initializer::Uniform { min: -k, max: k })
            .init(device)
    }
}

/// Zeroes the rows of `h` (`[B, H]`) where `reset` (`[B]`) is 1, keeps those where it is 0.
pub fn reset_rows(h: Tensor<2>, reset: Tensor<1>) -> Tensor<2> {
    let keep = reset.neg().add_scalar(1.0).unsqueeze_dim::<2>(1);
    h * keep
}

/// Column `t` of a `[B, T]` reset mask as a `[B, 1]` keep factor (0 resets, 1 keeps).
fn keep_at(reset_mask: &Tensor<2>, t: usize) -> Tensor<2> {
    reset_mask.clone().narrow(1, t, 1).neg().add_scalar(1.0)
}

/// Step `t` of a `[B, T, F]` tensor, as `[B, F]`.
fn step_of(xs: &Tensor<3>, t: usize) -> Tensor<2> {
    xs.clone().narrow(1, t, 1).squeeze_dim::<2>(1)
}

/// The state of an [`LstmCell`]: hidden `h` and cell `c`, both `[B, H]`.
#[derive(Clone, Debug)]
pub struct LstmState {
    /// Hidden state (the cell's output), `[B, H]`.
    pub h: Tensor<2>,
    /// Cell state, `[B, H]`.
    pub c: Tensor<2>,
}

impl LstmState {
    /// The zero state of a batch.
    pub fn zeros(batch: usize, hidden: usize, device: &Device) -> LstmState {
        LstmState {
            h: Tensor::zeros([batch, hidden], device),
            c: Tensor::zeros([batch, hidden], device),
        }
    }

    /// Zeroes the rows where `reset` (`[B]`) is 1 (an episode starts there).
    pub fn reset(self, reset: Tensor<1>) -> LstmState {
        let keep = reset.neg().add_scalar(1.0).unsqueeze_dim::<2>(1);
        self.scale(keep)
    }

    /// The same values cut from the autodiff graph (truncated backpropagation through time).
    pub fn detach(self) -> LstmState {
        LstmState {
            h: self.h.detach(),
            c: self.c.detach(),
        }
    }

    /// Both tensors times `keep` (`[B, 1]`).
    fn scale(self, keep: Tensor<2>) -> LstmState {
        LstmState {
            h: self.h * keep.clone(),
            c: self.c * keep,
        }
    }

    /// `valid * next + (1 - valid) * self`, `valid` `[B, 1]`: invalid rows keep their state.
    fn blend(self, next: LstmState, valid: Tensor<2>) -> LstmState {
        let stay = valid.clone().neg().add_scalar(1.0);
        LstmState {
            h: next.h * valid.clone() + self.h * stay.clone(),
            c: next.c * valid + self.c * stay,
        }
    }
}

/// An LSTM cell with fused gates, PyTorch's equations and gate order `i, f, g, o`:
///
/// ```text
/// [i f g o] = W_i x + b_i + W_h h + b_h
/// c' = sigmoid(f) * c + sigmoid(i) * tanh(g)
/// h' = sigmoid(o) * tanh(c')
/// ```
#[derive(Module, Debug)]
pub struct LstmCell {
    /// Input to the four gates, `in -> 4H` (`W_i`, `b_i`; gate `k` in columns `kH..(k+1)H`).
    pub input: Linear,
    /// Hidden state to the four gates, `H -> 4H` (`W_h`, `b_h`).
    pub hidden: Linear,
    hidden_size: usize,
}

impl LstmCell {
    /// Size of the hidden state.
    pub fn hidden_size(&self) -> usize {
        self.hidden_size
    }

    /// The zero state of a batch on this cell's device.
    pub fn zero_state(&self, batch: usize) -> LstmState {
        LstmState::zeros(batch, self.hidden_size, &self.input.weight.val().device())
    }

    /// One step: `x_t` `[B, in]` and the state to the next state (its `h` is the output).
    pub fn forward(&self, x_t: Tensor<2>, state: LstmState) -> LstmState {
        self.gates(self.input.forward(x_t), state)
    }

    /// The step from the input's gate projection `[B, 4H]`.
    fn gates(&self, gx: Tensor<2>, state: LstmState) -> LstmState {
        let z = gx + self.hidden.forward(state.h);
        let n = self.hidden_size;
        let i = sigmoid(z.clone().narrow(1, 0, n));
        let f = sigmoid(z.clone().narrow(1, n, n));
        let g = z.clone().narrow(1, 2 * n, n).tanh();
        let o = sigmoid(z.narrow(1, 3 * n, n));
        let c = f * state.c + i * g;
        let h = o * c.clone().tanh();
        LstmState { h, c }
    }

    /// Unrolls over `xs` `[B, T, in]` from `state`: the outputs `[B, T, H]` (`h` of each step)
    /// and the final state. Where `reset_mask` `[B, T]` is 1, the state is zeroed before step `t`
    /// (an episode starts at `t`); where it is 0 it carries over.
    pub fn forward_sequence(
        &self,
        xs: Tensor<3>,
        state: LstmState,
        reset_mask: Option<Tensor<2>>,
    ) -> (Tensor<3>, LstmState) {
        self.unroll(xs, state, reset_mask, None)
    }

    /// [`forward_sequence`](Self::forward_sequence) where steps whose `valid` `[B, T]` is 0
    /// (padding) leave the state unchanged, so the final state is the one after the last valid
    /// step; the outputs of invalid steps repeat the carried `h`.
    pub fn forward_sequence_masked(
        &self,
        xs: Tensor<3>,
        state: LstmState,
        reset_mask: Option<Tensor<2>>,
        valid: Tensor<2>,
    ) -> (Tensor<3>, LstmState) {
        self.unroll(xs, state, reset_mask, Some(valid))
    }

    /// [`forward_sequence_masked`](Self::forward_sequence_masked) composed from burn's tensor
    /// ops step by step (a thousand small autodiff nodes for IMPALA's unroll): the reference
    /// the fused operation is tested against.
    pub fn forward_sequence_composed(
        &self,
        xs: Tensor<3>,
        mut state: LstmState,
        reset_mask: Option<Tensor<2>>,
        valid: Option<Tensor<2>>,
    ) -> (Tensor<3>, LstmState) {
        let steps = xs.dims()[1];
        // One matmul for the input projections of every step.
        let gx = self.input.forward(xs);
        let mut outputs = Vec::with_capacity(steps);
        for t in 0..steps {
            if let Some(r) = &reset_mask {
                state = state.scale(keep_at(r, t));
            }
            let next = self.gates(step_of(&gx, t), state.clone());
            state = match &valid {
                Some(v) => state.blend(next, v.clone().narrow(1, t, 1)),
                None => next,
            };
            outputs.push(state.h.clone());
        }
        (Tensor::stack(outputs, 1), state)
    }

    /// The unroll as one fused operation ([`fused::lstm_unroll`]): the input projections of
    /// all steps in one matrix product, then the recurrence and its backward pass in one op.
    fn unroll(
        &self,
        xs: Tensor<3>,
        state: LstmState,
        reset_mask: Option<Tensor<2>>,
        valid: Option<Tensor<2>>,
    ) -> (Tensor<3>, LstmState) {
        let [batch, steps, _] = xs.dims();
        let n = self.hidden_size;
        let device = xs.device();
        if steps == 0 {
            return (Tensor::zeros([batch, 0, n], &device), state);
        }
        let gx = with_bias(self.input.forward(xs), &self.hidden);
        let keep = keep_mask(reset_mask, [batch, steps], &device);
        let valid = valid.unwrap_or_else(|| Tensor::ones([batch, steps], &device));
        let out = fused::lstm_unroll(gx, state.h, state.c, self.hidden.weight.val(), keep, valid);
        let h = step_of(&out, steps - 1);
        let c = step_of(&out, steps);
        (out.narrow(1, 0, steps), LstmState { h, c })
    }
}

/// `gx` `[B, T, G]` plus the bias of the hidden projection (the fused LSTM adds `h W_h` alone).
fn with_bias(gx: Tensor<3>, hidden: &Linear) -> Tensor<3> {
    match &hidden.bias {
        Some(b) => gx + b.val().unsqueeze_dim::<2>(0).unsqueeze_dim::<3>(0),
        None => gx,
    }
}

/// The keep factors `1 - reset` of a `[B, T]` reset mask (all ones without one).
fn keep_mask(reset_mask: Option<Tensor<2>>, dims: [usize; 2], device: &Device) -> Tensor<2> {
    match reset_mask {
        Some(r) => r.neg().add_scalar(1.0),
        None => Tensor::ones(dims, device),
    }
}

/// A GRU cell with fused gates, PyTorch's equations and gate order `r, z, n`:
///
/// ```text
/// r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
/// z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
/// n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
/// h' = (1 - z) * n + z * h
/// ```
#[derive(Module, Debug)]
pub struct GruCell {
    /// Input to the three gates, `in -> 3H` (gate `k` in columns `kH..(k+1)H`).
    pub input: Linear,
    /// Hidden state to the three gates, `H -> 3H`.
    pub hidden: Linear,
    hidden_size: usize,
}

impl GruCell {
    /// Size of the hidden state.
    pub fn hidden_size(&self) -> usize {
        self.hidden_size
    }

    /// The zero hidden state `[B, H]` of a batch on this cell's device.
    pub fn zero_state(&self, batch: usize) -> Tensor<2> {
        Tensor::zeros([batch, self.hidden_size], &self.input.weight.val().device())
    }

    /// One step: `x_t` `[B, in]` and `h` `[B, H]` to the next hidden state (also the output).
    pub fn forward(&self, x_t: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        self.gates(self.input.forward(x_t), h)
    }

    fn gates(&self, gx: Tensor<2>, h: Tensor<2>) -> Tensor<2> {
        let gh = self.hidden.forward(h.clone());
        let n = self.hidden_size;
        let r = sigmoid(gx.clone().narrow(1, 0, n) + gh.clone().narrow(1, 0, n));
        let z = sigmoid(gx.clone().narrow(1, n, n) + gh.clone().narrow(1, n, n));
        let cand = (gx.narrow(1, 2 * n, n) + r * gh.narrow(1, 2 * n, n)).tanh();
        let stay = z.clone();
        (z.neg().add_scalar(1.0)) * cand + stay * h
    }

    /// Unrolls over `xs` `[B, T, in]` from `h`: the outputs `[B, T, H]` and the final hidden
    /// state. Where `reset_mask` `[B, T]` is 1, the state is zeroed before step `t`. One fused
    /// operation ([`fused::gru_unroll`]) after the input projections of all steps.
    pub fn forward_sequence(
        &self,
        xs: Tensor<3>,
        h: Tensor<2>,
        reset_mask: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let [batch, steps, _] = xs.dims();
        let n = self.hidden_size;
        let device = xs.device();
        if steps == 0 {
            return (Tensor::zeros([batch, 0, n], &device), h);
        }
        let gx = self.input.forward(xs);
        let keep = keep_mask(reset_mask, [batch, steps], &device);
        let b_h = match &self.hidden.bias {
            Some(b) => b.val(),
            None => Tensor::zeros([3 * n], &device),
        };
        let out = fused::gru_unroll(gx, h, self.hidden.weight.val(), b_h, keep);
        let last = step_of(&out, steps - 1);
        (out, last)
    }

    /// [`forward_sequence`](Self::forward_sequence) composed from burn's tensor ops step by
    /// step: the reference the fused operation is tested against.
    pub fn forward_sequence_composed(
        &self,
        xs: Tensor<3>,
        mut h: Tensor<2>,
        reset_mask: Option<Tensor<2>>,
    ) -> (Tensor<3>, Tensor<2>) {
        let steps = xs.dims()[1];
        let gx = self.input.forward(xs);
        let mut outputs = Vec::with_capacity(steps);
        for t in 0..steps {
            if let Some(r) = &reset_mask {
                h = h * keep_at(r, t);
            }
            h = self.gates(step_of(&gx, t), h);
            outputs.push(h.clone());
        }
        (Tensor::stack(outputs, 1), h)
    }
}

/// Sizes of a [`SequenceEncoder`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SequenceEncoderConfig {
    /// Number of token ids.
    pub vocab: usize,
    /// Size of the word embeddings.
    pub embed: usize,
    /// Size of the LSTM's hidden state (the encoding).
    pub hidden: usize,
    /// The padding id, if any: its positions leave the state unchanged in
    /// [`SequenceEncoder::forward`].
    pub padding: Option<usize>,
}

impl SequenceEncoderConfig {
    /// A freshly initialised encoder (embeddings `N(0, 1)`).
    pub fn init(&self, device: &Device) -> SequenceEncoder {
        SequenceEncoder {
            embedding: EmbeddingConfig::new(self.vocab, self.embed).init(device),
            lstm: RecurrentConfig::new(self.embed, self.hidden).init_lstm(device),
            padding: self.padding,
        }
    }
}

/// Embedding + LSTM over token ids `[B, T]`: the hidden state after the last valid token,
/// `[B, H]` (zero for an empty sequence). For text observations (missions, descriptions).
#[derive(Module, Debug)]
pub struct SequenceEncoder {
    /// Word embeddings, `[vocab, embed]`.
    pub embedding: Embedding,
    /// The recurrent core.
    pub lstm: LstmCell,
    /// The padding id skipped by [`forward`](Self::forward), if any.
    pub padding: Option<usize>,
}

impl SequenceEncoder {
    /// Size of the encoding.
    pub fn output_dim(&self) -> usize {
        self.lstm.hidden_size()
    }

    /// Encodes `tokens` `[B, T]`; positions holding the padding id (if configured) are skipped,
    /// wherever they are.
    pub fn forward(&self, tokens: Tensor<2, Int>) -> Tensor<2> {
        let valid = self
            .padding
            .map(|p| tokens.clone().not_equal_elem(p as i64).float());
        self.encode(tokens, valid)
    }

    /// Encodes `tokens` `[B, T]` of which the first `lengths[b]` (`[B]`) are valid.
    pub fn forward_with_lengths(
        &self,
        tokens: Tensor<2, Int>,
        lengths: Tensor<1, Int>,
    ) -> Tensor<2> {
        let [batch, steps] = tokens.dims();
        let positions = Tensor::<1, Int>::arange(0..steps as i64, &tokens.device())
            .unsqueeze_dim::<2>(0)
            .expand([batch, steps]);
        let lengths = lengths.unsqueeze_dim::<2>(1).expand([batch, steps]);
        let valid = positions.lower(lengths).float();
        self.encode(tokens, Some(valid))
    }

    /// Embeds `tokens` `[B, T]`: `[B, T, embed]`.
    pub fn embed(&self, tokens: Tensor<2, Int>) -> Tensor<3> {
        self.embedding.forward(tokens)
    }

    fn encode(&self, tokens: Tensor<2, Int>, valid: Option<Tensor<2>>) -> Tensor<2> {
        let batch = tokens.dims()[0];
        let xs = self.embedding.forward(tokens);
        let state = self.lstm.zero_state(batch);
        let (_, last) = match valid {
            Some(v) => self.lstm.forward_sequence_masked(xs, state, None, v),
            None => self.lstm.forward_sequence(xs, state, None),
        };
        last.h
    }
}
