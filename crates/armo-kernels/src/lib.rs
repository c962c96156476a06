//! Fused CPU kernels for armo's networks, added to burn as a backend extension ([`FusedOps`]).
//!
//! Two costs of a training step on Flex, measured by profiling an ArAE step: GELU runs through
//! the `libm` crate's scalar `erff` (and glibc's scalar `expf` in its backward pass), about 12%
//! of the samples; and under autodiff burn's attention is a dozen separate differentiable ops
//! (scores, masks, a five-pass softmax), each with its own backward pass and allocation. Here
//! GELU is computed with branch-free arithmetic that the compiler vectorises (AVX2 + FMA when
//! the CPU has them, chosen at run time), within 4e-7·(1 + |x|) of exact; attention under
//! autodiff is two GEMMs around a vectorised, masked softmax, and one hand-written backward pass
//! from the weights it kept. Without autodiff (inference) attention is Flex's own kernel.
//!
//! Callers use the tensor-level functions ([`gelu`], [`attention`]); the traits are the seam a
//! GPU backend would implement.

mod gelu;
mod simd;
mod softmax;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind, unary};
use burn::backend::flex::{Flex, FlexTensor};
use burn::backend::ops::{ActivationOps, AttentionModuleOptions, BoolTensorOps, ModuleOps};
use burn::backend::tensor::{BoolTensor, FloatTensor};
use burn::backend::{Autodiff, Backend, DType, Dispatch, TensorMetadata, backend_extension};
use burn::tensor::{Bool, Tensor, TensorData};

use softmax::Visibility;

/// Operations armo runs fused. Each has the meaning of the burn op it names.
#[backend_extension(Flex, Autodiff)]
pub trait FusedOps: Backend {
    /// `x · Φ(x)`, exact (erf) GELU, as [`ActivationOps::gelu`].
    fn fused_gelu(x: FloatTensor<Self>) -> FloatTensor<Self>;
    /// Scaled dot-product attention (scale 1/√d), as [`ModuleOps::attention`] without mask,
    /// bias or softcap; causal aligns the last query with the last key.
    fn fused_attention(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        causal: bool,
    ) -> FloatTensor<Self>;
    /// [`FusedOps::fused_attention`] where `mask` `[B, H, Tq, Tk]` is true for hidden keys.
    fn fused_masked_attention(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        mask: BoolTensor<Self>,
    ) -> FloatTensor<Self>;
}

/// The kernels that the backward passes of [`FusedOps`] run on the backend under autodiff.
pub trait BackwardKernels: Backend {
    /// `grad · (Φ(x) + x · φ(x))`, as [`ActivationOps::gelu_backward`].
    fn fused_gelu_backward(x: FloatTensor<Self>, grad: FloatTensor<Self>) -> FloatTensor<Self>;
    /// Attention weights from raw scores `q·kᵀ` `[B, H, Tq, Tk]`: softmax of `scale · scores`
    /// over the visible keys (see [`FusedOps::fused_attention`]), 0 for hidden ones.
    fn attention_weights(
        scores: FloatTensor<Self>,
        mask: Option<BoolTensor<Self>>,
        causal: bool,
        scale: f32,
    ) -> FloatTensor<Self>;
    /// The gradient of the raw scores from that of the weights `p = attention_weights(s)`:
    /// `scale · p ⊙ (grad − rowsum(p ⊙ grad))`.
    fn softmax_backward(weights: FloatTensor<Self>, grad: FloatTensor<Self>, scale: f32)
    -> FloatTensor<Self>;
}

/// Exact GELU, fused: the same function as `burn::tensor::activation::gelu`.
pub fn gelu<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    Tensor::from_dispatch(Dispatch::fused_gelu(x.into_dispatch()))
}

/// Multi-head scaled dot-product attention `[B, H, T, D/H]` (scale 1/√(D/H)): burn's
/// `attention` op without bias or softcap, with a fused backward pass under autodiff.
/// A mask (`[B, H, Tq, Tk]`, true for hidden keys) and causality are not taken together.
pub fn attention(
    q: Tensor<4>,
    k: Tensor<4>,
    v: Tensor<4>,
    mask: Option<Tensor<4, Bool>>,
    causal: bool,
) -> Tensor<4> {
    let (q, k, v) = (q.into_dispatch(), k.into_dispatch(), v.into_dispatch());
    Tensor::from_dispatch(match mask {
        Some(mask) => {
            assert!(!causal, "a mask and causal attention are not combined");
            Dispatch::fused_masked_attention(q, k, v, mask.into_dispatch())
        }
        None => Dispatch::fused_attention(q, k, v, causal),
    })
}

/// `t`'s elements as a contiguous, unshared f32 buffer of exactly its size: `t` itself when it
/// already is one (so a kernel may write in place), otherwise a copy.
fn exclusive(t: FlexTensor) -> FlexTensor {
    let t = if t.is_contiguous() { t } else { t.to_contiguous() };
    let exact = t.layout().start_offset() == 0 && t.bytes().len() == t.layout().num_elements() * 4;
    if exact && t.is_unique() {
        return t;
    }
    let values = t.as_slice::<f32>().expect("contiguous f32").to_vec();
    FlexTensor::from_data(TensorData::new(values, t.shape()))
}

/// A contiguous f32 view of `t` (copied only when it is not contiguous).
fn contiguous(t: &FlexTensor) -> std::borrow::Cow<'_, [f32]> {
    match t.as_slice::<f32>() {
        Some(values) => std::borrow::Cow::Borrowed(values),
        None => {
            std::borrow::Cow::Owned(t.to_contiguous().as_slice::<f32>().expect("contiguous f32").to_vec())
        }
    }
}

impl FusedOps for Flex {
    fn fused_gelu(x: FlexTensor) -> FlexTensor {
        if x.dtype() != DType::F32 {
            return Flex::gelu(x);
        }
        let mut out = exclusive(x);
        gelu::forward_in_place(out.storage_mut::<f32>());
        out
    }

    fn fused_attention(q: FlexTensor, k: FlexTensor, v: FlexTensor, causal: bool) -> FlexTensor {
        let options = AttentionModuleOptions { scale: None, softcap: None, is_causal: causal };
        Flex::attention(q, k, v, None, None, options)
    }

    fn fused_masked_attention(q: FlexTensor, k: FlexTensor, v: FlexTensor, mask: FlexTensor) -> FlexTensor {
        let options = AttentionModuleOptions { scale: None, softcap: None, is_causal: false };
        Flex::attention(q, k, v, Some(mask), None, options)
    }
}

impl BackwardKernels for Flex {
    fn fused_gelu_backward(x: FlexTensor, grad: FlexTensor) -> FlexTensor {
        if x.dtype() != DType::F32 || grad.dtype() != DType::F32 || x.shape() != grad.shape() {
            return <Flex as ActivationOps<Flex>>::gelu_backward(x, grad);
        }
        let mut grad = exclusive(grad);
        gelu::backward_in_place(&contiguous(&x), grad.storage_mut::<f32>());
        grad
    }

    fn attention_weights(
        scores: FlexTensor,
        mask: Option<FlexTensor>,
        causal: bool,
        scale: f32,
    ) -> FlexTensor {
        assert_eq!(scores.dtype(), DType::F32, "fused attention runs in f32");
        let shape = scores.shape();
        let [.., queries, keys] = shape.dims::<4>();
        let mask = mask.map(|m| {
            let m = if m.shape() == shape { m } else { Flex::bool_expand(m, shape.clone()) };
            m.to_contiguous()
        });
        let mask_bytes = mask.as_ref().map(|m| {
            let start = m.layout().start_offset();
            &m.storage::<u8>()[start..start + shape.num_elements()]
        });
        let causal = causal.then_some((queries, keys as isize - queries as isize));
        let mut weights = exclusive(scores);
        softmax::softmax_rows(
            weights.storage_mut::<f32>(),
            keys,
            scale,
            Visibility { mask: mask_bytes, causal },
        );
        weights
    }

    fn softmax_backward(weights: FlexTensor, grad: FlexTensor, scale: f32) -> FlexTensor {
        let [.., keys] = weights.shape().dims::<4>();
        let mut grad = exclusive(grad);
        softmax::softmax_backward_rows(&contiguous(&weights), grad.storage_mut::<f32>(), keys, scale);
        grad
    }
}

/// The backward step of [`FusedOps::fused_gelu`] under autodiff; its state is the input.
#[derive(Debug)]
struct FusedGelu;

impl<B: BackwardKernels> Backward<B, 1> for FusedGelu {
    type State = FloatTensor<B>;

    fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let x = ops.state;
        unary::<B, _>(ops.parents, ops.node, grads, |grad| B::fused_gelu_backward(x, grad));
    }
}

/// The backward step of [`FusedOps::fused_attention`] under autodiff, from the weights `P` the
/// forward pass kept: `dV = Pᵀ·dO`, `dP = dO·Vᵀ`, `dS = softmax_backward(P, dP)`, `dQ = dS·K`,
/// `dK = dSᵀ·Q`.
#[derive(Debug)]
struct FusedAttention;

#[derive(Clone, Debug)]
struct AttentionState<B: Backend> {
    q: FloatTensor<B>,
    k: FloatTensor<B>,
    v: FloatTensor<B>,
    weights: FloatTensor<B>,
    scale: f32,
}

impl<B: BackwardKernels> Backward<B, 3> for FusedAttention {
    type State = AttentionState<B>;

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let AttentionState { q, k, v, weights, scale } = ops.state;
        let [node_q, node_k, node_v] = ops.parents;
        let grad_out = grads.consume::<B>(&ops.node);
        if let Some(node) = node_v {
            grads.register::<B>(
                node.id,
                B::float_matmul(B::float_transpose(weights.clone()), grad_out.clone()),
            );
        }
        if node_q.is_none() && node_k.is_none() {
            return;
        }
        let grad_weights = B::float_matmul(grad_out, B::float_transpose(v));
        let grad_scores = B::softmax_backward(weights, grad_weights, scale);
        if let Some(node) = node_q {
            grads.register::<B>(node.id, B::float_matmul(grad_scores.clone(), k));
        }
        if let Some(node) = node_k {
            grads.register::<B>(node.id, B::float_matmul(B::float_transpose(grad_scores), q));
        }
    }
}

impl<B: FusedOps + BackwardKernels, C: CheckpointStrategy> FusedOps for Autodiff<B, C> {
    fn fused_gelu(x: FloatTensor<Self>) -> FloatTensor<Self> {
        // Compute-bound: the input is kept for the backward pass rather than recomputed.
        match FusedGelu.prepare::<C>([x.node()]).compute_bound().stateful() {
            OpsKind::Tracked(prep) => {
                let input = x.into_primitive();
                prep.finish(input.clone(), B::fused_gelu(input))
            }
            OpsKind::UnTracked(prep) => prep.finish(B::fused_gelu(x.into_primitive())),
        }
    }

    fn fused_attention(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        causal: bool,
    ) -> FloatTensor<Self> {
        tracked_attention::<B, C>(q, k, v, None, causal)
    }

    fn fused_masked_attention(
        q: FloatTensor<Self>,
        k: FloatTensor<Self>,
        v: FloatTensor<Self>,
        mask: BoolTensor<Self>,
    ) -> FloatTensor<Self> {
        tracked_attention::<B, C>(q, k, v, Some(mask), false)
    }
}

/// Either attention under autodiff: forward on the inner backend, [`FusedAttention`] backward.
fn tracked_attention<B: FusedOps + BackwardKernels, C: CheckpointStrategy>(
    q: FloatTensor<Autodiff<B, C>>,
    k: FloatTensor<Autodiff<B, C>>,
    v: FloatTensor<Autodiff<B, C>>,
    mask: Option<BoolTensor<B>>,
    causal: bool,
) -> FloatTensor<Autodiff<B, C>> {
    let forward = |q, k, v, mask: Option<BoolTensor<B>>| match mask {
        Some(mask) => B::fused_masked_attention(q, k, v, mask),
        None => B::fused_attention(q, k, v, causal),
    };
    match FusedAttention.prepare::<C>([q.node(), k.node(), v.node()]).compute_bound().stateful() {
        OpsKind::Tracked(prep) => {
            // Two GEMMs around the vectorised softmax, keeping the weights for the backward
            // pass (Flex's kernels would compute them with a scalar softmax and drop them).
            let (q, k, v) = (q.into_primitive(), k.into_primitive(), v.into_primitive());
            let [.., head_dim] = q.shape().dims::<4>();
            let scale = 1.0 / (head_dim as f32).sqrt();
            let scores = B::float_matmul(q.clone(), B::float_transpose(k.clone()));
            let weights = B::attention_weights(scores, mask, causal, scale);
            let out = B::float_matmul(weights.clone(), v.clone());
            prep.finish(AttentionState { q, k, v, weights, scale }, out)
        }
        OpsKind::UnTracked(prep) => {
            prep.finish(forward(q.into_primitive(), k.into_primitive(), v.into_primitive(), mask))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, Distribution};

    type Reference = fn(Tensor<2>) -> Tensor<2>;

    fn max_difference<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
        (a - b).abs().max().into_scalar()
    }

    #[test]
    fn matches_burns_gelu_on_plain_and_strided_tensors() {
        let device = Device::flex();
        let x = Tensor::<2>::random([64, 96], Distribution::Normal(0.0, 3.0), &device);
        let reference: Reference = burn::tensor::activation::gelu;
        assert!(max_difference(gelu(x.clone()), reference(x.clone())) < 2e-6);
        // A transposed view is read in its own order.
        let t = x.clone().transpose();
        assert!(max_difference(gelu(t.clone()), reference(t)) < 2e-6);
        // The input is not changed, even when the kernel could work in place.
        let before = x.clone().into_data();
        let _ = gelu(x.clone());
        x.into_data().assert_eq(&before, true);
    }

    /// Burn's own attention (the composed, differentiable fallback under autodiff).
    fn burns_attention(
        q: Tensor<4>,
        k: Tensor<4>,
        v: Tensor<4>,
        mask: Option<Tensor<4, Bool>>,
        causal: bool,
    ) -> Tensor<4> {
        let options = AttentionModuleOptions { scale: None, softcap: None, is_causal: causal };
        burn::tensor::module::attention(q, k, v, mask, None, options)
    }

    #[test]
    fn attention_and_its_gradients_match_burns() {
        let device = Device::flex().autodiff();
        let normal = Distribution::Normal(0.0, 1.0);
        for (tq, tk, masked, causal) in
            [(7, 7, false, true), (5, 9, true, false), (3, 8, false, true), (4, 4, false, false)]
        {
            let q = Tensor::<4>::random([2, 3, tq, 8], normal, &device).require_grad();
            let k = Tensor::<4>::random([2, 3, tk, 8], normal, &device).require_grad();
            let v = Tensor::<4>::random([2, 3, tk, 8], normal, &device).require_grad();
            let w = Tensor::<4>::random([2, 3, tq, 8], normal, &device);
            // Hide the last two keys of the second batch item (a broadcast view, as armo's encoder passes).
            let mask = masked.then(|| {
                let hidden = Tensor::<1, burn::tensor::Int>::arange(0..tk as i64, &device)
                    .greater_equal_elem(tk as i64 - 2)
                    .reshape([1, 1, 1, tk])
                    .repeat_dim(0, 2);
                let item =
                    Tensor::<1, burn::tensor::Int>::arange(0..2, &device).equal_elem(1).reshape([2, 1, 1, 1]);
                hidden.bool_and(item.expand([2, 1, 1, tk])).expand([2, 3, tq, tk])
            });
            let fused = attention(q.clone(), k.clone(), v.clone(), mask.clone(), causal);
            let burns = burns_attention(q.clone(), k.clone(), v.clone(), mask, causal);
            assert!(max_difference(fused.clone(), burns.clone()) < 1e-5, "{tq}×{tk} forward");
            let g_fused = (fused * w.clone()).sum().backward();
            let g_burns = (burns * w).sum().backward();
            for (name, t) in [("q", &q), ("k", &k), ("v", &v)] {
                let (a, b) = (t.grad(&g_fused).unwrap(), t.grad(&g_burns).unwrap());
                assert!(max_difference(a, b) < 1e-5, "{tq}×{tk} causal {causal} mask {masked}: d{name}");
            }
        }
    }

    #[test]
    fn gradients_match_burns_gelu() {
        let device = Device::flex().autodiff();
        let x = Tensor::<2>::random([32, 48], Distribution::Normal(0.0, 2.0), &device).require_grad();
        let w = Tensor::<2>::random([32, 48], Distribution::Uniform(-1.0, 1.0), &device);
        let fused = (gelu(x.clone()) * w.clone()).sum().backward();
        let burns = (burn::tensor::activation::gelu(x.clone()) * w).sum().backward();
        let (a, b) = (x.grad(&fused).unwrap(), x.grad(&burns).unwrap());
        assert!(max_difference(a, b) < 2e-6);
    }
}
