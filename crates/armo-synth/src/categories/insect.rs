//! Insects and spiders.

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::Blueprint;

pub(super) fn insect(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let size: f32 = rng.random_range(0.18..0.3);
    let h: f32 = rng.random_range(0.3..0.5);
    let spider = rng.random_bool(0.3);
    let thorax = b.joint("thorax", Vec3::new(0.0, h, 0.0), None);
    ellipsoid(b, thorax, b.positions[thorax], Vec3::new(size * 0.7, size * 0.6, size), Quat::IDENTITY);
    let head = b.joint("head", Vec3::new(0.0, h + 0.02, size * 1.2), Some(thorax));
    ellipsoid(b, head, b.positions[head], Vec3::splat(size * 0.55), Quat::IDENTITY);
    let abdomen_n = rng.random_range(1..4);
    let abd_pts = path(
        Vec3::new(0.0, h, -size * 1.0),
        Vec3::new(0.0, 0.2, -1.0),
        &vec![size * 0.9; abdomen_n],
        Vec3::X,
        0.15,
        rng,
    );
    let abdomen = limb(b, "abdomen", thorax, &abd_pts, size * 0.6, size * 0.3);
    for &a in &abdomen[..abdomen.len().saturating_sub(1)] {
        let next = b.positions[a] + (b.positions[a] - b.positions[thorax]).normalize() * size * 0.45;
        ellipsoid(b, a, next, Vec3::new(size * 0.75, size * 0.6, size * 0.6), Quat::IDENTITY);
    }
    let pairs = if spider { 4 } else { 3 };
    for i in 0..pairs {
        for side in [-1.0f32, 1.0] {
            let z = (i as f32 - (pairs as f32 - 1.0) / 2.0) * size * 0.6;
            let hip = Vec3::new(side * size * 0.6, h - size * 0.2, z);
            let out = Vec3::new(side, rng.random_range(0.3..0.9), z * 2.0);
            leg(
                b,
                rng,
                &format!("leg{i}{side}_"),
                thorax,
                hip,
                out,
                &[size * 1.1, size * 1.4, size * 0.7],
                size * 0.12,
            );
        }
    }
    if !spider {
        for side in [-1.0f32, 1.0] {
            let base = b.positions[head] + Vec3::new(side * size * 0.2, size * 0.35, size * 0.3);
            let pts =
                path(base, Vec3::new(side * 0.4, 0.8, 0.7), &[size * 0.8, size * 0.8], Vec3::X, 0.4, rng);
            limb(b, &format!("antenna{side}_"), head, &pts, size * 0.05, size * 0.03);
        }
        if rng.random_bool(0.6) {
            for side in [-1.0f32, 1.0] {
                let base = b.positions[thorax] + Vec3::new(side * size * 0.4, size * 0.5, 0.0);
                let wing = b.joint(format!("wing{side}"), base, Some(thorax));
                let tip = base + Vec3::new(side * size * 2.2, size * rng.random_range(0.2..1.2), -size * 0.8);
                b.joint(format!("wing_end{side}"), tip, Some(wing));
                let rot =
                    Quat::from_rotation_arc(Vec3::X, (tip - base).normalize() * Vec3::new(side, 1.0, 1.0));
                ellipsoid(b, wing, (base + tip) * 0.5, Vec3::new(size * 1.2, size * 0.12, size * 0.45), rot);
            }
        }
    }
    if spider { "spider" } else { "insect" }
}
