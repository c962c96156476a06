//! The faceted mid-poly style: the smooth surface simplified by meshoptimizer's edge collapse to
//! a drawn triangle count, then flat-shaded with split vertices as low-poly exports are. The
//! simplifier keeps a subset of the original vertices, so their blended weights carry over.

use armo_core::{Mesh, Skin, Vec3};
use meshopt::{SimplifyOptions, simplify_decoder};
use rand::RngExt;
use rand::rngs::StdRng;

/// `mesh` simplified to about a triangle count drawn log-uniformly from `triangles` (fewer
/// where the mesh already has fewer), each triangle with its own three vertices and normal.
pub(crate) fn simplify(
    mesh: &Mesh,
    skin: &Skin,
    triangles: (usize, usize),
    rng: &mut StdRng,
) -> (Mesh, Skin) {
    let (lo, hi) = (triangles.0.max(1) as f32, triangles.1.max(triangles.0).max(1) as f32);
    let target = (lo.ln() + rng.random::<f32>() * (hi / lo).ln()).exp() as usize;
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let indices: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    // No error bound: the count is the goal; the collapse order still keeps the silhouette.
    // (meshoptimizer asserts that the target is not above the input.)
    let target_indices = (target * 3).min(indices.len());
    let kept = simplify_decoder(&indices, &positions, target_indices, f32::MAX, SimplifyOptions::None, None);
    let mut out = Mesh { normals: Some(Vec::new()), ..Mesh::default() };
    let mut influences = Vec::new();
    for t in kept.chunks_exact(3) {
        let corners = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
        if normal.length_squared() <= f32::EPSILON * f32::EPSILON {
            continue;
        }
        let first = out.positions.len() as u32;
        out.positions.extend(corners);
        out.normals.as_mut().expect("set above").extend([normal.normalize(); 3].map(Vec3::from));
        out.triangles.push([first, first + 1, first + 2]);
        influences.extend(t.iter().map(|&v| skin.influences[v as usize].clone()));
    }
    if out.triangles.is_empty() {
        // Nothing survived (a degenerate input): the smooth shape stands in.
        return (mesh.clone(), skin.clone());
    }
    (out, Skin { influences })
}
