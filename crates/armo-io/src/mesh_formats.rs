//! Unrigged mesh formats: OBJ (read with its `vt`, `vn` and `.mtl` materials; write), PLY and
//! STL (read).
//!
//! OBJ is parsed here rather than with `tobj` because `tobj` renumbers vertices in order of first
//! use and drops unreferenced ones, while RigNet's `skin` lines index the file's `v` lines in
//! order: vertex order must be the file's.

use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::Path;

use armo_core::{Mesh, Model, Vec2, Vec3};

use crate::limits::{Limits, read_regular_file};
use crate::{Format, Imported, IoError, write_atomic};

pub struct Obj;
pub struct Ply;
pub struct Stl;

impl Format for Obj {
    fn name(&self) -> &'static str {
        "OBJ"
    }
    fn extensions(&self) -> &'static [&'static str] {
        &["obj"]
    }
    fn carries_rig(&self) -> bool {
        false
    }
    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError> {
        let bytes = read_regular_file(path, limits.max_file_bytes)?;
        let obj = parse_obj(bytes.as_slice(), limits).map_err(|m| IoError::parse(path, "OBJ", m))?;
        let mut warnings = Vec::new();
        let mesh = obj.with_looks(crate::folder_of(path), limits, &mut warnings);
        Ok(Imported { model: Model::unrigged(mesh), warnings })
    }
    fn write(&self, model: &Model, path: &Path) -> Result<(), IoError> {
        write_atomic(path, |w| write_obj(&model.mesh, w))
    }
}

/// One corner of an OBJ face: its position, texture coordinate and normal (0-based).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct Corner {
    v: u32,
    vt: Option<u32>,
    vn: Option<u32>,
}

/// An OBJ file as written: its `v`, `vt` and `vn` lists, its faces fanned into triangles of
/// corners, the material each run of triangles uses (`usemtl`) and the libraries it names.
#[derive(Default)]
pub(crate) struct ObjFile {
    positions: Vec<Vec3>,
    uvs: Vec<Vec2>,
    normals: Vec<Vec3>,
    triangles: Vec<[Corner; 3]>,
    /// (first triangle, material name), in order.
    materials: Vec<(usize, String)>,
    libraries: Vec<String>,
}

/// Reads `v`, `vt`, `vn`, `f` (polygons fanned into triangles; negative indices are relative),
/// `usemtl` and `mtllib` lines, stopping as soon as the mesh outgrows `limits` (a long `f` line
/// makes many triangles).
pub(crate) fn parse_obj(reader: impl BufRead, limits: &Limits) -> Result<ObjFile, String> {
    let mut obj = ObjFile::default();
    for (n, line) in reader.lines().enumerate() {
        let line = line.map_err(|e| format!("line {}: {e}", n + 1))?;
        let mut words = line.split_whitespace();
        let numbers = |words: std::str::SplitWhitespace, k: usize, what: &str| -> Result<Vec<f32>, String> {
            let xs: Vec<f32> = words
                .take(k)
                .map(str::parse)
                .collect::<Result<_, _>>()
                .map_err(|e| format!("line {}: bad {what}: {e}", n + 1))?;
            Ok(xs)
        };
        match words.next() {
            Some("v") => {
                let xyz = numbers(words, 3, "vertex")?;
                if xyz.len() != 3 {
                    return Err(format!("line {}: a vertex needs 3 coordinates", n + 1));
                }
                obj.positions.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("vt") => {
                let uv = numbers(words, 2, "texture coordinate")?;
                obj.uvs
                    .push(Vec2::new(uv.first().copied().unwrap_or(0.0), uv.get(1).copied().unwrap_or(0.0)));
            }
            Some("vn") => {
                let xyz = numbers(words, 3, "normal")?;
                if xyz.len() != 3 {
                    return Err(format!("line {}: a normal needs 3 coordinates", n + 1));
                }
                obj.normals.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("f") => {
                let counts = [obj.positions.len(), obj.uvs.len(), obj.normals.len()].map(|c| c as i64);
                let index = |text: &str, k: usize, w: &str| -> Result<Option<u32>, String> {
                    if text.is_empty() {
                        return if k == 0 {
                            Err(format!("line {}: bad face index {w:?}", n + 1))
                        } else {
                            Ok(None)
                        };
                    }
                    let i: i64 = text.parse().map_err(|_| format!("line {}: bad face index {w:?}", n + 1))?;
                    let i = if i < 0 { counts[k] + i } else { i - 1 };
                    match (i >= 0 && i < counts[k], k) {
                        (true, _) => Ok(Some(i as u32)),
                        (false, 0) => Err(format!("line {}: face index {w} has no vertex", n + 1)),
                        // A texture coordinate or normal the file lacks is dropped, not fatal:
                        // the shape is still right.
                        (false, _) => Ok(None),
                    }
                };
                let corners: Vec<Corner> = words
                    .map(|w| {
                        let mut parts = w.split('/');
                        let mut next = |k| index(parts.next().unwrap_or(""), k, w);
                        Ok(Corner { v: next(0)?.expect("position required"), vt: next(1)?, vn: next(2)? })
                    })
                    .collect::<Result<_, String>>()?;
                for k in 2..corners.len() {
                    obj.triangles.push([corners[0], corners[k - 1], corners[k]]);
                }
                limits.check_mesh(obj.positions.len(), obj.triangles.len())?;
            }
            Some("usemtl") => obj.materials.push((obj.triangles.len(), words.collect::<Vec<_>>().join(" "))),
            Some("mtllib") => obj.libraries.push(words.collect::<Vec<_>>().join(" ")),
            _ => {}
        }
    }
    limits.check_mesh(obj.positions.len(), obj.triangles.len())?;
    if obj.positions.is_empty() {
        return Err("no vertices".into());
    }
    Ok(obj)
}

impl ObjFile {
    /// Positions and triangles alone, vertices in the file's `v` order (RigNet's `skin` lines
    /// index them so).
    pub(crate) fn shape(&self) -> Mesh {
        Mesh::new(self.positions.clone(), self.triangles.iter().map(|t| t.map(|c| c.v)).collect())
    }

    /// The mesh with its texture coordinates (flipped to glTF's top-left origin), normals and
    /// materials from the `.mtl` libraries in `folder` (read as [`crate::resource`] allows). A
    /// `v` used with several `vt`/`vn` is split: its first use keeps the file's index, the
    /// others are appended.
    fn with_looks(&self, folder: &Path, limits: &Limits, warnings: &mut Vec<String>) -> Mesh {
        let mut mesh = self.shape();
        let has_uvs = self.triangles.iter().flatten().any(|c| c.vt.is_some());
        let has_normals =
            self.triangles.iter().flatten().all(|c| c.vn.is_some()) && !self.triangles.is_empty();
        if has_uvs || has_normals {
            let mut first_use: Vec<Option<Corner>> = vec![None; self.positions.len()];
            let mut copies: HashMap<Corner, u32> = HashMap::new();
            let mut uvs = vec![Vec2::ZERO; self.positions.len()];
            let mut normals = vec![Vec3::Y; self.positions.len()];
            for (t, triangle) in self.triangles.iter().enumerate() {
                for (k, &corner) in triangle.iter().enumerate() {
                    let vertex = match first_use[corner.v as usize] {
                        None => {
                            first_use[corner.v as usize] = Some(corner);
                            corner.v
                        }
                        Some(first) if first == corner => corner.v,
                        Some(_) => *copies.entry(corner).or_insert_with(|| {
                            mesh.positions.push(self.positions[corner.v as usize]);
                            uvs.push(Vec2::ZERO);
                            normals.push(Vec3::Y);
                            mesh.positions.len() as u32 - 1
                        }),
                    };
                    if let Some(vt) = corner.vt {
                        let uv = self.uvs[vt as usize];
                        uvs[vertex as usize] = Vec2::new(uv.x, 1.0 - uv.y);
                    }
                    if let Some(vn) = corner.vn {
                        normals[vertex as usize] =
                            self.normals[vn as usize].try_normalize().unwrap_or(Vec3::Y);
                    }
                    mesh.triangles[t][k] = vertex;
                }
            }
            if has_uvs {
                mesh.uvs = vec![uvs];
            }
            if has_normals {
                mesh.normals = Some(normals);
            }
        }
        if !self.materials.is_empty() {
            let library = crate::mtl::read_libraries(&self.libraries, folder, limits, warnings);
            let (appearance, groups) = library.assign(&self.materials, self.triangles.len());
            mesh.groups = groups;
            mesh.appearance = Some(std::sync::Arc::new(appearance));
        }
        mesh
    }
}

pub(crate) fn write_obj(mesh: &Mesh, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "# written by armo {}", env!("CARGO_PKG_VERSION"))?;
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    Ok(())
}

impl Format for Ply {
    fn name(&self) -> &'static str {
        "PLY"
    }
    fn extensions(&self) -> &'static [&'static str] {
        &["ply"]
    }
    fn carries_rig(&self) -> bool {
        false
    }
    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError> {
        use ply_rs_bw::{parser::Parser, ply::DefaultElement, ply::Property};
        let fail = |m: String| IoError::parse(path, "PLY", m);
        let bytes = read_regular_file(path, limits.max_file_bytes)?;
        let ply = Parser::<DefaultElement>::new()
            .read_ply(&mut bytes.as_slice())
            .map_err(|e| fail(e.to_string()))?;
        let mut mesh = Mesh::default();
        for v in ply.payload.get("vertex").ok_or_else(|| fail("no vertex element".into()))? {
            let coord = |k: &str| v.get(k).and_then(Property::to_f32_lossy);
            match (coord("x"), coord("y"), coord("z")) {
                (Some(x), Some(y), Some(z)) => mesh.positions.push(Vec3::new(x, y, z)),
                _ => return Err(fail("a vertex lacks x, y or z".into())),
            }
        }
        for f in ply.payload.get("face").into_iter().flatten() {
            let list = f.get("vertex_indices").or_else(|| f.get("vertex_index"));
            let corners: Vec<i64> = match list {
                Some(Property::ListInt(l)) => l.iter().map(|&i| i as i64).collect(),
                Some(Property::ListUInt(l)) => l.iter().map(|&i| i as i64).collect(),
                Some(Property::ListShort(l)) => l.iter().map(|&i| i as i64).collect(),
                Some(Property::ListUShort(l)) => l.iter().map(|&i| i as i64).collect(),
                Some(Property::ListUChar(l)) => l.iter().map(|&i| i as i64).collect(),
                _ => return Err(fail("a face has no integer vertex_indices list".into())),
            };
            if corners.iter().any(|&i| i < 0 || i > u32::MAX as i64) {
                return Err(fail("a face has a negative vertex index".into()));
            }
            for k in 2..corners.len() {
                mesh.triangles.push([corners[0], corners[k - 1], corners[k]].map(|i| i as u32));
            }
            limits.check_mesh(mesh.positions.len(), mesh.triangles.len()).map_err(fail)?;
        }
        Ok(Imported { model: Model::unrigged(mesh), warnings: Vec::new() })
    }
}

impl Format for Stl {
    fn name(&self) -> &'static str {
        "STL"
    }
    fn extensions(&self) -> &'static [&'static str] {
        &["stl"]
    }
    fn carries_rig(&self) -> bool {
        false
    }
    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError> {
        let bytes = read_regular_file(path, limits.max_file_bytes)?;
        let stl =
            stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| IoError::parse(path, "STL", e))?;
        let mesh = Mesh::new(
            stl.vertices.iter().map(|v| Vec3::from_array(v.0)).collect(),
            stl.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect(),
        );
        Ok(Imported { model: Model::unrigged(mesh), warnings: Vec::new() })
    }
}
