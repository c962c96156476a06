//! armo-nn owns armo's neural networks, written with burn 0.22 on its Flex CPU backend: the
//! skeleton auto-encoder ArAE of paper §4.2 ([`arae`]), the learned rigger's point encoder
//! ([`points`]) and latent diffusion ([`diffusion`]) and its inference bundle ([`rigger`]), the
//! transformer pieces they are built from ([`nn`]), its joint features and tensor batches ([`features`], [`batch`]), the AdamW optimiser
//! with its state as safetensors ([`optim`]), weights in and out ([`weights`]), and
//! grammar-constrained sampling or beam search with a key/value cache ([`decode`]).
//!
//! It depends on armo-core, armo-tokens and armo-geom (surface sampling) only: data sets, run folders, the training loop and
//! validation live in armo-train.

pub mod arae;
pub mod batch;
pub mod config;
pub mod decode;
pub mod diffusion;
pub mod direct;
pub mod features;
pub mod nn;
pub mod optim;
pub mod points;
pub mod rigger;
pub mod weights;

use std::path::{Path, PathBuf};

pub use arae::ArAe;
pub use batch::{Batch, Example};
pub use config::{ArAeConfig, DenoiserConfig, DirectConfig};
pub use decode::{DecodeOptions, Pick, Sampling, Search, decode, decode_rows, reconstruct};
pub use diffusion::{Denoiser, DiffusionBatch, LatentStats, SamplerOptions, Schedule};
pub use direct::DirectRigger;
pub use optim::{AdamW, AdamWSettings};
pub use points::PointCloud;
pub use rigger::{CANDIDATE_TEMPERATURE, ModelFiles, NetworkTiming, RigOptions, Rigger};
pub use weights::{
    load_grown_module, load_module, load_module_bytes, load_module_bytes_dropping, load_weights,
    weights_bytes,
};

/// The token order every ArAE in armo is trained on.
pub const ORDERING: armo_tokens::Ordering = armo_tokens::Ordering::DepthFirst;

/// What can go wrong building, loading or saving a network.
#[derive(Debug, thiserror::Error)]
pub enum NetworkError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("weights: {0}")]
    Weights(String),
    #[error("tensor: {0}")]
    Tensor(String),
}

impl NetworkError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io { path: path.to_path_buf(), source }
    }
}
