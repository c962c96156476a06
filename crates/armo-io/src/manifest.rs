//! The `manifest.csv` that describes a folder of rigged models (docs/protocol §6): one row per model with
//! its file, category and counts. Read and written here, so every tool agrees on its columns.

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

    /// Writes `DIR/manifest.csv` atomically (a `split` column only when every entry has one).
    pub fn write(&self) -> Result<(), IoError> {
        let path = self.dir.join("manifest.csv");
        let with_split = !self.entries.is_empty() && self.entries.iter().all(|e| e.split.is_some());
        let mut writer = csv::Writer::from_writer(Vec::new());
        let mut header =
            vec!["id", "file", "category", "vertices", "triangles", "joints", "license", "notes"];
        if with_split {
            header.push("split");
        }
        let fail = |e: csv::Error| IoError::io(&path, std::io::Error::other(e));
        writer.write_record(&header).map_err(fail)?;
        for e in &self.entries {
            let mut row = vec![
                e.id.clone(),
                e.file.clone(),
                e.category.clone(),
                e.vertices.to_string(),
                e.triangles.to_string(),
                e.joints.to_string(),
                e.license.clone(),
                e.notes.clone(),
            ];
            if with_split {
                row.push(e.split.clone().unwrap_or_default());
            }
            writer.write_record(&row).map_err(fail)?;
        }
        let bytes =
            writer.into_inner().map_err(|e| IoError::io(&path, std::io::Error::other(e.to_string())))?;
        crate::write_atomic(&path, |w| w.write_all(&bytes))
    }

    pub fn path_of(&self, entry: &ManifestEntry) -> PathBuf {
        self.dir.join(&entry.file)
    }

    /// Gives entries without a split one, by [`split_20_to_1`] over those entries.
    pub fn assign_missing_splits(&mut self) {
        let open: Vec<usize> = (0..self.entries.len()).filter(|&i| self.entries[i].split.is_none()).collect();
        let keys: Vec<(&str, &str)> =
            open.iter().map(|&i| (self.entries[i].id.as_str(), self.entries[i].category.as_str())).collect();
        let tests = split_20_to_1(&keys);
        for (&i, test) in open.iter().zip(tests) {
            self.entries[i].split = Some(if test { "test" } else { "train" }.to_string());
        }
    }
}

/// The paper's 20:1 split per category, for `(id, category)` pairs: within each category the
/// models are ordered by a hash of their id and every 21st, starting with the first, is a test
/// model (`true`). Depends only on the ids, so adding a model to one category never moves models
/// of another, and a category of one model still gets its test model.
pub fn split_20_to_1(models: &[(&str, &str)]) -> Vec<bool> {
    let hash = |id: &str| armo_core::fnv1a(id.bytes());
    let mut categories: Vec<&str> = models.iter().map(|m| m.1).collect();
    categories.sort_unstable();
    categories.dedup();
    let mut test = vec![false; models.len()];
    for category in categories {
        let mut members: Vec<usize> = (0..models.len()).filter(|&i| models[i].1 == category).collect();
        members.sort_by_key(|&i| (hash(models[i].0), i));
        for (rank, i) in members.into_iter().enumerate() {
            test[i] = rank % 21 == 0;
        }
    }
    test
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(id: &str, category: &str, split: Option<&str>) -> ManifestEntry {
        ManifestEntry {
            id: id.into(),
            category: category.into(),
            split: split.map(str::to_string),
            ..ManifestEntry::default()
        }
    }

    #[test]
    fn missing_splits_are_20_to_1_per_category_and_stable() {
        let mut entries: Vec<ManifestEntry> =
            (0..42).map(|i| entry(&format!("a{i}"), "animal", None)).collect();
        entries.extend((0..5).map(|i| entry(&format!("p{i}"), "plant", None)));
        entries.push(entry("given", "plant", Some("train")));
        let mut m = Manifest { dir: PathBuf::new(), entries };
        m.assign_missing_splits();
        let tests = |cat: &str| {
            m.entries.iter().filter(|e| e.category == cat && e.split.as_deref() == Some("test")).count()
        };
        assert_eq!(tests("animal"), 2);
        assert_eq!(tests("plant"), 1, "a small category still gets one test model");
        assert_eq!(m.entries.last().unwrap().split.as_deref(), Some("train"), "a given split is kept");
        // Adding a plant does not move any animal.
        let before: Vec<_> =
            m.entries.iter().filter(|e| e.category == "animal").map(|e| e.split.clone()).collect();
        let mut grown = Manifest { dir: PathBuf::new(), entries: m.entries.clone() };
        grown.entries.iter_mut().for_each(|e| e.split = None);
        grown.entries.push(entry("p9", "plant", None));
        grown.assign_missing_splits();
        let after: Vec<_> =
            grown.entries.iter().filter(|e| e.category == "animal").map(|e| e.split.clone()).collect();
        assert_eq!(before, after);
    }

    #[test]
    fn written_manifests_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let mut entries = vec![entry("a,1", "animal", None), entry("b", "plant", None)];
        entries[0].notes = "quoted, \"really\"".into();
        let mut m = Manifest { dir: dir.path().to_owned(), entries };
        m.write().unwrap();
        let back = Manifest::read(dir.path()).unwrap();
        assert_eq!(back.entries[0].notes, m.entries[0].notes);
        assert!(back.entries.iter().all(|e| e.split.is_none()));
        m.assign_missing_splits();
        m.write().unwrap();
        let back = Manifest::read(dir.path()).unwrap();
        assert_eq!(back.entries[1].split, m.entries[1].split);
    }
}
