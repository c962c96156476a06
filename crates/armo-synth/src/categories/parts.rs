//! Shared body parts: limbs as chains of tapered capsules, ellipsoids, legs, bends.

use std::f32::consts::TAU;

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use crate::{Blueprint, Shape};

/// `dir` turned by a random angle up to `max` radians about a random perpendicular axis.
pub(super) fn jitter(dir: Vec3, rng: &mut StdRng, max: f32) -> Vec3 {
    let (u, v) = dir.normalize().any_orthonormal_pair();
    let a: f32 = rng.random_range(0.0..TAU);
    let axis = u * a.cos() + v * a.sin();
    Quat::from_axis_angle(axis, rng.random_range(0.0..=max)) * dir
}

/// A chain of joints from `parent` through `points` (the first is the chain's first joint),
/// with a tapered capsule per bone, radii from `r0` to `r1`. Returns the joint indices.
pub(super) fn limb(
    b: &mut Blueprint,
    name: &str,
    parent: usize,
    points: &[Vec3],
    r0: f32,
    r1: f32,
) -> Vec<usize> {
    let mut joints = Vec::with_capacity(points.len());
    let mut prev = parent;
    for (i, &p) in points.iter().enumerate() {
        let j = b.joint(format!("{name}{i}"), p, Some(prev));
        joints.push(j);
        prev = j;
    }
    let n = joints.len().max(2) - 1;
    for (i, w) in joints.windows(2).enumerate() {
        let t0 = i as f32 / n as f32;
        let t1 = (i + 1) as f32 / n as f32;
        b.bone(w[0], w[1], r0 + (r1 - r0) * t0, r0 + (r1 - r0) * t1);
    }
    joints
}

/// Points from `start` along `dir`, each segment `lengths[i]` long, turning by up to `bend`
/// radians per joint about `axis` (plus a little random wobble).
pub(super) fn path(
    start: Vec3,
    dir: Vec3,
    lengths: &[f32],
    axis: Vec3,
    bend: f32,
    rng: &mut StdRng,
) -> Vec<Vec3> {
    let mut points = vec![start];
    let mut d = dir.normalize();
    let mut p = start;
    for &len in lengths {
        p += d * len;
        points.push(p);
        d = jitter(Quat::from_axis_angle(axis.normalize(), bend) * d, rng, 0.12);
    }
    points
}

pub(super) fn ellipsoid(b: &mut Blueprint, owner: usize, center: Vec3, radii: Vec3, rotation: Quat) {
    b.part(owner, Shape::Ellipsoid { center, radii, rotation });
}

/// Rotation taking +y to `dir`.
pub(super) fn along(dir: Vec3) -> Quat {
    Quat::from_rotation_arc(Vec3::Y, dir.normalize())
}

/// Legs hanging from a horizontal body: used by quadrupeds, reptiles, insects and crabs.
#[allow(clippy::too_many_arguments)]
pub(super) fn leg(
    b: &mut Blueprint,
    rng: &mut StdRng,
    name: &str,
    parent: usize,
    hip: Vec3,
    out: Vec3,
    lengths: &[f32],
    r: f32,
) {
    let mut points = vec![hip];
    let mut p = hip;
    let n = lengths.len();
    for (i, &len) in lengths.iter().enumerate() {
        // Upper segments go out and up or down, the last ones down to the ground.
        let t = i as f32 / n.max(1) as f32;
        let dir = jitter((out * (1.0 - t) + Vec3::new(0.0, -1.2, 0.0) * (t + 0.3)).normalize(), rng, 0.15);
        p += dir * len;
        points.push(p);
    }
    limb(b, name, parent, &points, r, r * 0.55);
}
