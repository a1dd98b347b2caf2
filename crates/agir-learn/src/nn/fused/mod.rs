//! Recurrent cells as single backend operations with a hand-written backward pass.
//!
//! Composed from tensor ops, an LSTM unrolled over IMPALA's 100 steps is about a thousand small
//! autodiff nodes per batch (element-wise ops, narrows, copies and fills dominated the learner's
//! profile). Here the whole recurrence (the per-step `h W_h` products, the gate non-linearities,
//! episode resets and padding) is one operation on burn's `flex` backend, and its
//! backpropagation through time is one backward step over the tape the forward pass kept.
//! The input projections of all `T` steps stay one matrix product outside the operation, so
//! burn differentiates them as usual.
//!
//! The maths are pure functions over slices ([`lstm`], [`gru`]); this module wires them into
//! burn as a backend extension ([`FusedRecurrence`]) implemented for `Flex` (inference and
//! actors) and `Autodiff<Flex>` (learners).

mod gemm;
pub mod gru;
pub mod lstm;

use std::borrow::Cow;
use std::sync::Arc;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::{backend_extension, Autodiff, Backend, Dispatch, Flex, TensorMetadata};
use burn::tensor::{Tensor, TensorData};

use gru::{gru_backward, gru_forward, GruTape};
use lstm::{lstm_backward, lstm_forward, Dims, LstmTape};

/// The fused recurrences as backend operations. Call them through [`lstm_unroll`] and
/// [`gru_unroll`], which take and return ordinary tensors.
#[backend_extension(Flex, Autodiff)]
pub trait FusedRecurrence: Backend {
    /// The LSTM recurrence of [`lstm::lstm_forward`]: `gx [B, T, 4H]`, `h0, c0 [B, H]`,
    /// `w_h [H, 4H]`, `keep, valid [B, T]` to `[B, T + 1, H]`.
    fn lstm_unroll(
        gx: FloatTensor<Self>,
        h0: FloatTensor<Self>,
        c0: FloatTensor<Self>,
        w_h: FloatTensor<Self>,
        keep: FloatTensor<Self>,
        valid: FloatTensor<Self>,
    ) -> FloatTensor<Self>;

    /// The GRU recurrence of [`gru::gru_forward`]: `gx [B, T, 3H]`, `h0 [B, H]`,
    /// `w_h [H, 3H]`, `b_h [3H]`, `keep [B, T]` to `[B, T, H]`.
    fn gru_unroll(
        gx: FloatTensor<Self>,
        h0: FloatTensor<Self>,
        w_h: FloatTensor<Self>,
        b_h: FloatTensor<Self>,
        keep: FloatTensor<Self>,
    ) -> FloatTensor<Self>;
}

/// Runs the LSTM recurrence (see [`lstm::lstm_forward`]) on any float tensors of the `flex`
/// backend, differentiable when they are: returns `[B, T + 1, H]`, the hidden state after
/// each step and then the final cell state.
pub fn lstm_unroll(
    gx: Tensor<3>,
    h0: Tensor<2>,
    c0: Tensor<2>,
    w_h: Tensor<2>,
    keep: Tensor<2>,
    valid: Tensor<2>,
) -> Tensor<3> {
    Tensor::from_dispatch(<Dispatch as FusedRecurrence>::lstm_unroll(
        gx.into_dispatch(),
        h0.into_dispatch(),
        c0.into_dispatch(),
        w_h.into_dispatch(),
        keep.into_dispatch(),
        valid.into_dispatch(),
    ))
}

/// Runs the GRU recurrence (see [`gru::gru_forward`]), differentiable when its inputs are:
/// returns `[B, T, H]`.
pub fn gru_unroll(
    gx: Tensor<3>,
    h0: Tensor<2>,
    w_h: Tensor<2>,
    b_h: Tensor<1>,
    keep: Tensor<2>,
) -> Tensor<3> {
    Tensor::from_dispatch(<Dispatch as FusedRecurrence>::gru_unroll(
        gx.into_dispatch(),
        h0.into_dispatch(),
        w_h.into_dispatch(),
        b_h.into_dispatch(),
        keep.into_dispatch(),
    ))
}

/// The f32 values of a tensor, borrowed when it is contiguous.
fn values(t: &FlexTensor) -> Cow<'_, [f32]> {
    match t.as_slice::<f32>() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(
            t.to_contiguous()
                .into_data()
                .convert::<f32>()
                .try_into_vec::<f32>()
                .unwrap_or_default(),
        ),
    }
}

fn tensor(values: Vec<f32>, shape: &[usize]) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values, shape.to_vec()))
}

fn lstm_dims(gx: &FlexTensor) -> Dims {
    let s = gx.shape();
    Dims {
        batch: s[0],
        steps: s[1],
        hidden: s[2] / 4,
    }
}

fn gru_dims(gx: &FlexTensor) -> Dims {
    let s = gx.shape();
    Dims {
        batch: s[0],
        steps: s[1],
        hidden: s[2] / 3,
    }
}

fn lstm_run(
    gx: &FlexTensor,
    h0: &FlexTensor,
    c0: &FlexTensor,
    w_h: &FlexTensor,
    keep: &FlexTensor,
    valid: &FlexTensor,
    tape: Option<&mut LstmTape>,
) -> FlexTensor {
    let d = lstm_dims(gx);
    let out = lstm_forward(
        d,
        &values(gx),
        &values(h0),
        &values(c0),
        &values(w_h),
        &values(keep),
        &values(valid),
        tape,
    );
    tensor(out, &[d.batch, d.steps + 1, d.hidden])
}

fn gru_run(
    gx: &FlexTensor,
    h0: &FlexTensor,
    w_h: &FlexTensor,
    b_h: &FlexTensor,
    keep: &FlexTensor,
    tape: Option<&mut GruTape>,
) -> FlexTensor {
    let d = gru_dims(gx);
    let out = gru_forward(
        d,
        &values(gx),
        &values(h0),
        &values(w_h),
        &values(b_h),
        &values(keep),
        tape,
    );
    tensor(out, &[d.batch, d.steps, d.hidden])
}

impl FusedRecurrence for Flex {
    fn lstm_unroll(
        gx: FlexTensor,
        h0: FlexTensor,
        c0: FlexTensor,
        w_h: FlexTensor,
        keep: FlexTensor,
        valid: FlexTensor,
    ) -> FlexTensor {
        lstm_run(&gx, &h0, &c0, &w_h, &keep, &valid, None)
    }

    fn gru_unroll(
        gx: FlexTensor,
        h0: FlexTensor,
        w_h: FlexTensor,
        b_h: FlexTensor,
        keep: FlexTensor,
    ) -> FlexTensor {
        gru_run(&gx, &h0, &w_h, &b_h, &keep, None)
    }
}

/// What an LSTM unroll keeps for its backward step.
#[derive(Debug)]
struct LstmSaved {
    dims: Dims,
    tape: LstmTape,
    w_h: Vec<f32>,
    keep: Vec<f32>,
    valid: Vec<f32>,
}

#[derive(Debug)]
struct LstmBackward;

impl Backward<Flex, 4> for LstmBackward {
    type State = Arc<LstmSaved>;

    fn backward(self, ops: Ops<Self::State, 4>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [gx, h0, c0, w_h] = ops.parents;
        let d_out = grads.consume::<Flex>(&ops.node);
        let s = &ops.state;
        let g = lstm_backward(s.dims, &s.tape, &s.w_h, &s.keep, &s.valid, &values(&d_out));
        let Dims {
            batch,
            steps,
            hidden,
        } = s.dims;
        if let Some(node) = gx {
            grads.register::<Flex>(node.id, tensor(g.gx, &[batch, steps, 4 * hidden]));
        }
        if let Some(node) = h0 {
            grads.register::<Flex>(node.id, tensor(g.h0, &[batch, hidden]));
        }
        if let Some(node) = c0 {
            grads.register::<Flex>(node.id, tensor(g.c0, &[batch, hidden]));
        }
        if let Some(node) = w_h {
            grads.register::<Flex>(node.id, tensor(g.w_h, &[hidden, 4 * hidden]));
        }
    }
}

/// What a GRU unroll keeps for its backward step.
#[derive(Debug)]
struct GruSaved {
    dims: Dims,
    tape: GruTape,
    w_h: Vec<f32>,
    keep: Vec<f32>,
}

#[derive(Debug)]
struct GruBackward;

impl Backward<Flex, 4> for GruBackward {
    type State = Arc<GruSaved>;

    fn backward(self, ops: Ops<Self::State, 4>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [gx, h0, w_h, b_h] = ops.parents;
        let d_out = grads.consume::<Flex>(&ops.node);
        let s = &ops.state;
        let g = gru_backward(s.dims, &s.tape, &s.w_h, &s.keep, &values(&d_out));
        let Dims {
            batch,
            steps,
            hidden,
        } = s.dims;
        if let Some(node) = gx {
            grads.register::<Flex>(node.id, tensor(g.gx, &[batch, steps, 3 * hidden]));
        }
        if let Some(node) = h0 {
            grads.register::<Flex>(node.id, tensor(g.h0, &[batch, hidden]));
        }
        if let Some(node) = w_h {
            grads.register::<Flex>(node.id, tensor(g.w_h, &[hidden, 3 * hidden]));
        }
        if let Some(node) = b_h {
            grads.register::<Flex>(node.id, tensor(g.b_h, &[3 * hidden]));
        }
    }
}

impl<C: CheckpointStrategy> FusedRecurrence for Autodiff<Flex, C> {
    fn lstm_unroll(
        gx: FloatTensor<Self>,
        h0: FloatTensor<Self>,
        c0: FloatTensor<Self>,
        w_h: FloatTensor<Self>,
        keep: FloatTensor<Self>,
        valid: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        // The masks are data, not parameters: no gradient flows to them.
        let keep = keep.into_primitive();
        let valid = valid.into_primitive();
        let (gx, gx_node) = gx.into_parts();
        let (h0, h0_node) = h0.into_parts();
        let (c0, c0_node) = c0.into_parts();
        let (w_h, w_node) = w_h.into_parts();
        match LstmBackward
            .prepare::<C>([gx_node, h0_node, c0_node, w_node])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let mut tape = LstmTape::default();
                let out = lstm_run(&gx, &h0, &c0, &w_h, &keep, &valid, Some(&mut tape));
                let saved = LstmSaved {
                    dims: lstm_dims(&gx),
                    tape,
                    w_h: values(&w_h).into_owned(),
                    keep: values(&keep).into_owned(),
                    valid: values(&valid).into_owned(),
                };
                prep.finish(Arc::new(saved), out)
            }
            OpsKind::UnTracked(prep) => {
                prep.finish(lstm_run(&gx, &h0, &c0, &w_h, &keep, &valid, None))
            }
        }
    }

    fn gru_unroll(
        gx: FloatTensor<Self>,
        h0: FloatTensor<Self>,
        w_h: FloatTensor<Self>,
        b_h: FloatTensor<Self>,
        keep: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        let keep = keep.into_primitive();
        let (gx, gx_node) = gx.into_parts();
        let (h0, h0_node) = h0.into_parts();
        let (w_h, w_node) = w_h.into_parts();
        let (b_h, b_node) = b_h.into_parts();
        match GruBackward
            .prepare::<C>([gx_node, h0_node, w_node, b_node])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let mut tape = GruTape::default();
                let out = gru_run(&gx, &h0, &w_h, &b_h, &keep, Some(&mut tape));
                let saved = GruSaved {
                    dims: gru_dims(&gx),
                    tape,
                    w_h: values(&w_h).into_owned(),
                    keep: values(&keep).into_owned(),
                };
                prep.finish(Arc::new(saved), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(gru_run(&gx, &h0, &w_h, &b_h, &keep, None)),
        }
    }
}
