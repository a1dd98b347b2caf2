//! The small networks and the training plumbing the learnt bonuses share.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use crate::nn::{grid_batch, GridView, MinigridConv, MinigridConvConfig, EMBEDDING_SCALE};
use crate::optim::{clip_global_norm, ClipMode, OptimizerConfig};

/// The RIDE/TorchBeast conv torso, then linear layers where the view needs them (ReLU
/// between them): a grid view (MiniGrid's 7x7x3) to an embedding.
#[derive(Module, Debug)]
pub(crate) struct ObsNet {
    conv: MinigridConv,
    fcs: Vec<Linear>,
}

impl ObsNet {
    /// RIDE's `MinigridStateEmbeddingNet`, the embedding of its RIDE and RND models: three
    /// `[conv 3x3 stride 2, ELU]` layers of 32, 32 and `out` channels over a `grid`
    /// view scaled by 1/255 (a 7x7 view ends 1x1, so the embedding is the last layer's `out`
    /// channels; a larger view is flattened through a linear layer to `out`), initialised
    /// orthogonally with ReLU's gain and zero biases, as its `models.py`.
    pub(crate) fn state_embedding(grid: GridView, out: usize, device: &Device) -> ObsNet {
        let conv_cfg = MinigridConvConfig {
            view: grid.view,
            channels: grid.channels,
            last_filters: Some(out),
            ..MinigridConvConfig::default()
        };
        let flat = conv_cfg.output_dim();
        let net = ObsNet {
            conv: conv_cfg.init(device),
            fcs: (flat != out)
                .then(|| LinearConfig::new(flat, out).init(device))
                .into_iter()
                .collect(),
        };
        crate::nn::init::orthogonal(net, crate::nn::init::RELU_GAIN)
    }

    /// `n` views (u8, `[n, V, V, C]`) to `[n, out]`.
    pub(crate) fn forward_bytes(
        &self,
        obs: &[u8],
        n: usize,
        grid: GridView,
        device: &Device,
    ) -> Tensor<2> {
        let mut x = self.conv.forward(grid_batch(
            obs,
            n,
            1,
            grid.view,
            grid.channels,
            EMBEDDING_SCALE,
            device,
        ));
        let last = self.fcs.len().saturating_sub(1);
        for (i, l) in self.fcs.iter().enumerate() {
            x = l.forward(x);
            if i < last {
                x = relu(x);
            }
        }
        x
    }
}

/// One gradient step on `module` with global-norm clipping.
pub(crate) fn step<M: Module>(
    optim: &mut ModuleOptimizer,
    module: M,
    loss: Tensor<1>,
    lr: f64,
    grad_clip: f32,
) -> M {
    step_clipping_parts(optim, module, loss, lr, grad_clip, |m, grads, clip| {
        clip_global_norm(m, grads, clip);
    })
}

/// One gradient step on `module` whose parts (`parts(module)`, each a sub-module) are clipped
/// each on its own global norm, as RIDE clips its embedding, forward and inverse models (one
/// `clip_grad_norm_` per model).
pub(crate) fn step_clipping_parts<M: Module>(
    optim: &mut ModuleOptimizer,
    module: M,
    loss: Tensor<1>,
    lr: f64,
    grad_clip: f32,
    clip_parts: impl Fn(&M, &mut GradientsParams, f32),
) -> M {
    let mut grads = GradientsParams::from_grads(loss.backward(), &module);
    clip_parts(&module, &mut grads, grad_clip);
    optim.step(lr, module, grads)
}

/// The optimiser of a learnt bonus: RMSprop as the policy's (alpha 0.99, eps 1e-5, TorchBeast's
/// defaults), gradients clipped by the learner.
pub(crate) fn optimizer() -> ModuleOptimizer {
    OptimizerConfig {
        eps: 1e-5,
        ..OptimizerConfig::default()
    }
    .build(0.0, ClipMode::Global)
}

/// A running mean and variance over batches (Chan et al.'s parallel update), for RND's reward
/// normalisation.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunningStats {
    /// Mean so far.
    pub mean: f64,
    /// Variance so far.
    pub var: f64,
    /// Values seen (as a float, as the update weighs batches).
    pub count: f64,
}

impl Default for RunningStats {
    fn default() -> Self {
        RunningStats {
            mean: 0.0,
            var: 1.0,
            count: 1e-4,
        }
    }
}

impl RunningStats {
    /// Folds a batch of values in.
    pub fn update(&mut self, xs: &[f32]) {
        if xs.is_empty() {
            return;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
        let var = xs
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / n;
        let total = self.count + n;
        let delta = mean - self.mean;
        let m2 = self.var * self.count + var * n + delta * delta * self.count * n / total;
        self.mean += delta * n / total;
        self.var = m2 / total;
        self.count = total;
    }

    /// The standard deviation (at least 1e-8).
    pub fn std(&self) -> f64 {
        self.var.max(1e-16).sqrt()
    }
}

pub(crate) use crate::checkpoint::{load_trained, save_trained};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_stats_match_the_whole_sample() {
        let mut s = RunningStats::default();
        s.update(&[1.0, 2.0, 3.0]);
        s.update(&[4.0, 5.0]);
        // Mean 3, population variance 2 (up to the 1e-4 prior count).
        assert!((s.mean - 3.0).abs() < 1e-3, "{s:?}");
        assert!((s.var - 2.0).abs() < 1e-3, "{s:?}");
    }
}
