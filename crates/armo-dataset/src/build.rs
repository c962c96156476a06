//! Building a training set from a pile of rigged files (the paper's OmniRig pipeline, §3.1):
//! each file is read, checked against filters that each have a reason code, normalised to model
//! space (docs/protocol §1, the transform kept), labelled (from a labels file, else a marked
//! guess), deduplicated by geometry, split 20:1 per category, and written as Parquet shards with
//! an index. Work is kept per file under `OUT/.parts/`, so a rerun skips what is done and the
//! jobs of `--shard i/n` build one set together before [`assemble`] joins them.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use armo_core::{LabelledModel, Model, Normalization, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{DataError, read_parquet, write_parquet};

/// Thresholds of the filters, and the one repair (defaults as documented on each).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Filters {
    /// Fewest triangles (10).
    pub min_triangles: usize,
    /// Most triangles (500,000).
    pub max_triangles: usize,
    /// Largest share of vertices without skin weight (0.05).
    pub max_unweighted: f32,
    /// Farthest a joint may lie outside the mesh's box, as a share of its longest side (0.1).
    pub max_joint_outside: f32,
    /// Fewest and most joints that move vertices, after non-influencing helpers are left out (2, 100).
    pub min_joints: usize,
    pub max_joints: usize,
    /// Not a filter but the one repair: a model whose orientation is flagged (see
    /// [`Outcome::flags`]) is turned by the axis-aligned turn that clears its flags and makes
    /// its limbs hang down the most (the vertices each chain's end joint moves lying below it),
    /// when clearly more than before (off).
    #[serde(default)]
    pub fix_up_axis: bool,
    /// Largest share of bones (to joints that move vertices) of (almost) zero length (0.2;
    /// shorter than 0.1% of the model; a single such bone is always allowed).
    pub max_zero_bones: f32,
}

impl Default for Filters {
    fn default() -> Self {
        Self {
            min_triangles: 10,
            max_triangles: 500_000,
            max_unweighted: 0.05,
            max_joint_outside: 0.1,
            min_joints: 2,
            max_joints: 100,
            max_zero_bones: 0.2,
            fix_up_axis: false,
        }
    }
}

/// What happened to one input file: kept (with its facts) or dropped for a reason.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Outcome {
    pub file: String,
    pub id: String,
    /// `None`: kept. Otherwise one of `unreadable`, `no_skeleton`, `no_skin`, `poor_mesh`,
    /// `skin_mismatch`, `misaligned`, `unreasonable_skeleton`, `duplicate`, `reviewed`.
    pub rejected: Option<String>,
    pub detail: String,
    pub category: String,
    /// `labels` when the labels file named it, `guess` otherwise.
    pub category_source: String,
    pub vertices: usize,
    pub triangles: usize,
    pub joints: usize,
    pub deforming_joints: usize,
    /// The model-space transform: `(p − center) · scale`.
    pub center: [f32; 3],
    pub scale: f32,
    /// Order-independent hash of the model-space geometry (duplicates share it).
    pub geometry_hash: u64,
    /// Things a person should look at: `stands_tall` (an animal taller than long whose joints
    /// spread mostly up: on its tail?), `lies_flat` (a character lower than 0.6 of its depth: lying down?),
    /// `upside_down` (most end joints below the root in a character).
    pub flags: Vec<String>,
    /// When `fix_up_axis` turned the model: the file's axis that is +y in model space (`+z`,
    /// `-x`, ...); the model-space transform is then this turn after `(p − center) · scale`.
    #[serde(default)]
    pub up: String,
}

impl Outcome {
    /// A kept outcome with no facts yet.
    pub fn new(file: &str, id: &str) -> Self {
        Self {
            file: file.to_string(),
            id: id.to_string(),
            rejected: None,
            detail: String::new(),
            category: String::new(),
            category_source: String::new(),
            vertices: 0,
            triangles: 0,
            joints: 0,
            deforming_joints: 0,
            center: [0.0; 3],
            scale: 1.0,
            geometry_hash: 0,
            flags: Vec::new(),
            up: String::new(),
        }
    }
}

/// The files under `inputs` that carry a rig (glTF, GLB, FBX, RigNet `.txt`), sorted.
pub fn scan(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, DataError> {
    let mut files = Vec::new();
    let mut stack: Vec<PathBuf> = inputs.to_vec();
    while let Some(path) = stack.pop() {
        let meta = std::fs::symlink_metadata(&path)
            .map_err(|e| armo_io::IoError::Io { path: path.clone(), source: e })?;
        if meta.is_dir() {
            for entry in std::fs::read_dir(&path)
                .map_err(|e| armo_io::IoError::Io { path: path.clone(), source: e })?
            {
                let entry = entry.map_err(|e| armo_io::IoError::Io { path: path.clone(), source: e })?;
                stack.push(entry.path());
            }
        } else if meta.is_file() && is_rig_file(&path) {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

fn is_rig_file(path: &Path) -> bool {
    let rignet = path.extension().is_some_and(|e| e == "txt")
        && path.file_stem().is_some_and(|s| s.to_string_lossy().ends_with(armo_io::RIGNET_SUFFIX));
    armo_io::is_rigged_file(path) || rignet
}

/// Labels: model file (relative to an input folder) → category; a `manifest.csv`
/// (columns `file` and `category`) is a labels file.
pub fn read_labels(path: &Path) -> Result<HashMap<String, String>, DataError> {
    let fail = |message: String| DataError::Format { path: path.display().to_string(), message };
    let mut reader = csv::Reader::from_path(path).map_err(|e| fail(e.to_string()))?;
    let headers = reader.headers().map_err(|e| fail(e.to_string()))?.clone();
    let column = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| fail(format!("no column {name:?}")))
    };
    let (file, category) = (column("file")?, column("category")?);
    let mut labels = HashMap::new();
    for row in reader.records() {
        let row = row.map_err(|e| fail(e.to_string()))?;
        if let (Some(f), Some(c)) = (row.get(file), row.get(category)) {
            labels.insert(f.to_string(), c.to_string());
        }
    }
    Ok(labels)
}

/// The label of `file` (id `id`): by its path under its input folder (`id` with the file's
/// extension), then by shorter and shorter tails of that path (a labels file written for a
/// folder below the input), then by the full path or the bare id.
fn label_of<'a>(labels: &'a HashMap<String, String>, file: &Path, id: &str) -> Option<&'a String> {
    let relative = match file.extension().map(|e| e.to_string_lossy()) {
        Some(ext) if !id.ends_with(&format!(".{ext}")) => format!("{id}.{ext}"),
        _ => id.to_string(),
    };
    let mut tail = relative.as_str();
    loop {
        if let Some(c) = labels.get(tail) {
            return Some(c);
        }
        match tail.split_once('/') {
            Some((_, rest)) => tail = rest,
            None => break,
        }
    }
    labels.get(&file.display().to_string()).or_else(|| labels.get(id))
}

/// The id of `file` found under `root`: its path without extension, `/`-separated.
pub fn id_of(file: &Path, root: &Path) -> String {
    let relative = file.strip_prefix(root).unwrap_or(file);
    relative.with_extension("").to_string_lossy().replace('\\', "/")
}

/// `(file, id)` for every `(file, root)` (each file found under its root), the ids made unique:
/// files whose ids collide (`a.fbx` beside `a.glb`, one path under two inputs) keep their
/// extension, then a number.
pub fn unique_ids(files: Vec<(PathBuf, PathBuf)>) -> Vec<(PathBuf, String)> {
    let ids: Vec<String> = files.iter().map(|(f, root)| id_of(f, root)).collect();
    let mut count: HashMap<&str, usize> = HashMap::new();
    ids.iter().for_each(|id| *count.entry(id.as_str()).or_default() += 1);
    let mut taken = std::collections::HashSet::new();
    let mut out = Vec::with_capacity(files.len());
    for ((file, _), id) in files.iter().zip(&ids) {
        let mut unique = id.clone();
        if count[id.as_str()] > 1 {
            unique = format!("{id}.{}", file.extension().unwrap_or_default().to_string_lossy());
        }
        let base = unique.clone();
        let mut n = 2;
        while !taken.insert(unique.clone()) {
            unique = format!("{base}~{n}");
            n += 1;
        }
        out.push((file.clone(), unique));
    }
    out
}

/// Reads and checks one file. Never panics on a bad file: every failure is an outcome.
pub fn examine(
    file: &Path,
    id: &str,
    labels: &HashMap<String, String>,
    filters: &Filters,
) -> (Outcome, Option<LabelledModel>) {
    let mut outcome = Outcome::new(&file.display().to_string(), id);
    let reject = |mut o: Outcome, code: &str, detail: String| {
        o.rejected = Some(code.to_string());
        o.detail = detail;
        (o, None)
    };
    let model = match armo_io::read_model(file) {
        Ok(m) => m,
        Err(e) => return reject(outcome, "unreadable", e.to_string()),
    };
    if let Err((code, detail)) = check(&model, filters, &mut outcome) {
        return reject(outcome, code, detail);
    }
    let space = Normalization::model_space(&model.mesh);
    let mut normalized = normalize(&model, &space);
    outcome.center = space.center.to_array();
    outcome.scale = space.scale;
    outcome.geometry_hash = geometry_hash(&normalized.mesh.positions);
    let key = label_of(labels, file, id);
    (outcome.category, outcome.category_source) = match key {
        Some(c) => (c.clone(), "labels".into()),
        None => (guess_category(&normalized), "guess".into()),
    };
    outcome.flags = orientation_flags(&normalized, &outcome.category);
    if filters.fix_up_axis
        && !outcome.flags.is_empty()
        && let Some((up, turned)) = upright(&normalized, &outcome.category)
    {
        outcome.detail =
            format!("turned upright (was {}; +y is now the file's {up})", outcome.flags.join(" "));
        (normalized, outcome.up, outcome.flags) = (turned, up, Vec::new());
    }
    let record = LabelledModel {
        id: id.to_string(),
        category: outcome.category.clone(),
        source: outcome.file.clone(),
        model: normalized,
    };
    (outcome, Some(record))
}

/// The first filter `model` fails, as its reason code and a detail, filling in the facts the
/// filters look at (sizes and joint counts) as it goes. The generator's tests hold its models
/// to these filters too.
pub fn check(model: &Model, filters: &Filters, outcome: &mut Outcome) -> Result<(), (&'static str, String)> {
    let mesh = &model.mesh;
    (outcome.vertices, outcome.triangles) = (mesh.vertex_count(), mesh.triangles.len());
    let Some(rig) = &model.rig else {
        return Err(("no_skeleton", "the file has no skeleton".into()));
    };
    outcome.joints = rig.skeleton.len();
    let used = rig.skin.joints_used(rig.skeleton.len());
    outcome.deforming_joints = used.iter().filter(|&&u| u).count();
    if outcome.deforming_joints == 0 {
        return Err(("no_skin", "no vertex has a skin weight".into()));
    }
    let degenerate = mesh.triangles.iter().filter(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]).count();
    if outcome.triangles < filters.min_triangles || outcome.triangles > filters.max_triangles {
        let detail = format!(
            "{} triangles, outside {}..={}",
            outcome.triangles, filters.min_triangles, filters.max_triangles
        );
        return Err(("poor_mesh", detail));
    }
    if degenerate * 2 > outcome.triangles {
        let detail = format!("{degenerate} of {} triangles are degenerate", outcome.triangles);
        return Err(("poor_mesh", detail));
    }
    let unweighted = rig.skin.unweighted_count() as f32 / outcome.vertices.max(1) as f32;
    if unweighted > filters.max_unweighted {
        return Err(("skin_mismatch", format!("{:.0}% of vertices have no weight", 100.0 * unweighted)));
    }
    let space = Normalization::model_space(mesh);
    let size = 2.0 / space.scale;
    let (lo, hi) = mesh.bounds().expect("a valid mesh has vertices");
    let outside = rig
        .skeleton
        .positions
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(p, _)| (lo - *p).max(*p - hi).max(Vec3::ZERO).length())
        .fold(0.0f32, f32::max);
    if outside > filters.max_joint_outside * size {
        return Err((
            "misaligned",
            format!("a joint lies {:.0}% of the model's size outside its box", 100.0 * outside / size),
        ));
    }
    if outcome.deforming_joints < filters.min_joints || outcome.deforming_joints > filters.max_joints {
        let detail = format!(
            "{} joints move vertices, outside {}..={}",
            outcome.deforming_joints, filters.min_joints, filters.max_joints
        );
        return Err(("unreasonable_skeleton", detail));
    }
    // Bones to joints that move vertices: a helper on its parent (an IK target, a control root)
    // is common and harmless, as in the joint count.
    let bones: Vec<f32> = rig
        .skeleton
        .bones()
        .filter(|&(_, c)| used[c])
        .map(|(p, c)| rig.skeleton.positions[p].distance(rig.skeleton.positions[c]))
        .collect();
    let zero = bones.iter().filter(|&&l| l < 1e-3 * size).count();
    // One coincident helper is common in small rigs; more than that and a share are not.
    if zero >= 2 && zero as f32 > filters.max_zero_bones * bones.len() as f32 {
        return Err(("unreasonable_skeleton", format!("{zero} of {} bones have no length", bones.len())));
    }
    Ok(())
}

/// `model` in model space by `space` (mesh, joints; the skin and clips' frames unchanged but the
/// clips dropped: a training set holds rest poses).
fn normalize(model: &Model, space: &Normalization) -> Model {
    let mut out = model.clone();
    out.mesh = armo_core::Mesh::new(space.apply_all(&model.mesh.positions), model.mesh.triangles.clone());
    if let Some(rig) = &mut out.rig {
        rig.skeleton.positions = space.apply_all(&rig.skeleton.positions);
        rig.animations.clear();
    }
    out
}

/// FNV-1a over the sorted, millimetre-quantised (in model space) positions.
fn geometry_hash(positions: &[Vec3]) -> u64 {
    let mut keys: Vec<[i32; 3]> =
        positions.iter().map(|p| (*p * 1000.0).round().as_ivec3().to_array()).collect();
    keys.sort_unstable();
    armo_core::fnv1a(keys.iter().flatten().flat_map(|v| v.to_le_bytes()))
}

/// A rough category from the shape, for files no label names (marked `guess`): tall and
/// narrow with many joints a character, long and low an animal, else `other`.
fn guess_category(model: &Model) -> String {
    let (lo, hi) = model.mesh.bounds().expect("valid mesh");
    let e = hi - lo;
    let joints = model.rig.as_ref().map_or(0, |r| r.skeleton.len());
    let guess = if e.y > 1.3 * e.x.max(e.z) {
        if joints >= 30 { "complex_character" } else { "simple_character" }
    } else if e.x.max(e.z) > 1.3 * e.y {
        "animal"
    } else {
        "other"
    };
    guess.to_string()
}

/// Flags for a person to check, from the model-space mesh and skeleton (y up).
fn orientation_flags(model: &Model, category: &str) -> Vec<String> {
    let mut flags = Vec::new();
    let (lo, hi) = model.mesh.bounds().expect("valid mesh");
    let e = hi - lo;
    let character = category.ends_with("_character");
    // An animal is longer than it is tall; a character taller than it is deep (its width may
    // be its arm span).
    // Its joints spreading mostly up, not only its box being tall: boxy mobs (a cow, a calf)
    // and antlered deer are taller than long yet stand right.
    let upright_spine =
        model.rig.as_ref().and_then(|r| spread_axis(&r.skeleton)).is_some_and(|a| a.y.abs() > 0.8);
    if category == "animal" && e.y > e.x.max(e.z) && upright_spine {
        flags.push("stands_tall".to_string());
    }
    if character && e.y < 0.6 * e.z {
        flags.push("lies_flat".to_string());
    }
    if character && let Some(rig) = &model.rig {
        let s = &rig.skeleton;
        let children = s.children();
        let ends: Vec<usize> = (0..s.len()).filter(|&j| children[j].is_empty()).collect();
        if let Some(&root) = s.roots().first() {
            let below = ends.iter().filter(|&&j| s.positions[j].y < s.positions[root].y).count();
            // Feet and hands below the root: fine; head and hands above and nothing below is not.
            if !ends.is_empty() && below * 4 < ends.len() && s.positions[root].y > 0.3 {
                flags.push("upside_down".to_string());
            }
        }
    }
    flags
}

/// How much more a turn must make the limbs hang down ([`feet_down`]) than they did.
const MIN_FEET_GAIN: f32 = 0.3;

/// The axis-aligned turn (a quarter turn about x or z, or a half turn) that clears `model`'s
/// orientation flags and makes its limbs hang down the most ([`feet_down`]), with the file's
/// axis that now points up; `None` when no turn clears them and gains at least
/// [`MIN_FEET_GAIN`]. The box stays centred with the same longest side, so the model stays in model
/// space.
fn upright(model: &Model, category: &str) -> Option<(String, Model)> {
    use std::f32::consts::{FRAC_PI_2, PI};
    let turns = [
        glam::Quat::from_rotation_x(FRAC_PI_2),
        glam::Quat::from_rotation_x(-FRAC_PI_2),
        glam::Quat::from_rotation_z(FRAC_PI_2),
        glam::Quat::from_rotation_z(-FRAC_PI_2),
        glam::Quat::from_rotation_x(PI),
    ];
    // A turn must clearly bring the limbs down, not only clear a flag.
    let mut best: Option<(f32, glam::Quat, Model)> = None;
    let before = feet_down(model);
    for turn in turns {
        let mut turned = model.clone();
        turned.mesh.positions.iter_mut().for_each(|p| *p = turn * *p);
        if let Some(normals) = &mut turned.mesh.normals {
            normals.iter_mut().for_each(|n| *n = turn * *n);
        }
        let Some(rig) = &mut turned.rig else { return None };
        rig.skeleton.positions.iter_mut().for_each(|p| *p = turn * *p);
        if !orientation_flags(&turned, category).is_empty() {
            continue;
        }
        let score = feet_down(&turned);
        // Earlier turns win ties: quarter turns before the half turn.
        if score >= before + MIN_FEET_GAIN && best.as_ref().is_none_or(|b| score > b.0) {
            best = Some((score, turn, turned));
        }
    }
    let (_, turn, turned) = best?;
    let from = turn.inverse() * Vec3::Y;
    let axis = from.abs().max_position();
    let sign = if from[axis] > 0.0 { '+' } else { '-' };
    Some((format!("{sign}{}", ['x', 'y', 'z'][axis]), turned))
}

/// How much the limbs hang down, from −1 to 1: the mean, over the joints at the ends of the
/// chains that move vertices (legs, arms, head, tail), of how straight down the centre of the
/// vertices each moves lies from it. A standing creature's legs hang below their joints, also
/// in game rigs whose leg joints sit at the hips; on its tail they stick out sideways, on its
/// back they point up.
fn feet_down(model: &Model) -> f32 {
    let Some(rig) = &model.rig else { return 0.0 };
    let s = &rig.skeleton;
    let used = rig.skin.joints_used(s.len());
    let mut sums = vec![(Vec3::ZERO, 0.0f32); s.len()];
    for (p, influences) in model.mesh.positions.iter().zip(&rig.skin.influences) {
        for i in influences {
            let entry = &mut sums[i.joint as usize];
            (entry.0, entry.1) = (entry.0 + *p * i.weight, entry.1 + i.weight);
        }
    }
    // A chain's end: a joint that moves vertices with no joint below it that does.
    let mut moves_below = vec![false; s.len()];
    // Children before parents (files may list a child first).
    for j in s.topological_order().into_iter().rev() {
        if let Some(p) = s.parents[j] {
            moves_below[p] |= used[j] || moves_below[j];
        }
    }
    let (mut total, mut count) = (0.0f32, 0usize);
    for j in (0..s.len()).filter(|&j| used[j] && !moves_below[j] && s.parents[j].is_some()) {
        let (sum, weight) = sums[j];
        let Some(d) = (sum / weight.max(1e-12) - s.positions[j]).try_normalize() else { continue };
        total -= d.y;
        count += 1;
    }
    if count == 0 { 0.0 } else { total / count as f32 }
}

/// The direction along which a skeleton's joints spread most (unit; its sign is arbitrary):
/// a creature's body axis, head to tail, when its legs are shorter than its body.
fn spread_axis(s: &armo_core::Skeleton) -> Option<Vec3> {
    let n = s.positions.len();
    if n < 3 {
        return None;
    }
    let mean = s.positions.iter().copied().sum::<Vec3>() / n as f32;
    let mut cov = glam::Mat3::ZERO;
    for p in &s.positions {
        let d = *p - mean;
        cov += glam::Mat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    // Power iteration from a start not orthogonal to any axis.
    let mut v = Vec3::new(0.577, 0.578, 0.576);
    for _ in 0..64 {
        v = (cov * v).try_normalize()?;
    }
    Some(v)
}

/// Where a file's outcome (and, when kept, its model) is kept between runs.
fn part_paths(out: &Path, id: &str) -> (PathBuf, PathBuf) {
    let name: String =
        id.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    let hash = armo_core::fnv1a(id.bytes());
    let stem = format!("{name}-{hash:016x}");
    let parts = out.join(".parts");
    (parts.join(format!("{stem}.json")), parts.join(format!("{stem}.parquet")))
}

/// Examines `files` (path, id) in parallel, skipping those a previous run finished, and keeps
/// each outcome under `OUT/.parts/`. A folder built with other filters or labels is refused, so
/// parts never mix settings. `progress` is called once per file.
pub fn examine_all(
    files: &[(PathBuf, String)],
    out: &Path,
    labels: &HashMap<String, String>,
    filters: &Filters,
    progress: &(dyn Fn() + Sync),
) -> Result<usize, DataError> {
    let parts = out.join(".parts");
    std::fs::create_dir_all(&parts).map_err(|e| armo_io::IoError::Io { path: out.to_owned(), source: e })?;
    let mut sorted: Vec<(&String, &String)> = labels.iter().collect();
    sorted.sort();
    let settings = serde_json::to_vec_pretty(&serde_json::json!({ "filters": filters, "labels": sorted }))
        .expect("settings serialise");
    let settings_path = parts.join("settings.json");
    match armo_io::read_bytes(&settings_path) {
        Ok(before) if before != settings => {
            return Err(DataError::Format {
                path: out.display().to_string(),
                message: "was built with other filters or labels (or by an older armo); remove its .parts folder to start over, \
                          or choose another --out"
                    .into(),
            });
        }
        Ok(_) => {}
        Err(_) => armo_io::write_atomic(&settings_path, |w| w.write_all(&settings))?,
    }
    let done = files
        .par_iter()
        .map(|(file, id)| {
            let (json, parquet) = part_paths(out, id);
            if json.is_file() {
                progress();
                return Ok(0);
            }
            let (outcome, record) = examine(file, id, labels, filters);
            if let Some(record) = record {
                write_parquet(&parquet, std::slice::from_ref(&record), 1)?;
            }
            let text = serde_json::to_vec(&outcome).expect("outcomes serialise");
            // The outcome is written last: a part with its JSON is complete.
            armo_io::write_atomic(&json, |w| w.write_all(&text))?;
            progress();
            Ok(1)
        })
        .collect::<Result<Vec<usize>, DataError>>()?;
    Ok(done.iter().sum())
}

/// What [`assemble`] wrote.
#[derive(Debug, Default)]
pub struct Summary {
    pub kept: usize,
    /// Per reason code, the files dropped.
    pub rejected: Vec<(String, usize)>,
    /// (category, train, test).
    pub per_category: Vec<(String, usize, usize)>,
    pub shards: Vec<PathBuf>,
}

/// Joins the parts under `OUT/.parts/` into the data set (only those of `only`'s ids when
/// given: the files of this build), drops models named in `reviewed` (by id or file) and
/// geometry duplicates (the first id in order is kept), splits 20:1 per category, and writes
/// `train-NNNNN.parquet` and `test-NNNNN.parquet` shards of `per_shard` models (older shards
/// removed), `index.csv` (one row per kept model), `rejects.csv` and `report.md`.
pub fn assemble(
    out: &Path,
    per_shard: usize,
    reviewed: &std::collections::HashSet<String>,
    only: Option<&std::collections::HashSet<String>>,
) -> Result<Summary, DataError> {
    let parts = out.join(".parts");
    let io = |e: std::io::Error| DataError::Io(armo_io::IoError::Io { path: parts.clone(), source: e });
    let mut outcomes: Vec<Outcome> = Vec::new();
    for entry in std::fs::read_dir(&parts).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path.extension().is_some_and(|e| e == "json") && !path.ends_with("settings.json") {
            let bytes = armo_io::read_bytes(&path)?;
            let outcome: Outcome = serde_json::from_slice(&bytes).map_err(|e| DataError::Format {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
            if only.is_none_or(|ids| ids.contains(&outcome.id)) {
                outcomes.push(outcome);
            }
        }
    }
    outcomes.sort_by(|a, b| a.id.cmp(&b.id));
    for o in outcomes.iter_mut().filter(|o| o.rejected.is_none()) {
        if reviewed.contains(&o.id) || reviewed.contains(&o.file) {
            (o.rejected, o.detail) = (Some("reviewed".into()), "rejected at review".into());
        }
    }
    for entry in std::fs::read_dir(out).map_err(io)? {
        let path = entry.map_err(io)?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy().into_owned();
        if (name.starts_with("train-") || name.starts_with("test-")) && name.ends_with(".parquet") {
            std::fs::remove_file(&path).map_err(io)?;
        }
    }
    let mut first_of: HashMap<u64, String> = HashMap::new();
    for o in outcomes.iter_mut().filter(|o| o.rejected.is_none()) {
        if let Some(first) = first_of.get(&o.geometry_hash) {
            o.rejected = Some("duplicate".into());
            o.detail = format!("the same geometry as {first}");
        } else {
            first_of.insert(o.geometry_hash, o.id.clone());
        }
    }
    let kept: Vec<&Outcome> = outcomes.iter().filter(|o| o.rejected.is_none()).collect();
    let keys: Vec<(&str, &str)> = kept.iter().map(|o| (o.id.as_str(), o.category.as_str())).collect();
    let test = armo_io::manifest::split_20_to_1(&keys);
    let mut summary = Summary { kept: kept.len(), ..Summary::default() };
    let mut index = csv::Writer::from_writer(Vec::new());
    index
        .write_record([
            "id",
            "file",
            "category",
            "category_source",
            "split",
            "shard",
            "vertices",
            "triangles",
            "joints",
            "deforming_joints",
            "center_x",
            "center_y",
            "center_z",
            "scale",
            "flags",
            "up",
        ])
        .map_err(|e| DataError::Format { path: "index.csv".into(), message: e.to_string() })?;
    for split in ["train", "test"] {
        let members: Vec<&Outcome> =
            kept.iter().zip(&test).filter(|(_, t)| (**t) == (split == "test")).map(|(o, _)| *o).collect();
        for (k, chunk) in members.chunks(per_shard.max(1)).enumerate() {
            let shard = out.join(format!("{split}-{k:05}.parquet"));
            let mut records = Vec::with_capacity(chunk.len());
            for o in chunk {
                let (_, parquet) = part_paths(out, &o.id);
                records.extend(read_parquet(&parquet)?);
                index
                    .write_record([
                        o.id.clone(),
                        o.file.clone(),
                        o.category.clone(),
                        o.category_source.clone(),
                        split.to_string(),
                        shard.file_name().unwrap().to_string_lossy().into_owned(),
                        o.vertices.to_string(),
                        o.triangles.to_string(),
                        o.joints.to_string(),
                        o.deforming_joints.to_string(),
                        o.center[0].to_string(),
                        o.center[1].to_string(),
                        o.center[2].to_string(),
                        o.scale.to_string(),
                        o.flags.join(" "),
                        o.up.clone(),
                    ])
                    .map_err(|e| DataError::Format { path: "index.csv".into(), message: e.to_string() })?;
            }
            write_parquet(&shard, &records, 64)?;
            summary.shards.push(shard);
        }
    }
    let index = index
        .into_inner()
        .map_err(|e| DataError::Format { path: "index.csv".into(), message: e.to_string() })?;
    armo_io::write_atomic(&out.join("index.csv"), |w| w.write_all(&index))?;
    let mut rejects = csv::Writer::from_writer(Vec::new());
    let mut reasons: HashMap<String, usize> = HashMap::new();
    let csv_error = |e: csv::Error| DataError::Format { path: "rejects.csv".into(), message: e.to_string() };
    rejects.write_record(["file", "reason", "detail"]).map_err(csv_error)?;
    for o in outcomes.iter() {
        if let Some(reason) = &o.rejected {
            rejects.write_record([o.file.as_str(), reason, &o.detail]).map_err(csv_error)?;
            *reasons.entry(reason.clone()).or_default() += 1;
        }
    }
    let rejects = rejects
        .into_inner()
        .map_err(|e| DataError::Format { path: "rejects.csv".into(), message: e.to_string() })?;
    armo_io::write_atomic(&out.join("rejects.csv"), |w| w.write_all(&rejects))?;
    summary.rejected = reasons.into_iter().collect();
    summary.rejected.sort();
    let mut categories: HashMap<&str, (usize, usize)> = HashMap::new();
    for (o, &t) in kept.iter().zip(&test) {
        let c = categories.entry(o.category.as_str()).or_default();
        if t { c.1 += 1 } else { c.0 += 1 }
    }
    summary.per_category = categories.into_iter().map(|(c, (a, b))| (c.to_string(), a, b)).collect();
    summary.per_category.sort();
    let report = report(&summary, &outcomes);
    armo_io::write_atomic(&out.join("report.md"), |w| w.write_all(report.as_bytes()))?;
    Ok(summary)
}

fn report(summary: &Summary, outcomes: &[Outcome]) -> String {
    let mut r = format!(
        "# Data set\n\n{} files read: {} kept, {} dropped.\n\n",
        outcomes.len(),
        summary.kept,
        outcomes.len() - summary.kept
    );
    r += "| dropped because | files |\n|---|---|\n";
    for (reason, n) in &summary.rejected {
        r += &format!("| {reason} | {n} |\n");
    }
    r += "\n| category | train | test |\n|---|---|---|\n";
    for (c, train, test) in &summary.per_category {
        r += &format!("| {c} | {train} | {test} |\n");
    }
    let guessed = outcomes.iter().filter(|o| o.rejected.is_none() && o.category_source == "guess").count();
    let flagged: Vec<&Outcome> =
        outcomes.iter().filter(|o| o.rejected.is_none() && !o.flags.is_empty()).collect();
    r += &format!(
        "\n{guessed} categories are guesses (no label named the file). {} models are flagged for a look:\n\n",
        flagged.len()
    );
    for o in flagged {
        r += &format!("- `{}`: {}\n", o.id, o.flags.join(", "));
    }
    r
}
