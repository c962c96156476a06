//! armo-pipeline owns armo's workflows: [`rig`] a mesh with a skeleton method and a skinning
//! method, look methods up by name ([`skeleton_method`], [`skinning_method`]), and [`evaluate`]
//! a method or a folder of predictions against a folder of ground-truth models. The CLI is a thin
//! layer over this crate.

pub mod bench;
mod evaluate;
mod methods;

use std::time::{Duration, Instant};

use anyhow::Result;
use armo_core::{Mesh, Model, Rig};
use armo_skeleton::SkeletonMethod;
use armo_skin::SkinningMethod;

pub use evaluate::{EvalSource, GroundTruth, Poses, evaluate};
pub use methods::{
    SkeletonOptions, SkinningOptions, learned_method, skeleton_method, skeleton_methods, skinning_method,
    skinning_methods,
};

/// How long each stage of [`rig`] took.
#[derive(Clone, Copy, Debug, Default)]
pub struct RigTiming {
    pub skeleton: Duration,
    pub skinning: Duration,
}

/// A rigged copy of `mesh`: a skeleton from `skeleton`, weights from `skinning`; checked whole, so
/// an invalid rig is an error and never a file.
pub fn rig(
    mesh: &Mesh,
    skeleton: &dyn SkeletonMethod,
    skinning: &dyn SkinningMethod,
) -> Result<(Model, RigTiming)> {
    let start = Instant::now();
    let bones = skeleton.skeleton(mesh)?;
    let after_skeleton = Instant::now();
    let skin = skinning.skin(mesh, &bones)?;
    let timing = RigTiming { skeleton: after_skeleton - start, skinning: after_skeleton.elapsed() };
    let model = Model { mesh: mesh.clone(), rig: Some(Rig { skeleton: bones, skin }) };
    model.validate()?;
    Ok((model, timing))
}
