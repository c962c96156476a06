//! armo-geom owns the geometric machinery shared by skinning, rigging and evaluation:
//! [`SurfaceQuery`] (BVH ray casts and closest points, via `parry3d`), [`VoxelGrid`] (solid
//! voxelisation that tolerates open, intersecting and multi-part meshes) and [`geodesic`]
//! distances through a grid's solid voxels, closest points on [`segment`]s, and area-weighted
//! surface points with normals ([`sample_surface`], what the learned rigger's point encoder reads).

mod bucket_queue;
pub mod geodesic;
mod sampling;
pub mod segment;
mod surface;
mod tri_box;
mod voxel;

pub use bucket_queue::BucketQueue;
pub use sampling::{SurfacePoint, sample_surface};
pub use surface::SurfaceQuery;
pub use voxel::{Cell, VoxelGrid};
