//! Model and training settings, read from JSON config files (`configs/*.json`), never consts.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::ModelError;

/// The ArAE's sizes (paper §4.2, Fig. 3a).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArAeConfig {
    /// Coordinate bins per axis (SPEC §4: 256).
    pub bins: u32,
    /// Joints per skeleton at most (SPEC §4: 100); sets the longest token sequence.
    pub max_joints: usize,
    /// Width of every transformer layer.
    pub d_model: usize,
    pub heads: usize,
    /// Self-attention layers over the latent queries after their cross-attention to the joints.
    pub encoder_layers: usize,
    pub decoder_layers: usize,
    /// M: learnable queries, and so latent tokens.
    pub latent_tokens: usize,
    /// D: channels of each latent token (the bottleneck the diffusion model will learn).
    pub latent_channels: usize,
    /// Sin/cos frequency bands per coordinate of the joint embedding.
    pub frequency_bands: usize,
    /// MLP hidden width = `mlp_ratio · d_model`.
    pub mlp_ratio: usize,
}

impl ArAeConfig {
    /// Decoder input positions: BOS and 6 tokens per joint (EOS is only ever a target).
    pub fn max_tokens(&self) -> usize {
        1 + armo_tokens::TOKENS_PER_JOINT * self.max_joints
    }

    pub fn vocab(&self) -> armo_tokens::Vocab {
        armo_tokens::Vocab { bins: self.bins, control_tokens: 0 }
    }

    pub fn quantizer(&self) -> armo_tokens::Quantizer {
        armo_tokens::Quantizer { bins: self.bins }
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.d_model == 0 || self.heads == 0 || !self.d_model.is_multiple_of(self.heads) {
            return Err(format!(
                "d_model {} must be a positive multiple of heads {}",
                self.d_model, self.heads
            ));
        }
        if self.latent_tokens == 0 || self.latent_channels == 0 {
            return Err("latent_tokens and latent_channels must be positive".into());
        }
        if !(1..=100).contains(&self.max_joints) {
            return Err(format!("max_joints {} must be in 1..=100 (SPEC §4)", self.max_joints));
        }
        if self.bins < 2 || self.mlp_ratio == 0 || self.decoder_layers == 0 {
            return Err("bins ≥ 2, mlp_ratio ≥ 1 and decoder_layers ≥ 1 are required".into());
        }
        Ok(())
    }
}

/// Where training examples come from and how they are augmented.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// Share of each batch drawn from the real models (the rest from the generator).
    pub real_fraction: f64,
    /// Probability that an example is posed by the online pose augmentation.
    pub pose_probability: f64,
    /// Largest rotation per joint of a pose, degrees (axis-angle components uniform in ±this).
    pub pose_max_degrees: f32,
    /// Training skeletons with more joints are skipped (≤ the model's `max_joints`).
    pub max_joints: usize,
    /// Steps whose examples are drawn together and sorted by length before being split into
    /// batches, so a batch pads less (1 = off; measured: 49% of a padded batch is real at 1).
    #[serde(default = "one")]
    pub length_grouping: u64,
    /// Shape augmentation, after posing: each axis is shrunk by a random factor in
    /// [1 − this, 1], then all by the same factor so the largest is 1 again (proportions change,
    /// the skeleton stays inside model space). 0 = off.
    #[serde(default)]
    pub axis_shrink: f32,
    /// Probability that an example is mirrored left–right (x → −x).
    #[serde(default)]
    pub mirror_probability: f64,
    /// Standard deviation of Gaussian noise added to each joint, model-space units (a bin is
    /// 2/256 ≈ 0.0078). 0 = off.
    #[serde(default)]
    pub joint_jitter: f32,
}

fn one() -> u64 {
    1
}

/// Optimiser, schedule and bookkeeping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub seed: u64,
    pub steps: u64,
    pub batch_size: usize,
    pub learning_rate: f64,
    /// Linear warm-up steps, then cosine decay to `min_learning_rate` at `steps`.
    pub warmup_steps: u64,
    pub min_learning_rate: f64,
    pub weight_decay: f64,
    pub beta1: f64,
    pub beta2: f64,
    /// Gradients are scaled so their global L2 norm is at most this.
    pub clip_norm: f64,
    pub log_every: u64,
    pub validate_every: u64,
    pub checkpoint_every: u64,
    /// Validation skeletons per source (generated and real held-out) decoded greedily.
    pub validation_skeletons: usize,
    /// Each batch is split into this many shards whose forward and backward passes run on
    /// separate threads (1 = one pass over the whole batch; measured: 2 shards train 1.8×
    /// faster on 2 cores). Part of the run: the sums' rounding depends on it.
    #[serde(default = "one_shard")]
    pub parallel_shards: usize,
    /// Start from the weights of this run folder (its final weights, else its checkpoint's;
    /// the model configs must match) with a fresh optimizer: fine-tuning. Relative to the
    /// working directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_from: Option<String>,
}

fn one_shard() -> usize {
    1
}

/// One file holds everything a run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub model: ArAeConfig,
    pub data: DataConfig,
    pub train: TrainConfig,
}

impl RunConfig {
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::io(path, e))?;
        let config: RunConfig = serde_json::from_str(&text)
            .map_err(|e| ModelError::Config(format!("{}: {e}", path.display())))?;
        config.model.validate().map_err(|e| ModelError::Config(format!("{}: {e}", path.display())))?;
        Ok(config)
    }
}
