//! Plants: trees, flowers, vines.

use std::f32::consts::{PI, TAU};

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::{Blueprint, Shape};

pub(super) fn tree(b: &mut Blueprint, rng: &mut StdRng, max_joints: usize) -> &'static str {
    let root = b.joint("root", Vec3::ZERO, None);
    let trunk_n = rng.random_range(2..5);
    let height: f32 = rng.random_range(0.8..1.2);
    let trunk_r: f32 = rng.random_range(0.06..0.12);
    let pts =
        path(Vec3::new(0.0, 0.05, 0.0), Vec3::Y, &vec![height / trunk_n as f32; trunk_n], Vec3::X, 0.0, rng);
    let trunk = limb(b, "trunk", root, &pts, trunk_r, trunk_r * 0.6);
    b.part(
        root,
        Shape::Ellipsoid {
            center: Vec3::ZERO,
            radii: Vec3::new(trunk_r * 2.0, 0.04, trunk_r * 2.0),
            rotation: Quat::IDENTITY,
        },
    );
    let mut stack = vec![(*trunk.last().expect("trunk"), Vec3::Y, height * 0.5, trunk_r * 0.6, 0usize)];
    let max_depth = rng.random_range(2..4);
    let leafy = rng.random_bool(0.6);
    while let Some((at, dir, len, r, depth)) = stack.pop() {
        if depth >= max_depth || b.len() + 3 > max_joints {
            if leafy {
                let p = b.positions[at];
                b.parts.push(crate::Part {
                    shape: Shape::Ellipsoid {
                        center: p,
                        radii: Vec3::splat(len * 0.6 + 0.05),
                        rotation: Quat::IDENTITY,
                    },
                    owner: at,
                    separate: rng.random_bool(0.5),
                });
            }
            continue;
        }
        let branches = rng.random_range(2..4);
        for k in 0..branches {
            let around = TAU * k as f32 / branches as f32 + rng.random_range(0.0..1.0);
            let tilt: f32 = rng.random_range(0.4..0.9);
            let (u, v) = dir.any_orthonormal_pair();
            let d = (dir * tilt.cos() + (u * around.cos() + v * around.sin()) * tilt.sin()).normalize();
            let pts = path(
                b.positions[at] + d * 0.01,
                d,
                &[len * 0.5, len * 0.5],
                Vec3::Y.cross(d).normalize_or(Vec3::X),
                0.15,
                rng,
            );
            let branch = limb(b, &format!("branch{}_", b.len()), at, &pts, r, r * 0.6);
            stack.push((*branch.last().expect("branch"), d, len * 0.65, r * 0.6, depth + 1));
        }
    }
    "tree"
}

pub(super) fn flower(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let root = b.joint("root", Vec3::ZERO, None);
    let n = rng.random_range(3..6);
    let lean: f32 = rng.random_range(0.0..0.5);
    let pts =
        path(Vec3::new(0.0, 0.05, 0.0), Vec3::Y, &vec![1.4 / n as f32; n], Vec3::X, lean / n as f32, rng);
    let stem = limb(b, "stem", root, &pts, 0.03, 0.025);
    b.part(
        root,
        Shape::Ellipsoid { center: Vec3::ZERO, radii: Vec3::new(0.12, 0.05, 0.12), rotation: Quat::IDENTITY },
    );
    let head = *stem.last().expect("stem");
    let centre = b.positions[head];
    ellipsoid(b, head, centre, Vec3::new(0.09, 0.05, 0.09), Quat::IDENTITY);
    let petals = rng.random_range(4..9);
    let open: f32 = rng.random_range(0.1..1.2);
    for k in 0..petals {
        let a = TAU * k as f32 / petals as f32;
        let out = Vec3::new(a.cos(), open.sin().max(0.1), a.sin()).normalize();
        let petal = b.joint(format!("petal{k}"), centre + out * 0.06, Some(head));
        b.joint(format!("petal_end{k}"), centre + out * 0.3, Some(petal));
        let rot = Quat::from_rotation_arc(Vec3::X, out);
        ellipsoid(b, petal, centre + out * 0.18, Vec3::new(0.13, 0.03, 0.06), rot);
    }
    for (i, &s) in stem.iter().enumerate().skip(1).step_by(2) {
        let side = if i % 4 == 1 { 1.0 } else { -1.0 };
        // The leaf's joint sits a little out from the stem: on the stem's joint it would be a
        // bone of no length.
        let out = Vec3::new(side * 0.3, 0.1, 0.0);
        let leaf = b.joint(format!("leaf{i}"), b.positions[s] + out * 0.1, Some(s));
        let tip = b.joint(format!("leaf_end{i}"), b.positions[s] + out, Some(leaf));
        let mid = (b.positions[leaf] + b.positions[tip]) * 0.5;
        ellipsoid(b, leaf, mid, Vec3::new(0.17, 0.03, 0.06), Quat::from_rotation_z(side * 0.3));
    }
    "flower"
}

pub(super) fn vine(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let root = b.joint("root", Vec3::ZERO, None);
    let n = rng.random_range(8..20);
    let r: f32 = rng.random_range(0.025..0.05);
    let turn: f32 = rng.random_range(0.2..0.5);
    let pts = path(
        Vec3::new(0.0, 0.02, 0.0),
        Vec3::new(0.3, 1.0, 0.0),
        &vec![2.0 / n as f32; n],
        Vec3::Y,
        turn,
        rng,
    );
    let stem = limb(b, "vine", root, &pts, r, r * 0.5);
    for (i, &s) in stem.iter().enumerate().step_by(3).skip(1) {
        let d = jitter(Vec3::new(1.0, 0.2, 0.0), rng, PI);
        let leaf = b.joint(format!("leaf{i}"), b.positions[s] + d * 0.02, Some(s));
        let mid = b.positions[leaf] + d * 0.12;
        ellipsoid(b, leaf, mid, Vec3::new(0.12, 0.03, 0.07), Quat::from_rotation_arc(Vec3::X, d));
    }
    "vine"
}
