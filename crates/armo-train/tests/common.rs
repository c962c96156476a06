//! A tiny run for tests: trains in seconds on two cores.

use armo_nn::ArAeConfig;
use armo_train::{
    DataConfig, Quiet, RunConfig, TrainConfig, TrainError, TrainJob, TrainSummary, TrainingSet,
};

#[allow(dead_code)]
pub fn tiny_run(steps: u64) -> RunConfig {
    RunConfig {
        model: ArAeConfig::tiny(),
        data: DataConfig {
            real_fraction: 0.0,
            balance: Default::default(),
            pose_probability: 0.5,
            pose_max_degrees: 20.0,
            max_joints: 16,
            // Steps 1–2, 3–4, 5–6 are drawn together; the resume test stops at 3, mid-group.
            length_grouping: 2,
            axis_shrink: 0.3,
            mirror_probability: 0.5,
            joint_jitter: 0.005,
            rigs: armo_synth::RigDensity::Dense,
        },
        train: TrainConfig {
            seed: 7,
            steps,
            batch_size: 4,
            learning_rate: 3e-3,
            warmup_steps: 2,
            min_learning_rate: 1e-4,
            weight_decay: 0.01,
            beta1: 0.9,
            beta2: 0.99,
            clip_norm: 1.0,
            log_every: 1,
            validate_every: 1000,
            checkpoint_every: 3,
            validation_skeletons: 0,
            parallel_shards: 2,
            init_from: None,
            grown_learning_rate_scale: 1.0,
        },
    }
}

/// Every float parameter's values in a weights file, by path.
#[allow(dead_code)]
pub fn parameters(config: &ArAeConfig, weights: &std::path::Path) -> Vec<(String, Vec<f32>)> {
    let model = armo_nn::load_weights(config, weights, &burn::tensor::Device::flex()).unwrap();
    let mut out = Vec::new();
    armo_nn::optim::visit_parameters(&model, |path, values| {
        out.push((path.to_string(), values.into_data().try_to_vec().unwrap()));
    });
    out
}

/// Trains `run` in `out` with no validation sets and no progress output.
#[allow(dead_code)]
pub fn train(
    run: &RunConfig,
    data: &TrainingSet,
    out: &std::path::Path,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<TrainSummary, TrainError> {
    armo_train::train(&TrainJob { run, data, validation: &[], out, resume, stop_after }, &Quiet)
}

/// The (step, learning rate, loss) columns of a run's log.
#[allow(dead_code)]
pub fn losses(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("log.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(","))
        .collect()
}
