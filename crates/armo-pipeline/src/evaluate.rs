use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use armo_core::lbs::{posed_by, random_rotations};
use armo_core::{Model, Quat};
use armo_eval::{Row, Table, skeleton_metrics, skin_metrics};
use armo_io::manifest::{Manifest, ManifestEntry};
use armo_skeleton::SkeletonMethod;
use armo_skin::SkinningMethod;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rayon::prelude::*;

/// The ground-truth models: a folder with `manifest.csv` (docs/protocol §6), or any folder of rigged
/// files (category "uncategorized").
pub struct GroundTruth {
    pub manifest: Manifest,
}

impl GroundTruth {
    pub fn open(dir: &Path, split: Option<&str>) -> Result<Self> {
        let mut manifest = if dir.join("manifest.csv").is_file() || dir.is_file() {
            Manifest::read(dir)?
        } else {
            scan(dir)?
        };
        if let Some(split) = split {
            // The split training uses, where the manifest has none of its own.
            manifest.assign_missing_splits();
            manifest.entries.retain(|e| e.split.as_deref() == Some(split));
        }
        if manifest.entries.is_empty() {
            bail!("{}: no ground-truth models", dir.display());
        }
        Ok(Self { manifest })
    }
}

/// Every rigged model file under `dir`.
fn scan(dir: &Path) -> Result<Manifest> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).with_context(|| format!("{}: cannot list", d.display()))? {
            let path = entry?.path();
            if path.is_dir() {
                stack.push(path);
            } else if armo_io::is_rigged_file(&path) {
                files.push(path);
            }
        }
    }
    files.sort();
    let entries = files
        .iter()
        .map(|f| {
            let file = f.strip_prefix(dir).unwrap_or(f).to_string_lossy().into_owned();
            let id = Path::new(&file).with_extension("").to_string_lossy().into_owned();
            ManifestEntry { id, file, category: "uncategorized".into(), ..ManifestEntry::default() }
        })
        .collect();
    Ok(Manifest { dir: dir.to_owned(), entries })
}

/// What is being evaluated.
pub enum EvalSource<'a> {
    /// Rigged files in a folder, found by the GT file's relative path (any supported extension)
    /// or as `ID_rig.txt`.
    Predictions(PathBuf),
    /// A method run on each GT mesh (its skeleton), and optionally a skinning method run on the
    /// GT skeleton (its weights).
    Methods { skeleton: Option<&'a dyn SkeletonMethod>, skinning: Option<&'a dyn SkinningMethod> },
}

/// Random poses each GT model is also measured in, besides its rest pose (methods only): the GT
/// mesh is deformed by its own weights and the GT skeleton posed with it, every joint turned by
/// axis-angle components uniform in ±`degrees` (the pose augmentation of training), from a seed
/// fixed per model and pose.
#[derive(Clone, Copy, Debug, Default)]
pub struct Poses {
    pub count: usize,
    pub degrees: f32,
    /// The root joints are drawn a rotation but not turned: the model keeps its rest
    /// orientation and only its parts move, so a pose's cost can be split into the tilt and
    /// the articulation. The other joints' rotations are those of the full pose.
    pub still_root: bool,
}

/// `gt` in pose `k` of [`Poses`] (0 = rest).
fn posed(mut gt: Model, id: &str, k: usize, poses: Poses) -> Model {
    let Some(rig) = gt.rig.as_mut() else { return gt };
    if k == 0 {
        return gt;
    }
    // FNV-1a of the id: a seed that does not depend on the order models are listed in.
    let hash = armo_core::fnv1a(id.bytes());
    let mut rng = StdRng::seed_from_u64(hash ^ k as u64);
    let mut rotations = random_rotations(&mut rng, rig.skeleton.len(), poses.degrees.to_radians());
    if poses.still_root {
        for root in rig.skeleton.roots() {
            rotations[root] = Quat::IDENTITY;
        }
    }
    (rig.skeleton, gt.mesh.positions) = posed_by(rig, &gt.mesh.positions, &rotations);
    gt.mesh.normals = None;
    gt
}

fn prediction_path(dir: &Path, entry: &ManifestEntry) -> Option<PathBuf> {
    let rel = Path::new(&entry.file);
    let mut candidates: Vec<PathBuf> =
        armo_io::rigged_extensions().iter().map(|ext| dir.join(rel).with_extension(ext)).collect();
    candidates.push(dir.join(format!("{}_rig.txt", entry.id)));
    candidates.push(dir.join(rel.with_extension("txt")));
    candidates.into_iter().find(|c| c.is_file())
}

/// Called with each method's prediction as it is measured: the row (its metrics), the GT model
/// as the method saw it (posed where the row is) and the predicted skeleton. For review sheets.
pub type OnPrediction<'a> = &'a (dyn Fn(&Row, &Model, &armo_core::Skeleton) + Sync);

fn evaluate_one(
    gt_dir: &Manifest,
    entry: &ManifestEntry,
    pose: (usize, Poses),
    source: &EvalSource,
    with_skin: bool,
    on_prediction: Option<OnPrediction>,
) -> Row {
    let mut row = Row {
        id: armo_eval::posed_id(&entry.id, pose.0),
        category: entry.category.clone(),
        skeleton: None,
        skin: None,
        error: None,
    };
    let mut predicted = None;
    let result = (|| -> Result<Model> {
        let gt = posed(armo_io::read_model(&gt_dir.path_of(entry))?, &entry.id, pose.0, pose.1);
        let gt_rig = gt.rig.as_ref().ok_or_else(|| anyhow!("ground truth has no skeleton"))?;
        match source {
            EvalSource::Predictions(dir) => {
                let path = prediction_path(dir, entry)
                    .ok_or_else(|| anyhow!("no prediction in {}", dir.display()))?;
                let pred: Model = armo_io::read_model(&path)?;
                let rig = pred.rig.as_ref().ok_or_else(|| anyhow!("{}: no skeleton", path.display()))?;
                row.skeleton = Some(skeleton_metrics(&rig.skeleton, &gt_rig.skeleton, &gt.mesh));
                if with_skin {
                    if pred.mesh.vertex_count() != gt.mesh.vertex_count()
                        || rig.skeleton.len() != gt_rig.skeleton.len()
                    {
                        bail!("{}: skin evaluation needs the GT mesh and skeleton", path.display());
                    }
                    row.skin = Some(skin_metrics(&rig.skin, &gt_rig.skin, &gt_rig.skeleton, &gt.mesh));
                }
            }
            EvalSource::Methods { skeleton, skinning } => {
                if let Some(method) = skeleton {
                    let skeleton = method.skeleton(&gt.mesh)?;
                    row.skeleton = Some(skeleton_metrics(&skeleton, &gt_rig.skeleton, &gt.mesh));
                    predicted = Some(skeleton);
                }
                if let Some(method) = skinning {
                    let weights = method.skin(&gt.mesh, &gt_rig.skeleton)?;
                    row.skin = Some(skin_metrics(&weights, &gt_rig.skin, &gt_rig.skeleton, &gt.mesh));
                }
            }
        }
        Ok(gt)
    })();
    match result {
        Ok(gt) => {
            if let (Some(on_prediction), Some(skeleton)) = (on_prediction, &predicted) {
                on_prediction(&row, &gt, skeleton);
            }
        }
        Err(e) => {
            row.skeleton = None;
            row.skin = None;
            row.error = Some(format!("{e:#}"));
        }
    }
    row
}

/// Evaluates `source` on every GT model (in parallel), at rest and in `poses`; `tick` is called
/// once per model and pose done, and `on_prediction` (if given) with each method's skeleton.
pub fn evaluate(
    gt: &GroundTruth,
    source: &EvalSource,
    poses: Poses,
    with_skin: bool,
    tick: &(dyn Fn() + Sync),
    on_prediction: Option<OnPrediction>,
) -> Table {
    let jobs: Vec<(&ManifestEntry, usize)> =
        gt.manifest.entries.iter().flat_map(|e| (0..=poses.count).map(move |k| (e, k))).collect();
    let rows = jobs
        .par_iter()
        .map(|&(entry, k)| {
            let row = evaluate_one(&gt.manifest, entry, (k, poses), source, with_skin, on_prediction);
            tick();
            row
        })
        .collect();
    Table { rows }
}

#[cfg(test)]
mod tests {
    use armo_core::Vec3;

    use super::*;

    #[test]
    fn a_still_root_keeps_the_model_upright_and_moves_its_parts_as_the_full_pose() {
        let rest = armo_testkit::rigged_tube(2.0, 9, 4);
        let pose = |still_root| {
            let poses = Poses { count: 1, degrees: 30.0, still_root };
            posed(rest.clone(), "tube", 1, poses).rig.unwrap().skeleton.positions
        };
        let (full, still) = (pose(false), pose(true));
        let at_rest = &rest.rig.as_ref().unwrap().skeleton.positions;
        // The root's own bone turns only in the full pose.
        let first_bone = |p: &[Vec3]| (p[1] - p[0]).normalize();
        assert!(first_bone(&still).distance(first_bone(at_rest)) < 1e-5);
        assert!(first_bone(&full).distance(first_bone(at_rest)) > 1e-2);
        // Further down, the joints bend as in the full pose: the angle at joint 1 is the same.
        let bend = |p: &[Vec3]| (p[1] - p[0]).angle_between(p[2] - p[1]);
        assert!(bend(&still) > 1e-2);
        assert!((bend(&still) - bend(&full)).abs() < 1e-4);
    }
}
