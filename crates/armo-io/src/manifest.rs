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

    /// Gives entries without a split one (the paper's 20:1 per category): within each
    /// category, entries are ordered by a hash of their id and every 21st, starting with the
    /// first, is `test`; the rest are `train`. Depends only on the ids, so adding a model to
    /// one category never moves models of another.
    pub fn assign_missing_splits(&mut self) {
        let hash = |id: &str| {
            id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
        };
        let mut categories: Vec<String> = self.entries.iter().map(|e| e.category.clone()).collect();
        categories.sort();
        categories.dedup();
        for category in categories {
            let mut members: Vec<usize> = (0..self.entries.len())
                .filter(|&i| self.entries[i].category == category && self.entries[i].split.is_none())
                .collect();
            members.sort_by_key(|&i| (hash(&self.entries[i].id), i));
            for (rank, i) in members.into_iter().enumerate() {
                self.entries[i].split = Some(if rank % 21 == 0 { "test" } else { "train" }.to_string());
            }
        }
    }
}
