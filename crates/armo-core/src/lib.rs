//! armo-core owns the data types every other armo crate speaks: [`Mesh`], [`Skeleton`], sparse
//! [`Skin`] weights and the [`Model`] that bundles them, the deforming [`MeshSequence`] that
//! motion transfer reads, their validation with typed errors, the coordinate-space transforms of
//! docs/protocol §1, plain statistics about them ([`summary`]), and the nearest of a few points
//! ([`nearest_point`]: a skeleton's joints, which the rigger and the glTF writer both query).
//!
//! Nothing here does I/O; file formats live in `armo-io`.

mod animation;
mod appearance;
pub mod lbs;
mod mesh;
mod model;
mod points;
mod sequence;
mod skeleton;
mod skin;
pub mod space;
pub mod summary;
mod union_find;
mod weld;

pub use animation::Animation;
pub use appearance::{Appearance, Image};
pub use glam::Vec3;
pub use glam::{Quat, Vec2, Vec4};
pub use mesh::{Mesh, MeshError, MeshGroup, bounds_of};
pub use model::{LabelledModel, Model, ModelError, Rig};
pub use points::nearest_point;
pub use sequence::{MeshSequence, SequenceError};
pub use skeleton::{Skeleton, SkeletonError};
pub use skin::{Influence, MAX_GLTF_INFLUENCES, Skin, SkinError, WEIGHT_SUM_TOLERANCE, top_k_of};
pub use space::Normalization;
pub use union_find::UnionFind;
pub use weld::Welded;

/// 64-bit FNV-1a of `bytes`: the stable hash armo derives splits, seeds and ids from (it must
/// not change between versions or platforms, which `std`'s hashers do not promise).
pub fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}
