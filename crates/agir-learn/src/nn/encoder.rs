use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{MaxPool2d, MaxPool2dConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

/// The MiniGrid convolutional encoder of the thesis' DQN (and of rl-starter-files): conv 2x2 to
/// 16 channels, ReLU, max-pool 2x2, conv 2x2 to 32, ReLU, conv 2x2 to 64, ReLU, flattened.
#[derive(Module, Debug)]
pub struct GridEncoder {
    conv1: Conv2d,
    pool: MaxPool2d,
    conv2: Conv2d,
    conv3: Conv2d,
}

/// The encoder's input: channels (3 per stacked frame) and the side of the view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridEncoderConfig {
    /// Input channels (3 x stacked frames).
    pub channels: usize,
    /// Side of the square view (7 for MiniGrid).
    pub view: usize,
}

impl GridEncoderConfig {
    /// The number of features the encoder outputs.
    pub fn output_dim(&self) -> usize {
        let side = ((self.view - 1) / 2).saturating_sub(2);
        64 * side * side
    }

    /// A freshly initialised encoder.
    pub fn init(&self, device: &Device) -> GridEncoder {
        GridEncoder {
            conv1: Conv2dConfig::new([self.channels, 16], [2, 2]).init(device),
            pool: MaxPool2dConfig::new([2, 2]).with_strides([2, 2]).init(),
            conv2: Conv2dConfig::new([16, 32], [2, 2]).init(device),
            conv3: Conv2dConfig::new([32, 64], [2, 2]).init(device),
        }
    }
}

impl GridEncoder {
    /// `[B, C, V, V]` to `[B, features]`.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<2> {
        let x = self.pool.forward(relu(self.conv1.forward(x)));
        let x = relu(self.conv2.forward(x));
        let x = relu(self.conv3.forward(x));
        x.flatten(1, 3)
    }
}
