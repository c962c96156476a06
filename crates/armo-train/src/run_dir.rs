//! A run folder: `config.json`, `log.csv`, `validation.csv`, `loss.png`, `checkpoint/` (weights,
//! optimizer moments, state) and, once finished, `model.safetensors`. Every file is written
//! durably through armo-io's atomic writer; a checkpoint is swapped in so that a kill at any point
//! leaves a whole one (see [`save_checkpoint`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use armo_nn::{AdamW, AdamWSettings, ArAe, load_weights, weights_bytes};
use burn::module::Module;
use burn::store::ModuleSnapshot;
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

use crate::TrainError;
use crate::config::{RunConfig, TrainConfig};
use crate::train::Progress;
use crate::validation::ValidationScore;

/// What a checkpoint records besides tensors.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct TrainState {
    pub(crate) step: u64,
    /// Training seconds before this checkpoint, summed over sessions.
    pub(crate) seconds: f64,
    pub(crate) tokens: u64,
}

/// Weights file name, in a run folder and in its checkpoint.
pub(crate) const WEIGHTS: &str = "model.safetensors";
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
    pub fn latest_weights(&self) -> Result<PathBuf, TrainError> {
        [self.weights(), self.checkpoint().join(WEIGHTS)].into_iter().find(|p| p.exists()).ok_or_else(|| {
            TrainError::Checkpoint(format!("{}: no {WEIGHTS} or checkpoint/", self.root.display()))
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

/// Appends validation scores of `step` to the run's CSV, reports them, and redraws the plot.
pub(crate) fn record_validation(
    dir: &RunDir,
    step: u64,
    scores: &[ValidationScore],
    progress: &dyn Progress,
) -> Result<(), TrainError> {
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

/// Saves inference weights (safetensors, burn's Linear layout `[in, out]`), atomically and
/// durably.
pub fn save_weights<M: Module + ModuleSnapshot>(model: &M, path: &Path) -> Result<(), TrainError> {
    let bytes = weights_bytes(model)?;
    write_file(path, &bytes)
}

/// A trained run for inference (CPU): its config and its final weights, or its checkpoint's
/// when the run has not finished; also says which file was loaded.
pub fn load_run(root: &Path) -> Result<(RunConfig, ArAe, PathBuf), TrainError> {
    let dir = RunDir::new(root);
    let run = RunConfig::load(&dir.config())?;
    let weights = dir.latest_weights()?;
    let model = load_weights(&run.model, &weights, &Device::flex())?;
    Ok((run, model, weights))
}

pub(crate) fn save_checkpoint<M: Module + ModuleSnapshot>(
    dir: &RunDir,
    model: &M,
    optimizer: &AdamW,
    state: &TrainState,
) -> Result<(), TrainError> {
    // Written into a fresh folder (state.json last, every file synced), then swapped in: at any
    // kill point a whole checkpoint exists, as checkpoint/ or, between the two renames, as
    // checkpoint.old/ (which [`recover_checkpoint`] puts back).
    let fresh = dir.root.join("checkpoint.new");
    let _ = std::fs::remove_dir_all(&fresh);
    std::fs::create_dir_all(&fresh).map_err(|e| TrainError::io(&fresh, e))?;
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
        std::fs::rename(dir.checkpoint(), &old).map_err(|e| TrainError::io(&old, e))?;
    }
    std::fs::rename(&fresh, dir.checkpoint()).map_err(|e| TrainError::io(&dir.checkpoint(), e))?;
    sync_folder(&dir.checkpoint())?;
    let _ = std::fs::remove_dir_all(&old);
    Ok(())
}

fn old_checkpoint(dir: &RunDir) -> PathBuf {
    dir.root.join("checkpoint.old")
}

/// Whether `dir` has a whole checkpoint, putting back the previous one if a kill fell between
/// the two renames of [`save_checkpoint`]. A half-written `checkpoint.new/` is dropped.
pub(crate) fn recover_checkpoint(dir: &RunDir, progress: &dyn Progress) -> Result<bool, TrainError> {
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
    std::fs::rename(&old, dir.checkpoint()).map_err(|e| TrainError::io(&old, e))?;
    sync_folder(&dir.checkpoint())?;
    Ok(true)
}

/// The state and optimizer moments of the checkpoint in `dir` (its weights are the task's to
/// load).
pub(crate) fn load_checkpoint(
    dir: &RunDir,
    train: &TrainConfig,
    settings: AdamWSettings,
    device: &Device,
) -> Result<(TrainState, AdamW), TrainError> {
    let ckpt = dir.checkpoint();
    let state_path = ckpt.join(STATE);
    let text = std::fs::read_to_string(&state_path).map_err(|e| TrainError::io(&state_path, e))?;
    let state: TrainState = serde_json::from_str(&text)
        .map_err(|e| TrainError::Checkpoint(format!("{}: {e}", state_path.display())))?;
    let opt_path = ckpt.join(OPTIMIZER);
    // A finished run needs no optimizer moments (nothing is left to train; fine-tuning starts a
    // fresh optimizer), so a published run may leave them out.
    if state.step >= train.steps && !opt_path.exists() {
        return Ok((state, AdamW::new(settings)));
    }
    let bytes = std::fs::read(&opt_path).map_err(|e| TrainError::io(&opt_path, e))?;
    let optimizer = AdamW::from_safetensors(settings, &bytes, device)?;
    Ok((state, optimizer))
}

/// Drops log rows after `step` (written after the last checkpoint of an interrupted run).
pub(crate) fn truncate_logs(dir: &RunDir, step: u64) -> Result<(), TrainError> {
    for path in [dir.log(), dir.validation_log()] {
        let text = std::fs::read_to_string(&path).map_err(|e| TrainError::io(&path, e))?;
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

pub(crate) fn write_plot(dir: &RunDir) -> Result<(), TrainError> {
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
    let png = log_chart(&series, 800, 400).encode_png().map_err(|e| TrainError::Checkpoint(e.to_string()))?;
    write_file(&dir.plot(), &png)
}

/// Writes `path` atomically and durably (armo-io's writer syncs the file and its folder).
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    Ok(armo_io::write_atomic(path, |w| w.write_all(bytes))?)
}

/// Makes renames in `path`'s folder durable.
fn sync_folder(path: &Path) -> Result<(), TrainError> {
    armo_io::sync_folder(path).map_err(|e| TrainError::io(armo_io::folder_of(path), e))
}

pub(crate) fn append(path: &Path, line: &str) -> Result<(), TrainError> {
    let mut f = std::fs::OpenOptions::new().append(true).open(path).map_err(|e| TrainError::io(path, e))?;
    f.write_all(line.as_bytes()).and_then(|()| f.sync_data()).map_err(|e| TrainError::io(path, e))
}
