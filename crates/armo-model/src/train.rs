//! The training loop every armo model uses: deterministic batches, AdamW with warm-up + cosine
//! and global-norm clipping, checkpoints (safetensors weights and optimizer moments, JSON state)
//! with exact resume, a CSV log, a PNG loss plot, and periodic validation that decodes held-out
//! skeletons and scores them by CD-J2J (cross-entropy alone does not track skeleton quality).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use armo_core::{Normalization, Skeleton};
use armo_tokens::{Ordering, Strictness, detokenize};
use burn::module::{Module, ModuleMapper, Param};
use burn::optim::{GradientsAccumulator, GradientsParams};
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Device, Tensor};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ModelError;
use crate::arae::ArAe;
use crate::batch::{Batch, Example};
use crate::config::{RunConfig, TrainConfig};
use crate::data::{HeldOut, TrainingData};
use crate::decode::{DecodeOptions, decode};
use crate::optim::{AdamW, AdamWSettings};

/// The token order every ArAE in armo is trained on.
pub const ORDERING: Ordering = Ordering::DepthFirst;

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

/// What a checkpoint records besides tensors.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct TrainState {
    step: u64,
    /// Training seconds before this checkpoint, summed over sessions.
    seconds: f64,
    tokens: u64,
}

/// A named set of validation skeletons in model space.
pub struct ValidationSet {
    pub name: String,
    pub skeletons: Vec<HeldOut>,
}

/// Scores of one validation pass over one set.
#[derive(Clone, Debug, Serialize)]
pub struct ValidationScore {
    pub set: String,
    pub skeletons: usize,
    /// Mean CD-J2J of the reconstructions, evaluation space ×100 (SPEC §2).
    pub cd_j2j: f64,
    pub cd_j2j_median: f64,
    /// Share of skeletons whose tokens came back exactly.
    pub exact: f64,
    /// Mean |joints decoded − joints in the input's tokens|.
    pub joint_count_error: f64,
    /// Each skeleton of the set, in order.
    pub per_skeleton: Vec<Reconstruction>,
}

/// How one skeleton came back through the auto-encoder.
#[derive(Clone, Debug, Serialize)]
pub struct Reconstruction {
    pub label: String,
    /// Joints of the skeleton as tokens (joints sharing a bin cell merged into one).
    pub joints: usize,
    pub decoded_joints: usize,
    /// Evaluation space ×100.
    pub cd_j2j: f64,
    pub exact: bool,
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
    pub tokens: u64,
    pub last_loss: f64,
    pub validation: Vec<ValidationScore>,
}

/// Weights file name, in a run folder and in its checkpoint.
const WEIGHTS: &str = "model.safetensors";
const OPTIMIZER: &str = "optimizer.safetensors";
const STATE: &str = "state.json";

/// The files of a run folder.
pub struct RunDir {
    pub root: PathBuf,
}

impl RunDir {
    pub fn new(root: &Path) -> Self {
        Self { root: root.to_path_buf() }
    }
    pub fn config(&self) -> PathBuf {
        self.root.join("config.json")
    }
    pub fn checkpoint(&self) -> PathBuf {
        self.root.join("checkpoint")
    }
    /// The final weights, written when the run reaches its last step.
    pub fn weights(&self) -> PathBuf {
        self.root.join(WEIGHTS)
    }
    /// The newest weights: the final ones, else the checkpoint's (an unfinished run).
    pub fn latest_weights(&self) -> Result<PathBuf, ModelError> {
        [self.weights(), self.checkpoint().join(WEIGHTS)].into_iter().find(|p| p.exists()).ok_or_else(|| {
            ModelError::Checkpoint(format!("{}: no {WEIGHTS} or checkpoint/", self.root.display()))
        })
    }
    pub fn log(&self) -> PathBuf {
        self.root.join("log.csv")
    }
    pub fn validation_log(&self) -> PathBuf {
        self.root.join("validation.csv")
    }
    pub fn plot(&self) -> PathBuf {
        self.root.join("loss.png")
    }
}

/// Trains (or resumes) the ArAE of `run` in `out`. With `resume`, continues from the checkpoint
/// there; without, `out` must not hold a run yet. `stop_after` ends this call at that step (a
/// checkpoint is written), so long runs can be split across sessions.
pub fn train(
    run: &RunConfig,
    data: &TrainingData,
    validation: &[ValidationSet],
    out: &Path,
    resume: bool,
    stop_after: Option<u64>,
    progress: &dyn Progress,
) -> Result<TrainSummary, ModelError> {
    let dir = RunDir::new(out);
    let device = Device::flex().autodiff();
    let tc = &run.train;
    let (mut model, mut optimizer, mut state) = open_run(&dir, run, resume, &device, progress)?;
    let last = stop_after.unwrap_or(tc.steps).min(tc.steps);
    progress.start(state.step, last);
    let mut last_loss = f64::NAN;
    let mut validation_scores = Vec::new();
    let mut window = (Instant::now(), 0u64);
    let session_start = Instant::now();
    let seconds_before = state.seconds;
    while state.step < last {
        let step = state.step + 1;
        let examples = data.batch(tc.seed, step, tc.batch_size);
        let shards = Batch::shards(
            &examples,
            tc.parallel_shards,
            run.model.vocab(),
            run.model.frequency_bands,
            &device,
        );
        let targets: usize = shards.iter().map(|s| s.target_count).sum();
        let lr = learning_rate(tc, step);
        let (updated, loss_value, grad_norm) = train_step(model, &mut optimizer, &shards, lr, tc.clip_norm);
        model = updated;
        if !loss_value.is_finite() {
            return Err(ModelError::Diverged { step, loss: loss_value });
        }
        state.step = step;
        state.tokens += targets as u64;
        window.1 += targets as u64;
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
            validation_scores = validate(
                &model.valid(),
                &run.model,
                validation,
                &DecodeOptions::greedy(run.model.max_joints),
            );
            record_validation(&dir, step, &validation_scores, progress)?;
        }
        if step.is_multiple_of(tc.checkpoint_every) || step == last {
            state.seconds = seconds_before + session_start.elapsed().as_secs_f64();
            save_checkpoint(&dir, &model, &optimizer, &state)?;
        }
    }
    state.seconds = seconds_before + session_start.elapsed().as_secs_f64();
    if state.step == tc.steps {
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

/// The model, optimizer and step a call of [`train`] starts from: the checkpoint in `dir` (whose
/// config must be `run`) with `resume`, else a fresh model in a new run folder.
fn open_run(
    dir: &RunDir,
    run: &RunConfig,
    resume: bool,
    device: &Device,
    progress: &dyn Progress,
) -> Result<(ArAe, AdamW, TrainState), ModelError> {
    let tc = &run.train;
    let settings =
        AdamWSettings { beta1: tc.beta1, beta2: tc.beta2, epsilon: 1e-8, weight_decay: tc.weight_decay };
    let out = &dir.root;
    let started = dir.config().exists();
    if started {
        let saved = RunConfig::load(&dir.config())?;
        if resume && (saved.model != run.model || saved.train != run.train || saved.data != run.data) {
            return Err(ModelError::Config(format!(
                "{}: the run was started with another config; resume with the same one",
                dir.config().display()
            )));
        }
    }
    let has_checkpoint = started && recover_checkpoint(dir, progress)?;
    if resume && has_checkpoint {
        let (model, optimizer, state) = load_checkpoint(dir, run, settings, device)?;
        truncate_logs(dir, state.step)?;
        progress.message(&format!("resuming {} at step {}", out.display(), state.step));
        Ok((model, optimizer, state))
    } else {
        if has_checkpoint {
            return Err(ModelError::Config(format!(
                "{} already holds a run: pass --resume to continue it, or choose another --out",
                out.display()
            )));
        }
        // Nothing to lose: a run killed before its first checkpoint starts again from step 0.
        if started {
            progress.message(&format!(
                "{}: the run there stopped before its first checkpoint; starting it again",
                out.display()
            ));
        }
        std::fs::create_dir_all(out).map_err(|e| ModelError::io(out, e))?;
        write_file(&dir.config(), serde_json::to_string_pretty(run).expect("config serialises").as_bytes())?;
        write_file(&dir.log(), b"step,learning_rate,loss,grad_norm,tokens_per_second,seconds\n")?;
        write_file(
            &dir.validation_log(),
            b"step,set,skeletons,cd_j2j,cd_j2j_median,exact,joint_count_error\n",
        )?;
        device.seed(tc.seed);
        let model = match &tc.init_from {
            Some(from) => {
                let from = RunDir::new(Path::new(from));
                if RunConfig::load(&from.config())?.model != run.model {
                    return Err(ModelError::Config(format!(
                        "train.init_from {}: that run's model config differs from this one's",
                        from.root.display()
                    )));
                }
                let weights = from.latest_weights()?;
                progress.message(&format!("starting from the weights of {}", weights.display()));
                load_weights(&run.model, &weights, device)?
            }
            None => ArAe::new(&run.model, device),
        };
        Ok((model, AdamW::new(settings), TrainState { step: 0, seconds: 0.0, tokens: 0 }))
    }
}

/// Appends validation scores of `step` to the run's CSV, reports them, and redraws the plot.
fn record_validation(
    dir: &RunDir,
    step: u64,
    scores: &[ValidationScore],
    progress: &dyn Progress,
) -> Result<(), ModelError> {
    for s in scores {
        append(
            &dir.validation_log(),
            &format!(
                "{step},{},{},{:.4},{:.4},{:.4},{:.3}\n",
                s.set, s.skeletons, s.cd_j2j, s.cd_j2j_median, s.exact, s.joint_count_error
            ),
        )?;
        progress.message(&format!(
            "step {step}: {} CD-J2J {:.3}% (median {:.3}%), exact {:.0}%",
            s.set,
            s.cd_j2j,
            s.cd_j2j_median,
            100.0 * s.exact
        ));
    }
    write_plot(dir)
}

/// One optimisation step on a batch split into `shards`: returns the updated model, the mean
/// loss over all their targets before the update, and the gradient norm before clipping.
///
/// With several shards each runs its forward and backward pass on its own thread, through its
/// own copy of the parameters: burn's autodiff keeps graphs that share a tensor under one lock,
/// so shards using the same parameters would run their backward passes one after another.
pub fn train_step(
    model: ArAe,
    optimizer: &mut AdamW,
    shards: &[Batch],
    lr: f64,
    clip_norm: f64,
) -> (ArAe, f64, f64) {
    let targets: usize = shards.iter().map(|s| s.target_count).sum();
    let shard_step = |shard: &Batch| {
        let replica = if shards.len() == 1 { model.clone() } else { own_leaves(model.clone()) };
        let loss = replica.loss_sum(shard) / targets as f64;
        let value = loss.clone().into_scalar::<f32>() as f64;
        (value, GradientsParams::from_grads(loss.backward(), &replica))
    };
    let results: Vec<(f64, GradientsParams)> = shards.par_iter().map(shard_step).collect();
    let mut accumulator = GradientsAccumulator::<ArAe>::new();
    let mut loss_value = 0.0;
    for (value, grads) in results {
        loss_value += value;
        accumulator.accumulate(&model, grads);
    }
    let (model, grad_norm) = optimizer.step(model, accumulator.grads(), lr, clip_norm);
    (model, loss_value, grad_norm)
}

/// `model` with each parameter a fresh autodiff leaf (same `ParamId`, same values), so its
/// graph shares no node with another copy's.
fn own_leaves(model: ArAe) -> ArAe {
    struct Detach;
    impl ModuleMapper for Detach {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let (id, tensor, mapper) = param.consume();
            Param::from_mapped_value(id, tensor.detach().require_grad(), mapper)
        }
    }
    model.map(&mut Detach)
}

/// Reconstruction of every validation skeleton, decoded with `options`.
pub fn validate(
    model: &ArAe,
    config: &crate::config::ArAeConfig,
    sets: &[ValidationSet],
    options: &DecodeOptions,
) -> Vec<ValidationScore> {
    let device = Device::flex();
    let eval_space = Normalization { center: armo_core::Vec3::ZERO, scale: 0.5 };
    sets.iter()
        .filter(|s| !s.skeletons.is_empty())
        .map(|set| {
            // Chunks decode on all cores.
            let scored: Vec<Reconstruction> = set
                .skeletons
                .par_chunks(16)
                .flat_map_iter(|chunk| {
                    let examples: Vec<Example> = chunk
                        .iter()
                        .map(|h| Example::new(&h.skeleton, ORDERING, config.quantizer()))
                        .collect();
                    let tokens = reconstruct(model, config, &examples, options, &device);
                    chunk
                        .iter()
                        .zip(examples)
                        .zip(tokens)
                        .map(|((held_out, example), tokens)| {
                            let skeleton = &held_out.skeleton;
                            // Nothing decoded: score it as the root alone would.
                            let decoded =
                                detokenize(&tokens, config.vocab(), config.quantizer(), Strictness::Repair)
                                    .map(|d| d.skeleton)
                                    .unwrap_or_else(|_| Skeleton {
                                        names: vec!["root".into()],
                                        positions: vec![armo_core::Vec3::ZERO],
                                        parents: vec![None],
                                    });
                            Reconstruction {
                                label: held_out.label.clone(),
                                joints: example.joints(),
                                decoded_joints: decoded.len(),
                                cd_j2j: 100.0 * armo_eval::joint_chamfer(&decoded, skeleton, &eval_space),
                                exact: tokens == example.tokens,
                            }
                        })
                        .collect::<Vec<_>>()
                })
                .collect();
            let cds: Vec<f64> = scored.iter().map(|s| s.cd_j2j).collect();
            let exact = scored.iter().filter(|s| s.exact).count();
            let count_error: usize = scored.iter().map(|s| s.joints.abs_diff(s.decoded_joints)).sum();
            let n = set.skeletons.len();
            let mut sorted = cds.clone();
            sorted.sort_by(f64::total_cmp);
            ValidationScore {
                set: set.name.clone(),
                skeletons: n,
                cd_j2j: cds.iter().sum::<f64>() / n as f64,
                cd_j2j_median: sorted[n / 2],
                exact: exact as f64 / n as f64,
                joint_count_error: count_error as f64 / n as f64,
                per_skeleton: scored,
            }
        })
        .collect()
}

/// Encodes `examples` and decodes their latents back to tokens.
pub fn reconstruct(
    model: &ArAe,
    config: &crate::config::ArAeConfig,
    examples: &[Example],
    options: &DecodeOptions,
    device: &Device,
) -> Vec<Vec<u32>> {
    let batch = Batch::new(examples, config.vocab(), config.frequency_bands, device);
    let latent = model.encode(batch.features, batch.padding);
    decode(model, latent, config.vocab(), options)
}

/// Saves inference weights (safetensors, burn's Linear layout `[in, out]`), durably: written
/// beside `path`, synced, then renamed over it.
pub fn save_weights(model: &ArAe, path: &Path) -> Result<(), ModelError> {
    let tmp = path.with_extension("safetensors.tmp");
    let mut store = SafetensorsStore::from_file(&tmp);
    model.save_into(&mut store).map_err(|e| ModelError::Checkpoint(format!("{}: {e}", path.display())))?;
    sync_file(&tmp)?;
    std::fs::rename(&tmp, path).map_err(|e| ModelError::io(path, e))?;
    sync_folder(path)
}

/// A trained run for inference (CPU): its config and its final weights, or its checkpoint's
/// when the run has not finished; also says which file was loaded.
pub fn load_run(root: &Path) -> Result<(RunConfig, ArAe, PathBuf), ModelError> {
    let dir = RunDir::new(root);
    let run = RunConfig::load(&dir.config())?;
    let weights = dir.latest_weights()?;
    let model = load_weights(&run.model, &weights, &Device::flex())?;
    Ok((run, model, weights))
}

/// Loads weights saved by [`save_weights`] into a model built from `config` on `device`.
pub fn load_weights(
    config: &crate::config::ArAeConfig,
    path: &Path,
    device: &Device,
) -> Result<ArAe, ModelError> {
    if !path.exists() {
        return Err(ModelError::io(path, std::io::Error::new(std::io::ErrorKind::NotFound, "no such file")));
    }
    let mut model = ArAe::new(config, device);
    let mut store = SafetensorsStore::from_file(path);
    let result = model
        .load_from(&mut store)
        .map_err(|e| ModelError::Checkpoint(format!("{}: {e}", path.display())))?;
    if !result.errors.is_empty() || !result.missing.is_empty() {
        return Err(ModelError::Checkpoint(format!(
            "{}: does not fit this model ({} missing, {} errors)",
            path.display(),
            result.missing.len(),
            result.errors.len()
        )));
    }
    Ok(model)
}

fn save_checkpoint(
    dir: &RunDir,
    model: &ArAe,
    optimizer: &AdamW,
    state: &TrainState,
) -> Result<(), ModelError> {
    // Written into a fresh folder (state.json last, every file synced), then swapped in: at any
    // kill point a whole checkpoint exists, as checkpoint/ or, between the two renames, as
    // checkpoint.old/ (which [`recover_checkpoint`] puts back).
    let fresh = dir.root.join("checkpoint.new");
    let _ = std::fs::remove_dir_all(&fresh);
    std::fs::create_dir_all(&fresh).map_err(|e| ModelError::io(&fresh, e))?;
    save_weights(&model.valid(), &fresh.join(WEIGHTS))?;
    write_file(&fresh.join(OPTIMIZER), &optimizer.to_safetensors()?)?;
    write_file(
        &fresh.join(STATE),
        serde_json::to_string_pretty(state).expect("state serialises").as_bytes(),
    )?;
    sync_folder(&fresh.join(STATE))?;
    let old = old_checkpoint(dir);
    let _ = std::fs::remove_dir_all(&old);
    if dir.checkpoint().exists() {
        std::fs::rename(dir.checkpoint(), &old).map_err(|e| ModelError::io(&old, e))?;
    }
    std::fs::rename(&fresh, dir.checkpoint()).map_err(|e| ModelError::io(&dir.checkpoint(), e))?;
    sync_folder(&dir.checkpoint())?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

fn old_checkpoint(dir: &RunDir) -> PathBuf {
    dir.root.join("checkpoint.old")
}

/// Whether `dir` has a whole checkpoint, putting back the previous one if a kill fell between
/// the two renames of [`save_checkpoint`]. A half-written `checkpoint.new/` is dropped.
fn recover_checkpoint(dir: &RunDir, progress: &dyn Progress) -> Result<bool, ModelError> {
    let _ = std::fs::remove_dir_all(dir.root.join("checkpoint.new"));
    if dir.checkpoint().join(STATE).exists() {
        return Ok(true);
    }
    let old = old_checkpoint(dir);
    if !old.join(STATE).exists() {
        return Ok(false);
    }
    progress.message(&format!(
        "{}: restoring the previous checkpoint (the last save was cut off)",
        old.display()
    ));
    let _ = std::fs::remove_dir_all(dir.checkpoint());
    std::fs::rename(&old, dir.checkpoint()).map_err(|e| ModelError::io(&old, e))?;
    sync_folder(&dir.checkpoint())?;
    Ok(true)
}

fn load_checkpoint(
    dir: &RunDir,
    run: &RunConfig,
    settings: AdamWSettings,
    device: &Device,
) -> Result<(ArAe, AdamW, TrainState), ModelError> {
    let ckpt = dir.checkpoint();
    let state_path = ckpt.join(STATE);
    let text = std::fs::read_to_string(&state_path).map_err(|e| ModelError::io(&state_path, e))?;
    let state: TrainState = serde_json::from_str(&text)
        .map_err(|e| ModelError::Checkpoint(format!("{}: {e}", state_path.display())))?;
    let model = load_weights(&run.model, &ckpt.join(WEIGHTS), device)?;
    let opt_path = ckpt.join(OPTIMIZER);
    let bytes = std::fs::read(&opt_path).map_err(|e| ModelError::io(&opt_path, e))?;
    let optimizer = AdamW::from_safetensors(settings, &bytes, device)?;
    Ok((model, optimizer, state))
}

/// Drops log rows after `step` (written after the last checkpoint of an interrupted run).
fn truncate_logs(dir: &RunDir, step: u64) -> Result<(), ModelError> {
    for path in [dir.log(), dir.validation_log()] {
        let text = std::fs::read_to_string(&path).map_err(|e| ModelError::io(&path, e))?;
        let kept: String = text
            .lines()
            .enumerate()
            .filter(|(i, line)| {
                *i == 0
                    || line.split(',').next().and_then(|s| s.parse::<u64>().ok()).is_some_and(|s| s <= step)
            })
            .map(|(_, line)| format!("{line}\n"))
            .collect();
        write_file(&path, kept.as_bytes())?;
    }
    Ok(())
}

fn write_plot(dir: &RunDir) -> Result<(), ModelError> {
    use armo_render::plot::{Series, log_chart};
    let column = |path: &Path, col: usize, filter: Option<&str>| -> Vec<(f64, f64)> {
        std::fs::read_to_string(path)
            .unwrap_or_default()
            .lines()
            .skip(1)
            .filter_map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                if filter.is_some_and(|name| f.get(1) != Some(&name)) {
                    return None;
                }
                Some((f.first()?.parse().ok()?, f.get(col)?.parse().ok()?))
            })
            .collect()
    };
    let mut series = vec![Series { points: column(&dir.log(), 2, None), color: [30, 90, 200] }];
    for (name, color) in [("generated", [220, 60, 40]), ("real", [40, 160, 60])] {
        series.push(Series { points: column(&dir.validation_log(), 3, Some(name)), color });
    }
    let png = log_chart(&series, 800, 400).encode_png().map_err(|e| ModelError::Checkpoint(e.to_string()))?;
    write_file(&dir.plot(), &png)
}

/// Writes `path` durably: a synced temporary sibling renamed over it.
fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ModelError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| ModelError::io(&tmp, e))?;
    sync_file(&tmp)?;
    std::fs::rename(&tmp, path).map_err(|e| ModelError::io(path, e))?;
    sync_folder(path)
}

fn sync_file(path: &Path) -> Result<(), ModelError> {
    std::fs::File::open(path).and_then(|f| f.sync_all()).map_err(|e| ModelError::io(path, e))
}

/// Makes renames in `path`'s folder durable.
fn sync_folder(path: &Path) -> Result<(), ModelError> {
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::File::open(folder).and_then(|f| f.sync_all()).map_err(|e| ModelError::io(folder, e))
}

fn append(path: &Path, line: &str) -> Result<(), ModelError> {
    let mut f = std::fs::OpenOptions::new().append(true).open(path).map_err(|e| ModelError::io(path, e))?;
    f.write_all(line.as_bytes()).map_err(|e| ModelError::io(path, e))
}

#[cfg(test)]
mod tests {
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
}
