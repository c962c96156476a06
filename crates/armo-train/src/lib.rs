//! armo-train owns how armo's networks are trained: the run config and its checks ([`config`]),
//! the training data — generated skeletons and real rigged models, class-balanced and posed — and
//! the held-out sets ([`training_set`], [`dataset`] loads real models from a manifest or Parquet shards),
//! the run folder with its durable, resumable checkpoints, logs and plot ([`run_dir`]), the
//! sharded optimisation step and the loop, generic over a [`Task`] ([`train`]), validation that
//! decodes held-out skeletons and scores them ([`validation`]), the learned rigger's tasks — latent
//! diffusion and the direct variant — with their meshes-and-skeletons data ([`rig`]), and the
//! training benchmarks ([`bench`]).
//!
//! Networks, the optimiser and decoding are armo-nn's; this crate drives them.

pub mod bench;
pub mod config;
pub mod dataset;
pub mod rig;
pub mod run_dir;
pub mod sampler;
pub mod train;
pub mod training_set;
pub mod validation;

use std::path::{Path, PathBuf};

pub use config::{DataConfig, RunConfig, TrainConfig};
pub use rig::{RigRunConfig, RigTask, RigTrainingSet, ShapeSet};
pub use run_dir::{RunDir, load_run};
pub use train::{
    Progress, Quiet, RunPlan, Task, TrainJob, TrainSummary, learning_rate, optimization_step, train,
    train_step, train_task,
};
pub use training_set::{HeldOut, TrainingSet, held_out_real};
pub use validation::{Reconstruction, ValidationScore, ValidationSet, validate};

/// What can go wrong training or loading a run.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("config: {0}")]
    Config(String),
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    #[error("training diverged at step {step}: loss {loss}")]
    Diverged { step: u64, loss: f64 },
    #[error(transparent)]
    Network(#[from] armo_nn::NetworkError),
    #[error(transparent)]
    File(#[from] armo_io::IoError),
}

impl TrainError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), source }
    }
}
