//! The training loop every armo network uses: deterministic batches, AdamW with warm-up + cosine
//! and global-norm clipping, a sharded optimisation step, periodic validation, checkpoints with
//! exact resume ([`crate::run_dir`]).

use std::path::Path;
use std::time::Instant;

use armo_nn::{AdamW, AdamWSettings, ArAe, Batch, DecodeOptions, load_weights};
use burn::module::{Module, ModuleMapper, Param};
use burn::optim::{GradientsAccumulator, GradientsParams};
use burn::store::ModuleSnapshot;
use burn::tensor::{Device, Tensor};
use rayon::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::TrainError;
use crate::config::{RunConfig, TrainConfig};
use crate::run_dir::{
    RunDir, TrainState, WEIGHTS, append, load_checkpoint, record_validation, recover_checkpoint,
    save_checkpoint, save_weights, truncate_logs, write_file, write_plot,
};
use crate::training_set::TrainingSet;
use crate::validation::{ValidationScore, ValidationSet, validate};

/// Learning rate at `step` (1-based): linear warm-up, then cosine decay to the minimum.
pub fn learning_rate(config: &TrainConfig, step: u64) -> f64 {
    if step <= config.warmup_steps {
        return config.learning_rate * step as f64 / config.warmup_steps.max(1) as f64;
    }
    let span = config.steps.saturating_sub(config.warmup_steps).max(1) as f64;
    let t = ((step - config.warmup_steps) as f64 / span).min(1.0);
    config.min_learning_rate
        + 0.5 * (config.learning_rate - config.min_learning_rate) * (1.0 + (std::f64::consts::PI * t).cos())
}

/// Per-step progress for a progress bar.
pub trait Progress {
    fn start(&self, first_step: u64, last_step: u64);
    fn step(&self, step: u64, loss: f64);
    fn message(&self, text: &str);
}

/// A progress sink that ignores everything (tests, library use).
pub struct Quiet;

impl Progress for Quiet {
    fn start(&self, _: u64, _: u64) {}
    fn step(&self, _: u64, _: f64) {}
    fn message(&self, _: &str) {}
}

/// What a finished (or paused) run reports.
#[derive(Clone, Debug, Serialize)]
pub struct TrainSummary {
    pub step: u64,
    pub seconds: f64,
    /// Units trained on (tokens for the ArAE, examples for the denoiser), summed over sessions.
    pub tokens: u64,
    pub last_loss: f64,
    pub validation: Vec<ValidationScore>,
}

/// One kind of network as the loop sees it: its config, how a model is made and loaded, its
/// batches, its loss and its validation. [`train_task`] does the rest (schedule, sharded step,
/// logs, checkpoints, resume) the same way for every kind.
pub trait Task: Sync {
    /// The network, on the autodiff device while training.
    type Model: Module + ModuleSnapshot + Clone + Send + Sync;
    /// The tensors of one part of a step's batch.
    type Shard: Send + Sync;
    /// The whole run config, written to `config.json`; a resume must pass the same one.
    type Config: Serialize + DeserializeOwned + PartialEq;

    fn config(&self) -> &Self::Config;
    fn train_config(&self) -> &TrainConfig;
    /// What a unit of [`Task::units`] is, for the log's throughput column.
    fn unit(&self) -> &'static str;
    /// The model a new run starts from without `train.init_from` (drawn from the device's seed,
    /// or built on a trained part).
    fn new_model(&self, device: &Device, progress: &dyn Progress) -> Result<Self::Model, TrainError>;
    fn load_model(&self, weights: &Path, device: &Device) -> Result<Self::Model, TrainError>;
    /// The model a run starts from with `train.init_from` (its `weights`), and the paths of the
    /// parameters it grew (not in `weights`): by default exactly that run's, none grown; a task
    /// whose networks can grow may start a larger one from them.
    fn init_model(&self, weights: &Path, device: &Device) -> Result<(Self::Model, Vec<String>), TrainError> {
        Ok((self.load_model(weights, device)?, Vec::new()))
    }
    /// Checks that the run of `train.init_from` holds this task's kind of network, before its
    /// weights are loaded (a mismatch of shapes is caught by the loading anyway).
    fn check_init_from(&self, _from: &RunDir) -> Result<(), TrainError> {
        Ok(())
    }
    /// Writes what a new run folder needs besides the config (e.g. the frozen networks it uses).
    fn prepare(&self, _dir: &RunDir) -> Result<(), TrainError> {
        Ok(())
    }
    /// The batch of `step`, split into `train.parallel_shards` shards.
    fn shards(&self, step: u64, device: &Device) -> Vec<Self::Shard>;
    /// Units of a shard: the loss is averaged over them.
    fn units(&self, shard: &Self::Shard) -> usize;
    /// The loss summed over the shard's units.
    fn loss_sum(&self, model: &Self::Model, shard: &Self::Shard) -> Tensor<1>;
    /// Held-out scores of `model` (on the inference device).
    fn validate(&self, model: &Self::Model) -> Vec<ValidationScore>;
}

/// One call of [`train`]: what to train, on what, where, and how far.
pub struct TrainJob<'a> {
    pub run: &'a RunConfig,
    pub data: &'a TrainingSet,
    pub validation: &'a [ValidationSet],
    /// The run folder.
    pub out: &'a Path,
    /// Continue the run in `out` from its checkpoint (one killed before its first checkpoint
    /// starts over); without, `out` must not hold a checkpointed run yet.
    pub resume: bool,
    /// End this call at this step (a checkpoint is written), so long runs can be split across
    /// sessions.
    pub stop_after: Option<u64>,
}

/// Where and how far a call of [`train_task`] trains.
#[derive(Clone, Copy)]
pub struct RunPlan<'a> {
    pub out: &'a Path,
    pub resume: bool,
    pub stop_after: Option<u64>,
}

/// The ArAE as a [`Task`].
struct ArAeTask<'a> {
    run: &'a RunConfig,
    data: &'a TrainingSet,
    validation: &'a [ValidationSet],
}

impl Task for ArAeTask<'_> {
    type Model = ArAe;
    type Shard = Batch;
    type Config = RunConfig;

    fn config(&self) -> &RunConfig {
        self.run
    }
    fn train_config(&self) -> &TrainConfig {
        &self.run.train
    }
    fn unit(&self) -> &'static str {
        "tokens"
    }
    fn new_model(&self, device: &Device, _: &dyn Progress) -> Result<ArAe, TrainError> {
        Ok(ArAe::new(&self.run.model, device))
    }
    fn check_init_from(&self, from: &RunDir) -> Result<(), TrainError> {
        if RunConfig::load(&from.config())?.model != self.run.model {
            return Err(TrainError::Config(format!(
                "train.init_from {}: that run's model config differs from this one's",
                from.root.display()
            )));
        }
        Ok(())
    }
    fn load_model(&self, weights: &Path, device: &Device) -> Result<ArAe, TrainError> {
        Ok(load_weights(&self.run.model, weights, device)?)
    }
    fn shards(&self, step: u64, device: &Device) -> Vec<Batch> {
        let tc = &self.run.train;
        let examples = self.data.batch(tc.seed, step, tc.batch_size);
        Batch::shards(
            &examples,
            tc.parallel_shards,
            self.run.model.vocab(),
            self.run.model.frequency_bands,
            device,
        )
    }
    fn units(&self, shard: &Batch) -> usize {
        shard.target_count
    }
    fn loss_sum(&self, model: &ArAe, shard: &Batch) -> Tensor<1> {
        model.loss_sum(shard)
    }
    fn validate(&self, model: &ArAe) -> Vec<ValidationScore> {
        validate(model, &self.run.model, self.validation, &DecodeOptions::greedy(self.run.model.max_joints))
    }
}

/// Trains (or resumes) the ArAE of `job.run` in `job.out`.
pub fn train(job: &TrainJob, progress: &dyn Progress) -> Result<TrainSummary, TrainError> {
    let task = ArAeTask { run: job.run, data: job.data, validation: job.validation };
    train_task(&task, RunPlan { out: job.out, resume: job.resume, stop_after: job.stop_after }, progress)
}

/// Trains (or resumes) `task` in the run folder of `plan`.
pub fn train_task<T: Task>(
    task: &T,
    plan: RunPlan,
    progress: &dyn Progress,
) -> Result<TrainSummary, TrainError> {
    let dir = RunDir::new(plan.out);
    let device = Device::flex().autodiff();
    let tc = task.train_config();
    let (mut model, mut optimizer, mut state) = open_run(task, &dir, plan.resume, &device, progress)?;
    let last = plan.stop_after.unwrap_or(tc.steps).min(tc.steps);
    progress.start(state.step, last);
    let first_step = state.step;
    let mut last_loss = f64::NAN;
    let mut validation_scores = Vec::new();
    let mut window = (Instant::now(), 0u64);
    let session_start = Instant::now();
    let seconds_before = state.seconds;
    while state.step < last {
        let step = state.step + 1;
        let shards = task.shards(step, &device);
        let units: usize = shards.iter().map(|s| task.units(s)).sum();
        let lr = learning_rate(tc, step);
        let (updated, loss_value, grad_norm) = optimization_step(
            model,
            &mut optimizer,
            &shards,
            units,
            |m, s| task.loss_sum(m, s),
            lr,
            tc.clip_norm,
        );
        model = updated;
        if !loss_value.is_finite() {
            return Err(TrainError::Diverged { step, loss: loss_value });
        }
        state.step = step;
        state.tokens += units as u64;
        window.1 += units as u64;
        last_loss = loss_value;
        progress.step(step, loss_value);
        if step.is_multiple_of(tc.log_every) || step == last {
            let rate = window.1 as f64 / window.0.elapsed().as_secs_f64().max(1e-9);
            let seconds = seconds_before + session_start.elapsed().as_secs_f64();
            append(
                &dir.log(),
                &format!("{step},{lr:.6e},{loss_value:.5},{grad_norm:.4},{rate:.1},{seconds:.1}\n"),
            )?;
            window = (Instant::now(), 0);
        }
        if step.is_multiple_of(tc.validate_every) || step == tc.steps {
            validation_scores = task.validate(&model.valid());
            record_validation(&dir, step, &validation_scores, progress)?;
        }
        if step.is_multiple_of(tc.checkpoint_every) || step == last {
            state.seconds = seconds_before + session_start.elapsed().as_secs_f64();
            save_checkpoint(&dir, &model, &optimizer, &state)?;
        }
    }
    state.seconds = seconds_before + session_start.elapsed().as_secs_f64();
    // A finished run resumed again keeps its final weights file as it is.
    if state.step == tc.steps && (state.step > first_step || !dir.weights().exists()) {
        save_weights(&model.valid(), &dir.weights())?;
    }
    write_plot(&dir)?;
    Ok(TrainSummary {
        step: state.step,
        seconds: state.seconds,
        tokens: state.tokens,
        last_loss,
        validation: validation_scores,
    })
}

/// The model, optimizer and step a call of [`train_task`] starts from: the checkpoint in `dir`
/// (whose config must be the task's) with `resume`, else a fresh model in a new run folder.
fn open_run<T: Task>(
    task: &T,
    dir: &RunDir,
    resume: bool,
    device: &Device,
    progress: &dyn Progress,
) -> Result<(T::Model, AdamW, TrainState), TrainError> {
    let tc = task.train_config();
    let settings =
        AdamWSettings { beta1: tc.beta1, beta2: tc.beta2, epsilon: 1e-8, weight_decay: tc.weight_decay };
    let out = &dir.root;
    let started = dir.config().exists();
    if started && resume {
        let path = dir.config();
        let text = std::fs::read_to_string(&path).map_err(|e| TrainError::io(&path, e))?;
        let saved: Option<T::Config> = serde_json::from_str(&text).ok();
        if saved.as_ref() != Some(task.config()) {
            return Err(TrainError::Config(format!(
                "{}: the run was started with another config; resume with the same one",
                path.display()
            )));
        }
    }
    let has_checkpoint = started && recover_checkpoint(dir, progress)?;
    // Starting over is only safe where nothing of value exists: no checkpoint, no final weights,
    // no checkpoint folder without a config.
    if !has_checkpoint && (dir.weights().exists() || dir.checkpoint().exists()) {
        return Err(TrainError::Config(format!(
            "{} holds a run's weights or checkpoint but no resumable checkpoint with its config; \
             it is left as it is: choose another --out",
            out.display()
        )));
    }
    if has_checkpoint && !resume {
        return Err(TrainError::Config(format!(
            "{} already holds a run: pass --resume to continue it, or choose another --out",
            out.display()
        )));
    }
    if has_checkpoint {
        let (state, optimizer) = load_checkpoint(dir, tc, settings, device)?;
        let model = task.load_model(&dir.checkpoint().join(WEIGHTS), device)?;
        truncate_logs(dir, state.step)?;
        progress.message(&format!("resuming {} at step {}", out.display(), state.step));
        return Ok((model, optimizer, state));
    }
    // Nothing to lose: a run killed before its first checkpoint starts again from step 0.
    if started {
        progress.message(&format!(
            "{}: the run there stopped before its first checkpoint; starting it again",
            out.display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| TrainError::io(out, e))?;
    task.prepare(dir)?;
    let config = serde_json::to_string_pretty(task.config()).expect("config serialises");
    write_file(&dir.config(), config.as_bytes())?;
    let unit = task.unit();
    write_file(
        &dir.log(),
        format!("step,learning_rate,loss,grad_norm,{unit}_per_second,seconds\n").as_bytes(),
    )?;
    write_file(&dir.validation_log(), b"step,set,skeletons,cd_j2j,cd_j2j_median,exact,joint_count_error\n")?;
    device.seed(tc.seed);
    let mut optimizer = AdamW::new(settings);
    let model = match &tc.init_from {
        // Fine-tuning: the weights of another run, with a fresh optimizer.
        Some(from) => {
            let from = RunDir::new(Path::new(from));
            task.check_init_from(&from)?;
            let weights = from.latest_weights()?;
            progress.message(&format!("starting from the weights of {}", weights.display()));
            let (model, grown) = task.init_model(&weights, device)?;
            if tc.grown_learning_rate_scale != 1.0 {
                // Saved with the optimizer's moments, so a resume keeps it.
                optimizer.scale_learning_rate(&model, &grown, tc.grown_learning_rate_scale)?;
                progress.message(&format!(
                    "{} grown parameter tensors learn at {}× the rate",
                    grown.len(),
                    tc.grown_learning_rate_scale
                ));
            }
            model
        }
        None => task.new_model(device, progress)?,
    };
    Ok((model, optimizer, TrainState { step: 0, seconds: 0.0, tokens: 0 }))
}

/// One optimisation step of the ArAE on a batch split into `shards` (see [`optimization_step`]).
pub fn train_step(
    model: ArAe,
    optimizer: &mut AdamW,
    shards: &[Batch],
    lr: f64,
    clip_norm: f64,
) -> (ArAe, f64, f64) {
    let units: usize = shards.iter().map(|s| s.target_count).sum();
    optimization_step(model, optimizer, shards, units, |m, s| m.loss_sum(s), lr, clip_norm)
}

/// One optimisation step on a batch split into `shards`, `loss_sum` summing a shard's loss over
/// its units (`units` in all): returns the updated model, the mean loss over all units before the
/// update, and the gradient norm before clipping.
///
/// With several shards each runs its forward and backward pass on its own thread, through its
/// own copy of the parameters: burn's autodiff keeps graphs that share a tensor under one lock,
/// so shards using the same parameters would run their backward passes one after another.
pub fn optimization_step<M, S>(
    model: M,
    optimizer: &mut AdamW,
    shards: &[S],
    units: usize,
    loss_sum: impl Fn(&M, &S) -> Tensor<1> + Sync,
    lr: f64,
    clip_norm: f64,
) -> (M, f64, f64)
where
    M: Module + Clone + Send + Sync,
    S: Sync,
{
    let shard_step = |shard: &S| {
        let replica = if shards.len() == 1 { model.clone() } else { own_leaves(model.clone()) };
        let loss = loss_sum(&replica, shard) / units as f64;
        let value = loss.clone().into_scalar::<f32>() as f64;
        (value, GradientsParams::from_grads(loss.backward(), &replica))
    };
    let results: Vec<(f64, GradientsParams)> = shards.par_iter().map(shard_step).collect();
    let mut accumulator = GradientsAccumulator::<M>::new();
    let mut loss_value = 0.0;
    for (value, grads) in results {
        loss_value += value;
        accumulator.accumulate(&model, grads);
    }
    let (model, grad_norm) = optimizer.step(model, accumulator.grads(), lr, clip_norm);
    (model, loss_value, grad_norm)
}

/// `items` in at most `parts` shards for [`optimization_step`], balanced by length: sorted by
/// `length`, then cut where the costliest shard costs least. A shard pads every example to its
/// longest, so its cost is its size times (`fixed` + its longest `length`), `fixed` being what an
/// example costs whatever its length. Cut in arrival order, each shard would pad to the batch's
/// long tail; sorted, the short examples pad only to each other.
pub fn length_balanced_shards<T>(
    mut items: Vec<T>,
    parts: usize,
    fixed: usize,
    length: impl Fn(&T) -> usize,
) -> Vec<Vec<T>> {
    items.sort_by_key(&length);
    let lengths: Vec<usize> = items.iter().map(&length).collect();
    let n = lengths.len();
    if n == 0 {
        return Vec::new();
    }
    let parts = parts.clamp(1, n);
    // Sorted, a shard's longest example is its last.
    let cost = |from: usize, to: usize| (to - from) * (fixed + lengths[to - 1]);
    // best[p][i]: the least possible cost of the costliest shard when the first i items make p
    // shards; cut[p][i]: where the last of those shards starts.
    let mut best = vec![vec![usize::MAX; n + 1]; parts + 1];
    let mut cut = vec![vec![0; n + 1]; parts + 1];
    best[0][0] = 0;
    for p in 1..=parts {
        for i in p..=n {
            for j in (p - 1)..i {
                let worst = best[p - 1][j].max(cost(j, i));
                if best[p - 1][j] != usize::MAX && worst < best[p][i] {
                    (best[p][i], cut[p][i]) = (worst, j);
                }
            }
        }
    }
    // The last shard ends at n; each one's start, read back from `cut`, is where the one before ends.
    let mut ends = vec![n; parts];
    for p in (1..parts).rev() {
        ends[p - 1] = cut[p + 1][ends[p]];
    }
    let mut items = items.into_iter();
    let mut start = 0;
    let mut shards = Vec::with_capacity(parts);
    for end in ends {
        shards.push(items.by_ref().take(end - start).collect());
        start = end;
    }
    shards
}

/// `model` with each parameter a fresh autodiff leaf (same `ParamId`, same values), so its
/// graph shares no node with another copy's.
fn own_leaves<M: Module>(model: M) -> M {
    struct Detach;
    impl ModuleMapper for Detach {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let (id, tensor, mapper) = param.consume();
            Param::from_mapped_value(id, tensor.detach().require_grad(), mapper)
        }
    }
    model.map(&mut Detach)
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;

    #[test]
    fn warm_up_then_cosine_to_the_minimum() {
        let config: TrainConfig = serde_json::from_value(serde_json::json!({
            "seed": 0, "steps": 110, "batch_size": 1, "learning_rate": 1.0, "warmup_steps": 10,
            "min_learning_rate": 0.1, "weight_decay": 0.0, "beta1": 0.9, "beta2": 0.99, "clip_norm": 1.0,
            "log_every": 1, "validate_every": 1, "checkpoint_every": 1, "validation_skeletons": 0
        }))
        .unwrap();
        assert!((learning_rate(&config, 5) - 0.5).abs() < 1e-12);
        assert!((learning_rate(&config, 10) - 1.0).abs() < 1e-12);
        assert!((learning_rate(&config, 60) - 0.55).abs() < 1e-12, "half way: the mean of max and min");
        assert!((learning_rate(&config, 110) - 0.1).abs() < 1e-12);
        assert!((learning_rate(&config, 500) - 0.1).abs() < 1e-12, "stays at the minimum");
    }

    /// The cost of the costliest shard, as [`length_balanced_shards`] counts it.
    fn worst(shards: &[Vec<usize>], fixed: usize) -> usize {
        shards.iter().map(|s| s.len() * (fixed + s.iter().max().unwrap())).max().unwrap()
    }

    #[test]
    fn a_long_example_gets_a_shard_of_its_own_instead_of_padding_its_half_of_the_batch() {
        let batch = vec![1, 1, 1, 100, 1, 1, 1, 1];
        let shards = length_balanced_shards(batch, 2, 0, |&l| l);
        assert_eq!(shards, vec![vec![1; 7], vec![100]]);
        // When every example costs much besides its length, halves cost least.
        let shards = length_balanced_shards(vec![1, 1, 1, 100, 1, 1, 1, 1], 2, 1000, |&l| l);
        assert_eq!(shards.iter().map(Vec::len).collect::<Vec<_>>(), [4, 4]);
        assert_eq!(shards[1].last(), Some(&100));
    }

    #[test]
    fn shards_hold_every_item_once_and_no_cut_has_a_cheaper_costliest_shard() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let n = rng.random_range(1..9);
            let batch: Vec<usize> = (0..n).map(|_| rng.random_range(1..60)).collect();
            let (parts, fixed) = (rng.random_range(1..4), rng.random_range(0..50));
            let shards = length_balanced_shards(batch.clone(), parts, fixed, |&l| l);
            assert_eq!(shards.len(), parts.min(n));
            assert!(shards.iter().all(|s| !s.is_empty()));
            let all: Vec<usize> = shards.concat();
            let mut sorted = batch.clone();
            sorted.sort();
            assert_eq!(all, sorted, "sorted, consecutive, each item once");
            // Every way of cutting the sorted batch into that many shards costs at least as much.
            let k = shards.len();
            let best_cut = (0u32..1 << (n - 1))
                .filter(|cuts| cuts.count_ones() as usize == k - 1)
                .map(|cuts| {
                    let mut cut: Vec<Vec<usize>> = vec![vec![sorted[0]]];
                    for (i, &l) in sorted.iter().enumerate().skip(1) {
                        if cuts & (1 << (i - 1)) != 0 {
                            cut.push(Vec::new());
                        }
                        cut.last_mut().unwrap().push(l);
                    }
                    worst(&cut, fixed)
                })
                .min()
                .unwrap();
            assert_eq!(worst(&shards, fixed), best_cut, "{batch:?} in {parts} with {fixed}");
        }
        assert!(length_balanced_shards(Vec::<usize>::new(), 2, 0, |&l| l).is_empty());
    }
}
