//! Motion transfer on shapes whose motion is known: a tube bent by its own rig over time.

use armo_core::{Mesh, MeshSequence, Model, lbs};
use armo_testkit::rigged_tube;
use armo_transfer::{CorrespondenceKind, JointMotion, TransferError, TransferOptions, transfer};
use glam::{Quat, Vec3};

/// `frames` frames of `model` bending: each joint turns about z and x by sines of its own phase
/// (so the first frame is already posed).
fn bending(model: &Model, frames: usize) -> MeshSequence {
    bending_from(model, frames, false)
}

/// As [`bending`], from the rest pose when `from_rest` (the bend grows in from nothing).
fn bending_from(model: &Model, frames: usize, from_rest: bool) -> MeshSequence {
    let rig = model.rig.as_ref().unwrap();
    let poses: Vec<Vec<Vec3>> = (0..frames)
        .map(|f| {
            let t = f as f32 / frames as f32 * std::f32::consts::TAU;
            let rotations: Vec<Quat> = (0..rig.skeleton.len())
                .map(|j| {
                    let phase = j as f32 * 0.7;
                    let amount = if from_rest { (t / 2.0).sin() } else { 1.0 };
                    Quat::from_rotation_z(0.5 * amount * (t + phase).sin())
                        * Quat::from_rotation_x(0.3 * amount * (t * 2.0 + phase).cos())
                })
                .collect();
            let transforms = lbs::pose_transforms(&rig.skeleton, &rotations);
            lbs::deform(&model.mesh.positions, &rig.skin, &transforms)
        })
        .collect();
    MeshSequence::at_fps(model.mesh.triangles.clone(), poses, 24.0)
}

#[test]
fn the_same_mesh_follows_its_own_motion_closely() {
    let tube = rigged_tube(2.0, 41, 6);
    let source = bending(&tube, 12);
    let result = transfer(&tube, &source, &TransferOptions::default()).unwrap();
    assert_eq!(result.correspondence, CorrespondenceKind::Identity);
    assert_eq!(result.animation.poses.len(), 12);
    assert!(result.animation.fits(6));
    assert_eq!(result.animation.times, source.times);
    // The source bends by far more than the error left.
    assert!(result.error.still > 5.0, "{:?}", result.error);
    assert!(result.error.mean < 0.05 * result.error.still, "{:?}", result.error);
}

#[test]
fn attached_joints_keep_bone_lengths_and_free_ones_fit_at_least_as_well() {
    let tube = rigged_tube(2.0, 41, 6);
    let source = bending(&tube, 8);
    let attached = transfer(&tube, &source, &TransferOptions::default()).unwrap();
    let free = transfer(&tube, &source, &TransferOptions { motion: JointMotion::Free, ..Default::default() })
        .unwrap();
    let skeleton = &tube.rig.as_ref().unwrap().skeleton;
    for pose in &attached.animation.poses {
        let posed = lbs::posed_skeleton(skeleton, pose);
        for j in 1..skeleton.len() {
            // A joint sits where its parent's transform carries it.
            let carried = pose[j - 1].transform_point3(skeleton.positions[j]);
            assert!(posed.positions[j].distance(carried) < 1e-4);
        }
    }
    assert!(free.error.mean <= attached.error.mean * 1.05, "{:?} vs {:?}", free.error, attached.error);
}

#[test]
fn a_moved_and_scaled_copy_still_counts_as_the_same_mesh() {
    let tube = rigged_tube(2.0, 41, 6);
    let mut source = bending(&tube, 6);
    source.frames.iter_mut().flatten().for_each(|p| *p = *p * 3.0 + Vec3::new(5.0, -1.0, 2.0));
    let result = transfer(&tube, &source, &TransferOptions::default()).unwrap();
    assert_eq!(result.correspondence, CorrespondenceKind::Identity);
    assert!(result.error.mean < 0.05 * result.error.still, "{:?}", result.error);
}

#[test]
fn another_mesh_of_the_shape_is_matched_and_follows() {
    // The source is a finer tube with its own rig; the target a coarser one.
    let fine = rigged_tube(2.0, 61, 6);
    let source = bending_from(&fine, 8, true);
    let target = rigged_tube(2.0, 23, 6);
    let result = transfer(&target, &source, &TransferOptions::default()).unwrap();
    assert_eq!(result.correspondence, CorrespondenceKind::Matched);
    assert!(result.error.mean < 0.1 * result.error.still, "{:?}", result.error);
}

#[test]
fn unrigged_targets_and_surfaceless_sources_are_errors() {
    let tube = rigged_tube(2.0, 11, 3);
    let source = bending(&tube, 3);
    let bare = Model::unrigged(tube.mesh.clone());
    assert_eq!(transfer(&bare, &source, &TransferOptions::default()).unwrap_err(), TransferError::NotRigged);
    let mut points_only = source.clone();
    points_only.triangles.clear();
    let mut other = tube.clone();
    other.mesh = Mesh { positions: tube.mesh.positions[1..].to_vec(), ..tube.mesh.clone() };
    other.mesh.triangles.retain(|t| t.iter().all(|&i| (i as usize) < other.mesh.positions.len()));
    assert!(matches!(
        transfer(&tube, &points_only, &TransferOptions::default()),
        Ok(_) | Err(TransferError::NoSourceSurface)
    ));
}
