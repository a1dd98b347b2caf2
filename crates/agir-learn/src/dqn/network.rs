//! The Q-network of the thesis' DQN on MiniGrid (and, with the same architecture, DQN-F's
//! validity classifier): the MiniGrid encoder, a hidden layer, a Q (or logit) per action.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use crate::nn::{GridEncoder, GridEncoderConfig, QHead};

/// Encoder, one hidden layer, one output per action.
#[derive(Module, Debug)]
pub struct QNetwork {
    encoder: GridEncoder,
    hidden: Linear,
    head: QHead,
}

impl QNetwork {
    /// A network for `frames` stacked `view x view` MiniGrid observations and `actions` actions.
    pub fn new(
        frames: usize,
        view: usize,
        hidden: usize,
        actions: usize,
        dueling: bool,
        device: &Device,
    ) -> QNetwork {
        let enc = GridEncoderConfig {
            channels: 3 * frames,
            view,
        };
        QNetwork {
            encoder: enc.init(device),
            hidden: LinearConfig::new(enc.output_dim(), hidden).init(device),
            head: QHead::new(hidden, actions, dueling, device),
        }
    }

    /// `[B, 3k, V, V]` to `[B, actions]`.
    pub fn forward(&self, obs: Tensor<4>) -> Tensor<2> {
        let x = self.encoder.forward(obs);
        self.head.forward(relu(self.hidden.forward(x)))
    }
}
