//! Workloads for `armo bench`: synthetic rigged shapes of a chosen size, so timings are
//! reproducible without any data.

use std::f32::consts::TAU;

use armo_core::{Mesh, Skeleton, Vec3};

/// A star-shaped creature: `limbs` tapered tubes radiating from a centre, each a chain of joints,
/// with about `triangles` triangles and `joints` joints (one of them the root at the centre).
/// Limbs overlap at the centre, as separately modelled parts of real assets do.
pub fn star_creature(triangles: usize, joints: usize, limbs: usize) -> (Mesh, Skeleton) {
    let limbs = limbs.max(1);
    let sides = 24usize;
    let rings = (triangles / limbs / (2 * sides)).max(2) + 1;
    let mut mesh = Mesh::default();
    let mut skeleton =
        Skeleton { names: vec!["root".into()], positions: vec![Vec3::ZERO], parents: vec![None] };
    for limb in 0..limbs {
        // Directions spread over the sphere (golden-angle spiral).
        let t = (limb as f32 + 0.5) / limbs as f32;
        let (polar, azimuth) = ((1.0 - 2.0 * t).acos(), limb as f32 * 2.399_963);
        let dir = Vec3::new(polar.sin() * azimuth.cos(), polar.cos(), polar.sin() * azimuth.sin());
        let (u, v) = dir.any_orthonormal_pair();
        let base = mesh.positions.len() as u32;
        for r in 0..rings {
            let s = r as f32 / (rings - 1) as f32;
            let radius = 0.12 * (1.0 - 0.6 * s) * (1.0 + 0.15 * (s * 9.0).sin());
            let centre = dir * (0.05 + 0.95 * s);
            for k in 0..sides {
                let a = TAU * k as f32 / sides as f32;
                mesh.positions.push(centre + (u * a.cos() + v * a.sin()) * radius);
            }
        }
        for r in 0..rings - 1 {
            for k in 0..sides {
                let a = base + (r * sides + k) as u32;
                let b = base + (r * sides + (k + 1) % sides) as u32;
                let (c, d) = (a + sides as u32, b + sides as u32);
                mesh.triangles.push([a, c, b]);
                mesh.triangles.push([b, c, d]);
            }
        }
        let mut parent = 0;
        // The joints other than the root, spread as evenly as possible over the limbs.
        let per_limb_joints =
            ((joints.max(2) - 1) / limbs + usize::from(limb < (joints.max(2) - 1) % limbs)).max(1);
        for j in 0..per_limb_joints {
            let s = (j + 1) as f32 / per_limb_joints as f32;
            skeleton.names.push(format!("limb{limb}_{j}"));
            skeleton.positions.push(dir * (0.05 + 0.9 * s));
            skeleton.parents.push(Some(parent));
            parent = skeleton.len() - 1;
        }
    }
    (mesh, skeleton)
}

/// Peak resident memory of this process so far, in bytes (Linux `VmHWM`; `None` elsewhere).
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
