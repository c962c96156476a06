//! Other: robot arms, lamps, chains, tentacle monsters.

use std::f32::consts::TAU;

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::{Blueprint, Shape};

pub(super) fn robot_arm(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    b.blend = rng.random_range(0.006..0.012);
    let base = b.joint("base", Vec3::ZERO, None);
    b.part(
        base,
        Shape::RoundBox {
            center: Vec3::new(0.0, 0.06, 0.0),
            half: Vec3::new(0.25, 0.06, 0.25),
            rotation: Quat::IDENTITY,
            round: 0.02,
        },
    );
    let n = rng.random_range(3..7);
    let mut at = b.joint("turret", Vec3::new(0.0, 0.12, 0.0), Some(base));
    let mut p = b.positions[at];
    let mut dir = Vec3::Y;
    let w: f32 = rng.random_range(0.06..0.1);
    for i in 0..n {
        let len: f32 = rng.random_range(0.25..0.45);
        let next = b.joint(format!("link{i}"), p + dir * len, Some(at));
        let centre = p + dir * len * 0.5;
        b.part(
            at,
            Shape::RoundBox {
                center: centre,
                half: Vec3::new(w, len * 0.5, w * 0.8),
                rotation: along(dir),
                round: 0.015,
            },
        );
        b.part(
            next,
            Shape::Capsule {
                a: p + dir * len - Vec3::X * w * 1.1,
                b: p + dir * len + Vec3::X * w * 1.1,
                ra: w * 0.9,
                rb: w * 0.9,
            },
        );
        p += dir * len;
        at = next;
        dir = Quat::from_axis_angle(Vec3::X, rng.random_range(-1.2..1.2)) * dir;
    }
    for side in [-1.0f32, 1.0] {
        let finger = b.joint(format!("grip{side}"), p + Vec3::X * side * w * 0.5, Some(at));
        let tip = b.joint(format!("grip_end{side}"), b.positions[finger] + dir * 0.12, Some(finger));
        b.part(
            finger,
            Shape::RoundBox {
                center: (b.positions[finger] + b.positions[tip]) * 0.5,
                half: Vec3::new(0.015, 0.06, 0.03),
                rotation: along(dir),
                round: 0.008,
            },
        );
    }
    "robot arm"
}

pub(super) fn lamp(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    b.blend = rng.random_range(0.008..0.015);
    let base = b.joint("base", Vec3::ZERO, None);
    b.part(
        base,
        Shape::Ellipsoid {
            center: Vec3::new(0.0, 0.02, 0.0),
            radii: Vec3::new(0.3, 0.03, 0.3),
            rotation: Quat::IDENTITY,
        },
    );
    let a1: f32 = rng.random_range(-0.6..0.6);
    let a2: f32 = rng.random_range(0.5..2.0);
    let elbow = Vec3::new(0.0, 0.05, 0.0) + Quat::from_rotation_x(a1) * Vec3::Y * 0.7;
    let wrist = elbow + Quat::from_rotation_x(a1 + a2) * Vec3::Y * 0.6;
    let chain = limb(b, "arm", base, &[Vec3::new(0.0, 0.05, 0.0), elbow, wrist], 0.025, 0.025);
    let head_dir = Quat::from_rotation_x(a1 + a2 + rng.random_range(0.3..1.5)) * Vec3::Y;
    let head = b.joint("shade", wrist + head_dir * 0.05, Some(chain[2]));
    let end = b.joint("shade_end", wrist + head_dir * 0.3, Some(head));
    b.bone(head, end, 0.05, 0.16);
    "lamp"
}

pub(super) fn chain(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    b.blend = 0.01;
    let n = rng.random_range(4..10);
    let root = b.joint("anchor", Vec3::new(0.0, 2.0, 0.0), None);
    let mut at = root;
    let mut p = b.positions[root];
    let sway: f32 = rng.random_range(-0.3..0.3);
    for i in 0..n {
        let dir = Quat::from_rotation_z(sway * (i as f32 / n as f32)) * -Vec3::Y;
        let next = p + dir * 0.2;
        let link = b.joint(format!("link{i}"), next, Some(at));
        // Links alternate between two perpendicular planes, drawn as two bars each.
        let side = if i % 2 == 0 { Vec3::X } else { Vec3::Z } * 0.06;
        for s in [-1.0f32, 1.0] {
            b.part(at, Shape::Capsule { a: p + side * s, b: next + side * s, ra: 0.03, rb: 0.03 });
        }
        p = next;
        at = link;
    }
    "chain"
}

pub(super) fn tentacle_monster(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let size: f32 = rng.random_range(0.3..0.5);
    let root = b.joint("root", Vec3::new(0.0, 0.9, 0.0), None);
    ellipsoid(
        b,
        root,
        b.positions[root],
        Vec3::splat(size) * Vec3::new(1.0, rng.random_range(0.7..1.3), 1.0),
        Quat::IDENTITY,
    );
    let eye = rng.random_bool(0.7);
    if eye {
        b.parts.push(crate::Part {
            shape: Shape::Ellipsoid {
                center: b.positions[root] + Vec3::new(0.0, size * 0.3, size * 0.85),
                radii: Vec3::splat(size * 0.3),
                rotation: Quat::IDENTITY,
            },
            owner: root,
            separate: true,
        });
    }
    let arms = rng.random_range(3..9);
    for a in 0..arms {
        let angle = TAU * a as f32 / arms as f32;
        let up: f32 = rng.random_range(-1.0..0.6);
        let out = Vec3::new(angle.cos(), up, angle.sin());
        let n = rng.random_range(3..7);
        let axis = Vec3::Y.cross(out).normalize_or(Vec3::X);
        let pts = path(
            b.positions[root] + out.normalize() * size * 0.7,
            out,
            &vec![0.9 / n as f32; n],
            axis,
            rng.random_range(-0.5..0.5),
            rng,
        );
        limb(b, &format!("tentacle{a}_"), root, &pts, size * 0.25, size * 0.05);
    }
    "tentacle monster"
}
