//! Birds.

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::Blueprint;

pub(super) fn bird(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let size: f32 = rng.random_range(0.3..0.45);
    let leg_len: f32 = rng.random_range(0.2..0.6);
    let root = b.joint("root", Vec3::new(0.0, leg_len + size, 0.0), None);
    ellipsoid(
        b,
        root,
        b.positions[root],
        Vec3::new(size * 0.7, size * 0.8, size * 1.1),
        Quat::from_rotation_x(0.3),
    );
    let neck_n = rng.random_range(1..4);
    let neck_pts = path(
        b.positions[root] + Vec3::new(0.0, size * 0.5, size * 0.6),
        Vec3::new(0.0, 1.0, 0.4),
        &vec![size * 0.35; neck_n],
        Vec3::X,
        0.2,
        rng,
    );
    let neck = limb(b, "neck", root, &neck_pts, size * 0.28, size * 0.22);
    let head = *neck.last().expect("neck");
    ellipsoid(b, head, b.positions[head], Vec3::splat(size * 0.35), Quat::IDENTITY);
    let beak = b.joint("beak", b.positions[head] + Vec3::new(0.0, -0.02, size * 0.6), Some(head));
    b.bone(head, beak, size * 0.14, size * 0.02);
    let spread: f32 = rng.random_range(0.0..1.3);
    let wing_joints = rng.random_range(3..5);
    for side in [-1.0f32, 1.0] {
        let shoulder = b.positions[root] + Vec3::new(side * size * 0.6, size * 0.3, size * 0.2);
        let out = Vec3::new(side * spread.cos(), -spread.sin() * 0.3 - (1.3 - spread) * 0.6, -0.3);
        let seg = size * rng.random_range(0.8..1.3);
        let pts = path(shoulder, out, &vec![seg; wing_joints - 1], Vec3::Y * side, -0.25 * side, rng);
        let wing = limb(b, &format!("wing{side}_"), root, &pts, size * 0.12, size * 0.05);
        for w in wing.windows(2) {
            let (p, q) = (b.positions[w[0]], b.positions[w[1]]);
            let mid = (p + q) * 0.5 - Vec3::Z * size * 0.25;
            let rot = Quat::from_rotation_arc(Vec3::X, (q - p).normalize());
            ellipsoid(b, w[0], mid, Vec3::new(seg * 0.6, size * 0.1, size * 0.4), rot);
        }
    }
    for side in [-1.0f32, 1.0] {
        let hip = b.positions[root] + Vec3::new(side * size * 0.3, -size * 0.5, 0.0);
        let knee = hip + Vec3::new(0.0, -leg_len * 0.5, -0.05);
        let ankle = Vec3::new(hip.x, 0.03, 0.0);
        let toe = ankle + Vec3::new(0.0, -0.02, 0.12);
        limb(b, &format!("leg{side}_"), root, &[hip, knee, ankle, toe], size * 0.1, size * 0.05);
    }
    let tail = b.joint("tail", b.positions[root] + Vec3::new(0.0, 0.0, -size * 0.9), Some(root));
    let tail_end = b.joint(
        "tail_end",
        b.positions[tail] + Vec3::new(0.0, rng.random_range(-0.2..0.2), -size * 0.8),
        Some(tail),
    );
    let mid = (b.positions[tail] + b.positions[tail_end]) * 0.5;
    ellipsoid(b, tail, mid, Vec3::new(size * 0.35, size * 0.1, size * 0.5), Quat::IDENTITY);
    "bird"
}
