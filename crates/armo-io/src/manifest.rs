//! The `manifest.csv` that describes a folder of rigged models (SPEC §6): one row per model with
//! its file, category and counts.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::IoError;

#[derive(Clone, Debug, Default, Deserialize)]
pub struct ManifestEntry {
    pub id: String,
    /// Relative to the manifest's folder.
    pub file: String,
    pub category: String,
    #[serde(default)]
    pub vertices: usize,
    #[serde(default)]
    pub triangles: usize,
    #[serde(default)]
    pub joints: usize,
    #[serde(default)]
    pub license: String,
    #[serde(default)]
    pub notes: String,
    /// `train`/`test` in datasets built by armo; absent in a plain model folder.
    #[serde(default)]
    pub split: Option<String>,
}

#[derive(Clone, Debug)]
pub struct Manifest {
    pub dir: PathBuf,
    pub entries: Vec<ManifestEntry>,
}

impl Manifest {
    /// Reads `DIR/manifest.csv` (or the given CSV file).
    pub fn read(path: &Path) -> Result<Self, IoError> {
        let (dir, csv_path) = if path.is_dir() {
            (path.to_owned(), path.join("manifest.csv"))
        } else {
            (path.parent().unwrap_or(Path::new(".")).to_owned(), path.to_owned())
        };
        let file = std::fs::File::open(&csv_path).map_err(|e| IoError::io(&csv_path, e))?;
        let entries = csv::Reader::from_reader(file)
            .deserialize()
            .collect::<Result<Vec<ManifestEntry>, _>>()
            .map_err(|e| IoError::parse(&csv_path, "manifest CSV", e))?;
        Ok(Self { dir, entries })
    }

    pub fn path_of(&self, entry: &ManifestEntry) -> PathBuf {
        self.dir.join(&entry.file)
    }
}
