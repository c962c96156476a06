//! Latent diffusion (paper §4.2, Fig. 3b): a DDPM over normalised ArAE latents, conditioned on
//! the mesh's shape tokens, and its DDIM sampler with classifier-free guidance.
//!
//! The denoiser predicts v = √ᾱ·ε − √(1−ᾱ)·x₀ (Salimans & Ho's parameterisation: well scaled at
//! every noise level, so a few DDIM steps suffice) under a cosine schedule.

use burn::module::{Module, Param};
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::config::DenoiserConfig;
use crate::nn::{Block, CrossBlock, draw_parameters};
use crate::points::PointEncoder;

/// ᾱ(t) of the cosine schedule (Nichol & Dhariwal 2021) for t = 0..=T; ᾱ(0) = 1.
#[derive(Clone, Debug)]
pub struct Schedule {
    alpha_bar: Vec<f64>,
}

impl Schedule {
    pub fn cosine(timesteps: usize) -> Self {
        let s = 0.008;
        let f = |t: usize| {
            (((t as f64 / timesteps as f64) + s) / (1.0 + s) * std::f64::consts::FRAC_PI_2).cos().powi(2)
        };
        let mut alpha_bar = vec![1.0];
        for t in 1..=timesteps {
            // β ≤ 0.999 keeps the last steps finite.
            let beta = (1.0 - f(t) / f(t - 1)).min(0.999);
            alpha_bar.push(alpha_bar[t - 1] * (1.0 - beta));
        }
        Self { alpha_bar }
    }

    pub fn timesteps(&self) -> usize {
        self.alpha_bar.len() - 1
    }

    pub fn alpha_bar(&self, t: usize) -> f64 {
        self.alpha_bar[t.min(self.timesteps())]
    }

    /// `steps` timesteps from T down to 1, evenly spaced (DDIM's sub-sequence).
    pub fn sampling_steps(&self, steps: usize) -> Vec<usize> {
        let t = self.timesteps();
        let steps = steps.clamp(1, t);
        let mut out: Vec<usize> =
            (0..steps).map(|i| t - ((i as f64 * t as f64 / steps as f64).round() as usize)).collect();
        out.dedup();
        out
    }
}

/// Per-channel mean and standard deviation of the ArAE latents, so the diffusion runs on
/// unit-scale data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LatentStats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
}

impl LatentStats {
    /// Statistics of latents `[N, M, C]`.
    pub fn measure(latents: &Tensor<3>) -> Self {
        let [n, m, c] = latents.dims();
        let flat = latents.clone().reshape([n * m, c]);
        let mean = flat.clone().mean_dim(0);
        let var = (flat - mean.clone()).powi_scalar(2).mean_dim(0);
        let to_vec = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().expect("f32 latents");
        let std = to_vec(var.sqrt()).into_iter().map(|s| s.max(1e-4)).collect();
        Self { mean: to_vec(mean), std }
    }

    fn tensors(&self, device: &Device) -> (Tensor<3>, Tensor<3>) {
        let c = self.mean.len();
        let t = |v: &Vec<f32>| Tensor::<3>::from_data(TensorData::new(v.clone(), [1, 1, c]), device);
        (t(&self.mean), t(&self.std))
    }

    pub fn normalize(&self, latent: Tensor<3>) -> Tensor<3> {
        let dims = latent.dims();
        let (mean, std) = self.tensors(&latent.device());
        (latent - mean.expand(dims)) / std.expand(dims)
    }

    pub fn denormalize(&self, x: Tensor<3>) -> Tensor<3> {
        let dims = x.dims();
        let (mean, std) = self.tensors(&x.device());
        x * std.expand(dims) + mean.expand(dims)
    }
}

/// One denoiser layer: the latent tokens attend to each other, then to the shape.
#[derive(Module, Debug)]
pub struct DenoiserLayer {
    attend: Block,
    look: CrossBlock,
}

/// Point encoder + denoiser: predicts v for a noisy latent, a timestep and a mesh's points.
#[derive(Module, Debug)]
pub struct Denoiser {
    shape: PointEncoder,
    /// The shape tokens of "no mesh": what condition dropout trains, and what guidance
    /// contrasts with.
    no_shape: Param<Tensor<2>>,
    input: Linear,
    position: Param<Tensor<2>>,
    time_hidden: Linear,
    time_out: Linear,
    layers: Vec<DenoiserLayer>,
    norm_out: LayerNorm,
    output: Linear,
    d_model: usize,
}

/// The tensors of one training batch of the denoiser.
#[derive(Clone, Debug)]
pub struct DiffusionBatch {
    /// `[B, N, F]` point features.
    pub points: Tensor<3>,
    /// `[B, M, C]` normalised clean latents x₀.
    pub latents: Tensor<3>,
    /// `[B, M, C]` the noise ε added.
    pub noise: Tensor<3>,
    /// Each example's timestep in 1..=T.
    pub times: Vec<usize>,
    /// `[B, 1, 1]` 1 where the example's shape is dropped (classifier-free guidance).
    pub dropped: Tensor<3>,
}

impl DiffusionBatch {
    pub fn examples(&self) -> usize {
        self.times.len()
    }
}

impl Denoiser {
    pub fn new(config: &DenoiserConfig, device: &Device) -> Self {
        let d = config.d_model;
        let small = burn::module::Initializer::Normal { mean: 0.0, std: 0.02 };
        let model = Self {
            shape: PointEncoder::new(
                config.point_features(),
                d,
                config.heads,
                config.point_tokens,
                config.point_layers,
                config.mlp_ratio,
                device,
            ),
            no_shape: small.init([config.point_tokens, d], device),
            input: LinearConfig::new(config.latent_channels, d).init(device),
            position: small.init([config.latent_tokens, d], device),
            time_hidden: LinearConfig::new(d, d).init(device),
            time_out: LinearConfig::new(d, d).init(device),
            layers: (0..config.layers)
                .map(|_| DenoiserLayer {
                    attend: Block::new(d, config.heads, config.mlp_ratio, device),
                    look: CrossBlock::new(d, config.heads, config.mlp_ratio, device),
                })
                .collect(),
            norm_out: LayerNormConfig::new(d).init(device),
            output: LinearConfig::new(d, config.latent_channels).init(device),
            d_model: d,
        };
        draw_parameters(&model);
        model
    }

    /// Shape tokens `[B, Q, D]` of point features `[B, N, F]`.
    pub fn shape_tokens(&self, points: Tensor<3>) -> Tensor<3> {
        self.shape.forward(points)
    }

    /// The "no mesh" shape tokens for a batch of `b`.
    pub fn no_shape(&self, b: usize) -> Tensor<3> {
        let [q, d] = self.no_shape.dims();
        self.no_shape.val().reshape([1, q, d]).repeat_dim(0, b)
    }

    /// Sinusoidal embedding of each timestep, through a small MLP: `[B, 1, D]`.
    fn time_embedding(&self, times: &[usize], device: &Device) -> Tensor<3> {
        let d = self.d_model;
        let half = d / 2;
        let mut data = Vec::with_capacity(times.len() * d);
        for &t in times {
            for i in 0..d {
                let k = i % half.max(1);
                let freq = (-(10_000f64.ln()) * k as f64 / half.max(1) as f64).exp();
                let a = t as f64 * freq;
                data.push(if i < half { a.sin() } else { a.cos() } as f32);
            }
        }
        let e = Tensor::<3>::from_data(TensorData::new(data, [times.len(), 1, d]), device);
        self.time_out.forward(armo_kernels::gelu(self.time_hidden.forward(e)))
    }

    /// v predicted for noisy latents `x` `[B, M, C]` at `times`, given shape tokens `[B, Q, D]`.
    pub fn forward(&self, x: Tensor<3>, times: &[usize], shape: Tensor<3>) -> Tensor<3> {
        let [b, m, _] = x.dims();
        let d = self.d_model;
        let time = self.time_embedding(times, &x.device());
        let tokens = self.input.forward(x)
            + self.position.val().reshape([1, m, d]).expand([b, m, d])
            + time.clone().expand([b, m, d]);
        // The time also rides along as a token of its own, which every latent token can read.
        let mut h = Tensor::cat(vec![time, tokens], 1);
        for layer in &self.layers {
            h = layer.attend.forward(h, false);
            h = layer.look.forward(h, shape.clone(), None);
        }
        self.output.forward(self.norm_out.forward(h.slice([0..b, 1..m + 1, 0..d])))
    }

    /// Squared error of the v prediction, averaged over each example's latent and summed over
    /// the examples.
    pub fn loss_sum(&self, batch: &DiffusionBatch, schedule: &Schedule) -> Tensor<1> {
        let [b, m, c] = batch.latents.dims();
        let device = batch.latents.device();
        let column = |f: &dyn Fn(f64) -> f64| {
            let values: Vec<f32> = batch.times.iter().map(|&t| f(schedule.alpha_bar(t)) as f32).collect();
            Tensor::<3>::from_data(TensorData::new(values, [b, 1, 1]), &device).expand([b, m, c])
        };
        let (signal, noise_level) = (column(&|a| a.sqrt()), column(&|a| (1.0 - a).sqrt()));
        let x0 = batch.latents.clone();
        let eps = batch.noise.clone();
        let noisy = signal.clone() * x0.clone() + noise_level.clone() * eps.clone();
        let v = signal * eps - noise_level * x0;
        let shape = self.shape_tokens(batch.points.clone());
        let [_, q, d] = shape.dims();
        let drop = batch.dropped.clone().expand([b, q, d]);
        let condition = shape * (drop.clone().neg() + 1.0) + self.no_shape(b) * drop;
        let predicted = self.forward(noisy, &batch.times, condition);
        (predicted - v).powi_scalar(2).sum() / (m * c) as f64
    }
}

/// How latents are drawn from the denoiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplerOptions {
    /// DDIM steps (1 to T).
    pub steps: usize,
    /// Classifier-free guidance scale w: 1 = the conditional model alone, > 1 pushes away from
    /// the unconditional one.
    pub guidance: f32,
    pub seed: u64,
}

impl Default for SamplerOptions {
    fn default() -> Self {
        Self { steps: 25, guidance: 1.0, seed: 0 }
    }
}

/// Gaussian noise `[B, M, C]` from `seed`.
pub fn gaussian(dims: [usize; 3], seed: u64, device: &Device) -> Tensor<3> {
    let mut rng = StdRng::seed_from_u64(seed);
    let data: Vec<f32> = (0..dims.iter().product()).map(|_| StandardNormal.sample(&mut rng)).collect();
    Tensor::from_data(TensorData::new(data, dims), device)
}

/// Deterministic DDIM (η = 0) from Gaussian noise to normalised latents `[B, M, C]`, one per row of
/// `shape` (shape tokens `[B, Q, D]`). The same shape, options and seed give the same latents.
pub fn sample(
    denoiser: &Denoiser,
    shape: Tensor<3>,
    latent: [usize; 2],
    schedule: &Schedule,
    options: &SamplerOptions,
) -> Tensor<3> {
    let [b, _, _] = shape.dims();
    let device = shape.device();
    let dims = [b, latent[0], latent[1]];
    let mut x = gaussian(dims, options.seed, &device);
    let guided = (options.guidance - 1.0).abs() > 1e-6;
    let condition = if guided { Tensor::cat(vec![shape, denoiser.no_shape(b)], 0) } else { shape };
    let steps = schedule.sampling_steps(options.steps);
    let mut x0 = x.clone();
    for (i, &t) in steps.iter().enumerate() {
        let v = if guided {
            let both = denoiser.forward(
                Tensor::cat(vec![x.clone(), x.clone()], 0),
                &vec![t; 2 * b],
                condition.clone(),
            );
            let with = both.clone().slice([0..b, 0..dims[1], 0..dims[2]]);
            let without = both.slice([b..2 * b, 0..dims[1], 0..dims[2]]);
            without.clone() + (with - without) * options.guidance as f64
        } else {
            denoiser.forward(x.clone(), &vec![t; b], condition.clone())
        };
        let a = schedule.alpha_bar(t);
        let (sa, sn) = (a.sqrt(), (1.0 - a).sqrt());
        x0 = x.clone() * sa - v.clone() * sn;
        let eps = x.clone() * sn + v * sa;
        let previous = steps.get(i + 1).map_or(1.0, |&p| schedule.alpha_bar(p));
        x = x0.clone() * previous.sqrt() + eps * (1.0 - previous).sqrt();
    }
    x0
}
