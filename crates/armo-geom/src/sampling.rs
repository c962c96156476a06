//! Points on a mesh's surface, as the point encoder of the learned rigger reads a shape (paper
//! §4.2: 1,024 points with normals): each point falls on a triangle chosen with probability
//! proportional to its area, uniformly within it, and carries that triangle's unit normal.
//! The same mesh, count and seed always give the same points.

use armo_core::{Mesh, Vec3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// A surface point and the unit normal of the triangle it lies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub position: Vec3,
    pub normal: Vec3,
}

/// `count` area-weighted points on `mesh` for `seed`; `None` when the mesh has no area (no
/// triangles, or only degenerate ones).
pub fn sample_surface(mesh: &Mesh, count: usize, seed: u64) -> Option<Vec<SurfacePoint>> {
    let corners = |t: &[u32; 3]| t.map(|i| mesh.positions[i as usize]);
    // Running sums of triangle areas (twice the area; the factor cancels).
    let mut cumulative = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0f64;
    for t in &mesh.triangles {
        let [a, b, c] = corners(t);
        let area = (b - a).cross(c - a).length() as f64;
        total += if area.is_finite() { area } else { 0.0 };
        cumulative.push(total);
    }
    if total <= 0.0 {
        return None;
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let points = (0..count)
        .map(|_| {
            let pick = rng.random_range(0.0..total);
            // The first triangle whose running sum passes `pick` (zero-area ones never do).
            let k = cumulative.partition_point(|&s| s <= pick).min(mesh.triangles.len() - 1);
            let [a, b, c] = corners(&mesh.triangles[k]);
            // Uniform in the triangle: fold the unit square's upper half back onto it.
            let (mut u, mut v): (f32, f32) = (rng.random(), rng.random());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            let normal = (b - a).cross(c - a).normalize_or(Vec3::Y);
            SurfacePoint { position: a + (b - a) * u + (c - a) * v, normal }
        })
        .collect();
    Some(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles in the z = 0 plane: areas 1/2 (x < 0) and 3/2 (x > 1).
    fn two_triangles() -> Mesh {
        let positions = vec![
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        Mesh::new(positions, vec![[0, 1, 2], [3, 4, 5]])
    }

    #[test]
    fn points_are_area_weighted_on_the_triangles_and_deterministic() {
        let mesh = two_triangles();
        let points = sample_surface(&mesh, 4000, 7).unwrap();
        assert_eq!(points, sample_surface(&mesh, 4000, 7).unwrap(), "same seed, same points");
        assert_ne!(points, sample_surface(&mesh, 4000, 8).unwrap());
        let right = points.iter().filter(|p| p.position.x >= 1.0).count() as f64 / 4000.0;
        assert!((right - 0.75).abs() < 0.03, "share on the larger triangle: {right}");
        for p in &points {
            assert_eq!(p.position.z, 0.0);
            assert!(p.position.x + p.position.y <= 0.0 + 1e-5 || p.position.x >= 1.0, "{p:?} off both");
            assert!(p.position.y >= 0.0 && p.position.y <= 1.0);
            assert!((p.normal - Vec3::Z).length() < 1e-6);
        }
    }

    #[test]
    fn a_mesh_without_area_has_no_points() {
        let mut mesh = two_triangles();
        mesh.triangles.clear();
        assert!(sample_surface(&mesh, 10, 0).is_none());
        mesh.triangles.push([0, 0, 1]);
        assert!(sample_surface(&mesh, 10, 0).is_none());
    }
}
