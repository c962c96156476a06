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
    /// faster on 2 cores). The rigger's shards are cut by length, so they may differ in size
    /// ([`crate::train::length_balanced_shards`]). Part of the run: the sums' rounding depends on it.
    #[serde(default = "one_shard")]
    pub parallel_shards: usize,
    /// Start from the weights of this run folder (its final weights, else its checkpoint's;
    /// the model configs must match) with a fresh optimizer: fine-tuning. Relative to the
    /// working directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init_from: Option<String>,
    /// With `init_from`: the parts this run grows (absent from that run's weights: new rereads,
    /// decoder shape reads, the point depth's embedding) learn at this multiple of the rate, so
    /// they can catch up with the trained ones while those are only fine-tuned.
    #[serde(default = "unit_scale", skip_serializing_if = "is_unit_scale")]
    pub grown_learning_rate_scale: f64,
}

impl TrainConfig {
    /// The rules every network's train section meets.
    pub fn validate(&self) -> Result<(), String> {
        if self.steps == 0 || self.batch_size == 0 || self.parallel_shards == 0 {
            return Err("train: steps, batch_size and parallel_shards must be positive".into());
        }
        if self.log_every == 0 || self.validate_every == 0 || self.checkpoint_every == 0 {
            return Err("train: log_every, validate_every and checkpoint_every must be positive".into());
        }
        let scale = self.grown_learning_rate_scale;
        if !(scale.is_finite() && scale >= 0.0) {
            return Err("train: grown_learning_rate_scale must be a finite number ≥ 0".into());
        }
        if scale != 1.0 && self.init_from.is_none() {
            return Err(
                "train: grown_learning_rate_scale needs init_from (what grows is what it lacks)".into()
            );
        }
        Ok(())
    }
}

fn one_shard() -> usize {
    1
}

fn unit_scale() -> f64 {
    1.0
}

fn is_unit_scale(scale: &f64) -> bool {
    *scale == 1.0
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
        self.train.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn train_section(extra: serde_json::Value) -> TrainConfig {
        let mut json = serde_json::json!({
            "seed": 0, "steps": 10, "batch_size": 1, "learning_rate": 1.0, "warmup_steps": 1,
            "min_learning_rate": 0.1, "weight_decay": 0.0, "beta1": 0.9, "beta2": 0.99, "clip_norm": 1.0,
            "log_every": 1, "validate_every": 1, "checkpoint_every": 1, "validation_skeletons": 0
        });
        json.as_object_mut().unwrap().extend(extra.as_object().unwrap().clone());
        serde_json::from_value(json).unwrap()
    }

    #[test]
    fn a_grown_rate_scale_needs_a_run_to_grow_from_and_a_sane_value() {
        let plain = train_section(serde_json::json!({}));
        assert_eq!(plain.grown_learning_rate_scale, 1.0, "absent: every part at the common rate");
        assert!(plain.validate().is_ok());
        let from = serde_json::json!({"init_from": "runs/a", "grown_learning_rate_scale": 10.0});
        assert!(train_section(from).validate().is_ok());
        let alone = train_section(serde_json::json!({"grown_learning_rate_scale": 10.0}));
        assert!(alone.validate().unwrap_err().contains("needs init_from"));
        let negative =
            train_section(serde_json::json!({"init_from": "runs/a", "grown_learning_rate_scale": -1.0}));
        assert!(negative.validate().is_err());
    }
}
