use armo_core::{Mesh, Vec3};
use parry3d::query::{PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d::shape::TriMesh;

use crate::SurfacePoint;

/// Ray casts and closest-point queries against a triangle mesh through a BVH.
pub struct SurfaceQuery {
    trimesh: TriMesh,
    /// The mesh's index of each of `trimesh`'s triangles (degenerate ones are left out).
    kept: Vec<u32>,
}

impl SurfaceQuery {
    /// `None` when the mesh has no usable triangle.
    pub fn new(mesh: &Mesh) -> Option<Self> {
        let kept: Vec<u32> = (0..mesh.triangles.len() as u32)
            .filter(|&i| {
                let t = mesh.triangles[i as usize];
                t[0] != t[1] && t[1] != t[2] && t[0] != t[2]
            })
            .collect();
        if kept.is_empty() {
            return None;
        }
        let triangles = kept.iter().map(|&i| mesh.triangles[i as usize]).collect();
        TriMesh::new(mesh.positions.clone(), triangles).ok().map(|trimesh| Self { trimesh, kept })
    }

    /// Distance along the unit direction `dir` to the first surface hit, if within `max`.
    pub fn ray_hit(&self, origin: Vec3, dir: Vec3, max: f32) -> Option<f32> {
        self.trimesh.cast_local_ray(&Ray::new(origin, dir), max, false)
    }

    /// How far the surface reaches behind `point` along its normal: the distance along
    /// −normal to the opposite side (the part's local thickness, so `point − normal·depth/2`
    /// lies near the medial axis). Where −normal meets nothing (normals wound outside in), the
    /// depth is the distance along +normal, negated, so that same formula still finds the middle;
    /// 0 where neither ray hits within `max`. A hint, not a measurement: on an open sheet beside
    /// another part, or a mesh wound outside in with neighbours, the ray crosses the gap between
    /// parts instead (the orientation is judged per point, not per mesh).
    pub fn depth(&self, point: &SurfacePoint, max: f32) -> f32 {
        // Start just off the surface so the ray does not hit the point's own triangle.
        let offset = 1e-4 * max;
        let hit = |dir: Vec3| self.ray_hit(point.position + dir * offset, dir, max).map(|t| t + offset);
        hit(-point.normal).or_else(|| hit(point.normal).map(|t| -t)).unwrap_or(0.0)
    }

    /// The closest point of the surface to `p`.
    pub fn closest_point(&self, p: Vec3) -> Vec3 {
        self.trimesh.project_local_point(p, false).point
    }

    /// The mesh triangle closest to `p` and the barycentric coordinates of the closest point in
    /// it (which the mesh's vertices, moved, carry along).
    pub fn closest_triangle(&self, p: Vec3) -> (usize, [f32; 3]) {
        let (_, (part, location)) = self.trimesh.project_local_point_and_get_location(p, false);
        let barycentric = location.barycentric_coordinates().unwrap_or([1.0, 0.0, 0.0]);
        (self.kept[part as usize] as usize, barycentric)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armo_testkit::box_mesh;

    #[test]
    fn depth_is_the_thickness_behind_a_point_whichever_way_the_mesh_is_wound() {
        let slab = box_mesh(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.2));
        let top = SurfacePoint { position: Vec3::new(0.3, -0.2, 0.2), normal: Vec3::Z };
        let side = SurfacePoint { position: Vec3::new(1.0, 0.5, 0.1), normal: Vec3::X };
        let query = SurfaceQuery::new(&slab).unwrap();
        assert!((query.depth(&top, 2.0) - 0.2).abs() < 1e-4);
        assert!((query.depth(&side, 2.0) - 2.0).abs() < 1e-3, "across the slab's width");
        assert_eq!(query.depth(&side, 1.5), 0.0, "farther than `max` is no hit");
        // Wound inside out, the top's normal points down into the slab; the middle is found still.
        let mut flipped = slab.clone();
        flipped.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        let down = SurfacePoint { normal: -Vec3::Z, ..top };
        let depth = SurfaceQuery::new(&flipped).unwrap().depth(&down, 2.0);
        assert!((depth + 0.2).abs() < 1e-4, "{depth}");
        assert!(((down.position - down.normal * depth / 2.0).z - 0.1).abs() < 1e-4);
        // An open sheet has nothing behind it.
        let sheet = Mesh::new(slab.positions.clone(), slab.triangles[..2].to_vec());
        let on_sheet = SurfacePoint { position: Vec3::new(0.0, 0.0, 0.0), normal: -Vec3::Z };
        assert_eq!(SurfaceQuery::new(&sheet).unwrap().depth(&on_sheet, 2.0), 0.0);
    }
}
