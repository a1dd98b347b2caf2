//! The convolutional torso of the RIDE / TorchBeast MiniGrid networks (Raileanu & Rocktaschel
//! 2020, appendix A; Kuttler et al. 2019): three `[conv 3x3, stride 2, padding 1, 32 channels,
//! ELU]` layers over the egocentric `7 x 7 x 3` view, flattened. A 7x7 view shrinks to 4x4,
//! 2x2 and 1x1, so the torso outputs 32 features.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::PaddingConfig2d;
use burn::tensor::activation::elu;
use burn::tensor::{Device, Tensor};

/// Sizes of a [`MinigridConv`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MinigridConvConfig {
    /// Input channels (3 for one MiniGrid frame).
    pub channels: usize,
    /// Side of the square view (7 for MiniGrid).
    pub view: usize,
    /// Channels of every convolution (32 in the papers).
    pub filters: usize,
    /// Channels of the last convolution when they differ from `filters` (RIDE's state
    /// embedding ends with 128).
    pub last_filters: Option<usize>,
}

impl Default for MinigridConvConfig {
    fn default() -> Self {
        MinigridConvConfig {
            channels: 3,
            view: 7,
            filters: 32,
            last_filters: None,
        }
    }
}

impl MinigridConvConfig {
    /// The side after the three stride-2 convolutions: `ceil(v / 8)`.
    pub fn output_side(&self) -> usize {
        let mut side = self.view;
        for _ in 0..3 {
            side = side.div_ceil(2);
        }
        side
    }

    /// The number of features the torso outputs.
    pub fn output_dim(&self) -> usize {
        let s = self.output_side();
        self.last_filters.unwrap_or(self.filters) * s * s
    }

    /// A freshly initialised torso.
    pub fn init(&self, device: &Device) -> MinigridConv {
        let conv = |from: usize, to: usize| {
            Conv2dConfig::new([from, to], [3, 3])
                .with_stride([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(device)
        };
        MinigridConv {
            convs: vec![
                conv(self.channels, self.filters),
                conv(self.filters, self.filters),
                conv(self.filters, self.last_filters.unwrap_or(self.filters)),
            ],
        }
    }
}

/// Three `[conv 3x3 stride 2 pad 1, ELU]` layers, flattened: `[B, C, V, V]` to
/// `[B, filters * ceil(V/8)^2]`.
#[derive(Module, Debug)]
pub struct MinigridConv {
    convs: Vec<Conv2d>,
}

impl MinigridConv {
    /// `[B, C, V, V]` to `[B, features]`.
    pub fn forward(&self, mut x: Tensor<4>) -> Tensor<2> {
        for c in &self.convs {
            x = elu(c.forward(x), 1.0);
        }
        x.flatten(1, 3)
    }
}
