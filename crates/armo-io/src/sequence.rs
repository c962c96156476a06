//! Deforming mesh sequences, the sources of motion transfer: DeformingThings4D `.anime` files, a
//! folder of per-frame OBJ files, and an animated rigged file (glTF, GLB, FBX) whose clip is baked
//! to per-frame vertices (its rig serves only to move the mesh).
//!
//! `.anime` layout (little-endian, as DeformingThings4D documents it): `i32` frame count,
//! vertex count and triangle count; the first frame's vertices (`f32` × 3 each); the triangles
//! (`i32` × 3); then for every later frame each vertex's offset from the first frame.

use std::path::{Path, PathBuf};

use armo_core::{MeshSequence, Vec3};

use crate::limits::{Limits, read_regular_file};
use crate::{IoError, write_atomic};

/// Most vertex positions (frames × vertices) a sequence may hold: 1.2 GB of positions.
pub const MAX_SEQUENCE_POSITIONS: usize = 100_000_000;
/// Most frames a sequence may hold (almost six minutes at 30 frames/s): what follows it (a
/// target's vertices per frame) grows with the frames, not only with the file.
pub const MAX_SEQUENCE_FRAMES: usize = 10_000;

/// How to read a sequence.
#[derive(Clone, Debug)]
pub struct SequenceOptions {
    /// Frames per second of formats that store none (`.anime`, OBJ folders).
    pub fps: f32,
    /// Which clip of an animated rigged file (by name); the first when `None`.
    pub clip: Option<String>,
}

impl Default for SequenceOptions {
    fn default() -> Self {
        Self { fps: 30.0, clip: None }
    }
}

/// Reads the sequence at `path` (a `.anime` file, a folder of `.obj` frames, or an animated
/// `.glb`/`.gltf`/`.fbx`) under [`Limits::current`], validated.
pub fn read_sequence(path: &Path, options: &SequenceOptions) -> Result<MeshSequence, IoError> {
    if !(options.fps.is_finite() && options.fps > 0.0) {
        return Err(IoError::parse(path, "sequence", format!("frame rate {} is not positive", options.fps)));
    }
    let limits = Limits::current();
    let sequence = if path.is_dir() {
        read_obj_folder(path, options.fps, &limits)?
    } else {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "anime" => {
                let bytes = read_regular_file(path, limits.max_file_bytes)?;
                parse_anime(&bytes, options.fps, &limits).map_err(|m| IoError::parse(path, "anime", m))?
            }
            _ if crate::is_rigged_file(path) => bake_clip(path, options.clip.as_deref())?,
            _ => {
                return Err(IoError::parse(
                    path,
                    "sequence",
                    "not a mesh sequence: give a DeformingThings4D .anime file, a folder of .obj frames, \
                     or an animated .glb, .gltf or .fbx",
                ));
            }
        }
    };
    sequence.validate().map_err(|e| IoError::parse(path, "sequence", e))?;
    Ok(sequence)
}

/// The `.anime` bytes of `sequence` (its times are not stored: the format has none).
pub fn anime_bytes(sequence: &MeshSequence) -> Vec<u8> {
    let first = &sequence.frames[0];
    let mut out = Vec::with_capacity(12 + 12 * (first.len() * sequence.len() + sequence.triangles.len()));
    let mut words = |values: &[u32]| values.iter().for_each(|w| out.extend_from_slice(&w.to_le_bytes()));
    words(&[sequence.len() as u32, first.len() as u32, sequence.triangles.len() as u32]);
    first.iter().for_each(|p| words(&p.to_array().map(f32::to_bits)));
    sequence.triangles.iter().for_each(|t| words(t));
    for frame in &sequence.frames[1..] {
        frame.iter().zip(first).for_each(|(p, q)| words(&(*p - *q).to_array().map(f32::to_bits)));
    }
    out
}

/// Writes `sequence` as a `.anime` file (atomically).
pub fn write_anime(sequence: &MeshSequence, path: &Path) -> Result<(), IoError> {
    let bytes = anime_bytes(sequence);
    write_atomic(path, |w| w.write_all(&bytes))
}

fn parse_anime(bytes: &[u8], fps: f32, limits: &Limits) -> Result<MeshSequence, String> {
    let header = |i: usize| -> Result<usize, String> {
        let b = bytes.get(4 * i..4 * i + 4).ok_or("shorter than its 12-byte header")?;
        let n = i32::from_le_bytes(b.try_into().expect("4 bytes"));
        usize::try_from(n).map_err(|_| format!("negative count {n} in the header"))
    };
    let (frames, vertices, triangles) = (header(0)?, header(1)?, header(2)?);
    if frames == 0 || vertices == 0 {
        return Err(format!("{frames} frames of {vertices} vertices: nothing to play"));
    }
    limits.check_mesh(vertices, triangles)?;
    if frames > MAX_SEQUENCE_FRAMES || frames.saturating_mul(vertices) > MAX_SEQUENCE_POSITIONS {
        return Err(format!(
            "{frames} frames × {vertices} vertices is more than armo holds (at most {MAX_SEQUENCE_FRAMES} frames)"
        ));
    }
    let expected = 12 + 12 * (vertices * frames + triangles);
    if bytes.len() != expected {
        return Err(format!(
            "{} bytes, but its header ({frames} frames, {vertices} vertices, {triangles} triangles) \
             needs {expected}",
            bytes.len()
        ));
    }
    let word = |i: usize| -> [u8; 4] { bytes[i..i + 4].try_into().expect("4 bytes") };
    let vec3 = |at: usize| {
        Vec3::new(
            f32::from_le_bytes(word(at)),
            f32::from_le_bytes(word(at + 4)),
            f32::from_le_bytes(word(at + 8)),
        )
    };
    let first: Vec<Vec3> = (0..vertices).map(|v| vec3(12 + 12 * v)).collect();
    let faces_at = 12 + 12 * vertices;
    let triangle_list = (0..triangles)
        .map(|t| {
            // A negative index becomes one past any mesh's range; validation names it.
            std::array::from_fn(|k| i32::from_le_bytes(word(faces_at + 12 * t + 4 * k)) as u32)
        })
        .collect();
    let offsets_at = faces_at + 12 * triangles;
    let mut all = vec![first.clone()];
    for f in 1..frames {
        let base = offsets_at + 12 * vertices * (f - 1);
        all.push(first.iter().enumerate().map(|(v, &p)| p + vec3(base + 12 * v)).collect());
    }
    Ok(MeshSequence::at_fps(triangle_list, all, fps))
}

/// The `.obj` files of `folder` in natural order (`frame2` before `frame10`), each one frame.
fn read_obj_folder(folder: &Path, fps: f32, limits: &Limits) -> Result<MeshSequence, IoError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(folder)
        .map_err(|e| IoError::io(folder, e))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("obj")))
        .collect();
    files.sort_by_cached_key(|p| natural_key(&p.file_name().unwrap_or_default().to_string_lossy()));
    if files.is_empty() {
        return Err(IoError::parse(folder, "sequence", "the folder holds no .obj frames"));
    }
    if files.len() > MAX_SEQUENCE_FRAMES {
        let message = format!("{} frames, more than the {MAX_SEQUENCE_FRAMES} armo holds", files.len());
        return Err(IoError::parse(folder, "sequence", message));
    }
    let mut triangles = None;
    let mut frames = Vec::with_capacity(files.len());
    let mut positions = 0usize;
    for file in &files {
        let bytes = read_regular_file(file, limits.max_file_bytes)?;
        let mesh = crate::mesh_formats::parse_obj(bytes.as_slice(), limits)
            .map_err(|m| IoError::parse(file, "OBJ", m))?
            .shape();
        positions += mesh.vertex_count();
        if positions > MAX_SEQUENCE_POSITIONS {
            return Err(IoError::parse(folder, "sequence", "more frames × vertices than armo holds"));
        }
        match &triangles {
            None => triangles = Some(mesh.triangles),
            Some(first) if *first != mesh.triangles || mesh.vertex_count() != frames_len(&frames) => {
                return Err(IoError::parse(
                    file,
                    "sequence",
                    format!(
                        "its faces or vertex count differ from the first frame's ({})",
                        files[0].display()
                    ),
                ));
            }
            Some(_) => {}
        }
        frames.push(mesh.positions);
    }
    Ok(MeshSequence::at_fps(triangles.unwrap_or_default(), frames, fps))
}

fn frames_len(frames: &[Vec<Vec3>]) -> usize {
    frames.first().map_or(0, Vec::len)
}

/// Digits compare as numbers, the rest as text; names equal so (`f01`, `f1`) then by the name.
fn natural_key(name: &str) -> (Vec<(u64, String)>, String) {
    let mut key = Vec::new();
    let mut chars = name.chars().peekable();
    while let Some(&c) = chars.peek() {
        let digits = c.is_ascii_digit();
        let mut run = String::new();
        while let Some(&c) = chars.peek() {
            if c.is_ascii_digit() != digits {
                break;
            }
            run.push(c);
            chars.next();
        }
        key.push(if digits { (run.parse().unwrap_or(u64::MAX), String::new()) } else { (0, run) });
    }
    (key, name.to_string())
}

/// The clip `name` (or the first) of the animated rigged file at `path`, its mesh moved by its
/// own skin at each baked frame.
fn bake_clip(path: &Path, name: Option<&str>) -> Result<MeshSequence, IoError> {
    let model = crate::read_model(path)?;
    let no_clip = |what: String| IoError::parse(path, "sequence", what);
    let rig =
        model.rig.as_ref().ok_or_else(|| no_clip("the file has no rig, so no animation to bake".into()))?;
    let clip = match name {
        None => rig.animations.first().ok_or_else(|| no_clip("the file has no animation".into()))?,
        Some(name) => rig.animation(name).map_err(no_clip)?,
    };
    if clip.poses.len() > MAX_SEQUENCE_FRAMES
        || clip.poses.len().saturating_mul(model.mesh.vertex_count()) > MAX_SEQUENCE_POSITIONS
    {
        let message = format!(
            "clip {:?} bakes to {} frames × {} vertices, more than armo holds (at most {MAX_SEQUENCE_FRAMES} frames)",
            clip.name,
            clip.poses.len(),
            model.mesh.vertex_count()
        );
        return Err(no_clip(message));
    }
    let start = clip.times.first().copied().unwrap_or(0.0);
    let frames = rig.clip_vertices(&model.mesh.positions, clip);
    Ok(MeshSequence {
        triangles: model.mesh.triangles.clone(),
        times: clip.times.iter().map(|t| t - start).collect(),
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn waving_triangles() -> MeshSequence {
        let base = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.5)];
        let frames =
            (0..4).map(|f| base.iter().map(|&p| p + Vec3::Z * (f as f32 * 0.1) * p.x).collect()).collect();
        MeshSequence::at_fps(vec![[0, 1, 2], [1, 3, 2]], frames, 30.0)
    }

    #[test]
    fn anime_round_trips() {
        let s = waving_triangles();
        let back = parse_anime(&anime_bytes(&s), 30.0, &Limits::DEFAULT).unwrap();
        assert_eq!(back.triangles, s.triangles);
        assert_eq!(back.times, s.times);
        for (a, b) in back.frames.iter().flatten().zip(s.frames.iter().flatten()) {
            assert!((*a - *b).length() < 1e-6);
        }
    }

    #[test]
    fn truncated_or_lying_anime_is_refused() {
        let bytes = anime_bytes(&waving_triangles());
        let cut = parse_anime(&bytes[..bytes.len() - 5], 30.0, &Limits::DEFAULT).unwrap_err();
        assert!(cut.contains("needs"), "{cut}");
        assert!(parse_anime(&bytes[..7], 30.0, &Limits::DEFAULT).unwrap_err().contains("header"));
        let mut huge = bytes.clone();
        huge[4..8].copy_from_slice(&i32::MAX.to_le_bytes());
        assert!(parse_anime(&huge, 30.0, &Limits::DEFAULT).is_err());
        let mut negative = bytes;
        negative[0..4].copy_from_slice(&(-3i32).to_le_bytes());
        assert!(parse_anime(&negative, 30.0, &Limits::DEFAULT).unwrap_err().contains("negative"));
    }

    #[test]
    fn frames_sort_by_number() {
        let mut names = vec!["f10.obj", "f2.obj", "f1.obj"];
        names.sort_by_key(|n| natural_key(n));
        assert_eq!(names, ["f1.obj", "f2.obj", "f10.obj"]);
    }
}
