//! A run config (`configs/*.json`): the network's sizes, where the data come from and how they
//! are augmented, the optimiser and schedule. Read from JSON, never consts, and checked whole.

use std::path::Path;

use armo_nn::ArAeConfig;
use armo_synth::RigDensity;
use serde::{Deserialize, Serialize};

use crate::TrainError;

/// Where training examples come from and how they are augmented.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// Share of each batch drawn from the real models (the rest from the generator).
    pub real_fraction: f64,
    /// How the real models' categories are weighted (absent: every category equally).
    #[serde(default)]
    pub balance: crate::sampler::Balance,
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
    /// Generated skeletons' density; configs written before sparse rigs existed trained on
    /// dense ones, so that is what an absent field means.
    #[serde(default = "dense_rigs")]
    pub rigs: RigDensity,
}

fn one() -> u64 {
    1
}

/// What a config that names no rig density trained on.
pub(crate) fn dense_rigs() -> RigDensity {
    RigDensity::Dense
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
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrainError::io(path, e))?;
        let config: RunConfig = serde_json::from_str(&text)
            .map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))?;
        config.validate().map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))?;
        Ok(config)
    }

    /// Every rule a run config must meet, checked in one place (when it is loaded).
    pub fn validate(&self) -> Result<(), String> {
        self.model.validate()?;
        if self.data.max_joints > self.model.max_joints {
            return Err(format!(
                "data.max_joints {} exceeds model.max_joints {}",
                self.data.max_joints, self.model.max_joints
            ));
        }
        let d = &self.data;
        if !(0.0..=1.0).contains(&d.real_fraction)
            || !(0.0..=1.0).contains(&d.pose_probability)
            || !(0.0..=1.0).contains(&d.mirror_probability)
        {
            return Err(
                "data: real_fraction, pose_probability and mirror_probability must be in [0, 1]".into()
            );
        }
        let t = &self.train;
        if t.steps == 0 || t.batch_size == 0 || t.parallel_shards == 0 {
            return Err("train: steps, batch_size and parallel_shards must be positive".into());
        }
        if t.log_every == 0 || t.validate_every == 0 || t.checkpoint_every == 0 {
            return Err("train: log_every, validate_every and checkpoint_every must be positive".into());
        }
        Ok(())
    }
}
