use armo_core::{Mesh, Vec3};
use parry3d::query::{PointQuery, PointQueryWithLocation, Ray, RayCast};
use parry3d::shape::TriMesh;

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
