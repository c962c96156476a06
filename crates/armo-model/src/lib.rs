//! armo-model owns armo's neural networks, written with burn (Flex CPU backend; CUDA for users
//! with GPUs): the skeleton auto-encoder ArAE of paper §4.2 ([`arae`]), the transformer pieces
//! it is built from ([`nn`]), and the machinery every armo model trains with — batches and
//! data with pose augmentation ([`batch`], [`data`]), AdamW with exact-resume checkpoints
//! ([`optim`], [`train`]) and grammar-constrained sampling or beam search with a key/value cache
//! ([`decode`]).

pub mod arae;
pub mod batch;
pub mod bench;
pub mod config;
pub mod data;
pub mod decode;
pub mod nn;
pub mod optim;
pub mod train;

use std::path::{Path, PathBuf};

pub use arae::ArAe;
pub use batch::{Batch, Example};
pub use config::{ArAeConfig, DataConfig, RunConfig, TrainConfig};
pub use decode::{DecodeOptions, Grammar, Pick, Sampling, Search, decode};
pub use train::{
    ValidationScore, ValidationSet, load_weights, reconstruct, save_weights, train, train_step, validate,
};

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("config: {0}")]
    Config(String),
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    #[error("tensor: {0}")]
    Tensor(String),
    #[error("training diverged at step {step}: loss {loss}")]
    Diverged { step: u64, loss: f64 },
}

impl ModelError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), source }
    }
}
