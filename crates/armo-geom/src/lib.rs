//! armo-geom owns the geometric machinery shared by skinning, rigging and evaluation:
//! [`SurfaceQuery`] (BVH ray casts and closest points, via `parry3d`), [`VoxelGrid`] (solid
//! voxelisation that tolerates open, intersecting and multi-part meshes) and [`geodesic`]
//! distances through a grid's solid voxels, and closest points on [`segment`]s.

mod bucket_queue;
pub mod geodesic;
pub mod segment;
mod surface;
mod tri_box;
mod voxel;

pub use bucket_queue::BucketQueue;
pub use surface::SurfaceQuery;
pub use voxel::{Cell, VoxelGrid};
