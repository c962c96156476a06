//! armo-io owns every file format armo reads or writes. Each format implements [`Format`];
//! [`import`] picks one by extension, reads the file and validates the [`Model`] it yields, so
//! callers get either a consistent model or an [`IoError`] that names the file and the problem.
//! Writers go through [`write_atomic`] (or [`write_atomic_all`] for a format of several files): a
//! failed export never leaves a half-written file. Reading is hostile-input safe: a file can only
//! make armo read resources in its own folder, decoded sizes stay under [`Limits`], and no input
//! reaches a panic (a panic inside a third-party reader is caught and reported as an error).
//!
//! | format | read | write |
//! |---|---|---|
//! | glTF 2.0 (`.gltf`, `.glb`) | mesh, skeleton, skin, UVs, colours, materials, textures, animations | rigged GLB (docs/protocol §5), all of those kept |
//! | FBX binary and ASCII (`.fbx`) | mesh, skeleton, skin, UVs, materials, textures, animations | – |
//! | OBJ, PLY, STL | mesh | OBJ |
//! | RigNet (`.txt` beside an `.obj`) | skeleton, skin | skeleton, skin (+ OBJ) |
//!
//! Deforming mesh sequences (motion transfer's sources) are read by [`read_sequence`]:
//! DeformingThings4D `.anime` (also written), folders of OBJ frames, animated rigged files.

mod atomic;
mod error;
mod fbx;
mod gltf_io;
mod limits;
pub mod manifest;
mod mesh_formats;
mod mtl;
mod names;
mod resource;
mod rignet;
mod sequence;

use std::path::{Path, PathBuf};

use armo_core::Model;

pub use atomic::{Fill, folder_of, sync_folder, write_atomic, write_atomic_all};
pub use error::IoError;
pub use gltf_io::read::gltf_from_bytes;
pub use gltf_io::write::{GlbOptions, glb_bytes};
pub use limits::Limits;
pub use rignet::{RIGNET_SUFFIX, mesh_path_for, parse_rig, rig_text};
pub use sequence::{
    MAX_SEQUENCE_FRAMES, MAX_SEQUENCE_POSITIONS, SequenceOptions, anime_bytes, read_sequence, write_anime,
};

/// A model as read from a file, with what the reader noticed but could repair.
#[derive(Clone, Debug, Default)]
pub struct Imported {
    pub model: Model,
    pub warnings: Vec<String>,
}

/// One file format. Readers return models that may still be invalid; [`import`] validates.
pub trait Format: Sync {
    /// Short name for messages ("glTF", "FBX", …).
    fn name(&self) -> &'static str;
    /// Lower-case file extensions without the dot.
    fn extensions(&self) -> &'static [&'static str];
    /// Whether a file of this format can carry a skeleton and skin weights.
    fn carries_rig(&self) -> bool;
    /// Whether the file holds its own mesh (RigNet's rig text does not: its mesh is beside it).
    fn holds_mesh(&self) -> bool {
        true
    }
    /// Reads `path`, reading no file larger than `limits` allow and building no larger mesh.
    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError>;
    /// Writes `model` to `path` (atomically). Formats that cannot be written say so.
    fn write(&self, model: &Model, path: &Path) -> Result<(), IoError> {
        let _ = model;
        Err(IoError::Unsupported { path: path.to_owned(), format: self.name(), what: "writing" })
    }
    /// Every file [`Format::write`] creates or replaces for `path`: `path` itself, and for
    /// formats of several files the others (RigNet's rig text has its mesh beside it).
    fn outputs(&self, path: &Path) -> Vec<PathBuf> {
        vec![path.to_owned()]
    }
    /// Every file [`Format::read`] may read for `path` (RigNet's rig text also reads a mesh,
    /// found among several places).
    fn inputs(&self, path: &Path) -> Vec<PathBuf> {
        vec![path.to_owned()]
    }
}

/// Every format armo knows, in the order extensions are matched.
pub fn formats() -> &'static [&'static dyn Format] {
    &[
        &gltf_io::read::Gltf,
        &fbx::Fbx,
        &mesh_formats::Obj,
        &mesh_formats::Ply,
        &mesh_formats::Stl,
        &rignet::RigNet,
    ]
}

/// The format for `path`, chosen by its extension.
pub fn format_for(path: &Path) -> Result<&'static dyn Format, IoError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    formats()
        .iter()
        .copied()
        .find(|f| f.extensions().contains(&ext.as_str()))
        .ok_or_else(|| IoError::UnknownFormat { path: path.to_owned(), extension: ext })
}

/// Whether `path` names a file armo reads a mesh from by itself (any format but RigNet text).
pub fn is_mesh_file(path: &Path) -> bool {
    format_for(path).is_ok_and(|f| f.holds_mesh())
}

/// Whether `path` names a self-contained rigged file (glTF, GLB, FBX).
pub fn is_rigged_file(path: &Path) -> bool {
    format_for(path).is_ok_and(|f| f.holds_mesh() && f.carries_rig())
}

/// The extensions of self-contained rigged formats, in the order [`formats`] lists them.
pub fn rigged_extensions() -> Vec<&'static str> {
    formats()
        .iter()
        .filter(|f| f.holds_mesh() && f.carries_rig())
        .flat_map(|f| f.extensions())
        .copied()
        .collect()
}

/// Reads and validates any supported file under [`Limits::current`].
pub fn import(path: &Path) -> Result<Imported, IoError> {
    import_with(path, &Limits::current())
}

/// Reads and validates any supported file under `limits`.
pub fn import_with(path: &Path, limits: &Limits) -> Result<Imported, IoError> {
    let format = format_for(path)?;
    // The readers check what they hand to third-party parsers, but those parsers are large;
    // should one still panic on some input, that is this file's error, not the end of a batch.
    let read = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| format.read(path, limits)));
    let imported = read.unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        Err(IoError::parse(path, format.name(), format!("the reader failed on this file ({what})")))
    })?;
    let mesh = &imported.model.mesh;
    limits
        .check_mesh(mesh.vertex_count(), mesh.triangles.len())
        .map_err(|m| IoError::parse(path, format.name(), m))?;
    imported.model.validate().map_err(|source| IoError::Invalid { path: path.to_owned(), source })?;
    Ok(imported)
}

/// The bytes of a regular file of at most [`Limits::current`]'s `max_file_bytes`.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    limits::read_regular_file(path, Limits::current().max_file_bytes)
}

/// As [`read_bytes`], and never more than `max_bytes` (a cap of the caller's own, for files
/// that are never large, such as a model's weights).
pub fn read_bytes_at_most(path: &Path, max_bytes: u64) -> Result<Vec<u8>, IoError> {
    let limit = Limits::current().max_file_bytes;
    if max_bytes < limit {
        limits::read_capped(path, max_bytes, "")
    } else {
        limits::read_regular_file(path, limit)
    }
}

/// Every file reading `path` may read (see [`Format::inputs`]).
pub fn input_paths(path: &Path) -> Vec<PathBuf> {
    format_for(path).map_or_else(|_| vec![path.to_owned()], |f| f.inputs(path))
}

/// Every file writing `path` creates or replaces (see [`Format::outputs`]).
pub fn output_paths(path: &Path) -> Result<Vec<PathBuf>, IoError> {
    Ok(format_for(path)?.outputs(path))
}

/// Reads and validates any supported file, dropping the warnings.
pub fn read_model(path: &Path) -> Result<Model, IoError> {
    import(path).map(|i| i.model)
}

/// Validates `model` and writes it in the format `path`'s extension names.
pub fn write_model(model: &Model, path: &Path) -> Result<(), IoError> {
    let format = format_for(path)?;
    model.validate().map_err(|source| IoError::Invalid { path: path.to_owned(), source })?;
    format.write(model, path)
}
