use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

/// A multi-layer perceptron with ReLU between layers (none after the last).
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

/// Sizes of an [`Mlp`]: input, hidden..., output.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MlpConfig {
    /// Layer widths, input first, output last (at least two).
    pub sizes: Vec<usize>,
}

impl MlpConfig {
    /// A freshly initialised MLP.
    pub fn init(&self, device: &Device) -> Mlp {
        Mlp {
            layers: self
                .sizes
                .windows(2)
                .map(|w| LinearConfig::new(w[0], w[1]).init(device))
                .collect(),
        }
    }
}

impl Mlp {
    /// The same MLP redrawn as RIDE initialises its models ([`super::init::orthogonal`]): the
    /// hidden layers with `hidden_gain`, the output layer with `out_gain`, biases zero.
    pub fn orthogonal(self, hidden_gain: f64, out_gain: f64) -> Mlp {
        let last = self.layers.len().saturating_sub(1);
        Mlp {
            layers: self
                .layers
                .into_iter()
                .enumerate()
                .map(|(i, l)| {
                    super::init::orthogonal(l, if i < last { hidden_gain } else { out_gain })
                })
                .collect(),
        }
    }

    /// `[B, in]` to `[B, out]`.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len().saturating_sub(1);
        for (i, l) in self.layers.iter().enumerate() {
            x = l.forward(x);
            if i < last {
                x = relu(x);
            }
        }
        x
    }
}

/// The dueling head (Wang et al. 2016): `Q = V + A - mean(A)`.
#[derive(Module, Debug)]
pub struct DuelingHead {
    value: Linear,
    advantage: Linear,
}

impl DuelingHead {
    /// A head from `features` inputs to `actions` Q-values.
    pub fn new(features: usize, actions: usize, device: &Device) -> DuelingHead {
        DuelingHead {
            value: LinearConfig::new(features, 1).init(device),
            advantage: LinearConfig::new(features, actions).init(device),
        }
    }

    /// `[B, features]` to `[B, actions]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let v = self.value.forward(x.clone());
        let a = self.advantage.forward(x);
        let mean = a.clone().mean_dim(1);
        v + a - mean
    }
}

/// A Q-value head: plain linear or dueling.
#[derive(Module, Debug)]
pub enum QHead {
    /// `Q = W x + b`.
    Linear(Linear),
    /// `Q = V + A - mean(A)`.
    Dueling(DuelingHead),
}

impl QHead {
    /// A head from `features` to `actions`.
    pub fn new(features: usize, actions: usize, dueling: bool, device: &Device) -> QHead {
        if dueling {
            QHead::Dueling(DuelingHead::new(features, actions, device))
        } else {
            QHead::Linear(LinearConfig::new(features, actions).init(device))
        }
    }

    /// `[B, features]` to `[B, actions]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        match self {
            QHead::Linear(l) => l.forward(x),
            QHead::Dueling(d) => d.forward(x),
        }
    }
}
