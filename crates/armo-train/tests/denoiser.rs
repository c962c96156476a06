//! A tiny denoiser learns a handful of latents from their shapes, and its DDIM sampler is
//! deterministic per seed.

use armo_core::Vec3;
use armo_nn::diffusion::{gaussian, sample};
use armo_nn::points::point_batch;
use armo_nn::{
    AdamW, AdamWSettings, ArAeConfig, Denoiser, DenoiserConfig, DiffusionBatch, PointCloud, SamplerOptions,
    Schedule,
};
use armo_train::optimization_step;
use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Shape k: points on a box whose size and place differ per k.
fn shape(k: usize, points: usize) -> PointCloud {
    let mut rng = StdRng::seed_from_u64(k as u64);
    let centre = Vec3::new(0.4 * k as f32 - 0.6, 0.2 * (k % 2) as f32, -0.1 * k as f32);
    let size = Vec3::new(0.2 + 0.1 * k as f32, 0.3, 0.15);
    let positions = (0..points)
        .map(|_| {
            centre
                + size
                    * Vec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                    )
        })
        .collect();
    PointCloud { positions, normals: vec![Vec3::Y; points], depths: None }
}

fn config() -> DenoiserConfig {
    DenoiserConfig { condition_dropout: 0.0, ..DenoiserConfig::tiny(&ArAeConfig::tiny()) }
}

fn mean_square(a: Tensor<3>, b: Tensor<3>) -> f32 {
    (a - b).powi_scalar(2).mean().into_scalar::<f32>()
}

#[test]
fn a_tiny_denoiser_learns_four_latents_from_their_shapes() {
    let config = config();
    let (m, c) = (config.latent_tokens, config.latent_channels);
    let device = Device::flex().autodiff();
    device.seed(5);
    let shapes: Vec<PointCloud> = (0..4).map(|k| shape(k, config.points)).collect();
    let clouds: Vec<&PointCloud> = shapes.iter().collect();
    let targets = gaussian([4, m, c], 9, &Device::flex());
    let schedule = Schedule::cosine(config.timesteps);
    let mut model = Denoiser::new(&config, &device);
    let mut optimizer =
        AdamW::new(AdamWSettings { beta1: 0.9, beta2: 0.99, epsilon: 1e-8, weight_decay: 0.0 });
    let mut rng = StdRng::seed_from_u64(1);
    let (mut first, mut last) = (None, 0.0);
    for step in 0..600u64 {
        let batch = DiffusionBatch {
            points: point_batch(&clouds, config.point_features(), &device),
            latents: Tensor::from_data(targets.clone().into_data(), &device),
            noise: gaussian([4, m, c], 1000 + step, &device),
            times: (0..4).map(|_| rng.random_range(1..=config.timesteps)).collect(),
            dropped: Tensor::from_data(TensorData::new(vec![0.0f32; 4], [4, 1, 1]), &device),
        };
        let (updated, loss, _) =
            optimization_step(model, &mut optimizer, &[batch], 4, |d, b| d.loss_sum(b, &schedule), 3e-3, 1.0);
        model = updated;
        first.get_or_insert(loss);
        last = loss;
    }
    let first = first.unwrap();
    assert!(last < first / 4.0, "loss {first} → {last}");
    let model = model.valid();
    let cpu = Device::flex();
    let shape_tokens = model.shape_tokens(point_batch(&clouds, config.point_features(), &cpu));
    let options = SamplerOptions { steps: 20, guidance: 1.0, seed: 3 };
    let sampled = sample(&model, shape_tokens, [m, c], &schedule, &options);
    let error = mean_square(sampled.clone(), targets.clone());
    // Each target is unit Gaussian noise: a denoiser that ignored the shapes would be off by ≈ 1
    // (the mean) to 2 (another sample) per coordinate.
    assert!(error < 0.25, "sampled latents are {error} from their targets");
    // Each shape gets its own latent, not the others'.
    let swapped = Tensor::cat(
        vec![targets.clone().slice([1..4, 0..m, 0..c]), targets.clone().slice([0..1, 0..m, 0..c])],
        0,
    );
    assert!(mean_square(sampled, swapped) > 4.0 * error);
}

#[test]
fn sampling_is_deterministic_per_seed() {
    let config = config();
    let device = Device::flex();
    device.seed(2);
    let model = Denoiser::new(&config, &device);
    let schedule = Schedule::cosine(config.timesteps);
    let cloud = shape(1, config.points);
    let tokens = || model.shape_tokens(point_batch(&[&cloud], config.point_features(), &device));
    let draw = |seed, guidance| {
        let options = SamplerOptions { steps: 8, guidance, seed };
        sample(&model, tokens(), [config.latent_tokens, config.latent_channels], &schedule, &options)
            .into_data()
            .try_to_vec::<f32>()
            .unwrap()
    };
    assert_eq!(draw(4, 1.0), draw(4, 1.0));
    assert_eq!(draw(4, 2.5), draw(4, 2.5));
    assert_ne!(draw(4, 1.0), draw(5, 1.0));
    assert_ne!(draw(4, 1.0), draw(4, 2.5), "guidance changes the result");
}

#[test]
fn the_schedule_runs_from_clean_to_noise() {
    let schedule = Schedule::cosine(1000);
    assert_eq!(schedule.alpha_bar(0), 1.0);
    assert!(schedule.alpha_bar(1) > 0.999);
    assert!(schedule.alpha_bar(1000) < 1e-4);
    assert!((1..=1000).all(|t| schedule.alpha_bar(t) < schedule.alpha_bar(t - 1)));
    let steps = schedule.sampling_steps(25);
    assert_eq!(steps.len(), 25);
    assert_eq!(steps[0], 1000);
    assert!(steps.windows(2).all(|w| w[0] > w[1]) && *steps.last().unwrap() >= 1);
}
