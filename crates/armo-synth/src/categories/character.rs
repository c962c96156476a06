//! Complex and simple characters: humanoids with or without fingers.

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use super::parts::*;
use crate::Blueprint;

pub(super) fn humanoid(b: &mut Blueprint, rng: &mut StdRng, fingers: bool) -> &'static str {
    let leg: f32 = rng.random_range(0.7..1.0);
    let torso: f32 = rng.random_range(0.55..0.8);
    let head: f32 = rng.random_range(0.16..0.34) * if rng.random_bool(0.2) { 1.6 } else { 1.0 };
    let thick: f32 = rng.random_range(0.75..1.4);
    let width: f32 = rng.random_range(0.16..0.26) * thick.sqrt();
    let hips = b.joint("hips", Vec3::new(0.0, leg, 0.0), None);
    ellipsoid(
        b,
        hips,
        Vec3::new(0.0, leg + 0.03, 0.0),
        Vec3::new(width * 1.1, 0.14, 0.12) * thick,
        Quat::IDENTITY,
    );
    let lean = Vec3::new(0.0, 1.0, rng.random_range(-0.15..0.25));
    let spine = limb(
        b,
        "spine",
        hips,
        &path(Vec3::new(0.0, leg + 0.1, 0.0), lean, &[torso / 3.0; 3], Vec3::X, 0.0, rng),
        0.13 * thick,
        0.15 * thick,
    );
    let chest = spine[2];
    ellipsoid(
        b,
        spine[1],
        b.positions[spine[1]],
        Vec3::new(width, torso * 0.3, 0.13 * thick),
        Quat::IDENTITY,
    );
    ellipsoid(
        b,
        chest,
        b.positions[chest],
        Vec3::new(width * 1.15, torso * 0.25, 0.14 * thick),
        Quat::IDENTITY,
    );
    let neck_top = b.positions[spine[3]] + Vec3::new(0.0, 0.08 + head * 0.3, 0.02);
    let neck = limb(
        b,
        "neck",
        spine[3],
        &[b.positions[spine[3]] + Vec3::Y * 0.04, neck_top],
        0.06 * thick,
        0.055 * thick,
    );
    let head_end = neck_top + Vec3::Y * head * 2.0;
    let head_joint = b.joint("head", neck_top + Vec3::Y * 0.02, Some(neck[1]));
    b.joint("head_end", head_end, Some(head_joint));
    ellipsoid(
        b,
        head_joint,
        neck_top + Vec3::new(0.0, head, 0.03),
        Vec3::new(head * 0.85, head, head * 0.9),
        Quat::IDENTITY,
    );
    if rng.random_bool(0.25) {
        // Horns or ears.
        for side in [-1.0, 1.0] {
            let base = neck_top + Vec3::new(side * head * 0.6, head * 1.6, 0.0);
            let tip = base + jitter(Vec3::new(side * 0.4, 1.0, 0.0), rng, 0.4) * head * 0.8;
            let horn = b.joint(format!("horn{}", if side < 0.0 { "R" } else { "L" }), base, Some(head_joint));
            let end = b.joint(format!("horn_end{}", if side < 0.0 { "R" } else { "L" }), tip, Some(horn));
            b.bone(horn, end, head * 0.18, head * 0.05);
        }
    }
    // Arms: T, A or relaxed, elbows bent a little or a lot.
    let droop: f32 = [0.0, 0.6, 1.2][rng.random_range(0..3)] + rng.random_range(-0.15..0.15);
    let elbow: f32 = rng.random_range(0.0..0.9);
    let arm: f32 = rng.random_range(0.28..0.38) * (leg + torso) / 1.5;
    for (side, tag) in [(1.0f32, "L"), (-1.0, "R")] {
        let shoulder = b.positions[chest] + Vec3::new(side * width * 0.6, torso * 0.15, 0.0);
        let out = Vec3::new(side * droop.cos(), -droop.sin(), 0.0);
        let clav = b.joint(format!("clavicle{tag}"), shoulder, Some(chest));
        let upper = shoulder + Vec3::new(side * width * 0.55, 0.0, 0.0);
        let fore_dir = Quat::from_axis_angle(Vec3::Y, -side * elbow) * out;
        let points = [upper, upper + out * arm, upper + out * arm + fore_dir * arm * 0.95];
        let chain = limb(b, &format!("arm{tag}"), clav, &points, 0.06 * thick, 0.045 * thick);
        b.bone(clav, chain[0], 0.06 * thick, 0.06 * thick);
        let wrist = chain[2];
        let hand_dir = fore_dir;
        let palm = b.positions[wrist] + hand_dir * 0.06;
        ellipsoid(b, wrist, palm, Vec3::new(0.05, 0.065, 0.022) * thick.sqrt(), along(hand_dir));
        if fingers {
            let (u, _) = hand_dir.any_orthonormal_pair();
            for f in 0..5 {
                let spread = (f as f32 - 2.0) * 0.28 + rng.random_range(-0.05..0.05);
                let base = palm + u * (f as f32 - 2.0) * 0.022 + hand_dir * 0.05;
                let dir = Quat::from_axis_angle(Vec3::Z, side * spread * 0.3) * hand_dir;
                let curl: f32 = rng.random_range(0.0..0.6);
                let len = if f == 0 { 0.028 } else { 0.034 };
                let pts = path(base, dir, &[len, len * 0.85], Vec3::Z * side, curl, rng);
                limb(b, &format!("finger{tag}{f}_"), wrist, &pts, 0.012 * thick.sqrt(), 0.009);
            }
        } else {
            let tip = b.joint(format!("hand_end{tag}"), palm + hand_dir * 0.08, Some(wrist));
            b.bone(wrist, tip, 0.04, 0.03);
        }
    }
    // Legs: straight, bent or crouched.
    let crouch: f32 = [0.0, 0.3, 0.9][rng.random_range(0..3)];
    for (side, tag) in [(1.0f32, "L"), (-1.0, "R")] {
        let hip = Vec3::new(side * width * 0.55, leg - 0.02, 0.0);
        let splay: f32 = rng.random_range(0.0..0.15) * side;
        let thigh_dir =
            (Quat::from_axis_angle(Vec3::X, -crouch * 0.8) * Vec3::new(splay, -1.0, 0.0)).normalize();
        let knee = hip + thigh_dir * leg * 0.5;
        let shin_dir =
            (Quat::from_axis_angle(Vec3::X, crouch * 0.8) * Vec3::new(splay * 0.5, -1.0, 0.0)).normalize();
        let ankle = knee + shin_dir * leg * 0.45;
        let toe = ankle + Vec3::new(0.0, -0.03, 0.14 * thick.sqrt());
        let chain =
            limb(b, &format!("leg{tag}"), hips, &[hip, knee, ankle, toe], 0.085 * thick, 0.05 * thick);
        ellipsoid(
            b,
            chain[2],
            (ankle + toe) * 0.5,
            Vec3::new(0.05, 0.04, 0.1) * thick.sqrt(),
            Quat::IDENTITY,
        );
    }
    if rng.random_bool(0.2) {
        let start = Vec3::new(0.0, leg, -0.1);
        let n = rng.random_range(3..6);
        let pts = path(
            start,
            Vec3::new(0.0, -0.3, -1.0),
            &vec![0.14; n],
            Vec3::X,
            rng.random_range(-0.4..0.4),
            rng,
        );
        limb(b, "tail", hips, &pts, 0.06 * thick, 0.015);
    }
    if fingers { "humanoid with fingers" } else { "humanoid" }
}
