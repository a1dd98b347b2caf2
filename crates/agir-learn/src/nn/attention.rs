//! Attention pooling of a set of vectors conditioned on another vector (e.g. word embeddings
//! pooled under a speaker's voice print).

use super::{Mlp, MlpConfig};
use burn::module::Module;
use burn::tensor::activation::softmax;
use burn::tensor::{Bool, Device, Tensor};

/// Score given to masked items before the softmax: their weight underflows to exactly 0.
const MASKED_SCORE: f32 = -1.0e9;

/// Sizes of an [`AttentionPooling`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AttentionPoolingConfig {
    /// Size `D` of each item.
    pub item: usize,
    /// Size `C` of the conditioning vector.
    pub cond: usize,
    /// Hidden widths of the scoring MLP (ReLU between layers); empty for a linear scorer.
    pub hidden: Vec<usize>,
}

impl AttentionPoolingConfig {
    /// A freshly initialised pooling.
    pub fn init(&self, device: &Device) -> AttentionPooling {
        let mut sizes = vec![self.item + self.cond];
        sizes.extend(&self.hidden);
        sizes.push(1);
        AttentionPooling {
            score: MlpConfig { sizes }.init(device),
        }
    }
}

/// Attention pooling: `s_i = MLP([x_i ; cond])`, `w = softmax(s)` over the valid items,
/// output `sum_i w_i x_i`.
#[derive(Module, Debug)]
pub struct AttentionPooling {
    /// The scoring MLP, `D + C -> ... -> 1`.
    pub score: Mlp,
}

impl AttentionPooling {
    /// Pools `items` `[B, N, D]` under `cond` `[B, C]`; `mask` `[B, N]` is true on valid items
    /// (all valid when `None`). Returns the pooled vectors `[B, D]` and the weights `[B, N]`,
    /// which sum to 1 over valid items and are 0 on masked ones; a row with no valid item gets
    /// all-zero weights and a zero output.
    pub fn forward(
        &self,
        items: Tensor<3>,
        mask: Option<Tensor<2, Bool>>,
        cond: Tensor<2>,
    ) -> (Tensor<2>, Tensor<2>) {
        let [batch, n, d] = items.dims();
        let c = cond.dims()[1];
        let cond = cond.unsqueeze_dim::<3>(1).expand([batch, n, c]);
        let joint = Tensor::cat(vec![items.clone(), cond], 2).reshape([batch * n, d + c]);
        let scores = self.score.forward(joint).reshape([batch, n]);
        let weights = match mask {
            Some(valid) => {
                let scores = scores.mask_fill(valid.clone().bool_not(), MASKED_SCORE);
                softmax(scores, 1) * valid.float()
            }
            None => softmax(scores, 1),
        };
        let pooled = (items * weights.clone().unsqueeze_dim::<3>(2))
            .sum_dim(1)
            .squeeze_dim::<2>(1);
        (pooled, weights)
    }
}
