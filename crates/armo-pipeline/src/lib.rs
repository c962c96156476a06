//! armo-pipeline owns armo's workflows: [`rig`] a mesh with a skeleton method and a skinning
//! method, look methods up by name ([`skeleton_method`], [`skinning_method`]), and [`evaluate`]
//! a method or a folder of predictions against a folder of ground-truth models. The CLI is a thin
//! layer over this crate.

pub mod bench;
mod evaluate;
mod methods;

use std::time::{Duration, Instant};

use anyhow::Result;
use armo_core::{Mesh, Model, Rig, Skeleton, Skin};
use armo_skeleton::SkeletonMethod;
use armo_skin::SkinningMethod;

pub use evaluate::{EvalSource, GroundTruth, OnPrediction, Poses, evaluate};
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

/// Skin weights for `mesh` on `skeleton` in which only the joints marked in `deforming` take
/// weight: the others (IK and control targets, a floor-level master root: joints the source rig
/// weights nothing to) keep their place in the skeleton and get none. The method sees the
/// skeleton without them, each kept joint hanging from its nearest kept ancestor. When no joint
/// is marked, every joint deforms.
pub fn skin_deforming(
    method: &dyn SkinningMethod,
    mesh: &Mesh,
    skeleton: &Skeleton,
    deforming: &[bool],
) -> Result<Skin> {
    if !deforming.iter().any(|&d| d) {
        return Ok(method.skin(mesh, skeleton)?);
    }
    let (kept, new_index) = skeleton.retain(deforming);
    let mut old_index = vec![0u32; kept.len()];
    for (old, new) in new_index.iter().enumerate() {
        if let Some(new) = new {
            old_index[*new] = old as u32;
        }
    }
    let mut skin = method.skin(mesh, &kept)?;
    for influence in skin.influences.iter_mut().flatten() {
        influence.joint = old_index[influence.joint as usize];
    }
    Ok(skin)
}

/// A rigged copy of `mesh`: a skeleton from `skeleton`, weights from `skinning`; checked whole, so
/// an invalid rig is an error and never a file.
pub fn rig(
    mesh: &Mesh,
    skeleton: &dyn SkeletonMethod,
    skinning: &dyn SkinningMethod,
) -> Result<(Model, RigTiming)> {
    let start = Instant::now();
    let mut bones = skeleton.skeleton(mesh)?;
    armo_skeleton::naming::name_joints(&mut bones, mesh);
    let after_skeleton = Instant::now();
    let skin = skinning.skin(mesh, &bones)?;
    let timing = RigTiming { skeleton: after_skeleton - start, skinning: after_skeleton.elapsed() };
    let model = Model { mesh: mesh.clone(), rig: Some(Rig::new(bones, skin)) };
    model.validate()?;
    Ok((model, timing))
}
