//! armo-skeleton owns the step from a mesh to a skeleton. Every method implements
//! [`SkeletonMethod`]: the [`Learned`] rigger (point encoder + latent diffusion + ArAE decoder,
//! with the model shipped in `models/default`), and the [`Geometric`] baseline (voxels, a geodesic
//! level-set graph, simplification), the category-agnostic floor that learned methods must beat.
//! Methods work in model space (docs/protocol §1) and return skeletons in the mesh's own space.

mod geometric;
pub mod learned;
pub mod naming;
pub mod pose_fit;

use armo_core::{Mesh, Skeleton};
use thiserror::Error;

pub use geometric::Geometric;
pub use learned::Learned;

#[derive(Debug, Error)]
pub enum RigError {
    #[error("the mesh encloses no volume and has no surface to voxelise")]
    NoVolume,
    #[error("the mesh is empty")]
    EmptyMesh,
    #[error("the mesh has no triangle with an area, so there is no surface to read points from")]
    NoSurface,
    #[error("the learned rigger decoded no valid skeleton")]
    Decode,
}

/// A way to put a skeleton into a mesh.
pub trait SkeletonMethod: Sync {
    fn name(&self) -> &'static str;
    fn skeleton(&self, mesh: &Mesh) -> Result<Skeleton, RigError>;
}
