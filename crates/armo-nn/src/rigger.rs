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

use burn::tensor::{Device, Int, Tensor, TensorData};
use serde::Deserialize;

use crate::config::{ArAeConfig, DenoiserConfig, DirectConfig};
use crate::decode::{DecodeOptions, Sampling, decode, decode_rows};
use crate::diffusion::{Denoiser, LatentStats, SamplerOptions, Schedule, sample};
use crate::direct::DirectRigger;
use crate::points::{PointCloud, PointFeatures, point_batch};
use crate::weights::{load_module_bytes, load_module_bytes_dropping};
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
    /// Sampling temperature of the direct variant's candidates after each point cloud's greedy
    /// one ([`CANDIDATE_TEMPERATURE`]); the diffusion variant's candidates differ by their latents.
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

/// Several calls' times, stage by stage (a rig with several views calls the network once each).
impl std::ops::AddAssign for NetworkTiming {
    fn add_assign(&mut self, other: Self) {
        self.shape += other.shape;
        self.diffusion += other.diffusion;
        self.decoding += other.decoding;
    }
}

/// A loaded learned rigger (CPU, no autodiff).
pub struct Rigger {
    network: Network,
    pub arae_config: ArAeConfig,
    /// Surface points the network reads, and what it reads of each.
    pub points: usize,
    point_features: PointFeatures,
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
        let (network, points, point_features) = match model {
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
                let (points, features) = (config.points, config.point_features());
                (
                    Network::Diffusion(Box::new(DiffusionParts { arae, denoiser, config, stats, schedule })),
                    points,
                    features,
                )
            }
            ModelConfig::Direct(config) => {
                config.validate().map_err(|e| fail(CONFIG, e))?;
                // Without the training-only head, whose weights a trained model may carry.
                let inference = DirectConfig { offset_loss: 0.0, ..config.clone() };
                let direct = DirectRigger::new(&inference, &arae_config, arae, &device);
                let direct = load_module_bytes_dropping(
                    direct,
                    files.weights,
                    &weights_name,
                    DirectRigger::is_training_only,
                )?;
                (Network::Direct(Box::new(direct)), config.points, config.point_features())
            }
        };
        Ok(Self { network, arae_config, points, point_features })
    }

    /// Whether the network reads each point's depth ([`Sampling::depth`](crate::points::Sampling)).
    pub fn reads_depth(&self) -> bool {
        self.point_features.depth
    }

    /// Which variant this is: "diffusion" or "direct".
    pub fn variant(&self) -> &'static str {
        match self.network {
            Network::Diffusion(_) => "diffusion",
            Network::Direct(_) => "direct",
        }
    }

    /// Skeleton token sequences (coordinates only) for `clouds`, samplings of one shape's surface
    /// in model space (any number of points each, one number for all; the model trained with
    /// [`Rigger::points`]): `options.candidates` in all, shared out among the clouds in turn
    /// ([`candidates_per_cloud`]), the first clouds' first; and how long each stage took. Each
    /// candidate is a latent drawn by diffusion (in cloud order); the direct variant samples its
    /// tokens instead: each cloud's greedy sequence first, then the sampled ones cloud by cloud.
    /// `options.decode.search` is not used (candidates are drawn token by token). With one cloud these are the candidates
    /// of before, to the bit. `clouds` holds at least one.
    pub fn skeleton_tokens(
        &self,
        clouds: &[&PointCloud],
        options: &RigOptions,
    ) -> (Vec<Vec<u32>>, NetworkTiming) {
        assert!(!clouds.is_empty(), "a shape is read from at least one point cloud");
        let start = Instant::now();
        let device = Device::flex();
        let shares = candidates_per_cloud(options.candidates.max(1), clouds.len());
        let points = point_batch(&clouds[..shares.len()], self.point_features, &device);
        let vocab = self.arae_config.vocab();
        // Row i of the encoder's batch, repeated as often as `counts` says.
        let rows = |counts: &[usize]| -> Tensor<1, Int> {
            let rows: Vec<i64> =
                counts.iter().enumerate().flat_map(|(i, &n)| std::iter::repeat_n(i as i64, n)).collect();
            let n = rows.len();
            Tensor::from_data(TensorData::new(rows, [n]), &device)
        };
        match &self.network {
            Network::Diffusion(parts) => {
                let DiffusionParts { arae, denoiser, config, stats, schedule } = parts.as_ref();
                let shape = denoiser.shape_tokens(points).select(0, rows(&shares));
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
                let condition = direct.condition(points);
                let condition = Tensor::<3>::from_data(condition.into_data(), &device);
                let encoded = Instant::now();
                // Each cloud's greedy skeleton, then each cloud's sampled ones (the j-th of those
                // seeded `seed ^ j`, as `decode` seeds a batch), all in one batch: no sequence
                // waits for another batch to end. Sequences decode as they would alone.
                let sampled: Vec<usize> = shares.iter().map(|n| n - 1).collect();
                let sampled_rows: usize = sampled.iter().sum();
                let sampling = Sampling {
                    temperature: options.temperature,
                    top_k: 0,
                    top_p: 0.95,
                    seed: options.sampler.seed,
                };
                let samplings: Vec<Sampling> = std::iter::repeat_n(Sampling::GREEDY, shares.len())
                    .chain((0..sampled_rows).map(|j| Sampling { seed: sampling.seed ^ j as u64, ..sampling }))
                    .collect();
                let conditions = if sampled_rows == 0 {
                    condition
                } else {
                    Tensor::cat(vec![condition.clone(), condition.select(0, rows(&sampled))], 0)
                };
                let out = decode_rows(&direct.arae, conditions, vocab, &options.decode, &samplings);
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

/// How many of `candidates` each of `clouds` point clouds gives: as evenly as they share, the
/// first clouds one more; a cloud that would give none is left out (the list is shorter).
pub fn candidates_per_cloud(candidates: usize, clouds: usize) -> Vec<usize> {
    let clouds = clouds.clamp(1, candidates.max(1));
    (0..clouds).map(|i| candidates / clouds + usize::from(i < candidates % clouds)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_are_shared_evenly_among_clouds_the_first_ones_first() {
        assert_eq!(candidates_per_cloud(32, 4), [8, 8, 8, 8]);
        assert_eq!(candidates_per_cloud(10, 4), [3, 3, 2, 2]);
        assert_eq!(candidates_per_cloud(32, 1), [32]);
        // A cloud with no candidate to give is left out; at least one cloud gives one.
        assert_eq!(candidates_per_cloud(2, 4), [1, 1]);
        assert_eq!(candidates_per_cloud(1, 0), [1]);
    }
}
