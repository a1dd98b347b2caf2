//! Which optimiser, at what rate, with what clipping: the part of every algorithm's config that
//! builds its optimiser.

use burn::optim::decay::WeightDecayConfig;
use burn::optim::grad_clipping::GradientClippingConfig;
use burn::optim::{AdamConfig, ModuleOptimizer, RmsPropConfig};
use serde::{Deserialize, Serialize};

/// The optimiser family.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimizerKind {
    /// RMSprop without momentum (the thesis' DQN and IMPALA).
    #[default]
    RmsProp,
    /// Adam (HIGhER's instruction generator).
    Adam,
}

/// How gradients are clipped before the step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClipMode {
    /// Each parameter tensor's gradient is rescaled to norm at most `grad_clip` on its own.
    #[default]
    PerTensor,
    /// All gradients together are rescaled to global norm at most `grad_clip` (PyTorch's
    /// `clip_grad_norm_`).
    Global,
}

/// An optimiser with its hyper-parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimizerConfig {
    /// The family.
    pub kind: OptimizerKind,
    /// RMSprop's smoothing constant (PyTorch `alpha`).
    pub alpha: f32,
    /// Adam's first-moment decay.
    pub beta1: f32,
    /// Adam's second-moment decay.
    pub beta2: f32,
    /// The denominator's epsilon (PyTorch default 1e-8 for both; TorchBeast 1e-5 or 0.01).
    pub eps: f32,
    /// L2 weight decay (0 = none).
    pub weight_decay: f32,
}

impl Default for OptimizerConfig {
    fn default() -> Self {
        OptimizerConfig {
            kind: OptimizerKind::RmsProp,
            alpha: 0.99,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
        }
    }
}

impl OptimizerConfig {
    /// Checks the values, saying which is wrong (`what` names the config section).
    pub fn validate(&self, what: &str) -> Result<(), crate::config::ConfigError> {
        let ok = |c: bool, m: &str| {
            if c {
                Ok(())
            } else {
                Err(crate::config::ConfigError::new(format!("{what}.{m}")))
            }
        };
        ok((0.0..1.0).contains(&self.alpha), "alpha must be in [0, 1)")?;
        ok((0.0..1.0).contains(&self.beta1), "beta1 must be in [0, 1)")?;
        ok((0.0..1.0).contains(&self.beta2), "beta2 must be in [0, 1)")?;
        ok(self.eps > 0.0, "eps must be > 0")?;
        ok(self.weight_decay >= 0.0, "weight_decay must be >= 0")
    }

    /// The optimiser; with [`ClipMode::PerTensor`] and `grad_clip > 0` it clips each tensor
    /// itself (global clipping is done by the learner with [`super::clip_global_norm`]).
    pub fn build(&self, grad_clip: f32, clip: ClipMode) -> ModuleOptimizer {
        let clipping = (clip == ClipMode::PerTensor && grad_clip > 0.0)
            .then_some(GradientClippingConfig::Norm(grad_clip));
        let decay = (self.weight_decay > 0.0).then(|| WeightDecayConfig::new(self.weight_decay));
        match self.kind {
            OptimizerKind::RmsProp => RmsPropConfig::new()
                .with_alpha(self.alpha)
                .with_momentum(0.0)
                .with_epsilon(self.eps)
                .with_grad_clipping(clipping)
                .with_weight_decay(decay)
                .init(),
            OptimizerKind::Adam => AdamConfig::new()
                .with_beta_1(self.beta1)
                .with_beta_2(self.beta2)
                .with_epsilon(self.eps)
                .with_grad_clipping(clipping)
                .with_weight_decay(decay)
                .init(),
        }
    }
}
