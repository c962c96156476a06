//! The low-poly, box-built style of game assets (Minecraft/Luanti mobs, jam and store models):
//! every part of the blueprint becomes one closed prism (a cuboid, or 6 or 8 sides) aligned with
//! its bone and a little longer than it, so neighbouring parts overlap without being welded;
//! faces are flat-shaded with split vertices as game exports have; each part is skinned rigidly
//! to the joint that owns it. Ellipsoids and boxes become cuboids of their extents. With sparse
//! rigs, a joint's capsules that continue one another become one prism (a leg whose knee and
//! ankle were dropped is one box, as in game models).

use armo_core::{Influence, Mesh, Skin, Vec3};
use glam::Quat;
use rand::RngExt;
use rand::rngs::StdRng;

use crate::{Blueprint, Part, Shape};

pub(crate) fn mesh(blueprint: &Blueprint, rng: &mut StdRng, merge_chains: bool) -> (Mesh, Skin) {
    // One cross-section for the whole model, as an artist's style is consistent.
    let sides = [4, 4, 4, 6, 8][rng.random_range(0..5)];
    // Bone prisms reach past their joints by this share of their radius.
    let overlap = rng.random_range(0.3..1.0);
    let mut mesh = Mesh { normals: Some(Vec::new()), ..Mesh::default() };
    let mut influences = Vec::new();
    let parts = if merge_chains { merged_chains(&blueprint.parts) } else { blueprint.parts.clone() };
    for part in &parts {
        let prism = match part.shape {
            Shape::Capsule { a, b, ra, rb } => {
                let axis = (b - a).normalize_or(Vec3::Y);
                let (a, b) = (a - axis * ra * overlap, b + axis * rb * overlap);
                Prism {
                    a,
                    b,
                    radii: (Vec3::splat(ra), Vec3::splat(rb)),
                    rotation: Quat::from_rotation_arc(Vec3::Y, axis),
                    sides,
                }
            }
            Shape::Ellipsoid { center, radii, rotation } => cuboid(center, radii, rotation),
            Shape::RoundBox { center, half, rotation, .. } => cuboid(center, half, rotation),
        };
        let before = mesh.positions.len();
        prism.append_to(&mut mesh);
        influences.extend(
            (before..mesh.positions.len()).map(|_| vec![Influence { joint: part.owner as u32, weight: 1.0 }]),
        );
    }
    (mesh, Skin { influences })
}

/// `parts` with each run of capsules that one joint owns, end to start, joined into one capsule
/// from the run's first start to its last end. Builders add a limb's capsules in order, so a
/// run is met at its start.
fn merged_chains(parts: &[Part]) -> Vec<Part> {
    let mut used = vec![false; parts.len()];
    let mut out = Vec::with_capacity(parts.len());
    for i in 0..parts.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let Shape::Capsule { a, b: mut end, ra, rb: mut end_radius } = parts[i].shape else {
            out.push(parts[i]);
            continue;
        };
        let continues = |k: usize, end: Vec3| {
            parts[k].owner == parts[i].owner
                && parts[k].separate == parts[i].separate
                && matches!(parts[k].shape, Shape::Capsule { a, .. } if a == end)
        };
        while let Some(k) = (0..parts.len()).find(|&k| !used[k] && continues(k, end)) {
            used[k] = true;
            if let Shape::Capsule { b, rb, .. } = parts[k].shape {
                (end, end_radius) = (b, rb);
            }
        }
        out.push(Part { shape: Shape::Capsule { a, b: end, ra, rb: end_radius }, ..parts[i] });
    }
    out
}

/// A closed prism from `a` to `b` whose cross-section is a regular `sides`-gon scaled by the
/// (x, z) radii at each end, in the frame `rotation` (its +y runs from `a` to `b`).
struct Prism {
    a: Vec3,
    b: Vec3,
    radii: (Vec3, Vec3),
    rotation: Quat,
    sides: usize,
}

/// A cuboid of half-extents `half` about `center`, turned by `rotation`.
fn cuboid(center: Vec3, half: Vec3, rotation: Quat) -> Prism {
    let up = rotation * Vec3::Y * half.y;
    let r = Vec3::new(half.x, 0.0, half.z);
    Prism { a: center - up, b: center + up, radii: (r, r), rotation, sides: 4 }
}

impl Prism {
    /// Appends the prism's faces (two caps, `sides` walls), each with its own vertices and
    /// normal, wound outward.
    fn append_to(&self, mesh: &mut Mesh) {
        // A cuboid's corners sit on the axes' diagonals, so its half-extents are the radii.
        let corner = |k: usize, end: Vec3, radii: Vec3| {
            let angle = std::f32::consts::TAU * (k as f32 + 0.5) / self.sides as f32;
            let scale = if self.sides == 4 { std::f32::consts::SQRT_2 } else { 1.0 };
            let local = Vec3::new(angle.cos() * radii.x, 0.0, angle.sin() * radii.z) * scale;
            end + self.rotation * local
        };
        let bottom: Vec<Vec3> = (0..self.sides).map(|k| corner(k, self.a, self.radii.0)).collect();
        let top: Vec<Vec3> = (0..self.sides).map(|k| corner(k, self.b, self.radii.1)).collect();
        let centre = (self.a + self.b) * 0.5;
        let mut face = |corners: &[Vec3]| add_face(mesh, corners, centre);
        face(&bottom.iter().rev().copied().collect::<Vec<_>>());
        face(&top);
        for k in 0..self.sides {
            let next = (k + 1) % self.sides;
            face(&[bottom[k], bottom[next], top[next], top[k]]);
        }
    }
}

/// A flat convex polygon as a triangle fan with its own vertices and one normal, turned to
/// face away from `inside`.
fn add_face(mesh: &mut Mesh, corners: &[Vec3], inside: Vec3) {
    let first = mesh.positions.len() as u32;
    let mut normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or(Vec3::Y);
    let outward = normal.dot(corners[0] - inside) >= 0.0;
    if !outward {
        normal = -normal;
    }
    mesh.positions.extend_from_slice(corners);
    if let Some(normals) = &mut mesh.normals {
        normals.extend(std::iter::repeat_n(normal, corners.len()));
    }
    for k in 1..corners.len() as u32 - 1 {
        let t = [first, first + k, first + k + 1];
        mesh.triangles.push(if outward { t } else { [t[0], t[2], t[1]] });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cuboid_is_closed_flat_shaded_and_outward() {
        let mut mesh = Mesh { normals: Some(Vec::new()), ..Mesh::default() };
        cuboid(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.5, 1.0, 0.25), Quat::IDENTITY).append_to(&mut mesh);
        assert_eq!(mesh.triangles.len(), 12);
        assert_eq!(mesh.positions.len(), 24, "6 faces of 4 split vertices");
        let (lo, hi) = mesh.bounds().unwrap();
        assert!((lo - Vec3::new(0.5, 1.0, 2.75)).abs().max_element() < 1e-5, "{lo}");
        assert!((hi - Vec3::new(1.5, 3.0, 3.25)).abs().max_element() < 1e-5, "{hi}");
        // Outward: positive signed volume, and every normal points away from the centre.
        let p = |i: u32| mesh.positions[i as usize] - Vec3::new(1.0, 2.0, 3.0);
        let volume: f32 = mesh.triangles.iter().map(|t| p(t[0]).dot(p(t[1]).cross(p(t[2]))) / 6.0).sum();
        assert!((volume - 1.0).abs() < 1e-4, "volume {volume}");
        let normals = mesh.normals.as_ref().unwrap();
        assert!(mesh.positions.iter().zip(normals).all(|(&v, &n)| n.dot(v - Vec3::new(1.0, 2.0, 3.0)) > 0.0));
    }
}
