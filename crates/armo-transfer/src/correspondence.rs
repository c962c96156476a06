//! Where each target vertex is on the source: the same vertex when both meshes are one, else the
//! closest point of the source's first frame after aligning the two shapes (boxes matched, then a
//! smooth non-rigid pull of the target onto the source).

use armo_core::{Mesh, MeshSequence, Normalization, Welded};
use armo_geom::SurfaceQuery;
use glam::Vec3;
use rayon::prelude::*;

/// A source point for every target vertex, and the map from the source's space to the target's.
pub struct Correspondence {
    pub kind: CorrespondenceKind,
    /// Per target vertex: three source vertices and their barycentric weights.
    anchors: Vec<([u32; 3], [f32; 3])>,
    source_space: Normalization,
    target_space: Normalization,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorrespondenceKind {
    /// The meshes have the same vertices and triangles (poses, places and sizes may differ):
    /// vertex `i` is vertex `i`.
    Identity,
    /// Different meshes: each target vertex is matched to a point of the source's surface.
    Matched,
}

/// Rounds of the non-rigid pull, each with smoother displacements than none.
const PULL_ROUNDS: usize = 8;

impl Correspondence {
    /// How `target` (rest) corresponds to `source`'s first frame. `None` when the source has no
    /// usable triangle to match against.
    pub fn new(target: &Mesh, source: &MeshSequence) -> Option<Self> {
        let first = source.frame_mesh(0);
        if first.triangles == target.triangles && first.vertex_count() == target.vertex_count() {
            let source_space = same_mesh_space(&first, target);
            let anchors = (0..target.vertex_count() as u32).map(|i| ([i, i, i], [1.0, 0.0, 0.0])).collect();
            let target_space = Normalization::IDENTITY;
            return Some(Self { kind: CorrespondenceKind::Identity, anchors, source_space, target_space });
        }
        // Both in model space (longest side 2), so sizes and positions agree before matching.
        let target_space = Normalization::model_space(target);
        let source_space = Normalization::model_space(&first);
        let t: Vec<Vec3> = target.positions.iter().map(|&p| target_space.apply(p)).collect();
        let s: Vec<Vec3> = first.positions.iter().map(|&p| source_space.apply(p)).collect();
        let surface = SurfaceQuery::new(&Mesh::new(s, first.triangles.clone()))?;
        let pulled = pull_onto(target, &t, &surface);
        let anchors = pulled
            .par_iter()
            .map(|&p| {
                let (triangle, barycentric) = surface.closest_triangle(p);
                (first.triangles[triangle], barycentric)
            })
            .collect();
        Some(Self { kind: CorrespondenceKind::Matched, anchors, source_space, target_space })
    }

    /// Every target vertex's source point in `frame`, in the target's space.
    pub fn points(&self, frame: &[Vec3]) -> Vec<Vec3> {
        self.anchors
            .iter()
            .map(|(v, b)| {
                let p =
                    frame[v[0] as usize] * b[0] + frame[v[1] as usize] * b[1] + frame[v[2] as usize] * b[2];
                self.target_space.invert(self.source_space.apply(p))
            })
            .collect()
    }
}

/// For one mesh in two files: the source's size brought to the target's by their mean edge
/// lengths, which posing hardly changes. Same size: the same space (a source baked from the
/// target's own clip stays where it is); otherwise the first frame's centroid is put on the
/// target's (where the two are placed apart says nothing of the motion). What is left of a
/// global offset or turn is the root's to fit.
fn same_mesh_space(first: &Mesh, target: &Mesh) -> Normalization {
    let scale = mean_edge(target) / mean_edge(first).max(f32::MIN_POSITIVE);
    if !scale.is_finite() || (scale - 1.0).abs() < 1e-3 {
        return Normalization::IDENTITY;
    }
    let centroid = |m: &Mesh| m.positions.iter().sum::<Vec3>() / m.vertex_count().max(1) as f32;
    // (p − c_s)·s + c_t = (p − (c_s − c_t / s))·s
    Normalization { center: centroid(first) - centroid(target) / scale, scale }
}

fn mean_edge(mesh: &Mesh) -> f32 {
    let p = &mesh.positions;
    let total: f32 = mesh
        .triangles
        .iter()
        .map(|t| (0..3).map(|k| p[t[k] as usize].distance(p[t[(k + 1) % 3] as usize])).sum::<f32>())
        .sum();
    total / (3 * mesh.triangles.len()).max(1) as f32
}

/// The target's vertices (model space) pulled onto the source surface by displacements smoothed
/// over the target's own surface, from very smooth (the shape as a whole moves) to local, so
/// that a limb lands on the matching limb rather than on whatever surface is nearest.
fn pull_onto(target: &Mesh, start: &[Vec3], surface: &SurfaceQuery) -> Vec<Vec3> {
    let welded = Welded::new(target);
    let neighbours = neighbours(&welded);
    let mut at: Vec<Vec3> = vec![Vec3::ZERO; welded.positions.len()];
    for (v, &w) in welded.vertex_of.iter().enumerate() {
        at[w as usize] = start[v];
    }
    for round in 0..PULL_ROUNDS {
        let mut step: Vec<Vec3> = at.par_iter().map(|&p| surface.closest_point(p) - p).collect();
        // Halve the smoothing each round: 128 passes first, one at the end.
        let passes = 1usize << (PULL_ROUNDS - 1 - round);
        for _ in 0..passes {
            step = smooth(&step, &neighbours);
        }
        at.iter_mut().zip(&step).for_each(|(p, d)| *p += *d);
    }
    welded.vertex_of.iter().map(|&w| at[w as usize]).collect()
}

fn neighbours(welded: &Welded) -> Vec<Vec<u32>> {
    let mut n = vec![Vec::new(); welded.positions.len()];
    for t in &welded.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            n[a as usize].push(b);
            n[b as usize].push(a);
        }
    }
    n.iter_mut().for_each(|list| {
        list.sort_unstable();
        list.dedup();
    });
    n
}

/// One pass of uniform Laplacian smoothing (each value halfway to its neighbours' mean).
fn smooth(values: &[Vec3], neighbours: &[Vec<u32>]) -> Vec<Vec3> {
    values
        .iter()
        .zip(neighbours)
        .map(|(&v, n)| {
            if n.is_empty() {
                return v;
            }
            let mean = n.iter().map(|&k| values[k as usize]).sum::<Vec3>() / n.len() as f32;
            (v + mean) * 0.5
        })
        .collect()
}
