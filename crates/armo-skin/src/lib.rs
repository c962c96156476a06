//! armo-skin owns the step from a mesh and a skeleton to skin weights. Every method implements
//! [`SkinningMethod`]: [`PartAware`] (`auto`, armo's default: separate parts that one bone
//! explains follow it rigidly, the rest get bone heat), [`BoneHeat`] (Baran & Popović 2007,
//! Pinocchio's and Blender's), [`GeodesicVoxelBinding`] (Dionne & de Lasa 2013, the paper's and
//! Maya's), and two baselines that show what they are worth: [`InverseDistance`] (top-4 of 1/d²
//! to the bones, no geodesics) and [`NearestBone`] (rigid).
//!
//! Convention shared by all methods: joint `j` owns the bones from `j` to each of its children;
//! a leaf joint owns a short bone past itself ([`LEAF_TAIL`]). A vertex weighted to `j` moves
//! with `j`'s rotation, which is what glTF and every engine do.

mod bones;
mod distance;
mod gvb;
mod heat;
mod parts;

use armo_core::{Mesh, Skeleton, Skin};
use thiserror::Error;

pub use bones::{LEAF_TAIL, Segment, nearest_joint, nearest_joints, owned_segments};
pub use distance::{InverseDistance, NearestBone};
pub use gvb::GeodesicVoxelBinding;
pub use heat::BoneHeat;
pub use parts::{PartAware, RigidParts};

#[derive(Debug, Error)]
pub enum SkinningError {
    #[error("the skeleton has no joints")]
    NoJoints,
    #[error("the mesh has no vertices")]
    NoVertices,
    #[error("the heat equation could not be solved (the sparse factorisation failed)")]
    Solver,
}

/// A way to compute skin weights for a mesh bound to a skeleton (both in the same space).
pub trait SkinningMethod: Sync {
    fn name(&self) -> &'static str;
    fn skin(&self, mesh: &Mesh, skeleton: &Skeleton) -> Result<Skin, SkinningError>;
}

fn check(mesh: &Mesh, skeleton: &Skeleton) -> Result<(), SkinningError> {
    if skeleton.is_empty() {
        return Err(SkinningError::NoJoints);
    }
    if mesh.positions.is_empty() {
        return Err(SkinningError::NoVertices);
    }
    Ok(())
}
