//! armo-pipeline owns armo's workflows: [`rig`] a mesh with a skeleton method and a skinning
//! method, look methods up by name ([`skeleton_method`], [`skinning_method`]), and [`evaluate`]
//! a method or a folder of predictions against a folder of ground-truth models. The CLI is a thin
//! layer over this crate.

pub mod bench;
mod evaluate;
mod methods;

use anyhow::Result;
use armo_core::{Mesh, Model, Rig};
use armo_skeleton::SkeletonMethod;
use armo_skin::SkinningMethod;

pub use evaluate::{EvalSource, GroundTruth, evaluate};
pub use methods::{SkinningOptions, skeleton_method, skeleton_methods, skinning_method, skinning_methods};

/// A rigged copy of `mesh`: a skeleton from `skeleton`, weights from `skinning`.
pub fn rig(mesh: &Mesh, skeleton: &dyn SkeletonMethod, skinning: &dyn SkinningMethod) -> Result<Model> {
    let bones = skeleton.skeleton(mesh)?;
    let skin = skinning.skin(mesh, &bones)?;
    let model = Model { mesh: mesh.clone(), rig: Some(Rig { skeleton: bones, skin }) };
    model.validate()?;
    Ok(model)
}
