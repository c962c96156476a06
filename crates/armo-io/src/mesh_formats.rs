//! Unrigged mesh formats: OBJ (read and write), PLY and STL (read).
//!
//! OBJ is parsed here rather than with `tobj` because `tobj` renumbers vertices in order of first
//! use and drops unreferenced ones, while RigNet's `skin` lines index the file's `v` lines in
//! order: vertex order must be the file's.

use std::io::{BufRead, Write};
use std::path::Path;

use armo_core::{Mesh, Model, Vec3};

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
        let mesh = parse_obj(bytes.as_slice(), limits).map_err(|m| IoError::parse(path, "OBJ", m))?;
        Ok(Imported { model: Model::unrigged(mesh), warnings: Vec::new() })
    }
    fn write(&self, model: &Model, path: &Path) -> Result<(), IoError> {
        write_atomic(path, |w| write_obj(&model.mesh, w))
    }
}

/// Reads `v` and `f` lines (polygons fanned into triangles; negative indices are relative),
/// stopping as soon as the mesh outgrows `limits` (a long `f` line makes many triangles).
pub(crate) fn parse_obj(reader: impl BufRead, limits: &Limits) -> Result<Mesh, String> {
    let mut mesh = Mesh::default();
    for (n, line) in reader.lines().enumerate() {
        let line = line.map_err(|e| format!("line {}: {e}", n + 1))?;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let xyz: Vec<f32> = words
                    .take(3)
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("line {}: bad vertex: {e}", n + 1))?;
                if xyz.len() != 3 {
                    return Err(format!("line {}: a vertex needs 3 coordinates", n + 1));
                }
                mesh.positions.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("f") => {
                let count = mesh.positions.len() as i64;
                let corners: Vec<u32> = words
                    .map(|w| {
                        let i: i64 = w
                            .split('/')
                            .next()
                            .unwrap_or("")
                            .parse()
                            .map_err(|_| format!("line {}: bad face index {w:?}", n + 1))?;
                        let i = if i < 0 { count + i } else { i - 1 };
                        if i < 0 || i >= count {
                            return Err(format!("line {}: face index {w} has no vertex", n + 1));
                        }
                        Ok(i as u32)
                    })
                    .collect::<Result<_, _>>()?;
                for k in 2..corners.len() {
                    mesh.triangles.push([corners[0], corners[k - 1], corners[k]]);
                }
                limits.check_mesh(mesh.positions.len(), mesh.triangles.len())?;
            }
            _ => {}
        }
    }
    limits.check_mesh(mesh.positions.len(), mesh.triangles.len())?;
    if mesh.positions.is_empty() {
        return Err("no vertices".into());
    }
    Ok(mesh)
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
