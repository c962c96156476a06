//! Transformer pieces shared by armo's networks: pre-LayerNorm blocks whose attention is fused
//! ([`armo_kernels::attention`]: Flex's own kernel at inference, one forward and one backward
//! step under autodiff), and a key/value cache for incremental decoding.

use burn::module::{Module, ModuleVisitor, Param};
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::module::attention;
use burn::tensor::ops::AttentionModuleOptions;
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};

/// Keys and values of one attention, split into heads: `[B, H, T, D/H]` each.
pub type KeysValues = (Tensor<4>, Tensor<4>);

/// Multi-head attention: queries from `x`, keys and values from `context` (itself for
/// self-attention).
#[derive(Module, Debug)]
pub struct Attention {
    query: Linear,
    key: Linear,
    value: Linear,
    output: Linear,
    heads: usize,
}

impl Attention {
    pub fn new(d_model: usize, heads: usize, device: &Device) -> Self {
        let linear = || LinearConfig::new(d_model, d_model).init(device);
        Self { query: linear(), key: linear(), value: linear(), output: linear(), heads }
    }

    /// `[B, T, D]` → `[B, H, T, D/H]`.
    fn split_heads(&self, x: Tensor<3>) -> Tensor<4> {
        let [b, t, d] = x.dims();
        x.reshape([b, t, self.heads, d / self.heads]).swap_dims(1, 2)
    }

    fn merge_heads(&self, x: Tensor<4>) -> Tensor<3> {
        let [b, h, t, dh] = x.dims();
        x.swap_dims(1, 2).reshape([b, t, h * dh])
    }

    /// `mask`: `[B, H, Tq, Tk]`, true where a key must be ignored.
    pub fn forward(
        &self,
        x: Tensor<3>,
        context: Tensor<3>,
        mask: Option<Tensor<4, Bool>>,
        causal: bool,
    ) -> Tensor<3> {
        self.forward_to(x, self.keys_values(context), mask, causal)
    }

    /// The keys and values `[B, H, Tk, D/H]` of `context`: computed once, they serve every
    /// later attention to a context that does not change.
    pub fn keys_values(&self, context: Tensor<3>) -> KeysValues {
        let k = self.split_heads(self.key.forward(context.clone()));
        (k, self.split_heads(self.value.forward(context)))
    }

    /// As [`forward`](Self::forward), to a context's [`keys_values`](Self::keys_values).
    pub fn forward_to(
        &self,
        x: Tensor<3>,
        (k, v): KeysValues,
        mask: Option<Tensor<4, Bool>>,
        causal: bool,
    ) -> Tensor<3> {
        let q = self.split_heads(self.query.forward(x));
        self.output.forward(self.merge_heads(armo_kernels::attention(q, k, v, mask, causal)))
    }

    /// Self-attention of new positions `x` `[B, T, D]` to everything cached so far plus
    /// themselves; appends their keys and values to `cache`. The first call (the prefix) may
    /// bring several positions, which attend causally among themselves; each later call brings
    /// one, which sees the filled part of the cache ([`LayerCache`]).
    pub fn forward_cached(&self, x: Tensor<3>, cache: &mut Option<LayerCache>) -> Tensor<3> {
        let q = self.split_heads(self.query.forward(x.clone()));
        let k_new = self.split_heads(self.key.forward(x.clone()));
        let v_new = self.split_heads(self.value.forward(x));
        let [_, _, new, _] = q.dims();
        // Only the first call (the prefix) brings several positions, which attend causally
        // among themselves.
        let options = AttentionModuleOptions { scale: None, softcap: None, is_causal: new > 1 };
        let out = match cache.take() {
            None => {
                let out = attention(q, k_new.clone(), v_new.clone(), None, None, options);
                *cache = Some(LayerCache::new(k_new, v_new));
                out
            }
            Some(layer) => {
                assert!(new == 1, "a cached call adds one position or starts the cache");
                let layer = layer.push(k_new, v_new);
                let (k, v) = (layer.keys.clone(), layer.values.clone());
                let out = attention(q, k, v, Some(layer.unfilled()), None, options);
                *cache = Some(layer);
                out
            }
        };
        self.output.forward(self.merge_heads(out))
    }
}

/// Positions a [`LayerCache`] holds room for beyond the prefix at first; it doubles when full.
const CACHE_ROOM: usize = 128;

/// One self-attention's keys and values `[B, H, capacity, D/H]` for the positions decoded so
/// far, the first `len` positions filled. A new position is written in place (the buffers are
/// not shared) and attention reads the whole buffer with the rest masked: appending by
/// concatenation copied the whole cache at every step, a sixth of `armo rig`'s time.
#[derive(Clone, Debug)]
pub struct LayerCache {
    keys: Tensor<4>,
    values: Tensor<4>,
    len: usize,
}

impl LayerCache {
    fn new(keys: Tensor<4>, values: Tensor<4>) -> Self {
        let [b, h, len, dh] = keys.dims();
        let device = keys.device();
        let room = |t: Tensor<4>| {
            Tensor::zeros([b, h, len + CACHE_ROOM, dh], &device).slice_assign([0..b, 0..h, 0..len, 0..dh], t)
        };
        Self { keys: room(keys), values: room(values), len }
    }

    fn capacity(&self) -> usize {
        self.keys.dims()[2]
    }

    /// The cache with one more position. It is taken by value: a buffer written while another
    /// handle to it lives would be copied first.
    fn push(self, key: Tensor<4>, value: Tensor<4>) -> Self {
        let Self { mut keys, mut values, len } = self;
        let [b, h, capacity, dh] = keys.dims();
        if len == capacity {
            let device = keys.device();
            let grow = |t: Tensor<4>| Tensor::cat(vec![t, Tensor::zeros([b, h, capacity, dh], &device)], 2);
            keys = grow(keys);
            values = grow(values);
        }
        let at = [0..b, 0..h, len..len + 1, 0..dh];
        Self {
            keys: keys.slice_assign(at.clone(), key),
            values: values.slice_assign(at, value),
            len: len + 1,
        }
    }

    /// `[1, 1, 1, capacity]`, true for the positions not filled yet.
    fn unfilled(&self) -> Tensor<4, Bool> {
        let capacity = self.capacity();
        let hidden: Vec<bool> = (0..capacity).map(|i| i >= self.len).collect();
        Tensor::from_data(TensorData::new(hidden, [1, 1, 1, capacity]), &self.keys.device())
    }

    /// Row r becomes old row `rows[r]`.
    pub fn select(self, rows: Tensor<1, Int>) -> Self {
        Self { keys: self.keys.select(0, rows.clone()), values: self.values.select(0, rows), len: self.len }
    }
}

#[derive(Module, Debug)]
pub struct Mlp {
    up: Linear,
    down: Linear,
}

impl Mlp {
    pub fn new(d_model: usize, hidden: usize, device: &Device) -> Self {
        Self {
            up: LinearConfig::new(d_model, hidden).init(device),
            down: LinearConfig::new(hidden, d_model).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.down.forward(armo_kernels::gelu(self.up.forward(x)))
    }
}

/// `linear` with every weight and bias zero: a residual branch that ends in it adds nothing.
pub(crate) fn zeroed(linear: Linear) -> Linear {
    Linear {
        weight: linear.weight.map(|w| w.zeros_like()),
        bias: linear.bias.map(|b| b.map(|b| b.zeros_like())),
    }
}

/// Pre-LayerNorm transformer block: `x + attn(ln(x))`, then `x + mlp(ln(x))`.
#[derive(Module, Debug)]
pub struct Block {
    norm_attention: LayerNorm,
    attention: Attention,
    norm_mlp: LayerNorm,
    mlp: Mlp,
}

impl Block {
    pub fn new(d_model: usize, heads: usize, mlp_ratio: usize, device: &Device) -> Self {
        Self {
            norm_attention: LayerNormConfig::new(d_model).init(device),
            attention: Attention::new(d_model, heads, device),
            norm_mlp: LayerNormConfig::new(d_model).init(device),
            mlp: Mlp::new(d_model, mlp_ratio * d_model, device),
        }
    }

    pub fn forward(&self, x: Tensor<3>, causal: bool) -> Tensor<3> {
        let h = self.norm_attention.forward(x.clone());
        let x = x + self.attention.forward(h.clone(), h, None, causal);
        x.clone() + self.mlp.forward(self.norm_mlp.forward(x))
    }

    /// The block with its residual branches ending in zeros: it passes its input through
    /// unchanged until training moves those weights, so it can be added to a trained network
    /// without changing what the network computes.
    pub fn silenced(mut self) -> Self {
        self.attention.output = zeroed(self.attention.output);
        self.mlp.down = zeroed(self.mlp.down);
        self
    }

    pub fn forward_cached(&self, x: Tensor<3>, cache: &mut Option<LayerCache>) -> Tensor<3> {
        let h = self.norm_attention.forward(x.clone());
        let x = x + self.attention.forward_cached(h, cache);
        x.clone() + self.mlp.forward(self.norm_mlp.forward(x))
    }
}

/// Cross-attention block: `x + attn(ln(x), ln(context))`, then the MLP.
#[derive(Module, Debug)]
pub struct CrossBlock {
    norm_query: LayerNorm,
    norm_context: LayerNorm,
    attention: Attention,
    norm_mlp: LayerNorm,
    mlp: Mlp,
}

impl CrossBlock {
    pub fn new(d_model: usize, heads: usize, mlp_ratio: usize, device: &Device) -> Self {
        Self {
            norm_query: LayerNormConfig::new(d_model).init(device),
            norm_context: LayerNormConfig::new(d_model).init(device),
            attention: Attention::new(d_model, heads, device),
            norm_mlp: LayerNormConfig::new(d_model).init(device),
            mlp: Mlp::new(d_model, mlp_ratio * d_model, device),
        }
    }

    /// As [`Block::silenced`]: the identity until trained.
    pub fn silenced(mut self) -> Self {
        self.attention.output = zeroed(self.attention.output);
        self.mlp.down = zeroed(self.mlp.down);
        self
    }

    pub fn forward(&self, x: Tensor<3>, context: Tensor<3>, mask: Option<Tensor<4, Bool>>) -> Tensor<3> {
        self.forward_to(x, self.keys_values(context), mask)
    }

    /// The keys and values this block's attention draws from `context`: computed once, they
    /// serve every later call of [`forward_to`](Self::forward_to) for that context.
    pub fn keys_values(&self, context: Tensor<3>) -> KeysValues {
        self.attention.keys_values(self.norm_context.forward(context))
    }

    /// As [`forward`](Self::forward), to a context's [`keys_values`](Self::keys_values).
    pub fn forward_to(&self, x: Tensor<3>, context: KeysValues, mask: Option<Tensor<4, Bool>>) -> Tensor<3> {
        let q = self.norm_query.forward(x.clone());
        let x = x + self.attention.forward_to(q, context, mask, false);
        x.clone() + self.mlp.forward(self.norm_mlp.forward(x))
    }
}

/// Draws every parameter of `module` now, in field order, so that its initial weights depend on
/// the device seed alone (burn draws a parameter lazily, when it is first used).
pub fn draw_parameters<M: Module>(module: &M) {
    struct Draw;
    impl ModuleVisitor for Draw {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            param.val();
        }
    }
    module.visit(&mut Draw);
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    /// Past the cache's first room (so it grows), each cached step's output is the full causal
    /// pass's at that position.
    #[test]
    fn cached_attention_matches_the_causal_pass_as_the_cache_grows() {
        let device = Device::flex();
        device.seed(5);
        let attention = Attention::new(16, 2, &device);
        let steps = CACHE_ROOM + 20;
        let x = Tensor::<3>::random([2, 3 + steps, 16], Distribution::Normal(0.0, 1.0), &device);
        let full: Vec<f32> =
            attention.forward(x.clone(), x.clone(), None, true).into_data().try_to_vec().unwrap();
        let mut cache = None;
        let mut cached = vec![attention.forward_cached(x.clone().slice([0..2, 0..3, 0..16]), &mut cache)];
        for t in 3..3 + steps {
            cached.push(attention.forward_cached(x.clone().slice([0..2, t..t + 1, 0..16]), &mut cache));
        }
        assert!(cache.as_ref().is_some_and(|c| c.capacity() > 3 + CACHE_ROOM), "the cache grew");
        let got: Vec<f32> = Tensor::cat(cached, 1).into_data().try_to_vec().unwrap();
        let worst = full.iter().zip(&got).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        assert_eq!(full.len(), got.len());
        assert!(worst < 1e-5, "cached attention differs by {worst}");
    }
}
