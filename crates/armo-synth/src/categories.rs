//! One builder per category. Conventions: y up, the creature faces +z, sizes in model units with
//! the creature about 2 across. Every builder draws proportions, part thicknesses and the rest
//! pose at random, so no two samples share a layout.

use std::f32::consts::{PI, TAU};

use armo_core::Vec3;
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use crate::{Blueprint, Category, Shape};

/// Builds a blueprint of `category`; returns what kind of thing it is.
pub(crate) fn build(category: Category, rng: &mut StdRng, max_joints: usize) -> (&'static str, Blueprint) {
    let mut b = Blueprint { blend: rng.random_range(0.025..0.05), ..Default::default() };
    let kind = match category {
        Category::ComplexCharacter => humanoid(&mut b, rng, true),
        Category::SimpleCharacter => humanoid(&mut b, rng, false),
        Category::Animal => match rng.random_range(0..10) {
            0..6 => quadruped(&mut b, rng),
            6..8 => reptile(&mut b, rng),
            _ => snake(&mut b, rng),
        },
        Category::Marine => match rng.random_range(0..4) {
            0 => fish(&mut b, rng),
            1 => octopus(&mut b, rng),
            2 => crab(&mut b, rng),
            _ => ray(&mut b, rng),
        },
        Category::Bird => bird(&mut b, rng),
        Category::Insect => insect(&mut b, rng),
        Category::Plant => match rng.random_range(0..3) {
            0 => flower(&mut b, rng),
            1 => vine(&mut b, rng),
            _ => tree(&mut b, rng, max_joints),
        },
        Category::Other => match rng.random_range(0..4) {
            0 => robot_arm(&mut b, rng),
            1 => lamp(&mut b, rng),
            2 => chain(&mut b, rng),
            _ => tentacle_monster(&mut b, rng),
        },
    };
    // Rig density varies as in real assets: some rigs skip minor joints (one bone then spans
    // two segments). Finger joints stay, so complex characters keep their 3-joint fingers.
    let drop = [0.0, 0.0, 0.15, 0.3][rng.random_range(0..4)];
    let keep: Vec<bool> = (0..b.len())
        .map(|j| b.parents[j].is_none() || b.names[j].contains("finger") || !rng.random_bool(drop))
        .collect();
    // Small rigs keep all their joints: a skeleton needs at least one bone.
    if keep.iter().filter(|k| **k).count() >= MIN_JOINTS.max(b.len() / 2) {
        drop_joints(&mut b, &keep);
    }
    truncate(&mut b, max_joints);
    (kind, b)
}

/// Fewest joints a thinned rig may keep.
const MIN_JOINTS: usize = 4;

/// Removes the joints not kept: children and parts move to the nearest kept ancestor.
fn drop_joints(b: &mut Blueprint, keep: &[bool]) {
    let (skeleton, new_index) = b.skeleton().retain(keep);
    let kept_ancestor = |mut j: usize| loop {
        if let Some(n) = new_index[j] {
            return n;
        }
        j = b.parents[j].expect("roots are kept");
    };
    for part in &mut b.parts {
        part.owner = kept_ancestor(part.owner);
    }
    b.names = skeleton.names;
    b.positions = skeleton.positions;
    b.parents = skeleton.parents;
}

/// Keeps the first `max` joints (builders add parents first) and the parts they own.
fn truncate(b: &mut Blueprint, max: usize) {
    if b.len() <= max {
        return;
    }
    b.names.truncate(max);
    b.positions.truncate(max);
    b.parents.truncate(max);
    b.parts.retain(|p| p.owner < max);
}

/// `dir` turned by a random angle up to `max` radians about a random perpendicular axis.
fn jitter(dir: Vec3, rng: &mut StdRng, max: f32) -> Vec3 {
    let (u, v) = dir.normalize().any_orthonormal_pair();
    let a: f32 = rng.random_range(0.0..TAU);
    let axis = u * a.cos() + v * a.sin();
    Quat::from_axis_angle(axis, rng.random_range(0.0..=max)) * dir
}

/// A chain of joints from `parent` through `points` (the first is the chain's first joint),
/// with a tapered capsule per bone, radii from `r0` to `r1`. Returns the joint indices.
fn limb(b: &mut Blueprint, name: &str, parent: usize, points: &[Vec3], r0: f32, r1: f32) -> Vec<usize> {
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
fn path(start: Vec3, dir: Vec3, lengths: &[f32], axis: Vec3, bend: f32, rng: &mut StdRng) -> Vec<Vec3> {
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

fn ellipsoid(b: &mut Blueprint, owner: usize, center: Vec3, radii: Vec3, rotation: Quat) {
    b.part(owner, Shape::Ellipsoid { center, radii, rotation });
}

/// Rotation taking +y to `dir`.
fn along(dir: Vec3) -> Quat {
    Quat::from_rotation_arc(Vec3::Y, dir.normalize())
}

fn humanoid(b: &mut Blueprint, rng: &mut StdRng, fingers: bool) -> &'static str {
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

/// Legs hanging from a horizontal body: used by quadrupeds, reptiles, insects and crabs.
#[allow(clippy::too_many_arguments)]
fn leg(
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

fn quadruped(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn reptile(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn snake(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn fish(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn octopus(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn crab(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn ray(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn bird(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn insect(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn tree(b: &mut Blueprint, rng: &mut StdRng, max_joints: usize) -> &'static str {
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

fn flower(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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
        let leaf = b.joint(format!("leaf{i}"), b.positions[s], Some(s));
        let tip =
            b.joint(format!("leaf_end{i}"), b.positions[s] + Vec3::new(side * 0.3, 0.1, 0.0), Some(leaf));
        let mid = (b.positions[leaf] + b.positions[tip]) * 0.5;
        ellipsoid(b, leaf, mid, Vec3::new(0.17, 0.03, 0.06), Quat::from_rotation_z(side * 0.3));
    }
    "flower"
}

fn vine(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn robot_arm(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn lamp(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn chain(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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

fn tentacle_monster(b: &mut Blueprint, rng: &mut StdRng) -> &'static str {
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
