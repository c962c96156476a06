//! Animals: quadrupeds, reptiles, snakes.

use std::f32::consts::PI;

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::Blueprint;

pub(super) fn quadruped(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let height: f32 = rng.random_range(0.5..1.0);
    let length: f32 = rng.random_range(0.8..1.4);
    let thick: f32 = rng.random_range(0.12..0.24);
    let pelvis = b.joint("pelvis", Vec3::new(0.0, height, -length / 2.0), None);
    let spine = limb(
        b,
        "spine",
        pelvis,
        &path(
            Vec3::new(0.0, height, -length / 4.0),
            Vec3::Z,
            &[length / 4.0; 3],
            Vec3::X,
            rng.random_range(-0.1..0.1),
            rng,
        ),
        thick,
        thick * 1.1,
    );
    b.bone(pelvis, spine[0], thick * 0.95, thick);
    ellipsoid(
        b,
        spine[1],
        b.positions[spine[1]],
        Vec3::new(thick * 1.2, thick * 1.25, length * 0.35),
        Quat::IDENTITY,
    );
    let chest = spine[3];
    let neck_dir = Vec3::new(0.0, rng.random_range(0.3..1.2), 1.0);
    let neck = limb(
        b,
        "neck",
        chest,
        &path(b.positions[chest], neck_dir, &[0.14, 0.14], Vec3::X, 0.2, rng),
        thick * 0.6,
        thick * 0.5,
    );
    let head = *neck.last().expect("neck");
    let snout = b.positions[head] + Vec3::new(0.0, -0.04, rng.random_range(0.15..0.3));
    let nose = b.joint("snout", snout, Some(head));
    b.bone(head, nose, thick * 0.75, thick * 0.35);
    for side in [-1.0f32, 1.0] {
        let base = b.positions[head] + Vec3::new(side * thick * 0.5, thick * 0.55, -0.02);
        let ear = b.joint(format!("ear{side}"), base, Some(head));
        let tip = b.joint(
            format!("ear_end{side}"),
            base + jitter(Vec3::new(side * 0.3, 1.0, -0.2), rng, 0.3) * thick * 0.9,
            Some(ear),
        );
        b.bone(ear, tip, thick * 0.18, thick * 0.06);
    }
    let segs = [height * 0.42, height * 0.38, height * 0.22];
    for (parent, z_name) in [(pelvis, "hind"), (chest, "fore")] {
        for side in [-1.0f32, 1.0] {
            let hip = b.positions[parent] + Vec3::new(side * thick * 0.7, -thick * 0.3, 0.0);
            leg(
                b,
                rng,
                &format!("{z_name}leg{side}_"),
                parent,
                hip,
                Vec3::new(side * 0.15, 0.0, 0.1),
                &segs,
                thick * 0.45,
            );
        }
    }
    let n = rng.random_range(2..7);
    let tail = path(
        b.positions[pelvis] - Vec3::Z * 0.05,
        Vec3::new(0.0, rng.random_range(-0.5..0.8), -1.0),
        &vec![0.1; n],
        Vec3::X,
        rng.random_range(-0.3..0.3),
        rng,
    );
    limb(b, "tail", pelvis, &tail, thick * 0.3, thick * 0.08);
    "quadruped"
}

pub(super) fn reptile(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let length: f32 = rng.random_range(1.0..1.6);
    let thick: f32 = rng.random_range(0.08..0.15);
    let h = thick * 1.6;
    let pelvis = b.joint("pelvis", Vec3::new(0.0, h, -length * 0.2), None);
    let body = limb(
        b,
        "spine",
        pelvis,
        &path(
            Vec3::new(0.0, h, -length * 0.05),
            Vec3::Z,
            &[length * 0.12; 4],
            Vec3::Y,
            rng.random_range(-0.15..0.15),
            rng,
        ),
        thick * 1.3,
        thick,
    );
    b.bone(pelvis, body[0], thick * 1.2, thick * 1.3);
    let head = *body.last().expect("body");
    let snout = b.joint("snout", b.positions[head] + Vec3::new(0.0, 0.0, thick * 2.5), Some(head));
    b.bone(head, snout, thick * 0.9, thick * 0.4);
    for (parent, name) in [(pelvis, "hind"), (body[2], "fore")] {
        for side in [-1.0f32, 1.0] {
            let hip = b.positions[parent] + Vec3::new(side * thick, 0.0, 0.0);
            leg(
                b,
                rng,
                &format!("{name}leg{side}_"),
                parent,
                hip,
                Vec3::new(side, 0.1, 0.2),
                &[thick * 2.2, thick * 1.8, thick * 0.8],
                thick * 0.4,
            );
        }
    }
    let n = rng.random_range(4..9);
    let tail = path(
        b.positions[pelvis],
        -Vec3::Z,
        &vec![length * 0.09; n],
        Vec3::Y,
        rng.random_range(-0.3..0.3),
        rng,
    );
    limb(b, "tail", pelvis, &tail, thick * 0.9, thick * 0.1);
    "reptile"
}

pub(super) fn snake(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
    let n = rng.random_range(10..30);
    let thick: f32 = rng.random_range(0.05..0.1);
    let root = b.joint("root", Vec3::new(0.0, thick, 0.0), None);
    let amplitude: f32 = rng.random_range(0.3..1.0);
    let pts = path(Vec3::new(0.0, thick, 0.05), Vec3::Z, &vec![2.0 / n as f32; n], Vec3::Y, 0.0, rng);
    // A lateral wave, coiling upwards now and then.
    let lift = rng.random_bool(0.3);
    let pts: Vec<Vec3> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let t = i as f32 / n as f32;
            Vec3::new(
                amplitude * 0.3 * (t * 3.0 * PI).sin(),
                p.y + if lift && t > 0.7 { (t - 0.7) * 1.5 } else { 0.0 },
                p.z,
            )
        })
        .collect();
    let body = limb(b, "body", root, &pts, thick, thick * 0.4);
    let head = *body.last().expect("body");
    ellipsoid(b, head, b.positions[head], Vec3::new(thick * 1.3, thick * 0.9, thick * 2.0), Quat::IDENTITY);
    "snake"
}
