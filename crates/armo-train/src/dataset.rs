//! Real rigged models for training and evaluation, from a folder with a `manifest.csv` (its
//! split column, or a 20:1 split per category where it has none) or from Parquet shards written
//! by `armo synth --format parquet` or `armo dataset build` (shards named `test-…` are held
//! out, every other shard trains).

use std::path::{Path, PathBuf};

use armo_io::manifest::Manifest;

use crate::TrainError;
use armo_core::LabelledModel;

/// Rigged models of `path` split into (train, test); models without a skeleton are skipped
/// and named in the returned notes.
pub fn load_real(path: &Path) -> Result<RealSplit, TrainError> {
    let mut split = RealSplit::default();
    if let Some(shards) = parquet_shards(path)? {
        for shard in shards {
            let records =
                armo_dataset::read_parquet(&shard).map_err(|e| TrainError::Config(e.to_string()))?;
            // `armo dataset build` names its test shards test-NNNNN.parquet; any other shard trains.
            let test = shard.file_name().is_some_and(|n| n.to_string_lossy().starts_with("test-"));
            for r in records.into_iter().filter(|r| r.model.rig.is_some()) {
                if test { split.test.push(r) } else { split.train.push(r) }
            }
        }
        return Ok(split);
    }
    let mut manifest = Manifest::read(path).map_err(|e| {
        TrainError::Config(format!("{}: needs a manifest.csv or Parquet shards: {e}", path.display()))
    })?;
    manifest.assign_missing_splits();
    for entry in &manifest.entries {
        let file = manifest.path_of(entry);
        let model = armo_io::read_model(&file)?;
        if model.rig.is_none() {
            split.skipped.push(format!("{}: no skeleton", file.display()));
            continue;
        }
        let real = LabelledModel {
            id: entry.id.clone(),
            category: entry.category.clone(),
            source: entry.file.clone(),
            model,
        };
        if entry.split.as_deref() == Some("test") { split.test.push(real) } else { split.train.push(real) }
    }
    Ok(split)
}

/// Real models by split, and what was skipped and why.
#[derive(Default)]
pub struct RealSplit {
    pub train: Vec<LabelledModel>,
    pub test: Vec<LabelledModel>,
    pub skipped: Vec<String>,
}

/// The Parquet shards at `path` (a file, or a folder holding `*.parquet` and no manifest).
fn parquet_shards(path: &Path) -> Result<Option<Vec<PathBuf>>, TrainError> {
    let is_parquet = |p: &Path| p.extension().is_some_and(|e| e == "parquet");
    if path.is_file() && is_parquet(path) {
        return Ok(Some(vec![path.to_path_buf()]));
    }
    if !path.is_dir() || path.join("manifest.csv").is_file() {
        return Ok(None);
    }
    let mut shards: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| TrainError::io(path, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_parquet(p))
        .collect();
    shards.sort();
    Ok((!shards.is_empty()).then_some(shards))
}
