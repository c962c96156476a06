//! Vertices merged where they share a position, and the connected parts that follow.
//!
//! Files split vertices at UV and normal seams, and box-built game models are made of separate,
//! overlapping parts. Welding at identical positions undoes the seams but keeps the parts: the
//! parts an artist modelled are the parts found here (`armo inspect` counts them, skinning
//! binds them).

use std::collections::HashMap;

use glam::Vec3;

use crate::{Mesh, UnionFind};

/// A mesh with coincident vertices merged.
#[derive(Clone, Debug, PartialEq)]
pub struct Welded {
    /// For each vertex of the mesh, its welded vertex.
    pub vertex_of: Vec<u32>,
    pub positions: Vec<Vec3>,
    /// The mesh's triangles over welded vertices; triangles that welding collapses are dropped.
    pub triangles: Vec<[u32; 3]>,
    /// For each welded vertex, its connected part, numbered from 0 in order of first vertex.
    pub part_of: Vec<u32>,
    pub part_count: usize,
}

impl Welded {
    /// Welds vertices whose positions are bit-identical (what seam splits produce).
    pub fn new(mesh: &Mesh) -> Self {
        let mut first_at: HashMap<[u32; 3], u32> = HashMap::new();
        let mut positions = Vec::new();
        let vertex_of: Vec<u32> = mesh
            .positions
            .iter()
            .map(|p| {
                *first_at.entry(p.to_array().map(f32::to_bits)).or_insert_with(|| {
                    positions.push(*p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let triangles: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .map(|t| t.map(|i| vertex_of[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        let mut sets = UnionFind::new(positions.len());
        for t in &triangles {
            sets.union(t[0] as usize, t[1] as usize);
            sets.union(t[0] as usize, t[2] as usize);
        }
        let mut number: HashMap<usize, u32> = HashMap::new();
        let part_of: Vec<u32> = (0..positions.len())
            .map(|v| {
                let next = number.len() as u32;
                *number.entry(sets.find(v)).or_insert(next)
            })
            .collect();
        Self { vertex_of, positions, triangles, part_count: number.len(), part_of }
    }

    /// The part of each vertex of the original mesh.
    pub fn mesh_vertex_parts(&self) -> Vec<u32> {
        self.vertex_of.iter().map(|&w| self.part_of[w as usize]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seams_weld_and_separate_parts_stay_apart() {
        // Two triangles sharing an edge through duplicated vertices, and one triangle apart.
        let positions = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::X,
            Vec3::Y,
            Vec3::ONE,
            Vec3::splat(5.0),
            Vec3::new(6.0, 5.0, 5.0),
            Vec3::new(5.0, 6.0, 5.0),
        ];
        let mesh = Mesh::new(positions, vec![[0, 1, 2], [3, 5, 4], [6, 7, 8]]);
        let welded = Welded::new(&mesh);
        assert_eq!(welded.positions.len(), 7);
        assert_eq!(welded.vertex_of[3], welded.vertex_of[1]);
        assert_eq!(welded.part_count, 2);
        assert_eq!(welded.mesh_vertex_parts(), vec![0, 0, 0, 0, 0, 0, 1, 1, 1]);
    }

    #[test]
    fn collapsed_triangles_are_dropped_and_loose_vertices_are_parts() {
        let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        let welded = Welded::new(&mesh);
        assert!(welded.triangles.is_empty());
        assert_eq!(welded.part_count, 3);
    }
}
