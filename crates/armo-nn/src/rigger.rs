//! The learned rigger for inference: a model folder (or its files' bytes, for a model built into
//! the binary) loaded into the frozen ArAE, the denoiser and the latent statistics; and the
//! path from a point cloud to skeleton tokens: shape tokens → DDIM → latents → grammar-constrained
//! decoding.
//!
//! A model folder holds `config.json` (its `model` section is the [`DenoiserConfig`]),
//! `latent_stats.json`, `arae.json` and `arae.safetensors` (the ArAE it decodes with), and the
//! denoiser's weights: `model.safetensors`, or `checkpoint/model.safetensors` while it trains.

use std::path::Path;

use burn::tensor::Device;
use serde::Deserialize;

use crate::config::{ArAeConfig, DenoiserConfig};
use crate::decode::{DecodeOptions, decode};
use crate::diffusion::{Denoiser, LatentStats, SamplerOptions, Schedule, sample};
use crate::points::{PointCloud, point_batch};
use crate::weights::load_module_bytes;
use crate::{ArAe, NetworkError};

/// The files of a model, read into memory.
pub struct ModelFiles {
    pub config: String,
    pub latent_stats: String,
    pub arae_config: String,
    pub arae_weights: Vec<u8>,
    pub weights: Vec<u8>,
}

pub const CONFIG: &str = "config.json";
pub const LATENT_STATS: &str = "latent_stats.json";
pub const ARAE_CONFIG: &str = "arae.json";
pub const ARAE_WEIGHTS: &str = "arae.safetensors";
pub const WEIGHTS: &str = "model.safetensors";

impl ModelFiles {
    /// Reads a model folder; its newest denoiser weights are the final ones, else the
    /// checkpoint's.
    pub fn read(dir: &Path) -> Result<Self, NetworkError> {
        let text = |name: &str| {
            let path = dir.join(name);
            std::fs::read_to_string(&path).map_err(|e| NetworkError::io(&path, e))
        };
        let weights = [dir.join(WEIGHTS), dir.join("checkpoint").join(WEIGHTS)]
            .into_iter()
            .find(|p| p.is_file())
            .unwrap_or_else(|| dir.join(WEIGHTS));
        let arae = dir.join(ARAE_WEIGHTS);
        Ok(Self {
            config: text(CONFIG)?,
            latent_stats: text(LATENT_STATS)?,
            arae_config: text(ARAE_CONFIG)?,
            arae_weights: std::fs::read(&arae).map_err(|e| NetworkError::io(&arae, e))?,
            weights: std::fs::read(&weights).map_err(|e| NetworkError::io(&weights, e))?,
        })
    }
}

/// How the rigger turns one shape into skeletons.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigOptions {
    pub sampler: SamplerOptions,
    /// Latents drawn (each decoded into one candidate skeleton).
    pub candidates: usize,
    pub decode: DecodeOptions,
}

/// A loaded learned rigger (CPU, no autodiff).
pub struct Rigger {
    pub arae: ArAe,
    pub arae_config: ArAeConfig,
    pub denoiser: Denoiser,
    pub config: DenoiserConfig,
    pub stats: LatentStats,
    schedule: Schedule,
}

/// The part of a run config the rigger needs.
#[derive(Deserialize)]
struct ModelSection {
    model: DenoiserConfig,
}

impl Rigger {
    pub fn load(dir: &Path) -> Result<Self, NetworkError> {
        Self::from_files(ModelFiles::read(dir)?, &dir.display().to_string())
    }

    /// Builds the rigger from a model's files; `name` says where they came from in errors.
    pub fn from_files(files: ModelFiles, name: &str) -> Result<Self, NetworkError> {
        let parse = |what: &str, e: serde_json::Error| NetworkError::Weights(format!("{name}: {what}: {e}"));
        let config = serde_json::from_str::<ModelSection>(&files.config).map_err(|e| parse(CONFIG, e))?.model;
        let arae_config: ArAeConfig =
            serde_json::from_str(&files.arae_config).map_err(|e| parse(ARAE_CONFIG, e))?;
        let stats: LatentStats =
            serde_json::from_str(&files.latent_stats).map_err(|e| parse(LATENT_STATS, e))?;
        config.validate().map_err(|e| NetworkError::Weights(format!("{name}: {CONFIG}: {e}")))?;
        arae_config.validate().map_err(|e| NetworkError::Weights(format!("{name}: {ARAE_CONFIG}: {e}")))?;
        config.fits(&arae_config).map_err(|e| NetworkError::Weights(format!("{name}: {e}")))?;
        if stats.mean.len() != config.latent_channels || stats.std.len() != config.latent_channels {
            return Err(NetworkError::Weights(format!(
                "{name}: {LATENT_STATS}: one value per latent channel"
            )));
        }
        let device = Device::flex();
        let arae = load_module_bytes(
            ArAe::new(&arae_config, &device),
            files.arae_weights,
            &format!("{name}/{ARAE_WEIGHTS}"),
        )?;
        let denoiser =
            load_module_bytes(Denoiser::new(&config, &device), files.weights, &format!("{name}/{WEIGHTS}"))?;
        let schedule = Schedule::cosine(config.timesteps);
        Ok(Self { arae, arae_config, denoiser, config, stats, schedule })
    }

    /// Skeleton token sequences (coordinates only) for `cloud`, a shape in model space with
    /// [`DenoiserConfig::points`] points: one per candidate latent.
    pub fn skeleton_tokens(&self, cloud: &PointCloud, options: &RigOptions) -> Vec<Vec<u32>> {
        let device = Device::flex();
        let k = options.candidates.max(1);
        let points = point_batch(&[cloud], self.config.point_bands, &device);
        let shape = self.denoiser.shape_tokens(points).repeat_dim(0, k);
        let latent = sample(
            &self.denoiser,
            shape,
            [self.config.latent_tokens, self.config.latent_channels],
            &self.schedule,
            &options.sampler,
        );
        let latent = self.stats.denormalize(latent);
        decode(&self.arae, latent, self.arae_config.vocab(), &options.decode)
    }
}
