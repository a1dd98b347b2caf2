//! The Q-networks of the thesis' DQN (and, with the same architecture, DQN-F's validity
//! classifier): an encoder of the observation, a hidden layer, a Q (or logit) per action.
//!
//! - On MiniGrid (thesis 2.5.1): the MiniGrid convolutional encoder over stacked frames.
//! - On text games (thesis 2.5.2): each of the three texts (feedback, room description,
//!   inventory) encoded by its own embedding + LSTM, the encodings concatenated.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use agir_core::{DType, Element, ObservationSpace};

use crate::nn::{
    grid_batch, GridEncoder, GridEncoderConfig, QHead, SequenceEncoder, SequenceEncoderConfig,
    GRID_SCALE,
};
use crate::TrainError;

/// What the Q-network reads, read off the observation space (one part, see
/// [`Input::of_space`]): the encoder it gets, and how one observation lies in the replay's
/// bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Input {
    /// `frames` stacked `view x view x channels` grid encodings (u8): a convolutional encoder.
    Grid {
        /// Stacked frames.
        frames: usize,
        /// Side of the view.
        view: usize,
        /// Channels of a cell (MiniGrid's 3: type, colour, state).
        channels: usize,
    },
    /// `fields` texts of `tokens` token ids each (u32, little-endian in the packed
    /// observation, 0 = padding), ids below `vocab`: one embedding + LSTM encoder per text.
    Tokens {
        /// Texts per observation (3: feedback, description, inventory).
        fields: usize,
        /// Tokens per text.
        tokens: usize,
        /// Vocabulary size.
        vocab: usize,
    },
}

impl Input {
    /// What a Q-network reads from observations of `space`: a byte buffer (a grid
    /// environment's, or any environment's through [`agir_core::wrappers::Packed`]) of one
    /// part, either grid frames (u8 `[frames, V, V, C]` or `[V, V, C]`) or token fields
    /// (u32 `[fields, tokens]` with its vocabulary size as `categories`).
    pub fn of_space(space: &ObservationSpace) -> Result<Input, TrainError> {
        let fail = |why: String| Err(TrainError::Env(format!("DQN cannot read {space}: {why}")));
        if space.dtype != DType::U8 {
            return fail(
                "its replay stores observations as bytes; wrap the environment in \
                 agir_core::wrappers::Packed"
                    .into(),
            );
        }
        let part = match space.parts.as_slice() {
            [part] => part,
            parts => {
                let names: Vec<&str> = parts.iter().map(|p| p.name.as_str()).collect();
                return fail(format!(
                    "it reads observations of one part, these have {} ({}); FetchAttr's image \
                     and mission are read by HIGhER's goal network",
                    names.len(),
                    names.join(", ")
                ));
            }
        };
        match (part.dtype, part.shape.as_slice(), part.categories) {
            (DType::U8, &[frames, v, w, channels], _) if v == w => Ok(Input::Grid {
                frames,
                view: v,
                channels,
            }),
            (DType::U8, &[v, w, channels], _) if v == w => Ok(Input::Grid {
                frames: 1,
                view: v,
                channels,
            }),
            (DType::U32, &[fields, tokens], Some(vocab)) => Ok(Input::Tokens {
                fields,
                tokens,
                vocab,
            }),
            (DType::U32, &[_, _], None) => {
                fail("token fields need their vocabulary size (the part's `categories`)".into())
            }
            _ => fail(
                "it reads grid frames (u8 [frames, V, V, C] or [V, V, C]) or token fields \
                 (u32 [fields, tokens])"
                    .into(),
            ),
        }
    }

    /// Frames the replay stacks into one observation (text observations are not stacked).
    pub fn frames(&self) -> usize {
        match *self {
            Input::Grid { frames, .. } => frames,
            Input::Tokens { .. } => 1,
        }
    }

    /// Bytes of one stored frame.
    pub fn frame_len(&self) -> usize {
        match *self {
            Input::Grid { view, channels, .. } => view * view * channels,
            Input::Tokens { fields, tokens, .. } => fields * tokens * DType::U32.size(),
        }
    }
}

/// Sizes of the text encoders.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TextNetConfig {
    /// Word-embedding width (the authors' 128).
    pub embed: usize,
    /// LSTM hidden size of each text's encoder (the authors' 256).
    pub hidden: usize,
}

impl Default for TextNetConfig {
    fn default() -> Self {
        TextNetConfig {
            embed: 128,
            hidden: 256,
        }
    }
}

/// Encoder, one hidden layer, one output per action.
#[derive(Module, Debug)]
pub struct QNetwork {
    encoder: Option<GridEncoder>,
    texts: Vec<SequenceEncoder>,
    hidden: Linear,
    head: QHead,
}

impl QNetwork {
    /// A network reading `input` with a hidden layer of `hidden` units and `actions` outputs.
    pub fn new(
        input: Input,
        text: TextNetConfig,
        hidden: usize,
        actions: usize,
        dueling: bool,
        device: &Device,
    ) -> QNetwork {
        let (encoder, texts, features) = match input {
            Input::Grid {
                frames,
                view,
                channels,
            } => {
                let enc = GridEncoderConfig {
                    channels: channels * frames,
                    view,
                };
                (Some(enc.init(device)), Vec::new(), enc.output_dim())
            }
            Input::Tokens { fields, vocab, .. } => {
                let enc = SequenceEncoderConfig {
                    vocab,
                    embed: text.embed,
                    hidden: text.hidden,
                    padding: Some(0),
                };
                let texts = (0..fields).map(|_| enc.init(device)).collect();
                (None, texts, fields * text.hidden)
            }
        };
        QNetwork {
            encoder,
            texts,
            hidden: LinearConfig::new(features, hidden).init(device),
            head: QHead::new(hidden, actions, dueling, device),
        }
    }

    /// `[B, C k, V, V]` grid observations to `[B, actions]`.
    ///
    /// # Panics
    /// On a network built for text observations (use [`QNetwork::forward_bytes`], which
    /// dispatches on the layout).
    pub fn forward(&self, obs: Tensor<4>) -> Tensor<2> {
        match &self.encoder {
            Some(enc) => self
                .head
                .forward(relu(self.hidden.forward(enc.forward(obs)))),
            None => panic!("QNetwork::forward takes grid observations; this network reads text"),
        }
    }

    /// `fields` tensors of token ids `[B, T]` to `[B, actions]`.
    pub fn forward_text(&self, fields: Vec<Tensor<2, Int>>) -> Tensor<2> {
        let codes: Vec<Tensor<2>> = self
            .texts
            .iter()
            .zip(fields)
            .map(|(enc, tokens)| enc.forward(tokens))
            .collect();
        let x = Tensor::cat(codes, 1);
        self.head.forward(relu(self.hidden.forward(x)))
    }

    /// A batch of `batch` observations stored as `input` bytes to `[B, actions]`.
    pub fn forward_bytes(
        &self,
        obs: &[u8],
        batch: usize,
        input: Input,
        device: &Device,
    ) -> Tensor<2> {
        match input {
            Input::Grid {
                frames,
                view,
                channels,
            } => self.forward(grid_batch(
                obs, batch, frames, view, channels, GRID_SCALE, device,
            )),
            Input::Tokens { fields, tokens, .. } => {
                self.forward_text(token_batch(obs, batch, fields, tokens, device))
            }
        }
    }
}

/// Splits a batch of text observations (`[B, fields, tokens]` u32 little-endian) into one
/// `[B, T_f]` id tensor per field, where `T_f` is the longest text of the field in the batch:
/// trailing padding is cut (the encoders skip padding, so the values are the same, and short
/// texts such as the inventory cost a few LSTM steps instead of `tokens`).
pub fn token_batch(
    obs: &[u8],
    batch: usize,
    fields: usize,
    tokens: usize,
    device: &Device,
) -> Vec<Tensor<2, Int>> {
    let size = DType::U32.size();
    debug_assert_eq!(obs.len(), batch * fields * tokens * size);
    let id = |b: usize, f: usize, t: usize| {
        let at = ((b * fields + f) * tokens + t) * size;
        u32::get_le(&obs[at..at + size])
    };
    (0..fields)
        .map(|f| {
            let len = (0..batch)
                .map(|b| {
                    (0..tokens)
                        .rev()
                        .find(|&t| id(b, f, t) != 0)
                        .map_or(0, |t| t + 1)
                })
                .max()
                .unwrap_or(0)
                .max(1);
            let mut ids = Vec::with_capacity(batch * len);
            for b in 0..batch {
                ids.extend((0..len).map(|t| i64::from(id(b, f, t))));
            }
            Tensor::from_data(TensorData::new(ids, [batch, len]), device)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{cpu, to_vec};

    fn text_obs(fields: &[&[u32]], tokens: usize) -> Vec<u8> {
        let mut out = Vec::new();
        for f in fields {
            for t in 0..tokens {
                out.extend(f.get(t).copied().unwrap_or(0).to_le_bytes());
            }
        }
        out
    }

    #[test]
    fn text_network_reads_each_field_and_skips_padding() {
        let dev = cpu(false);
        dev.seed(1);
        let layout = Input::Tokens {
            fields: 3,
            tokens: 6,
            vocab: 20,
        };
        let text = TextNetConfig {
            embed: 8,
            hidden: 16,
        };
        let net = QNetwork::new(layout, text, 32, 5, false, &dev);
        let a = text_obs(&[&[3, 4, 5], &[6, 7], &[8]], 6);
        let q = to_vec(net.forward_bytes(&a, 1, layout, &dev));
        assert_eq!(q.len(), 5);
        // Padding anywhere leaves the encoding unchanged.
        let padded = text_obs(&[&[3, 0, 4, 5], &[0, 6, 7], &[8, 0]], 6);
        let qp = to_vec(net.forward_bytes(&padded, 1, layout, &dev));
        for (x, y) in q.iter().zip(&qp) {
            assert!((x - y).abs() < 1e-5, "{q:?} vs {qp:?}");
        }
        // Each field matters: another inventory gives other values.
        let b = text_obs(&[&[3, 4, 5], &[6, 7], &[9]], 6);
        assert_ne!(q, to_vec(net.forward_bytes(&b, 1, layout, &dev)));
        // A batch of two gives each row its own values.
        let both = [a.clone(), b].concat();
        let q2 = to_vec(net.forward_bytes(&both, 2, layout, &dev));
        for (x, y) in q.iter().zip(&q2[..5]) {
            assert!((x - y).abs() < 1e-5);
        }
    }

    #[test]
    fn the_input_is_read_off_the_space() {
        let stacked = ObservationSpace::new(vec![3, 7, 7, 3], DType::U8);
        let g = Input::of_space(&stacked).unwrap();
        assert_eq!(
            g,
            Input::Grid {
                frames: 3,
                view: 7,
                channels: 3
            }
        );
        assert_eq!((g.frames(), g.frame_len()), (3, 147));
        let four = Input::of_space(&ObservationSpace::new(vec![5, 5, 4], DType::U8)).unwrap();
        assert_eq!((four.frames(), four.frame_len()), (1, 100));
        let text = ObservationSpace::categorical(vec![3, 64], DType::U32, 500);
        let t = Input::of_space(&text.packed()).unwrap();
        assert_eq!((t.frames(), t.frame_len()), (1, 768));
        assert_eq!(
            t,
            Input::Tokens {
                fields: 3,
                tokens: 64,
                vocab: 500
            }
        );
        // What it cannot read says why and what to do.
        let err = |s: &ObservationSpace| Input::of_space(s).unwrap_err().to_string();
        assert!(err(&text).contains("wrappers::Packed"), "{}", err(&text));
        let untyped = ObservationSpace::new(vec![3, 64], DType::U32).packed();
        assert!(
            err(&untyped).contains("vocabulary size"),
            "{}",
            err(&untyped)
        );
        let fetch =
            ObservationSpace::with_parts(DType::U8, &[("image", &[7, 7, 4]), ("mission", &[10])]);
        assert!(err(&fetch).contains("image, mission"), "{}", err(&fetch));
        let flat = ObservationSpace::new(vec![12], DType::U8);
        assert!(err(&flat).contains("grid frames"), "{}", err(&flat));
    }
}
