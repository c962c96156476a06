//! The autoregressive auto-encoder (paper §4.2, Fig. 3a).
//!
//! Encoder F_j: each joint's (parent xyz, joint xyz) pair gets a sin/cos frequency embedding
//! plus an embedding of its index in the token order (the paper's padded joint sequence); M
//! learnable queries cross-attend to the (padded, masked) joints, then self-attend; a linear
//! map gives the latent L (M × C). Decoder F_a: a causal GPT whose sequence is the latent (mapped
//! back to the model width), then BOS, then the skeleton tokens; it is trained by next-token
//! cross-entropy with EOS as the last target.
//!
//! The decoder may also read a shape ([`ArAe::with_shape_reads`], the direct rigger's option):
//! after each layer, a cross-attention to the shape's tokens. Its condition is then the latent
//! with the shape tokens beside it on the channel axis, `[B, M, C + D]`, so that every decoding
//! routine, which only selects and repeats a condition's rows, serves both kinds.

use burn::module::{Module, Param};
use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Bool, Device, Int, Tensor};

use crate::batch::Batch;
use crate::config::ArAeConfig;
use crate::features::feature_width;
use crate::nn::{Block, CrossBlock, KeysValues, LayerCache, draw_parameters};

#[derive(Module, Debug)]
pub struct ArAe {
    joint_embedding: Linear,
    /// Each joint's place in the token order: the encoder knows which joint is written k-th,
    /// so decoding pair k is a lookup rather than a sort of the joint set.
    joint_order: Embedding,
    queries: Param<Tensor<2>>,
    cross: CrossBlock,
    encoder: Vec<Block>,
    norm_latent: LayerNorm,
    to_latent: Linear,
    from_latent: Linear,
    latent_position: Param<Tensor<2>>,
    token_embedding: Embedding,
    position_embedding: Embedding,
    decoder: Vec<Block>,
    /// One cross-attention to the shape tokens after each decoder layer; empty when the decoder
    /// reads the latent alone (the auto-encoder).
    shape_reads: Vec<CrossBlock>,
    norm_out: LayerNorm,
    head: Linear,
    heads: usize,
    frequency_bands: usize,
}

impl ArAe {
    pub fn new(config: &ArAeConfig, device: &Device) -> Self {
        let d = config.d_model;
        let small = burn::module::Initializer::Normal { mean: 0.0, std: 0.02 };
        let vocab = config.vocab().size() as usize;
        let model = Self {
            joint_embedding: LinearConfig::new(feature_width(config.frequency_bands), d).init(device),
            joint_order: EmbeddingConfig::new(config.max_joints, d)
                .with_initializer(small.clone())
                .init(device),
            queries: small.init([config.latent_tokens, d], device),
            cross: CrossBlock::new(d, config.heads, config.mlp_ratio, device),
            encoder: (0..config.encoder_layers)
                .map(|_| Block::new(d, config.heads, config.mlp_ratio, device))
                .collect(),
            norm_latent: LayerNormConfig::new(d).init(device),
            to_latent: LinearConfig::new(d, config.latent_channels).init(device),
            from_latent: LinearConfig::new(config.latent_channels, d).init(device),
            latent_position: small.init([config.latent_tokens, d], device),
            token_embedding: EmbeddingConfig::new(vocab, d).with_initializer(small.clone()).init(device),
            position_embedding: EmbeddingConfig::new(config.max_tokens(), d)
                .with_initializer(small)
                .init(device),
            decoder: (0..config.decoder_layers)
                .map(|_| Block::new(d, config.heads, config.mlp_ratio, device))
                .collect(),
            shape_reads: Vec::new(),
            norm_out: LayerNormConfig::new(d).init(device),
            head: LinearConfig::new(d, vocab).init(device),
            heads: config.heads,
            frequency_bands: config.frequency_bands,
        };
        draw_parameters(&model);
        model
    }

    /// The model whose decoder also reads a shape: one cross-attention to the shape tokens
    /// (`[B, M, D]`, at the model's width D) after each layer, drawn now.
    pub fn with_shape_reads(mut self, mlp_ratio: usize, device: &Device) -> Self {
        let [_, d] = self.latent_position.dims();
        self.shape_reads =
            self.decoder.iter().map(|_| CrossBlock::new(d, self.heads, mlp_ratio, device)).collect();
        draw_parameters(&self.shape_reads);
        self
    }

    /// The model with its shape reads [silenced](CrossBlock::silenced): its decoder computes
    /// what it did without them, so they can be grown onto a trained decoder.
    pub fn with_silent_shape_reads(mut self) -> Self {
        self.shape_reads =
            std::mem::take(&mut self.shape_reads).into_iter().map(CrossBlock::silenced).collect();
        self
    }

    /// Whether the decoder reads a shape beside its latent.
    pub fn reads_shape(&self) -> bool {
        !self.shape_reads.is_empty()
    }

    /// A condition's latent `[B, M, C]` and, when the decoder reads a shape, the shape tokens
    /// beside it.
    fn split_condition(&self, condition: Tensor<3>) -> (Tensor<3>, Option<Tensor<3>>) {
        if !self.reads_shape() {
            return (condition, None);
        }
        let [b, m, width] = condition.dims();
        let c = self.from_latent.weight.dims()[0];
        let shape = condition.clone().slice([0..b, 0..m, c..width]);
        (condition.slice([0..b, 0..m, 0..c]), Some(shape))
    }

    /// The latent `[B, M, C]` of a condition (see [`logits`](Self::logits)).
    pub fn latent_of(&self, condition: Tensor<3>) -> Tensor<3> {
        self.split_condition(condition).0
    }

    /// Each shape read's keys and values of `shape` (none without a shape): the shape does not
    /// change while a sequence is decoded, so they are computed once.
    fn shape_contexts(&self, shape: Option<Tensor<3>>) -> Vec<KeysValues> {
        let Some(shape) = shape else { return Vec::new() };
        self.shape_reads.iter().map(|read| read.keys_values(shape.clone())).collect()
    }

    /// Decoder layer `layer`'s read of the shape whose `contexts` it has, if it reads one.
    fn read_shape(&self, layer: usize, h: Tensor<3>, contexts: &[KeysValues]) -> Tensor<3> {
        match (self.shape_reads.get(layer), contexts.get(layer)) {
            (Some(read), Some(context)) => read.forward_to(h, context.clone(), None),
            _ => h,
        }
    }

    /// Latents `[B, M, C]` of joint features `[B, J, F]`; `padding` `[B, J]` is true for the
    /// padded joints, which no query may see.
    pub fn encode(&self, features: Tensor<3>, padding: Tensor<2, Bool>) -> Tensor<3> {
        let [b, j, _] = features.dims();
        let [m, d] = self.queries.dims();
        let order =
            Tensor::<1, Int>::arange(0..j as i64, &features.device()).reshape([1, j]).repeat_dim(0, b);
        let joints = self.joint_embedding.forward(features) + self.joint_order.forward(order);
        let queries = self.queries.val().reshape([1, m, d]).repeat_dim(0, b);
        let mask = padding.reshape([b, 1, 1, j]).expand([b, self.heads, m, j]);
        let mut h = self.cross.forward(queries, joints, Some(mask));
        for block in &self.encoder {
            h = block.forward(h, false);
        }
        self.to_latent.forward(self.norm_latent.forward(h))
    }

    /// The decoder's prefix: latents mapped to the model width, plus their position embedding.
    fn prefix(&self, latent: Tensor<3>) -> Tensor<3> {
        let [m, d] = self.latent_position.dims();
        self.from_latent.forward(latent) + self.latent_position.val().reshape([1, m, d])
    }

    /// Embeddings of `tokens` `[B, T]` at positions `start..start+T`.
    fn embed(&self, tokens: Tensor<2, Int>, start: usize) -> Tensor<3> {
        let [b, t] = tokens.dims();
        let device = tokens.device();
        let positions = Tensor::<1, Int>::arange(start as i64..(start + t) as i64, &device)
            .reshape([1, t])
            .repeat_dim(0, b);
        self.token_embedding.forward(tokens) + self.position_embedding.forward(positions)
    }

    /// Next-token logits `[B, T, V]` for decoder inputs `[B, T]` (BOS, tokens…) after
    /// `condition` (the latent, and the shape tokens beside it when the decoder reads a shape).
    pub fn logits(&self, condition: Tensor<3>, inputs: Tensor<2, Int>) -> Tensor<3> {
        let [_, m, _] = condition.dims();
        let [b, t] = inputs.dims();
        let (latent, shape) = self.split_condition(condition);
        let contexts = self.shape_contexts(shape);
        let mut h = Tensor::cat(vec![self.prefix(latent), self.embed(inputs, 0)], 1);
        for (layer, block) in self.decoder.iter().enumerate() {
            h = self.read_shape(layer, block.forward(h, true), &contexts);
        }
        let [_, _, d] = h.dims();
        self.head.forward(self.norm_out.forward(h.slice([0..b, m..m + t, 0..d])))
    }

    /// Mean next-token cross-entropy over the non-padded targets of `batch`.
    pub fn loss(&self, batch: &Batch) -> Tensor<1> {
        self.loss_sum(batch) / batch.target_count as f64
    }

    /// The cross-entropy of [`loss`](Self::loss) summed over the targets, not averaged.
    pub fn loss_sum(&self, batch: &Batch) -> Tensor<1> {
        let latent = self.encode(batch.features.clone(), batch.padding.clone());
        self.decoding_loss_sum(latent, batch)
    }

    /// Next-token cross-entropy of `batch`'s tokens after `condition` (see
    /// [`logits`](Self::logits)), summed over the targets.
    pub fn decoding_loss_sum(&self, condition: Tensor<3>, batch: &Batch) -> Tensor<1> {
        let logits = self.logits(condition, batch.inputs.clone());
        let [b, t, v] = logits.dims();
        let log_p = log_softmax(logits.reshape([b * t, v]), 1);
        let picked = log_p.gather(1, batch.targets.clone().reshape([b * t, 1]));
        let weights = batch.target_weights.clone().reshape([b * t, 1]);
        (picked * weights).sum().neg()
    }

    /// Starts incremental decoding after `condition` (see [`logits`](Self::logits)): runs the
    /// prefix and BOS through the decoder, filling one key/value cache per layer, and returns the
    /// logits `[B, V]` of the first token.
    pub fn start_decoding(&self, condition: Tensor<3>, bos: u32, cache: &mut DecoderCache) -> Tensor<2> {
        let [b, _, _] = condition.dims();
        let device = condition.device();
        let (latent, shape) = self.split_condition(condition);
        let bos = Tensor::<2, Int>::full([b, 1], bos as i64, &device);
        let x = Tensor::cat(vec![self.prefix(latent), self.embed(bos, 0)], 1);
        cache.layers = (0..self.decoder.len()).map(|_| None).collect();
        // Split into heads, the shape's keys and values are strided views, which Flex's
        // attention copies to contiguous memory on every call: every layer at every step. They
        // are laid out contiguously once here instead (decoding has no gradient to keep).
        cache.shape =
            self.shape_contexts(shape).into_iter().map(|(k, v)| (contiguous(k), contiguous(v))).collect();
        cache.next_position = 1;
        self.step(x, cache)
    }

    /// Feeds one token per sequence `[B]` and returns the next logits `[B, V]`.
    pub fn decode_next(&self, tokens: Tensor<1, Int>, cache: &mut DecoderCache) -> Tensor<2> {
        let [b] = tokens.dims();
        let x = self.embed(tokens.reshape([b, 1]), cache.next_position);
        cache.next_position += 1;
        self.step(x, cache)
    }

    fn step(&self, mut h: Tensor<3>, cache: &mut DecoderCache) -> Tensor<2> {
        for (i, (block, layer)) in self.decoder.iter().zip(&mut cache.layers).enumerate() {
            h = self.read_shape(i, block.forward_cached(h, layer), &cache.shape);
        }
        let [b, t, d] = h.dims();
        let last = h.slice([0..b, t - 1..t, 0..d]);
        let logits = self.head.forward(self.norm_out.forward(last));
        let v = logits.dims()[2];
        logits.reshape([b, v])
    }

    /// Sin/cos bands of the joint features [`encode`](Self::encode) expects.
    pub fn frequency_bands(&self) -> usize {
        self.frequency_bands
    }

    /// Decoder positions available for tokens (BOS included).
    pub fn max_positions(&self) -> usize {
        self.position_embedding.weight.dims()[0]
    }
}

/// `t` with its elements in contiguous row-major memory (a copy, outside any autodiff graph).
fn contiguous(t: Tensor<4>) -> Tensor<4> {
    let device = t.device();
    Tensor::from_data(t.into_data(), &device)
}

/// Keys and values of every decoder layer for the positions decoded so far.
#[derive(Default)]
pub struct DecoderCache {
    layers: Vec<Option<LayerCache>>,
    /// Each shape read's keys and values of the shape the decoder reads; empty without one.
    shape: Vec<KeysValues>,
    /// The position index of the next token fed (BOS is 0).
    next_position: usize,
}

impl DecoderCache {
    pub fn positions_used(&self) -> usize {
        self.next_position
    }

    /// Row r of the cache becomes old row `rows[r]` (beam search keeps the best extensions).
    pub fn reorder(&mut self, rows: Tensor<1, Int>) {
        for layer in &mut self.layers {
            *layer = layer.take().map(|cache| cache.select(rows.clone()));
        }
        for (k, v) in &mut self.shape {
            *k = k.clone().select(0, rows.clone());
            *v = v.clone().select(0, rows.clone());
        }
    }
}
