//! Initialisations the reference codes use beyond burn's defaults.

use burn::module::{Module, ModuleMapper, Param};
use burn::nn::Initializer;
use burn::tensor::Tensor;

/// `module` with every weight (a parameter of rank 2 or more) redrawn (semi-)orthogonal with
/// `gain` and every bias (rank 1) set to zero: RIDE's `init(m, nn.init.orthogonal_, constant 0,
/// gain)` of its `models.py`, which its MiniGrid networks use throughout (gain `sqrt(2)`, ReLU's,
/// for hidden layers; 1 for output layers). burn's orthogonal draw flattens a weight from its
/// first dimension as PyTorch's does; a linear weight is stored `[in, out]` here and `[out, in]`
/// there, and the transpose of a uniformly drawn semi-orthogonal matrix is one too, so the
/// distribution is the same.
///
/// The draws come from the backend's generator: call it inside [`super::seeded`].
pub fn orthogonal<M: Module>(module: M, gain: f64) -> M {
    module.map(&mut Orthogonal { gain })
}

/// The gain PyTorch's `calculate_gain('relu')` gives.
pub const RELU_GAIN: f64 = std::f64::consts::SQRT_2;

struct Orthogonal {
    gain: f64,
}

impl ModuleMapper for Orthogonal {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let gain = self.gain;
        param.map(|t| {
            if D < 2 {
                t.zeros_like()
            } else {
                let device = t.device();
                Initializer::Orthogonal { gain }
                    .init::<D, _>(t.shape(), &device)
                    .val()
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{seeded, to_vec};
    use burn::nn::conv::Conv2dConfig;
    use burn::nn::LinearConfig;

    #[test]
    fn weights_are_orthogonal_with_the_gain_and_biases_zero() {
        let lin = seeded(3, |d| orthogonal(LinearConfig::new(6, 4).init(d), 2.0));
        let w = lin.weight.val();
        // [in = 6, out = 4]: the 4 columns are orthogonal, of norm `gain`.
        let gram = to_vec(w.clone().transpose().matmul(w));
        for i in 0..4 {
            for j in 0..4 {
                let want = if i == j { 4.0 } else { 0.0 };
                assert!((gram[i * 4 + j] - want).abs() < 1e-4, "{gram:?}");
            }
        }
        assert!(to_vec(lin.bias.unwrap().val()).iter().all(|&b| b == 0.0));
        let conv = seeded(3, |d| {
            orthogonal(Conv2dConfig::new([3, 8], [3, 3]).init(d), RELU_GAIN)
        });
        // [out = 8, in * 3 * 3 = 27]: the 8 rows are orthogonal, of norm sqrt(2).
        let w = conv.weight.val().reshape([8, 27]);
        let gram = to_vec(w.clone().matmul(w.transpose()));
        for i in 0..8 {
            for j in 0..8 {
                let want = if i == j { 2.0 } else { 0.0 };
                assert!((gram[i * 8 + j] - want).abs() < 1e-4, "{gram:?}");
            }
        }
        // Seeded: the same draw again.
        let again = seeded(3, |d| orthogonal(LinearConfig::new(6, 4).init(d), 2.0));
        assert_eq!(to_vec(again.weight.val()), to_vec(lin.weight.val()));
    }
}
