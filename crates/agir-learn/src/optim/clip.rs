//! Gradient clipping by the global norm of all of a module's gradients (PyTorch's
//! `clip_grad_norm_`, what TorchBeast and most DQN code use), as opposed to burn's per-tensor
//! clipping, which rescales each parameter tensor on its own and so changes the gradient's
//! direction.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

struct SquaredNorm<'a> {
    grads: &'a GradientsParams,
    total: f64,
}

impl ModuleVisitor for SquaredNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            let s: f32 = g.powf_scalar(2.0).sum().into_scalar();
            self.total += f64::from(s);
        }
    }
}

struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f32,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register::<D>(param.id, g * self.factor);
        }
    }
}

/// The L2 norm of all of `module`'s gradients in `grads`, taken together.
pub fn global_norm<M: Module>(module: &M, grads: &GradientsParams) -> f64 {
    let mut v = SquaredNorm { grads, total: 0.0 };
    module.visit(&mut v);
    v.total.sqrt()
}

/// Rescales `grads` so that their global norm is at most `max_norm`; returns the norm before
/// clipping. Nothing changes when the norm is within bounds (or `max_norm` is not positive).
pub fn clip_global_norm<M: Module>(module: &M, grads: &mut GradientsParams, max_norm: f32) -> f64 {
    let norm = global_norm(module, grads);
    if max_norm > 0.0 && norm > f64::from(max_norm) {
        // PyTorch's clip_grad_norm_ adds 1e-6 to the norm in the same place.
        let factor = (f64::from(max_norm) / (norm + 1e-6)) as f32;
        let mut v = Scale { grads, factor };
        module.visit(&mut v);
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{cpu, to_vec};
    use burn::nn::{Linear, LinearConfig};
    use burn::tensor::TensorData;

    fn grads_of(scale: f32) -> (Linear, GradientsParams) {
        let dev = cpu(true);
        dev.seed(3);
        let lin = LinearConfig::new(3, 2).init(&dev);
        let x = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, -2.0, 0.5], [1, 3]), &dev);
        let loss = lin.forward(x).sum() * scale;
        let g = GradientsParams::from_grads(loss.backward(), &lin);
        (lin, g)
    }

    #[test]
    fn norm_is_the_l2_norm_of_every_gradient_together() {
        let (lin, g) = grads_of(1.0);
        // d(sum(Wx + b))/dW = x for each output row, /db = 1: two rows of x and two ones.
        let expected = (2.0 * (1.0f64 + 4.0 + 0.25) + 2.0).sqrt();
        assert!((global_norm(&lin, &g) - expected).abs() < 1e-5);
    }

    #[test]
    fn clipping_rescales_all_tensors_by_one_factor() {
        let (lin, mut g) = grads_of(10.0);
        let before_w = to_vec(g.get::<2>(lin.weight.id).unwrap());
        let before_b = to_vec(g.get::<1>(lin.bias.as_ref().unwrap().id).unwrap());
        let norm = clip_global_norm(&lin, &mut g, 1.0);
        assert!(norm > 1.0);
        assert!((global_norm(&lin, &g) - 1.0).abs() < 1e-4);
        let after_w = to_vec(g.get::<2>(lin.weight.id).unwrap());
        let after_b = to_vec(g.get::<1>(lin.bias.as_ref().unwrap().id).unwrap());
        let f = after_b[0] / before_b[0];
        for (a, b) in after_w.iter().zip(&before_w) {
            assert!((a / b - f).abs() < 1e-5, "direction kept");
        }
    }

    #[test]
    fn small_gradients_are_left_alone() {
        let (lin, mut g) = grads_of(0.01);
        let before = to_vec(g.get::<2>(lin.weight.id).unwrap());
        clip_global_norm(&lin, &mut g, 40.0);
        assert_eq!(before, to_vec(g.get::<2>(lin.weight.id).unwrap()));
    }
}
