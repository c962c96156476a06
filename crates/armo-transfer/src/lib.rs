//! armo-transfer owns motion transfer (paper §6): a rigged target moved the way a deforming mesh
//! sequence moves. Each target vertex gets a point on the source ([`Correspondence`]: the same
//! vertex when the meshes are one, otherwise a match after aligning the shapes); the target's
//! skin says which of those points each joint carries; each frame, each joint's rigid transform is
//! fitted to its points' motion by weighted Kabsch — turning about where its parent carries it, so
//! bones stay attached ([`JointMotion::Attached`], the default), or alone ([`JointMotion::Free`]).
//! The result is an [`Animation`] of the target's skeleton, which armo's GLB writer turns into
//! joint channels, and its error against the source.

mod correspondence;
mod fit;

use armo_core::{Animation, MeshSequence, Model, Normalization, Rig, lbs};
use glam::Vec3;
use rayon::prelude::*;
use thiserror::Error;

pub use correspondence::{Correspondence, CorrespondenceKind};
pub use fit::JointMotion;

#[derive(Clone, Debug)]
pub struct TransferOptions {
    pub motion: JointMotion,
    /// The clip's name in the written file.
    pub clip_name: String,
}

impl Default for TransferOptions {
    fn default() -> Self {
        Self { motion: JointMotion::Attached, clip_name: "transfer".into() }
    }
}

#[derive(Debug, Error, PartialEq)]
pub enum TransferError {
    #[error("the target has no rig (skeleton and skin weights); rig it first with `armo rig`")]
    NotRigged,
    #[error("the source sequence has no triangles to match the target against")]
    NoSourceSurface,
    #[error("the source sequence is not valid: {0}")]
    Source(#[from] armo_core::SequenceError),
    #[error(
        "{frames} frames × {vertices} target vertices is more than armo follows at once ({limit} positions)"
    )]
    TooLarge { frames: usize, vertices: usize, limit: usize },
}

/// Most target positions (frames × target vertices) one transfer tracks: 1.2 GB.
pub const MAX_TRACKED_POSITIONS: usize = 100_000_000;

/// A transferred clip and how closely it follows the source.
#[derive(Clone, Debug)]
pub struct Transfer {
    pub animation: Animation,
    pub correspondence: CorrespondenceKind,
    pub error: MotionError,
}

/// Distances between the skinned target and its source points, in percent of the target's
/// longest side (docs/protocol §1's evaluation space, as the skeleton metrics).
#[derive(Clone, Debug, PartialEq)]
pub struct MotionError {
    /// Mean over frames of the mean vertex distance.
    pub mean: f32,
    /// Per frame.
    pub per_frame: Vec<f32>,
    /// The same had the target stood still at its rest pose: the scale of the source's motion.
    pub still: f32,
}

/// Moves `target`'s rig the way `source` moves.
pub fn transfer(
    target: &Model,
    source: &MeshSequence,
    options: &TransferOptions,
) -> Result<Transfer, TransferError> {
    let rig = target.rig.as_ref().ok_or(TransferError::NotRigged)?;
    source.validate()?;
    let (frames, vertices) = (source.len(), target.mesh.vertex_count());
    if frames.saturating_mul(vertices) > MAX_TRACKED_POSITIONS {
        return Err(TransferError::TooLarge { frames, vertices, limit: MAX_TRACKED_POSITIONS });
    }
    let correspondence = Correspondence::new(&target.mesh, source).ok_or(TransferError::NoSourceSurface)?;
    // Each frame is fitted from the target's rest pose, which its skin binds, whatever pose
    // the source starts in.
    let rest = &target.mesh.positions;
    let tracks: Vec<Vec<Vec3>> = source.frames.par_iter().map(|frame| correspondence.points(frame)).collect();
    let fitter = fit::Fitter::new(&rig.skeleton, &rig.skin, options.motion);
    let poses: Vec<_> = tracks.par_iter().map(|moved| fitter.fit_frame(rest, moved)).collect();
    let animation = Animation { name: options.clip_name.clone(), times: source.times.clone(), poses };
    let error = motion_error(target, rig, &tracks, &animation);
    Ok(Transfer { animation, correspondence: correspondence.kind, error })
}

/// How far `animation` skins the target's vertices from their source points (`tracks`).
pub fn motion_error(target: &Model, rig: &Rig, tracks: &[Vec<Vec3>], animation: &Animation) -> MotionError {
    let rest = &target.mesh.positions;
    let percent = 100.0 * Normalization::eval_space(&target.mesh).scale;
    let mean_distance = |a: &[Vec3], b: &[Vec3]| {
        a.iter().zip(b).map(|(p, q)| p.distance(*q)).sum::<f32>() / a.len().max(1) as f32 * percent
    };
    let per_frame: Vec<f32> = animation
        .poses
        .par_iter()
        .zip(tracks)
        .map(|(pose, moved)| mean_distance(&lbs::deform(rest, &rig.skin, pose), moved))
        .collect();
    let frames = per_frame.len().max(1) as f32;
    let still = tracks.iter().map(|moved| mean_distance(rest, moved)).sum::<f32>() / frames;
    MotionError { mean: per_frame.iter().sum::<f32>() / frames, per_frame, still }
}
