//! RigNet's text rig format, the interchange format of RigNet, MagicArticulate and Puppeteer:
//!
//! ```text
//! joints NAME x y z        one per joint
//! root NAME
//! hier PARENT CHILD        one per bone
//! skin VID NAME W NAME W … one per vertex; VID indexes the OBJ's `v` lines from 0
//! ```
//!
//! The rig file holds no mesh; it sits beside one. Reading `DIR/NAME.txt` looks for the mesh at
//! `DIR/NAME.obj`, then (for `NAME_rig.txt`) `DIR/NAME.obj` without the suffix, then RigNet's own
//! layout `DIR/../obj/NAME.obj`. Writing `DIR/NAME.txt` (or `NAME_rig.txt`) also writes
//! `DIR/NAME.obj`, both or neither ([`write_atomic_all`]); [`Format::outputs`] names both, so
//! callers can refuse to replace an input or say that a file beside the output is replaced. The format names joints, so names are made unique and spaces replaced by `_`;
//! it has one root, so a forest is written with its extra roots attached to the nearest joint of
//! the main tree ([`Skeleton::with_single_root`]).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use armo_core::{Influence, Model, Rig, Skeleton, Skin, Vec3};

use crate::atomic::Fill;
use crate::limits::{Limits, read_regular_file};
use crate::mesh_formats::{parse_obj, write_obj};
use crate::names::unique_names;
use crate::{Format, Imported, IoError, write_atomic_all};

/// The suffix RigNet-style tools append to a rig file's stem.
pub const RIGNET_SUFFIX: &str = "_rig";

pub struct RigNet;

impl Format for RigNet {
    fn name(&self) -> &'static str {
        "RigNet txt"
    }
    fn extensions(&self) -> &'static [&'static str] {
        &["txt"]
    }
    fn carries_rig(&self) -> bool {
        true
    }
    fn holds_mesh(&self) -> bool {
        false
    }
    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError> {
        let bytes = read_regular_file(path, limits.max_file_bytes)?;
        let text =
            String::from_utf8(bytes).map_err(|_| IoError::parse(path, "RigNet txt", "not UTF-8 text"))?;
        let candidates = mesh_candidates(path);
        let mesh_path = candidates.iter().find(|c| c.is_file()).ok_or_else(|| {
            let list: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
            IoError::parse(
                path,
                "RigNet txt",
                format!("no mesh beside the rig; looked for {}", list.join(", ")),
            )
        })?;
        let obj = read_regular_file(mesh_path, limits.max_file_bytes)?;
        let mesh =
            parse_obj(obj.as_slice(), limits).map_err(|m| IoError::parse(mesh_path, "OBJ", m))?.shape();
        let mut warnings = Vec::new();
        let rig = parse_rig(&text, mesh.vertex_count(), &mut warnings)
            .map_err(|m| IoError::parse(path, "RigNet txt", m))?;
        Ok(Imported { model: Model { mesh, rig: Some(rig) }, warnings })
    }
    fn write(&self, model: &Model, path: &Path) -> Result<(), IoError> {
        let rig = model.rig.as_ref().ok_or(IoError::Unsupported {
            path: path.to_owned(),
            format: "RigNet txt",
            what: "writing a model without a skeleton",
        })?;
        let text = rig_text(rig);
        let mesh: Fill = Box::new(|w| write_obj(&model.mesh, w));
        let rig: Fill = Box::new(move |w| w.write_all(text.as_bytes()));
        write_atomic_all(vec![(mesh_path_for(path), mesh), (path.to_owned(), rig)])
    }
    fn outputs(&self, path: &Path) -> Vec<PathBuf> {
        vec![path.to_owned(), mesh_path_for(path)]
    }
    fn inputs(&self, path: &Path) -> Vec<PathBuf> {
        std::iter::once(path.to_owned()).chain(mesh_candidates(path)).collect()
    }
}

fn stem_without_suffix(path: &Path) -> String {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    stem.strip_suffix(RIGNET_SUFFIX).unwrap_or(stem).to_string()
}

fn mesh_candidates(rig: &Path) -> Vec<PathBuf> {
    let dir = rig.parent().unwrap_or(Path::new("."));
    let stem = rig.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    let mut out = vec![dir.join(format!("{stem}.obj"))];
    let base = stem_without_suffix(rig);
    if base != stem {
        out.push(dir.join(format!("{base}.obj")));
    }
    out.push(dir.join("..").join("obj").join(format!("{base}.obj")));
    out
}

/// Where [`RigNet`] writes the mesh for a rig file.
pub fn mesh_path_for(rig: &Path) -> PathBuf {
    rig.with_file_name(format!("{}.obj", stem_without_suffix(rig)))
}

/// Parses RigNet rig text for a mesh of `vertex_count` vertices; warnings collect repairs.
pub fn parse_rig(text: &str, vertex_count: usize, warnings: &mut Vec<String>) -> Result<Rig, String> {
    let mut skeleton = Skeleton::default();
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut root = None;
    let mut skin = Skin::unweighted(vertex_count);
    let mut renormalised = 0;
    let number = |w: Option<&str>, n: usize| -> Result<f32, String> {
        let w = w.ok_or(format!("line {n}: missing number"))?;
        let x: f32 = w.parse().map_err(|_| format!("line {n}: {w:?} is not a number"))?;
        if x.is_finite() { Ok(x) } else { Err(format!("line {n}: {w} is not finite")) }
    };
    // Joints first: hier and skin lines may precede the joint lines they name.
    for (n, line) in text.lines().enumerate().map(|(i, l)| (i + 1, l)) {
        let mut words = line.split_whitespace();
        if words.next() == Some("joints") {
            let name = words.next().ok_or(format!("line {n}: joint without a name"))?;
            let p = Vec3::new(number(words.next(), n)?, number(words.next(), n)?, number(words.next(), n)?);
            if index.insert(name, skeleton.len()).is_some() {
                return Err(format!("line {n}: joint {name} is defined twice"));
            }
            skeleton.names.push(name.to_string());
            skeleton.positions.push(p);
            skeleton.parents.push(None);
        }
    }
    let joint = |name: Option<&str>, n: usize| -> Result<usize, String> {
        let name = name.ok_or(format!("line {n}: missing joint name"))?;
        index.get(name).copied().ok_or(format!("line {n}: no joint named {name}"))
    };
    for (n, line) in text.lines().enumerate().map(|(i, l)| (i + 1, l)) {
        let mut words = line.split_whitespace();
        match words.next() {
            None | Some("joints") => {}
            Some("root") => root = Some(joint(words.next(), n)?),
            Some("hier") => {
                let parent = joint(words.next(), n)?;
                let child = joint(words.next(), n)?;
                if skeleton.parents[child].replace(parent).is_some() {
                    return Err(format!("line {n}: joint {} has two parents", skeleton.names[child]));
                }
            }
            Some("skin") => {
                let vid: usize =
                    words.next().and_then(|w| w.parse().ok()).ok_or(format!("line {n}: bad vertex id"))?;
                if vid >= vertex_count {
                    return Err(format!(
                        "line {n}: vertex {vid} does not exist (the mesh has {vertex_count})"
                    ));
                }
                let mut list: Vec<Influence> = Vec::new();
                while let Some(name) = words.next() {
                    let j = joint(Some(name), n)? as u32;
                    let weight = number(words.next(), n)?;
                    if weight < 0.0 {
                        return Err(format!("line {n}: negative weight {weight}"));
                    }
                    match list.iter_mut().find(|i| i.joint == j) {
                        Some(i) => i.weight += weight,
                        None if weight > 0.0 => list.push(Influence { joint: j, weight }),
                        None => {}
                    }
                }
                let sum: f32 = list.iter().map(|i| i.weight).sum();
                if !sum.is_finite() {
                    return Err(format!(
                        "line {n}: the weights of vertex {vid} add up to more than a float holds"
                    ));
                }
                if sum > 0.0 && (sum - 1.0).abs() > 1e-3 {
                    renormalised += 1;
                    list.iter_mut().for_each(|i| i.weight /= sum);
                }
                skin.influences[vid] = list;
            }
            Some(other) => return Err(format!("line {n}: unknown record {other:?}")),
        }
    }
    if skeleton.is_empty() {
        return Err("no joints".into());
    }
    if let Some(r) = root
        && skeleton.parents[r].is_some()
    {
        return Err(format!("root {} has a parent", skeleton.names[r]));
    }
    if renormalised > 0 {
        warnings.push(format!("{renormalised} vertices had weights not summing to 1; renormalised"));
    }
    Ok(Rig::new(skeleton, skin))
}

/// The RigNet text for `rig` (see the module doc for how names and forests are handled).
pub fn rig_text(rig: &Rig) -> String {
    let skeleton = rig.skeleton.with_single_root();
    let names = unique_names(&skeleton.names, |n| n.split_whitespace().collect::<Vec<_>>().join("_"));
    let mut out = String::new();
    for (name, p) in names.iter().zip(&skeleton.positions) {
        let _ = writeln!(out, "joints {name} {:.8} {:.8} {:.8}", p.x, p.y, p.z);
    }
    for r in skeleton.roots() {
        let _ = writeln!(out, "root {}", names[r]);
    }
    for (v, list) in rig.skin.influences.iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        let _ = write!(out, "skin {v}");
        for i in list {
            let _ = write!(out, " {} {:.8}", names[i.joint as usize], i.weight);
        }
        out.push('\n');
    }
    for (p, c) in skeleton.bones() {
        let _ = writeln!(out, "hier {} {}", names[p], names[c]);
    }
    out
}
