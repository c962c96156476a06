//! Training the learned rigger (paper §4.2, Fig. 3b): the point encoder and latent denoiser learn
//! to predict, from a mesh's surface points, the latent a frozen ArAE gives its skeleton.
//!
//! Examples are meshes with their skeletons — generated (every category, the style mix of the
//! config) and real (class-balanced), posed by the online augmentation with the mesh deformed by
//! its own weights, mirrored at random — in model space. A batch depends only on (seed, step).
//! The run folder is also a model folder ([`armo_nn::rigger`]): it gets a copy of the ArAE and the
//! latent statistics when it is created.

use std::path::{Path, PathBuf};

use armo_core::LabelledModel;
use armo_nn::direct::OFFSET_POINTS;
use armo_nn::points::{PointFeatures, Sampling, bone_offsets, point_batch};
use armo_nn::rigger::{ARAE_CONFIG, ARAE_WEIGHTS, LATENT_STATS};
use armo_nn::{
    ArAe, ArAeConfig, Batch, DecodeOptions, Denoiser, DenoiserConfig, DiffusionBatch, DirectConfig,
    DirectRigger, Example, LatentStats, ORDERING, PointCloud, SamplerOptions, Schedule,
};
use armo_synth::{Category, RigDensity, Style, StyleMix, StyleWeights, SynthConfig, generate};
use burn::tensor::{Device, Tensor, TensorData};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::TrainError;
use crate::config::TrainConfig;
use crate::run_dir::{RunDir, load_run, write_file};
use crate::sampler::{Balance, RealSampler};
use crate::train::{Progress, Task, length_balanced_shards};
use crate::training_set::{HELD_OUT_SEED, HeldOut, Reshape, posed_in_model_space, reshaped_in_model_space};
use crate::validation::{ValidationScore, score, summarize};

/// Where the rigger's examples come from and how they are augmented.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigDataConfig {
    /// Share of examples drawn from the real models (the rest from the generator).
    pub real_fraction: f64,
    /// How the real models' categories are weighted (absent: every category equally).
    #[serde(default)]
    pub balance: Balance,
    pub pose_probability: f64,
    /// Largest rotation per joint of a pose, degrees.
    pub pose_max_degrees: f32,
    /// Examples with more joints are skipped (≤ the ArAE's `max_joints`).
    pub max_joints: usize,
    pub mirror_probability: f64,
    /// Part resizing after posing ([`Reshape::part_scale`]; 0 = off, as runs before it).
    #[serde(default)]
    pub part_scale: f32,
    /// Proportions ([`Reshape::axis_shrink`]; 0 = off, as runs before it).
    #[serde(default)]
    pub axis_shrink: f32,
    /// Generated shapes, the runs before faceted shapes existed: the share of the low-poly style
    /// (the rest smooth). Give this or `style_mix`; neither means each category's default mix
    /// ([`StyleWeights::default_for`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lowpoly_share: Option<f64>,
    /// Generated shapes: the same style weights for every category.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub style_mix: Option<StyleWeights>,
    /// Generated rigs' density (absent: dense, as the runs before sparse rigs).
    #[serde(default = "crate::config::dense_rigs")]
    pub rigs: RigDensity,
    /// Examples the latent statistics are measured on when the run starts.
    pub stats_examples: usize,
    /// Generated smooth shapes: surface-nets cells along the longest side, drawn from this range.
    /// Coarser than the generator's default: 1,024 points read the same shape from a few thousand
    /// triangles, and meshing is most of the time an example takes.
    pub synth_resolution: (usize, usize),
}

/// A rigger run config (`configs/rig-*.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigRunConfig {
    pub model: DenoiserConfig,
    /// The ArAE run folder whose (frozen) latents the denoiser learns; copied into the run.
    pub arae: String,
    pub data: RigDataConfig,
    pub train: TrainConfig,
}

impl RigRunConfig {
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrainError::io(path, e))?;
        Self::parse(&text).map_err(|e| TrainError::Config(format!("{}: {e}", path.display())))
    }

    /// A diffusion rigger config from JSON text, checked whole.
    fn parse(text: &str) -> Result<Self, String> {
        let config: Self = serde_json::from_str(text).map_err(|e| e.to_string())?;
        config.model.validate().map_err(|e| format!("model: {e}"))?;
        check_data(&config.data, &config.train)?;
        Ok(config)
    }
}

/// The rules both rigger configs' data and train sections meet.
fn check_data(d: &RigDataConfig, t: &TrainConfig) -> Result<(), String> {
    if ![d.real_fraction, d.pose_probability, d.mirror_probability, d.lowpoly_share.unwrap_or(0.0)]
        .iter()
        .all(|p| (0.0..=1.0).contains(p))
    {
        return Err("data: probabilities must be in [0, 1]".into());
    }
    if !(0.0..=1.0).contains(&d.part_scale) || !(0.0..0.9).contains(&d.axis_shrink) {
        return Err("data: part_scale must be in [0, 1] and axis_shrink in [0, 0.9)".into());
    }
    match (d.lowpoly_share, d.style_mix) {
        (Some(_), Some(_)) => return Err("data: give lowpoly_share or style_mix, not both".into()),
        (None, Some(w)) if !w.is_valid() => {
            return Err("data: style_mix weights must be finite, non-negative and not all zero".into());
        }
        _ => {}
    }
    if d.stats_examples == 0 {
        return Err("data: stats_examples must be positive".into());
    }
    t.validate()
}

/// One training example: a shape's points, its skeleton's tokens, and the first
/// [`OFFSET_POINTS`] points' offsets to the nearest bone (the offset loss's targets).
#[derive(Clone, Debug)]
pub struct RigExample {
    pub cloud: PointCloud,
    pub skeleton: Example,
    pub offsets: Vec<armo_core::Vec3>,
}

/// Everything the rigger's batches are drawn from.
pub struct RigTrainingSet {
    config: RigDataConfig,
    synth: SynthConfig,
    sampling: Sampling,
    quantizer: armo_tokens::Quantizer,
    /// Real training models, drawn class-balanced.
    real: RealSampler,
}

impl RigTrainingSet {
    pub fn new(
        config: RigDataConfig,
        sampling: Sampling,
        quantizer: armo_tokens::Quantizer,
        real: Vec<LabelledModel>,
    ) -> Self {
        let mix = match (config.lowpoly_share, config.style_mix) {
            (Some(share), _) => StyleMix::Same(StyleWeights::two_way(share)),
            (None, Some(weights)) => StyleMix::Same(weights),
            (None, None) => StyleMix::PerCategory,
        };
        let synth = SynthConfig {
            max_joints: config.max_joints,
            style: Style::Mix,
            mix,
            rigs: config.rigs,
            resolution: config.synth_resolution,
            ..SynthConfig::default()
        };
        let real = RealSampler::new(real, config.balance);
        Self { config, synth, sampling, quantizer, real }
    }

    pub fn real_models(&self) -> &RealSampler {
        &self.real
    }

    /// The `size` examples of `step` (drawn in parallel; each from its own seed).
    pub fn batch(&self, seed: u64, step: u64, size: usize) -> Vec<RigExample> {
        (0..size)
            .into_par_iter()
            .map(|i| {
                let mut rng = StdRng::seed_from_u64(
                    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                        ^ step.wrapping_mul(0xD6E8_FEB8_6659_FD93)
                        ^ i as u64,
                );
                loop {
                    if let Some(example) = self.draw(&mut rng) {
                        return example;
                    }
                }
            })
            .collect()
    }

    fn draw(&self, rng: &mut StdRng) -> Option<RigExample> {
        let c = &self.config;
        let pose = rng.random_bool(c.pose_probability).then_some(c.pose_max_degrees.to_radians());
        let generated;
        let model = if !self.real.is_empty() && rng.random_bool(c.real_fraction) {
            &self.real.draw(rng).model
        } else {
            let category = Category::ALL[rng.random_range(0..Category::ALL.len())];
            generated = generate(category, rng.random_range(0..HELD_OUT_SEED), &self.synth).model;
            &generated
        };
        let reshape = Reshape { pose, part_scale: c.part_scale, axis_shrink: c.axis_shrink };
        let (mesh, mut skeleton) = reshaped_in_model_space(model, reshape, rng)?;
        let mut cloud = self.sampling.cloud(&mesh, rng.random())?;
        if skeleton.is_empty() || skeleton.len() > c.max_joints {
            return None;
        }
        if rng.random_bool(c.mirror_probability) {
            cloud = cloud.mirrored();
            skeleton.positions.iter_mut().for_each(|p| p.x = -p.x);
        }
        let first = &cloud.positions[..cloud.len().min(OFFSET_POINTS)];
        let offsets = bone_offsets(first, &skeleton);
        Some(RigExample { cloud, skeleton: Example::new(&skeleton, ORDERING, self.quantizer), offsets })
    }

    /// Held-out generated shapes at rest: `count`, categories in turn, seeds no run trains on.
    pub fn generated_validation(&self, count: usize) -> Vec<HeldOutShape> {
        (0..count)
            .into_par_iter()
            .filter_map(|i| {
                let category = Category::ALL[i % Category::ALL.len()];
                let seed = HELD_OUT_SEED + i as u64;
                let model = generate(category, seed, &self.synth).model;
                HeldOutShape::new(format!("{} seed {seed}", category.as_str()), &model, self.sampling, seed)
            })
            .collect()
    }
}

/// A held-out shape: its points in model space and its skeleton.
#[derive(Clone, Debug)]
pub struct HeldOutShape {
    pub cloud: PointCloud,
    pub skeleton: HeldOut,
}

impl HeldOutShape {
    /// `model` at rest in model space, sampled as `sampling` says from `seed`.
    pub fn new(label: String, model: &armo_core::Model, sampling: Sampling, seed: u64) -> Option<Self> {
        let mut rng = StdRng::seed_from_u64(seed);
        let (mesh, skeleton) = posed_in_model_space(model, None, &mut rng)?;
        let cloud = sampling.cloud(&mesh, seed)?;
        Some(Self { cloud, skeleton: HeldOut { label, skeleton } })
    }
}

/// A named set of held-out shapes.
pub struct ShapeSet {
    pub name: String,
    pub shapes: Vec<HeldOutShape>,
}

/// What both rigger variants take from their ArAE run: the network, its config, the weights
/// file (copied into the run folder) and the statistics of its latents.
struct FrozenArAe {
    arae: ArAe,
    config: ArAeConfig,
    weights: PathBuf,
    stats: LatentStats,
}

impl FrozenArAe {
    /// Loads the ArAE run at `path` and measures its latents on `data`'s examples of a seed no
    /// training step uses (the same for a fresh and a resumed run).
    fn load(path: &str, data: &RigTrainingSet, seed: u64, examples: usize) -> Result<Self, TrainError> {
        let (run, arae, weights) = load_run(Path::new(path))?;
        if data.config.max_joints > run.model.max_joints {
            return Err(TrainError::Config(format!(
                "data.max_joints {} exceeds the ArAE's max_joints {}",
                data.config.max_joints, run.model.max_joints
            )));
        }
        let mut frozen = Self {
            arae,
            config: run.model,
            weights,
            stats: LatentStats { mean: Vec::new(), std: Vec::new() },
        };
        let examples = data.batch(seed ^ 0xA5A5_5A5A, 0, examples);
        frozen.stats = LatentStats::measure(&frozen.latents(&examples));
        Ok(frozen)
    }

    /// ArAE latents `[B, M, C]` of the examples' skeletons (inference device, no gradient).
    fn latents(&self, examples: &[RigExample]) -> Tensor<3> {
        let device = Device::flex();
        let skeletons: Vec<Example> = examples.iter().map(|e| e.skeleton.clone()).collect();
        let parts: Vec<Tensor<3>> = skeletons
            .chunks(64)
            .map(|chunk| {
                let batch = Batch::new(chunk, self.config.vocab(), self.config.frequency_bands, &device);
                self.arae.encode(batch.features, batch.padding)
            })
            .collect();
        Tensor::cat(parts, 0)
    }

    /// Writes the ArAE and the latent statistics into a new run folder (a model folder).
    fn prepare(&self, dir: &RunDir) -> Result<(), TrainError> {
        let bytes = std::fs::read(&self.weights).map_err(|e| TrainError::io(&self.weights, e))?;
        write_file(&dir.root.join(ARAE_WEIGHTS), &bytes)?;
        let arae = serde_json::to_string_pretty(&self.config).expect("config serialises");
        write_file(&dir.root.join(ARAE_CONFIG), arae.as_bytes())?;
        let stats = serde_json::to_string(&self.stats).expect("stats serialise");
        write_file(&dir.root.join(LATENT_STATS), stats.as_bytes())
    }

    /// Scores of the skeletons `tokens_of` decodes for each held-out set, by chunks of 8 shapes.
    fn validate(
        &self,
        sets: &[ShapeSet],
        tokens_of: impl Fn(&[HeldOutShape]) -> Vec<Vec<u32>> + Sync,
    ) -> Vec<ValidationScore> {
        sets.iter()
            .filter(|s| !s.shapes.is_empty())
            .map(|set| {
                let scored = set
                    .shapes
                    .par_chunks(8)
                    .flat_map_iter(|chunk| {
                        let tokens = tokens_of(chunk);
                        chunk
                            .iter()
                            .zip(tokens)
                            .map(|(shape, tokens)| score(&shape.skeleton, &tokens, &self.config))
                            .collect::<Vec<_>>()
                    })
                    .collect();
                summarize(&set.name, scored)
            })
            .collect()
    }
}

/// The bone offsets `[B, K, 3]` of `examples`, which have K each (their clouds are one size).
fn offset_batch(examples: &[RigExample], device: &Device) -> Tensor<3> {
    let k = examples.first().map_or(0, |e| e.offsets.len());
    assert!(examples.iter().all(|e| e.offsets.len() == k), "the examples of a batch have as many offsets");
    let data: Vec<f32> = examples.iter().flat_map(|e| e.offsets.iter().flat_map(|o| o.to_array())).collect();
    Tensor::from_data(TensorData::new(data, [examples.len(), k, 3]), device)
}

fn point_features(shapes: &[HeldOutShape], features: PointFeatures, device: &Device) -> Tensor<3> {
    let clouds: Vec<&PointCloud> = shapes.iter().map(|s| &s.cloud).collect();
    point_batch(&clouds, features, device)
}

/// The diffusion rigger as a [`Task`] for the training loop.
pub struct RigTask<'a> {
    pub run: &'a RigRunConfig,
    pub data: &'a RigTrainingSet,
    pub validation: &'a [ShapeSet],
    frozen: FrozenArAe,
    schedule: Schedule,
}

impl<'a> RigTask<'a> {
    /// Loads the frozen ArAE of `run.arae` and measures the latent statistics.
    pub fn new(
        run: &'a RigRunConfig,
        data: &'a RigTrainingSet,
        validation: &'a [ShapeSet],
    ) -> Result<Self, TrainError> {
        let frozen = FrozenArAe::load(&run.arae, data, run.train.seed, run.data.stats_examples)?;
        run.model.fits(&frozen.config).map_err(|e| TrainError::Config(format!("arae {}: {e}", run.arae)))?;
        Ok(Self { run, data, validation, frozen, schedule: Schedule::cosine(run.model.timesteps) })
    }

    fn shard(&self, examples: &[RigExample], rng: &mut StdRng, device: &Device) -> DiffusionBatch {
        let b = examples.len();
        let (m, c) = (self.run.model.latent_tokens, self.run.model.latent_channels);
        let latents = self.frozen.stats.normalize(self.frozen.latents(examples)).into_data();
        let noise: Vec<f32> = (0..b * m * c).map(|_| StandardNormal.sample(rng)).collect();
        let times: Vec<usize> = (0..b).map(|_| rng.random_range(1..=self.run.model.timesteps)).collect();
        let dropped: Vec<f32> = (0..b)
            .map(|_| if rng.random_bool(self.run.model.condition_dropout) { 1.0 } else { 0.0 })
            .collect();
        let clouds: Vec<&PointCloud> = examples.iter().map(|e| &e.cloud).collect();
        DiffusionBatch {
            points: point_batch(&clouds, self.run.model.point_features(), device),
            latents: Tensor::from_data(latents, device),
            noise: Tensor::from_data(TensorData::new(noise, [b, m, c]), device),
            times,
            dropped: Tensor::from_data(TensorData::new(dropped, [b, 1, 1]), device),
        }
    }

    /// Skeleton tokens the rigger decodes for each shape (DDIM, greedy, one candidate).
    fn rig_tokens(&self, denoiser: &Denoiser, shapes: &[HeldOutShape]) -> Vec<Vec<u32>> {
        let shape =
            denoiser.shape_tokens(point_features(shapes, self.run.model.point_features(), &Device::flex()));
        let latent = armo_nn::diffusion::sample(
            denoiser,
            shape,
            [self.run.model.latent_tokens, self.run.model.latent_channels],
            &self.schedule,
            &SamplerOptions::default(),
        );
        let latent = self.frozen.stats.denormalize(latent);
        let frozen = &self.frozen;
        armo_nn::decode(
            &frozen.arae,
            latent,
            frozen.config.vocab(),
            &DecodeOptions::greedy(self.run.data.max_joints),
        )
    }
}

impl Task for RigTask<'_> {
    type Model = Denoiser;
    type Shard = DiffusionBatch;
    type Config = RigRunConfig;

    fn config(&self) -> &RigRunConfig {
        self.run
    }
    fn train_config(&self) -> &TrainConfig {
        &self.run.train
    }
    fn unit(&self) -> &'static str {
        "examples"
    }
    fn new_model(&self, device: &Device, _: &dyn Progress) -> Result<Denoiser, TrainError> {
        Ok(Denoiser::new(&self.run.model, device))
    }
    fn load_model(&self, weights: &Path, device: &Device) -> Result<Denoiser, TrainError> {
        Ok(armo_nn::load_module(Denoiser::new(&self.run.model, device), weights)?)
    }
    fn prepare(&self, dir: &RunDir) -> Result<(), TrainError> {
        self.frozen.prepare(dir)
    }
    fn shards(&self, step: u64, device: &Device) -> Vec<DiffusionBatch> {
        let tc = &self.run.train;
        let examples = self.data.batch(tc.seed, step, tc.batch_size);
        let mut rng = StdRng::seed_from_u64(tc.seed ^ step.wrapping_mul(0x2545_F491_4F6C_DD1D));
        let size = examples.len().div_ceil(tc.parallel_shards).max(1);
        examples.chunks(size).map(|chunk| self.shard(chunk, &mut rng, device)).collect()
    }
    fn units(&self, shard: &DiffusionBatch) -> usize {
        shard.examples()
    }
    fn loss_sum(&self, model: &Denoiser, shard: &DiffusionBatch) -> Tensor<1> {
        model.loss_sum(shard, &self.schedule)
    }
    fn validate(&self, model: &Denoiser) -> Vec<ValidationScore> {
        self.frozen.validate(self.validation, |shapes| self.rig_tokens(model, shapes))
    }
}

/// A direct-variant rigger run config (`configs/rig-direct-*.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectRunConfig {
    pub model: DirectConfig,
    /// The ArAE run folder whose decoder the rigger starts from (and fine-tunes).
    pub arae: String,
    pub data: RigDataConfig,
    pub train: TrainConfig,
}

impl DirectRunConfig {
    /// A direct rigger config from JSON text, checked whole.
    fn parse(text: &str) -> Result<Self, String> {
        let config: Self = serde_json::from_str(text).map_err(|e| e.to_string())?;
        config.model.validate().map_err(|e| format!("model: {e}"))?;
        check_data(&config.data, &config.train)?;
        Ok(config)
    }
}

/// Either rigger run config, told apart by their model sections.
pub enum AnyRigRun {
    Diffusion(RigRunConfig),
    Direct(DirectRunConfig),
}

impl AnyRigRun {
    pub fn load(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrainError::io(path, e))?;
        match (RigRunConfig::parse(&text), DirectRunConfig::parse(&text)) {
            (Ok(diffusion), _) => Ok(Self::Diffusion(diffusion)),
            (Err(_), Ok(direct)) => Ok(Self::Direct(direct)),
            (Err(diffusion), Err(direct)) => Err(TrainError::Config(format!(
                "{}: neither a diffusion rigger config ({diffusion}) nor a direct one ({direct})",
                path.display()
            ))),
        }
    }
}

/// The direct variant as a [`Task`]: point encoder + ArAE decoder, cross-entropy.
pub struct DirectTask<'a> {
    pub run: &'a DirectRunConfig,
    pub data: &'a RigTrainingSet,
    pub validation: &'a [ShapeSet],
    frozen: FrozenArAe,
}

impl<'a> DirectTask<'a> {
    pub fn new(
        run: &'a DirectRunConfig,
        data: &'a RigTrainingSet,
        validation: &'a [ShapeSet],
    ) -> Result<Self, TrainError> {
        let frozen = FrozenArAe::load(&run.arae, data, run.train.seed, run.data.stats_examples)?;
        Ok(Self { run, data, validation, frozen })
    }

    /// What an example costs besides its tokens, in decoder positions, for balancing shards: the
    /// latent prefix, and the shape reads, each projecting every point's key and value (2d² a
    /// point) where a decoder position costs about 12d² in each layer.
    fn fixed_positions(&self) -> usize {
        let reads = 1 + self.run.model.point_rereads;
        let decoder_layers = self.frozen.config.decoder_layers.max(1);
        self.frozen.config.latent_tokens + self.run.model.points * reads * 2 / (12 * decoder_layers)
    }
}

/// The tensors of one part of a direct-variant step.
pub struct DirectShard {
    points: Tensor<3>,
    tokens: Batch,
    /// Normalised latents of the true skeletons (with `model.latent_loss` > 0).
    latents: Option<Tensor<3>>,
    /// The examples' bone offsets `[B, K, 3]` (with `model.offset_loss` > 0).
    offsets: Option<Tensor<3>>,
}

impl Task for DirectTask<'_> {
    type Model = DirectRigger;
    type Shard = DirectShard;
    type Config = DirectRunConfig;

    fn config(&self) -> &DirectRunConfig {
        self.run
    }
    fn train_config(&self) -> &TrainConfig {
        &self.run.train
    }
    fn unit(&self) -> &'static str {
        "tokens"
    }
    /// A fresh point encoder before the ArAE's trained decoder.
    fn new_model(&self, device: &Device, progress: &dyn Progress) -> Result<DirectRigger, TrainError> {
        let arae = armo_nn::load_weights(&self.frozen.config, &self.frozen.weights, device)?;
        progress.message(&format!("decoder from {}", self.frozen.weights.display()));
        Ok(DirectRigger::new(&self.run.model, &self.frozen.config, arae, device))
    }
    fn load_model(&self, weights: &Path, device: &Device) -> Result<DirectRigger, TrainError> {
        let arae = ArAe::new(&self.frozen.config, device);
        Ok(armo_nn::load_module(
            DirectRigger::new(&self.run.model, &self.frozen.config, arae, device),
            weights,
        )?)
    }
    /// A run with more point-encoder rereads, or decoder shape reads or point depth, than the one
    /// it starts from grows them: they start as the identity, so the grown rigger begins as the
    /// trained one and learns what they add.
    fn init_model(&self, weights: &Path, device: &Device) -> Result<(DirectRigger, Vec<String>), TrainError> {
        let arae = ArAe::new(&self.frozen.config, device);
        let model =
            DirectRigger::new(&self.run.model, &self.frozen.config, arae, device).with_silent_growth();
        // A run without the offset head may start from one trained with it.
        Ok(armo_nn::load_grown_module(
            model,
            weights,
            DirectRigger::is_growable,
            DirectRigger::is_training_only,
        )?)
    }
    fn prepare(&self, dir: &RunDir) -> Result<(), TrainError> {
        self.frozen.prepare(dir)
    }
    fn shards(&self, step: u64, device: &Device) -> Vec<DirectShard> {
        let tc = &self.run.train;
        let examples = self.data.batch(tc.seed, step, tc.batch_size);
        let config = &self.frozen.config;
        length_balanced_shards(examples, tc.parallel_shards, self.fixed_positions(), |e| {
            e.skeleton.tokens.len()
        })
        .iter()
        .map(|chunk| {
            let clouds: Vec<&PointCloud> = chunk.iter().map(|e| &e.cloud).collect();
            let skeletons: Vec<Example> = chunk.iter().map(|e| e.skeleton.clone()).collect();
            let latents = (self.run.model.latent_loss > 0.0).then(|| {
                let target = self.frozen.stats.normalize(self.frozen.latents(chunk));
                Tensor::from_data(target.into_data(), device)
            });
            let offsets = (self.run.model.offset_loss > 0.0).then(|| offset_batch(chunk, device));
            DirectShard {
                points: point_batch(&clouds, self.run.model.point_features(), device),
                tokens: Batch::new(&skeletons, config.vocab(), config.frequency_bands, device),
                latents,
                offsets,
            }
        })
        .collect()
    }
    fn units(&self, shard: &DirectShard) -> usize {
        shard.tokens.target_count
    }
    fn loss_sum(&self, model: &DirectRigger, shard: &DirectShard) -> Tensor<1> {
        let target = shard.latents.clone().map(|t| (t, &self.frozen.stats, self.run.model.latent_loss));
        let offsets = shard.offsets.clone().map(|o| (o, self.run.model.offset_loss));
        model.loss_sum(shard.points.clone(), &shard.tokens, target, offsets)
    }
    fn validate(&self, model: &DirectRigger) -> Vec<ValidationScore> {
        self.frozen.validate(self.validation, |shapes| {
            let condition =
                model.condition(point_features(shapes, self.run.model.point_features(), &Device::flex()));
            let options = DecodeOptions::greedy(self.run.data.max_joints);
            armo_nn::decode(&model.arae, condition, self.frozen.config.vocab(), &options)
        })
    }
}
