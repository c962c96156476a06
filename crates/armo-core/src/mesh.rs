use glam::Vec3;
use thiserror::Error;

/// A triangle mesh: positions and triangles, optionally per-vertex normals.
///
/// Vertices are kept exactly as a file stores them (glTF splits vertices at UV and normal seams), so
/// vertex indices stay aligned with the file's skin weights.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    pub normals: Option<Vec<Vec3>>,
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
}

impl Mesh {
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Self {
        Self { positions, triangles, normals: None }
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
        Ok(())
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

    /// Appends `other`, offsetting its triangle indices.
    pub fn append(&mut self, other: &Mesh) {
        let offset = self.positions.len() as u32;
        let had_normals = self.normals.is_some() || self.positions.is_empty();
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
