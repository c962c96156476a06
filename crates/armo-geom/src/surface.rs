use armo_core::{Mesh, Vec3};
use parry3d::query::{PointQuery, Ray, RayCast};
use parry3d::shape::TriMesh;

/// Ray casts and closest-point queries against a triangle mesh through a BVH.
pub struct SurfaceQuery {
    trimesh: TriMesh,
}

impl SurfaceQuery {
    /// `None` when the mesh has no usable triangle.
    pub fn new(mesh: &Mesh) -> Option<Self> {
        let triangles: Vec<[u32; 3]> =
            mesh.triangles.iter().copied().filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]).collect();
        if triangles.is_empty() {
            return None;
        }
        TriMesh::new(mesh.positions.clone(), triangles).ok().map(|trimesh| Self { trimesh })
    }

    /// Distance along the unit direction `dir` to the first surface hit, if within `max`.
    pub fn ray_hit(&self, origin: Vec3, dir: Vec3, max: f32) -> Option<f32> {
        self.trimesh.cast_local_ray(&Ray::new(origin, dir), max, false)
    }

    /// The closest point of the surface to `p`.
    pub fn closest_point(&self, p: Vec3) -> Vec3 {
        self.trimesh.project_local_point(p, false).point
    }
}
