use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};
use thiserror::Error;

use crate::Appearance;

/// A triangle mesh: positions and triangles, optionally per-vertex normals, and what it looks
/// like as the file had it (texture coordinates, colours, materials per triangle range).
///
/// Vertices are kept exactly as a file stores them (glTF splits vertices at UV and normal seams), so
/// vertex indices stay aligned with the file's skin weights.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinate sets (glTF `TEXCOORD_n`), each with one entry per vertex.
    pub uvs: Vec<Vec<Vec2>>,
    /// Linear RGBA per vertex (glTF `COLOR_0`).
    pub colors: Option<Vec<Vec4>>,
    /// Consecutive runs of triangles and their material (a file's primitives, in order); empty:
    /// one run without material.
    pub groups: Vec<MeshGroup>,
    /// The materials, textures and images that `groups` name (shared, so clones are cheap).
    pub appearance: Option<Arc<Appearance>>,
}

/// `triangles` consecutive triangles drawn with material `material` of the mesh's appearance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshGroup {
    pub triangles: usize,
    pub material: Option<usize>,
}

#[derive(Debug, Error, PartialEq)]
pub enum MeshError {
    #[error("the mesh has no vertices")]
    Empty,
    #[error("vertex {vertex} has a non-finite position {position:?}")]
    NonFinitePosition { vertex: usize, position: [f32; 3] },
    #[error("triangle {triangle} refers to vertex {index}, but the mesh has {count} vertices")]
    IndexOutOfRange { triangle: usize, index: u32, count: usize },
    #[error("the mesh has {positions} positions but {normals} normals")]
    NormalCount { positions: usize, normals: usize },
    #[error("vertex {vertex} has a non-finite normal")]
    NonFiniteNormal { vertex: usize },
    #[error("texture coordinate set {set} has {len} entries, but the mesh has {count} vertices")]
    UvCount { set: usize, len: usize, count: usize },
    #[error("the mesh has {len} colours, but {count} vertices")]
    ColorCount { len: usize, count: usize },
    #[error("the groups cover {covered} triangles, but the mesh has {count}")]
    GroupCoverage { covered: usize, count: usize },
    #[error("a group names material {material}, but the mesh has {count}")]
    MaterialOutOfRange { material: usize, count: usize },
}

impl Mesh {
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Self {
        Self { positions, triangles, ..Self::default() }
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Checks the invariants every consumer relies on: finite numbers and indices in range.
    pub fn validate(&self) -> Result<(), MeshError> {
        if self.positions.is_empty() {
            return Err(MeshError::Empty);
        }
        if let Some(vertex) = self.positions.iter().position(|p| !p.is_finite()) {
            let position = self.positions[vertex].to_array();
            return Err(MeshError::NonFinitePosition { vertex, position });
        }
        let count = self.positions.len();
        for (triangle, tri) in self.triangles.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= count) {
                return Err(MeshError::IndexOutOfRange { triangle, index, count });
            }
        }
        if let Some(normals) = &self.normals {
            if normals.len() != count {
                return Err(MeshError::NormalCount { positions: count, normals: normals.len() });
            }
            if let Some(vertex) = normals.iter().position(|n| !n.is_finite()) {
                return Err(MeshError::NonFiniteNormal { vertex });
            }
        }
        for (set, uvs) in self.uvs.iter().enumerate() {
            if uvs.len() != count {
                return Err(MeshError::UvCount { set, len: uvs.len(), count });
            }
        }
        if let Some(colors) = self.colors.as_ref().filter(|c| c.len() != count) {
            return Err(MeshError::ColorCount { len: colors.len(), count });
        }
        if !self.groups.is_empty() {
            let covered = self.groups.iter().map(|g| g.triangles).sum();
            if covered != self.triangles.len() {
                return Err(MeshError::GroupCoverage { covered, count: self.triangles.len() });
            }
            let materials = self.appearance.as_ref().map_or(0, |a| a.materials.len());
            if let Some(material) = self.groups.iter().filter_map(|g| g.material).find(|&m| m >= materials) {
                return Err(MeshError::MaterialOutOfRange { material, count: materials });
            }
        }
        Ok(())
    }

    /// The groups, or one group of every triangle without material when there are none.
    pub fn groups_or_whole(&self) -> Vec<MeshGroup> {
        if self.groups.is_empty() {
            vec![MeshGroup { triangles: self.triangles.len(), material: None }]
        } else {
            self.groups.clone()
        }
    }

    /// Axis-aligned bounding box `(min, max)`; `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds_of(&self.positions)
    }

    /// Area-weighted vertex normals; vertices that touch no non-degenerate triangle get +Y, so
    /// every normal is unit length (glTF requires it).
    pub fn compute_normals(&self) -> Vec<Vec3> {
        let mut normals = vec![Vec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let n = (b - a).cross(c - a);
            for &i in t {
                normals[i as usize] += n;
            }
        }
        normals.into_iter().map(|n| n.try_normalize().unwrap_or(Vec3::Y)).collect()
    }

    /// Appends `other`, offsetting its triangle indices. Attributes that only one side has are
    /// dropped; `other`'s materials are not taken over (its groups lose their material unless
    /// both share one appearance).
    pub fn append(&mut self, other: &Mesh) {
        let offset = self.positions.len() as u32;
        let was_empty = self.positions.is_empty();
        if was_empty {
            self.uvs = other.uvs.clone();
            self.colors = other.colors.clone();
            self.appearance = other.appearance.clone();
        } else {
            if self.uvs.len() == other.uvs.len() {
                self.uvs.iter_mut().zip(&other.uvs).for_each(|(a, b)| a.extend_from_slice(b));
            } else {
                self.uvs.clear();
            }
            match (&mut self.colors, &other.colors) {
                (Some(a), Some(b)) => a.extend_from_slice(b),
                _ => self.colors = None,
            }
        }
        if !self.groups.is_empty() || !other.groups.is_empty() {
            let same = match (&self.appearance, &other.appearance) {
                (Some(a), Some(b)) => Arc::ptr_eq(a, b),
                _ => false,
            };
            let mut groups = self.groups_or_whole();
            groups.extend(
                other
                    .groups_or_whole()
                    .into_iter()
                    .map(|g| MeshGroup { material: g.material.filter(|_| same), ..g }),
            );
            self.groups = groups.into_iter().filter(|g| g.triangles > 0).collect();
        }
        let had_normals = self.normals.is_some() || was_empty;
        match (&mut self.normals, &other.normals, had_normals) {
            (Some(n), Some(o), _) => n.extend_from_slice(o),
            (None, Some(o), true) => self.normals = Some(o.clone()),
            // One part without normals: drop them rather than mix given and guessed ones.
            _ => self.normals = None,
        }
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(other.triangles.iter().map(|t| t.map(|i| i + offset)));
    }
}

/// Axis-aligned bounding box `(min, max)` of `points`; `None` when empty.
pub fn bounds_of(points: &[Vec3]) -> Option<(Vec3, Vec3)> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))))
}
