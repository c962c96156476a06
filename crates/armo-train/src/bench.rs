//! Throughput of the ArAE on a fixed synthetic batch (`armo bench model`): training tokens per
//! second and decode milliseconds per token. `bench/pytorch_arae.py` builds the same network
//! and batch in PyTorch, so the two can be compared on one machine.

use std::time::Instant;

use serde::Serialize;

use armo_core::{Skeleton, Vec3};
use burn::module::Module;
use burn::tensor::Device;

use armo_nn::{AdamW, AdamWSettings, ArAe, ArAeConfig, Batch, DecodeOptions, Example, ORDERING, decode};

use crate::train::train_step;

/// A skeleton of `joints` joints: a spine with side branches, spread over model space.
pub fn bench_skeleton(joints: usize, variant: usize) -> Skeleton {
    let positions = (0..joints)
        .map(|i| {
            let t = i as f32 / joints.max(1) as f32;
            let side = if i % 3 == 0 {
                0.0
            } else if i % 3 == 1 {
                0.6
            } else {
                -0.6
            };
            Vec3::new(side * t + 0.01 * variant as f32, -0.9 + 1.8 * t, 0.3 * (7.0 * t).sin())
        })
        .collect();
    let parents = (0..joints)
        .map(|i| if i == 0 { None } else { Some(if i % 3 == 0 { i - 3 } else { i - i % 3 }) })
        .collect();
    Skeleton { names: (0..joints).map(|i| format!("j{i}")).collect(), positions, parents }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchReport {
    pub parameters: usize,
    pub batch_size: usize,
    pub joints: usize,
    /// Target tokens per training step (EOS included).
    pub tokens_per_step: usize,
    /// Threads each running the forward and backward pass of a part of the batch.
    pub shards: usize,
    /// Median seconds of one training step (forward, backward, AdamW).
    pub step_seconds: f64,
    pub train_tokens_per_second: f64,
    /// Median milliseconds per decoded token, batch 1, greedy, with the key/value cache.
    pub decode_ms_per_token: f64,
    pub threads: usize,
}

pub fn run(
    config: &ArAeConfig,
    batch_size: usize,
    joints: usize,
    steps: usize,
    shards: usize,
) -> BenchReport {
    let device = Device::flex().autodiff();
    device.seed(0);
    let examples: Vec<Example> = (0..batch_size)
        .map(|v| Example::new(&bench_skeleton(joints, v), ORDERING, config.quantizer()))
        .collect();
    let batch = Batch::shards(&examples, shards, config.vocab(), config.frequency_bands, &device);
    let tokens_per_step: usize = batch.iter().map(|b| b.target_count).sum();
    let mut model = ArAe::new(config, &device);
    let parameters = model.num_params();
    let mut optimizer =
        AdamW::new(AdamWSettings { beta1: 0.9, beta2: 0.99, epsilon: 1e-8, weight_decay: 0.01 });
    let mut times = Vec::new();
    for i in 0..steps + 2 {
        let start = Instant::now();
        let (m, _, _) = train_step(model, &mut optimizer, &batch, 1e-4, 1.0);
        model = m;
        if i >= 2 {
            times.push(start.elapsed().as_secs_f64());
        }
    }
    times.sort_by(f64::total_cmp);
    let step_seconds = times[times.len() / 2];

    let inference = model.valid();
    let cpu = Device::flex();
    let one = Batch::new(&examples[..1], config.vocab(), config.frequency_bands, &cpu);
    let latent = inference.encode(one.features, one.padding);
    // Unconstrained greedy decoding of an untrained-for-this model may stop early; the grammar
    // with a fixed joint cap makes every run decode the same number of tokens.
    let options = DecodeOptions { min_joints: joints, ..DecodeOptions::greedy(joints) };
    let mut per_token = Vec::new();
    for _ in 0..3 {
        let start = Instant::now();
        let tokens = decode(&inference, latent.clone(), config.vocab(), &options);
        let n = tokens[0].len().max(1);
        per_token.push(start.elapsed().as_secs_f64() * 1000.0 / n as f64);
    }
    per_token.sort_by(f64::total_cmp);
    BenchReport {
        parameters,
        batch_size,
        joints,
        tokens_per_step,
        shards: batch.len(),
        step_seconds,
        train_tokens_per_second: tokens_per_step as f64 / step_seconds,
        decode_ms_per_token: per_token[1],
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    }
}

/// What [`denoiser`] measured.
#[derive(Clone, Debug, Serialize)]
pub struct DenoiserBench {
    pub parameters: usize,
    pub batch_size: usize,
    /// Median seconds of a training step on a fixed batch (no data generation).
    pub step_seconds: f64,
    /// Training examples drawn per second (generated shapes meshed, posed, sampled).
    pub examples_per_second: f64,
}

/// Training steps of the denoiser of `run` on a fixed batch of generated shapes with random
/// latents (after 2 warm-up steps; median of `steps`), and how fast examples are generated.
pub fn denoiser(run: &crate::rig::RigRunConfig, steps: usize) -> DenoiserBench {
    use armo_nn::diffusion::gaussian;
    use armo_nn::{Denoiser, DiffusionBatch, PointCloud, Schedule};
    use burn::tensor::{Tensor, TensorData};

    let config = &run.model;
    let data =
        crate::rig::RigTrainingSet::new(run.data.clone(), config.sampling(), Default::default(), Vec::new());
    let b = run.train.batch_size;
    let start = Instant::now();
    let examples = data.batch(run.train.seed, 1, b);
    let examples_per_second = b as f64 / start.elapsed().as_secs_f64();
    let device = Device::flex().autodiff();
    device.seed(0);
    let schedule = Schedule::cosine(config.timesteps);
    let size = b.div_ceil(run.train.parallel_shards.max(1));
    let shards: Vec<DiffusionBatch> = examples
        .chunks(size)
        .enumerate()
        .map(|(i, chunk)| {
            let clouds: Vec<&PointCloud> = chunk.iter().map(|e| &e.cloud).collect();
            let n = chunk.len();
            let dims = [n, config.latent_tokens, config.latent_channels];
            DiffusionBatch {
                points: armo_nn::points::point_batch(&clouds, config.point_features(), &device),
                latents: gaussian(dims, i as u64, &device),
                noise: gaussian(dims, 100 + i as u64, &device),
                times: (0..n).map(|k| 1 + (k * 37) % config.timesteps).collect(),
                dropped: Tensor::from_data(TensorData::new(vec![0.0f32; n], [n, 1, 1]), &device),
            }
        })
        .collect();
    let mut model = Denoiser::new(config, &device);
    let parameters = model.num_params();
    let mut optimizer =
        AdamW::new(AdamWSettings { beta1: 0.9, beta2: 0.99, epsilon: 1e-8, weight_decay: 0.01 });
    let mut times = Vec::new();
    for i in 0..steps.max(1) + 2 {
        let start = Instant::now();
        let (m, _, _) = crate::train::optimization_step(
            model,
            &mut optimizer,
            &shards,
            b,
            |d, s| d.loss_sum(s, &schedule),
            1e-4,
            1.0,
        );
        model = m;
        if i >= 2 {
            times.push(start.elapsed().as_secs_f64());
        }
    }
    times.sort_by(f64::total_cmp);
    DenoiserBench { parameters, batch_size: b, step_seconds: times[times.len() / 2], examples_per_second }
}
