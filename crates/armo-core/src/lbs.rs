//! Linear blend skinning: posing a skeleton by per-joint rotations and deforming a mesh with its
//! weights, and the random poses that pose augmentation and the deformation metric draw.
//! Used by the deformation metric (docs/protocol §3), pose augmentation and the viewer.

use glam::{Affine3A, Quat, Vec3};
use rand::RngExt;

use crate::{Rig, Skeleton, Skin};

/// World transforms of every joint when joint `j` is rotated by `rotations[j]` about its own
/// rest position, composed down the hierarchy: `G_j = G_parent · T(p_j) · R_j · T(-p_j)`.
/// Requires a valid skeleton.
pub fn pose_transforms(skeleton: &Skeleton, rotations: &[Quat]) -> Vec<Affine3A> {
    pose_and_scale_transforms(skeleton, rotations, &vec![1.0; skeleton.len()])
}

/// [`pose_transforms`] where joint `j` also scales its part uniformly by `scales[j]` about its
/// rest position: `G_j = G_parent · T(p_j) · R_j · S_j · T(-p_j)`. A part grows or shrinks with
/// everything below it and stays joined to its parent at the joint, so even a rigidly skinned
/// mesh does not tear.
pub fn pose_and_scale_transforms(skeleton: &Skeleton, rotations: &[Quat], scales: &[f32]) -> Vec<Affine3A> {
    let mut world = vec![Affine3A::IDENTITY; skeleton.len()];
    for j in skeleton.topological_order() {
        let p = skeleton.positions[j];
        let mut turn = Affine3A::from_quat(rotations[j]);
        if scales[j] != 1.0 {
            turn *= Affine3A::from_scale(Vec3::splat(scales[j]));
        }
        let local = Affine3A::from_translation(p) * turn * Affine3A::from_translation(-p);
        world[j] = match skeleton.parents[j] {
            Some(parent) => world[parent] * local,
            None => local,
        };
    }
    world
}

/// Joint positions after posing by `transforms` (from [`pose_transforms`]); the skeleton's
/// tree is kept, so the posed skeleton is a new rest pose with the same connectivity.
pub fn posed_skeleton(skeleton: &Skeleton, transforms: &[Affine3A]) -> Skeleton {
    Skeleton {
        names: skeleton.names.clone(),
        positions: skeleton.positions.iter().zip(transforms).map(|(&p, g)| g.transform_point3(p)).collect(),
        parents: skeleton.parents.clone(),
    }
}

/// `v' = Σ_j w_j · G_j · v`; vertices without weights stay where they are.
pub fn deform(positions: &[Vec3], skin: &Skin, transforms: &[Affine3A]) -> Vec<Vec3> {
    positions
        .iter()
        .zip(&skin.influences)
        .map(|(&v, list)| {
            if list.is_empty() {
                return v;
            }
            list.iter().map(|i| transforms[i.joint as usize].transform_point3(v) * i.weight).sum()
        })
        .collect()
}

/// One rotation per joint: an axis-angle vector with components uniform in ±`limit` radians.
/// Also the online pose augmentation's draw (paper §5.1).
pub fn random_rotations(rng: &mut impl rand::Rng, joints: usize, limit: f32) -> Vec<Quat> {
    (0..joints)
        .map(|_| {
            let v = Vec3::new(
                rng.random_range(-limit..=limit),
                rng.random_range(-limit..=limit),
                rng.random_range(-limit..=limit),
            );
            Quat::from_scaled_axis(v)
        })
        .collect()
}

/// `rig` in a random pose ([`random_rotations`] with `limit`): its skeleton posed and `positions`
/// (the rest mesh's vertices) deformed by its weights, as pose augmentation and posed evaluation
/// see a model.
pub fn random_pose(
    rig: &Rig,
    positions: &[Vec3],
    rng: &mut impl rand::Rng,
    limit: f32,
) -> (Skeleton, Vec<Vec3>) {
    posed_by(rig, positions, &random_rotations(rng, rig.skeleton.len(), limit))
}

/// `rig` with each joint turned by its rotation: its skeleton posed and `positions` (the rest
/// mesh's vertices) deformed by its weights.
pub fn posed_by(rig: &Rig, positions: &[Vec3], rotations: &[Quat]) -> (Skeleton, Vec<Vec3>) {
    let transforms = pose_transforms(&rig.skeleton, rotations);
    (posed_skeleton(&rig.skeleton, &transforms), deform(positions, &rig.skin, &transforms))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Influence;

    /// Three joints up the y axis, one unit apart.
    fn chain() -> Skeleton {
        Skeleton {
            names: vec!["a".into(), "b".into(), "c".into()],
            positions: vec![Vec3::ZERO, Vec3::Y, 2.0 * Vec3::Y],
            parents: vec![None, Some(0), Some(1)],
        }
    }

    #[test]
    fn rotating_the_middle_joint_bends_the_tip() {
        let s = chain();
        let quarter = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let g = pose_transforms(&s, &[Quat::IDENTITY, quarter, Quat::IDENTITY]);
        // The tip (at y=2) turns about (0,1,0) by 90° about z: to (-1, 1, 0).
        assert!((g[2].transform_point3(s.positions[2]) - Vec3::new(-1.0, 1.0, 0.0)).length() < 1e-6);
        let skin = Skin {
            influences: vec![vec![Influence { joint: 1, weight: 0.5 }, Influence { joint: 0, weight: 0.5 }]],
        };
        let out = deform(&[2.0 * Vec3::Y], &skin, &g);
        assert!((out[0] - Vec3::new(-0.5, 1.5, 0.0)).length() < 1e-6);
    }

    #[test]
    fn scaling_a_joint_grows_its_part_about_the_joint() {
        let s = chain();
        let none = [Quat::IDENTITY; 3];
        assert_eq!(pose_and_scale_transforms(&s, &none, &[1.0; 3]), pose_transforms(&s, &none));
        let g = pose_and_scale_transforms(&s, &none, &[1.0, 2.0, 1.0]);
        let posed = posed_skeleton(&s, &g);
        // b stays where it is (its part is joined to a there); c, one unit above b, moves to two.
        assert_eq!(posed.positions[1], Vec3::Y);
        assert!((posed.positions[2] - 3.0 * Vec3::Y).length() < 1e-6);
        // A vertex owned by b beside the joint grows away from it.
        assert!((g[1].transform_point3(Vec3::new(0.5, 1.0, 0.0)) - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6);
    }
}
