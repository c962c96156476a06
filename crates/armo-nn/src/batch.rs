//! Skeletons as training examples, and examples as padded tensors.

use armo_core::Skeleton;
use armo_tokens::{Ordering, Quantizer, TOKENS_PER_JOINT, Vocab, tokenize};
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};

use crate::features::{feature_width, pair_features};

/// One skeleton as the ArAE sees it: its tokens, and the (parent, joint) pairs the encoder reads,
/// taken from the tokens' bin centres, so the encoder input is exactly what must be decoded.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    pub tokens: Vec<u32>,
    pub pairs: Vec<[f32; 6]>,
}

impl Example {
    /// From a skeleton in model space (a forest is joined into one tree first).
    pub fn new(skeleton: &Skeleton, ordering: Ordering, q: Quantizer) -> Self {
        let single = if skeleton.roots().len() > 1 { skeleton.with_single_root() } else { skeleton.clone() };
        Self::from_tokens(tokenize(&single, ordering, q), q)
    }

    /// From a token sequence (whole pairs; a decoded one, to be encoded again).
    pub fn from_tokens(tokens: Vec<u32>, q: Quantizer) -> Self {
        let pairs =
            tokens.chunks_exact(TOKENS_PER_JOINT).map(|c| std::array::from_fn(|i| q.decode(c[i]))).collect();
        Self { tokens, pairs }
    }

    pub fn joints(&self) -> usize {
        self.pairs.len()
    }
}

/// Padded tensors of a batch of examples.
#[derive(Clone, Debug)]
pub struct Batch {
    /// `[B, J, F]` joint features (zeros where padded).
    pub features: Tensor<3>,
    /// `[B, J]` true where a joint is padding.
    pub padding: Tensor<2, Bool>,
    /// `[B, T]` decoder inputs: BOS, tokens, PAD….
    pub inputs: Tensor<2, Int>,
    /// `[B, T]` targets: tokens, EOS, PAD….
    pub targets: Tensor<2, Int>,
    /// `[B, T]` 1 for a real target, 0 for padding.
    pub target_weights: Tensor<2>,
    /// Number of real targets (tokens the batch trains on).
    pub target_count: usize,
}

impl Batch {
    /// `examples` split into `parts` batches of (nearly) equal size, in order, for a step whose
    /// forward and backward passes run on several threads at once.
    pub fn shards(
        examples: &[Example],
        parts: usize,
        vocab: Vocab,
        bands: usize,
        device: &Device,
    ) -> Vec<Self> {
        let size = examples.len().div_ceil(parts.max(1)).max(1);
        examples.chunks(size).map(|chunk| Self::new(chunk, vocab, bands, device)).collect()
    }

    pub fn new(examples: &[Example], vocab: Vocab, bands: usize, device: &Device) -> Self {
        assert!(!examples.is_empty(), "a batch needs an example");
        let b = examples.len();
        let joints = examples.iter().map(Example::joints).max().unwrap_or(0).max(1);
        let steps = examples.iter().map(|e| e.tokens.len()).max().unwrap_or(0) + 1;
        let width = feature_width(bands);
        let mut features = Vec::with_capacity(b * joints * width);
        let mut padding = Vec::with_capacity(b * joints);
        let (mut inputs, mut targets, mut weights) = (Vec::new(), Vec::new(), Vec::new());
        let mut target_count = 0;
        for example in examples {
            for pair in &example.pairs {
                pair_features(*pair, bands, &mut features);
            }
            features.resize(features.len() + (joints - example.joints()) * width, 0.0);
            padding.extend((0..joints).map(|j| j >= example.joints()));
            let n = example.tokens.len();
            inputs.push(vocab.bos() as i64);
            inputs.extend(example.tokens.iter().map(|&t| t as i64));
            targets.extend(example.tokens.iter().map(|&t| t as i64));
            targets.push(vocab.eos() as i64);
            for _ in n + 1..steps {
                inputs.push(vocab.pad() as i64);
                targets.push(vocab.pad() as i64);
            }
            weights.extend((0..steps).map(|i| if i <= n { 1.0f32 } else { 0.0 }));
            target_count += n + 1;
        }
        Self {
            features: Tensor::from_data(TensorData::new(features, [b, joints, width]), device),
            padding: Tensor::from_data(TensorData::new(padding, [b, joints]), device),
            inputs: Tensor::from_data(TensorData::new(inputs, [b, steps]), device),
            targets: Tensor::from_data(TensorData::new(targets, [b, steps]), device),
            target_weights: Tensor::from_data(TensorData::new(weights, [b, steps]), device),
            target_count,
        }
    }
}
