//! Marine creatures: fish, octopus, crabs, rays.

use std::f32::consts::TAU;

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::Blueprint;

pub(super) fn fish(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let length: f32 = rng.random_range(1.2..2.0);
    let depth: f32 = rng.random_range(0.2..0.45);
    let root = b.joint("root", Vec3::ZERO, None);
    let n = rng.random_range(3..6);
    let pts = path(
        Vec3::new(0.0, 0.0, length * 0.35),
        -Vec3::Z,
        &vec![length * 0.7 / n as f32; n],
        Vec3::Y,
        rng.random_range(-0.15..0.15),
        rng,
    );
    let body = limb(b, "body", root, &pts, depth * 0.5, depth * 0.12);
    ellipsoid(
        b,
        root,
        Vec3::new(0.0, 0.0, length * 0.1),
        Vec3::new(depth * 0.35, depth, length * 0.35),
        Quat::IDENTITY,
    );
    let tail = *body.last().expect("body");
    let fin = b.joint("tail_fin", b.positions[tail] - Vec3::Z * depth * 0.8, Some(tail));
    ellipsoid(
        b,
        tail,
        (b.positions[tail] + b.positions[fin]) * 0.5,
        Vec3::new(0.035, depth * 0.9, depth * 0.45),
        Quat::IDENTITY,
    );
    let dorsal = b.positions[root] + Vec3::new(0.0, depth * 0.9, 0.0);
    ellipsoid(b, root, dorsal, Vec3::new(0.035, depth * 0.35, length * 0.15), Quat::from_rotation_x(-0.4));
    for side in [-1.0f32, 1.0] {
        let base = Vec3::new(side * depth * 0.3, -depth * 0.3, length * 0.15);
        let fin_j = b.joint(format!("pectoral{side}"), base, Some(root));
        let end =
            b.joint(format!("pectoral_end{side}"), base + Vec3::new(side * 0.15, -0.1, -0.12), Some(fin_j));
        let mid = (b.positions[fin_j] + b.positions[end]) * 0.5;
        ellipsoid(b, fin_j, mid, Vec3::new(0.1, 0.03, 0.06), Quat::from_rotation_z(side * 0.5));
    }
    let jaw = b.joint("jaw", Vec3::new(0.0, -depth * 0.2, length * 0.4), Some(root));
    let jaw_end = b.joint("jaw_end", Vec3::new(0.0, -depth * 0.25, length * 0.48), Some(jaw));
    b.bone(jaw, jaw_end, depth * 0.15, depth * 0.08);
    "fish"
}

pub(super) fn octopus(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let size: f32 = rng.random_range(0.25..0.4);
    let root = b.joint("root", Vec3::new(0.0, 0.6, 0.0), None);
    let mantle = b.joint("mantle", Vec3::new(0.0, 0.6 + size * 1.2, -size * 0.3), Some(root));
    b.bone(root, mantle, size * 0.8, size);
    ellipsoid(b, mantle, b.positions[mantle], Vec3::new(size, size * 1.3, size), Quat::from_rotation_x(-0.3));
    let arms = 8;
    let segs = rng.random_range(4..7);
    let curl: f32 = rng.random_range(0.1..0.5);
    for a in 0..arms {
        let angle = TAU * a as f32 / arms as f32 + rng.random_range(-0.1..0.1);
        let out = Vec3::new(angle.cos(), -rng.random_range(0.3..1.2), angle.sin());
        let start = b.positions[root] + Vec3::new(angle.cos(), 0.0, angle.sin()) * size * 0.5;
        let axis = Vec3::new(-angle.sin(), 0.0, angle.cos());
        let pts = path(start, out, &vec![0.9 / segs as f32; segs], axis, curl, rng);
        limb(b, &format!("arm{a}_"), root, &pts, size * 0.28, size * 0.05);
    }
    "octopus"
}

pub(super) fn crab(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let w: f32 = rng.random_range(0.35..0.55);
    let h: f32 = rng.random_range(0.35..0.55);
    let root = b.joint("root", Vec3::new(0.0, h, 0.0), None);
    ellipsoid(b, root, b.positions[root], Vec3::new(w, w * 0.35, w * 0.75), Quat::IDENTITY);
    for i in 0..4 {
        for side in [-1.0f32, 1.0] {
            let z = (i as f32 - 1.5) * w * 0.35;
            let hip = Vec3::new(side * w * 0.85, h, z);
            leg(
                b,
                rng,
                &format!("leg{i}{side}_"),
                root,
                hip,
                Vec3::new(side, 0.6, z),
                &[w * 0.6, w * 0.7, w * 0.5],
                w * 0.08,
            );
        }
    }
    for side in [-1.0f32, 1.0] {
        let base = Vec3::new(side * w * 0.6, h, w * 0.65);
        let pts = [base, base + Vec3::new(side * 0.15, 0.05, 0.2), base + Vec3::new(side * 0.2, 0.08, 0.4)];
        let arm = limb(b, &format!("claw{side}_"), root, &pts, w * 0.1, w * 0.12);
        let tip = arm[2];
        ellipsoid(
            b,
            tip,
            b.positions[tip] + Vec3::Z * 0.06,
            Vec3::new(0.07, 0.05, 0.12) * (w / 0.45),
            Quat::IDENTITY,
        );
    }
    "crab"
}

pub(super) fn ray(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let span: f32 = rng.random_range(0.7..1.0);
    let root = b.joint("root", Vec3::ZERO, None);
    ellipsoid(b, root, Vec3::ZERO, Vec3::new(span * 0.3, 0.08, 0.45), Quat::IDENTITY);
    let flap: f32 = rng.random_range(-0.5..0.5);
    for side in [-1.0f32, 1.0] {
        let pts = path(
            Vec3::new(side * 0.2, 0.0, 0.05),
            Vec3::new(side, 0.0, -0.1),
            &[span * 0.35, span * 0.35],
            Vec3::Z * side,
            flap,
            rng,
        );
        let wing = limb(b, &format!("wing{side}_"), root, &pts, 0.06, 0.02);
        for w in wing.windows(2) {
            let mid = (b.positions[w[0]] + b.positions[w[1]]) * 0.5;
            ellipsoid(b, w[0], mid, Vec3::new(span * 0.2, 0.04, 0.3), Quat::IDENTITY);
        }
    }
    let n = rng.random_range(3..7);
    let tail =
        path(Vec3::new(0.0, 0.0, -0.4), -Vec3::Z, &vec![0.15; n], Vec3::Y, rng.random_range(-0.2..0.2), rng);
    limb(b, "tail", root, &tail, 0.04, 0.01);
    "ray"
}
