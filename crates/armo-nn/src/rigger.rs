//! The learned rigger for inference: a model's files (read from a model folder by
//! `armo_skeleton::Learned::load`, or built into the binary) loaded into its network, and the path
//! from a point cloud to skeleton tokens: shape tokens → a latent (by DDIM for the diffusion
//! variant, straight from the point encoder for the direct one) → grammar-constrained decoding.
//!
//! A model folder holds `config.json` (its `model` section is a [`DenoiserConfig`] or a
//! [`DirectConfig`], which tells the variants apart), `latent_stats.json`, `arae.json` and
//! `arae.safetensors` (the ArAE the diffusion variant decodes with), and the network's weights:
//! `model.safetensors`, or `checkpoint/model.safetensors` while it trains.

use std::time::{Duration, Instant};

use burn::tensor::{Device, Tensor};
use serde::Deserialize;

use crate::config::{ArAeConfig, DenoiserConfig, DirectConfig};
use crate::decode::{DecodeOptions, Sampling, decode};
use crate::diffusion::{Denoiser, LatentStats, SamplerOptions, Schedule, sample};
use crate::direct::DirectRigger;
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

/// How the rigger turns one shape into skeletons.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigOptions {
    pub sampler: SamplerOptions,
    /// Latents drawn (each decoded into one candidate skeleton).
    pub candidates: usize,
    pub decode: DecodeOptions,
    /// Sampling temperature of the direct variant's candidates after the first, greedy one
    /// ([`CANDIDATE_TEMPERATURE`]); the diffusion variant's candidates differ by their latents.
    pub temperature: f32,
}

/// The direct variant's default candidate temperature: its samples differ enough for the pick to
/// matter while staying skeletons of the same shape.
pub const CANDIDATE_TEMPERATURE: f32 = 0.7;

/// Time spent in each stage of [`Rigger::skeleton_tokens`].
#[derive(Clone, Copy, Debug, Default)]
pub struct NetworkTiming {
    /// Point features and the point encoder.
    pub shape: Duration,
    /// DDIM sampling of the latents (zero for the direct variant).
    pub diffusion: Duration,
    /// Autoregressive decoding of every candidate.
    pub decoding: Duration,
}

/// A loaded learned rigger (CPU, no autodiff).
pub struct Rigger {
    network: Network,
    pub arae_config: ArAeConfig,
    /// Surface points the network reads, and their frequency bands.
    pub points: usize,
    point_bands: usize,
}

/// The two variants (see [`crate::diffusion`] and [`crate::direct`]).
enum Network {
    Diffusion(Box<DiffusionParts>),
    Direct(Box<DirectRigger>),
}

struct DiffusionParts {
    arae: ArAe,
    denoiser: Denoiser,
    config: DenoiserConfig,
    stats: LatentStats,
    schedule: Schedule,
}

/// The part of a run config the rigger needs: its model section, which tells the variants apart.
#[derive(Deserialize)]
struct ModelSection {
    model: ModelConfig,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum ModelConfig {
    Diffusion(DenoiserConfig),
    Direct(DirectConfig),
}

impl Rigger {
    /// Builds the rigger from a model's files; `name` says where they came from in errors.
    pub fn from_files(files: ModelFiles, name: &str) -> Result<Self, NetworkError> {
        let fail = |what: &str, e: String| NetworkError::Weights(format!("{name}: {what}: {e}"));
        let model = serde_json::from_str::<ModelSection>(&files.config)
            .map_err(|e| fail(CONFIG, format!("not a rigger's config ({e})")))?
            .model;
        let arae_config: ArAeConfig =
            serde_json::from_str(&files.arae_config).map_err(|e| fail(ARAE_CONFIG, e.to_string()))?;
        arae_config.validate().map_err(|e| fail(ARAE_CONFIG, e))?;
        let device = Device::flex();
        let arae = ArAe::new(&arae_config, &device);
        let weights_name = format!("{name}/{WEIGHTS}");
        let (network, points, point_bands) = match model {
            ModelConfig::Diffusion(config) => {
                config.validate().map_err(|e| fail(CONFIG, e))?;
                config.fits(&arae_config).map_err(|e| fail(CONFIG, e))?;
                let stats: LatentStats = serde_json::from_str(&files.latent_stats)
                    .map_err(|e| fail(LATENT_STATS, e.to_string()))?;
                if stats.mean.len() != config.latent_channels || stats.std.len() != config.latent_channels {
                    return Err(fail(LATENT_STATS, "one value per latent channel is needed".into()));
                }
                let arae = load_module_bytes(arae, files.arae_weights, &format!("{name}/{ARAE_WEIGHTS}"))?;
                let denoiser =
                    load_module_bytes(Denoiser::new(&config, &device), files.weights, &weights_name)?;
                let schedule = Schedule::cosine(config.timesteps);
                let (points, bands) = (config.points, config.point_bands);
                (
                    Network::Diffusion(Box::new(DiffusionParts { arae, denoiser, config, stats, schedule })),
                    points,
                    bands,
                )
            }
            ModelConfig::Direct(config) => {
                config.validate().map_err(|e| fail(CONFIG, e))?;
                let direct = DirectRigger::new(&config, &arae_config, arae, &device);
                let direct = load_module_bytes(direct, files.weights, &weights_name)?;
                (Network::Direct(Box::new(direct)), config.points, config.point_bands)
            }
        };
        Ok(Self { network, arae_config, points, point_bands })
    }

    /// Which variant this is: "diffusion" or "direct".
    pub fn variant(&self) -> &'static str {
        match self.network {
            Network::Diffusion(_) => "diffusion",
            Network::Direct(_) => "direct",
        }
    }

    /// Skeleton token sequences (coordinates only) for `cloud`, a shape in model space (any
    /// number of points; the model trained with [`Rigger::points`]): one per candidate (a latent
    /// drawn by diffusion; the direct variant samples its tokens instead, greedily for the first
    /// candidate); and how long each stage took.
    pub fn skeleton_tokens(
        &self,
        cloud: &PointCloud,
        options: &RigOptions,
    ) -> (Vec<Vec<u32>>, NetworkTiming) {
        let start = Instant::now();
        let device = Device::flex();
        let k = options.candidates.max(1);
        let points = point_batch(&[cloud], self.point_bands, &device);
        let vocab = self.arae_config.vocab();
        match &self.network {
            Network::Diffusion(parts) => {
                let DiffusionParts { arae, denoiser, config, stats, schedule } = parts.as_ref();
                let shape = denoiser.shape_tokens(points).repeat_dim(0, k);
                let encoded = Instant::now();
                let latent = sample(
                    denoiser,
                    shape,
                    [config.latent_tokens, config.latent_channels],
                    schedule,
                    &options.sampler,
                );
                let latent = stats.denormalize(latent);
                // Tensors are lazy: read the latent back so its time is not counted as decoding.
                let latent = Tensor::<3>::from_data(latent.into_data(), &device);
                let sampled = Instant::now();
                let tokens = decode(arae, latent, vocab, &options.decode);
                let timing = NetworkTiming {
                    shape: encoded - start,
                    diffusion: sampled - encoded,
                    decoding: sampled.elapsed(),
                };
                (tokens, timing)
            }
            Network::Direct(direct) => {
                let latent = direct.latent(points);
                let latent = Tensor::<3>::from_data(latent.into_data(), &device);
                let encoded = Instant::now();
                let mut out = decode(&direct.arae, latent.clone(), vocab, &options.decode);
                if k > 1 {
                    // The other candidates are sampled, in one batch (each row draws from its
                    // own generator).
                    let sampling = Sampling {
                        temperature: options.temperature,
                        top_k: 0,
                        top_p: 0.95,
                        seed: options.sampler.seed,
                    };
                    let decode_options = DecodeOptions { sampling, ..options.decode };
                    out.extend(decode(&direct.arae, latent.repeat_dim(0, k - 1), vocab, &decode_options));
                }
                let timing = NetworkTiming {
                    shape: encoded - start,
                    diffusion: Duration::ZERO,
                    decoding: encoded.elapsed(),
                };
                (out, timing)
            }
        }
    }
}
