//! Names for the joints of skeletons armo makes, so that artists' tools can tell sides apart.
//!
//! Blender's mirror and symmetrize tools pair bones by their `.L` / `.R` suffixes. A learned or
//! geometric skeleton has no names of its own, so [`name_joints`] gives it some:
//! 1. the symmetry plane: of the planes x = centre and z = centre of the mesh's box, the one that
//!    mirrors the mesh's surface onto itself best, if it does so about as well as resampling the
//!    surface does (glTF's +Y is up, so a left–right plane is vertical);
//! 2. mirrored joints: a joint off the plane whose mirror image lands on another joint, and that
//!    joint's mirror image back on it, is a side joint; the character's left (+X when the plane is
//!    x = centre, glTF's front being +Z; −Z when the plane is z = centre, the model facing +X)
//!    gets `.L`, the other `.R`, with the same base name;
//! 3. base names by the tree's shape: `root`; joints on the plane above the root `spine_1…`, the
//!    highest tip of that chain `head`, the others `tail_1…`; a side chain (from a joint on the
//!    plane out to its tips) is a `leg` if it heads mostly down from where it hangs on the body to
//!    its farthest joint and an `arm` otherwise,
//!    numbered along the body when a side has several (`leg1_2.L` is the second joint of the first
//!    leg on the left).

use armo_core::{Mesh, Skeleton, Vec3};

/// How close (as a share of the mesh's longest side) a joint's mirror image must land on its
/// partner.
const MIRROR_TOLERANCE: f32 = 0.03;

/// How much farther mirrored surface points may lie from the surface than resampled ones.
const SAMPLING_SLACK: f32 = 1.5;

/// Renames every joint of `skeleton` (an armo-made one: its names carry nothing).
pub fn name_joints(skeleton: &mut Skeleton, mesh: &Mesh) {
    let Some((lo, hi)) = mesh.bounds() else { return };
    let size = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    let centre = (lo + hi) * 0.5;
    let side = symmetry_axis(mesh, centre).map(|axis| sides(skeleton, axis, centre[axis], size));
    let side = side.unwrap_or_else(|| vec![Side::Centre; skeleton.len()]);
    skeleton.names = base_names(skeleton, &side, size)
        .into_iter()
        .zip(&side)
        .map(|(base, s)| match s {
            Side::Left(_) => format!("{base}.L"),
            Side::Right(_) => format!("{base}.R"),
            Side::Centre => base,
        })
        .collect();
    make_unique(&mut skeleton.names);
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Side {
    Centre,
    /// With the joint's mirror partner.
    Left(usize),
    Right(usize),
}

fn mirror(p: Vec3, axis: usize, plane: f32) -> Vec3 {
    let mut q = p;
    q[axis] = 2.0 * plane - p[axis];
    q
}

/// x (0) or z (2), whichever plane through the box centre mirrors the surface onto itself, if
/// either does: mirrored surface points must lie as close to the surface's points as a second,
/// independent sampling of the same surface does (up to [`SAMPLING_SLACK`]).
fn symmetry_axis(mesh: &Mesh, centre: Vec3) -> Option<usize> {
    let sample = |seed| -> Option<Vec<Vec3>> {
        Some(armo_geom::sample_surface(mesh, 512, seed)?.iter().map(|p| p.position).collect())
    };
    let (reference, probe) = (sample(7)?, sample(8)?);
    let mean_gap = |points: &mut dyn Iterator<Item = Vec3>| {
        let (mut total, mut count) = (0.0f32, 0usize);
        for q in points {
            total += reference.iter().map(|r| r.distance_squared(q)).fold(f32::INFINITY, f32::min).sqrt();
            count += 1;
        }
        total / count.max(1) as f32
    };
    let baseline = mean_gap(&mut probe.iter().copied());
    [0, 2]
        .into_iter()
        .map(|axis| (axis, mean_gap(&mut probe.iter().map(|&p| mirror(p, axis, centre[axis])))))
        .filter(|&(_, gap)| gap <= SAMPLING_SLACK * baseline)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(axis, _)| axis)
}

/// Each joint's side: mutual mirror partners off the plane are left and right.
fn sides(skeleton: &Skeleton, axis: usize, plane: f32, size: f32) -> Vec<Side> {
    let p = &skeleton.positions;
    let partner = |j: usize| {
        let q = mirror(p[j], axis, plane);
        (0..p.len())
            .filter(|&k| k != j)
            .min_by(|&a, &b| p[a].distance(q).total_cmp(&p[b].distance(q)))
            .filter(|&k| p[k].distance(q) < MIRROR_TOLERANCE * size)
    };
    // +X is the character's left when it faces +Z; with the plane z = centre it faces +X and
    // its left is −Z.
    let left_sign = if axis == 0 { 1.0 } else { -1.0 };
    (0..p.len())
        .map(|j| {
            let off = (p[j][axis] - plane) * left_sign;
            match partner(j) {
                Some(k) if off.abs() > MIRROR_TOLERANCE * size && partner(k) == Some(j) => {
                    if off > 0.0 {
                        Side::Left(k)
                    } else {
                        Side::Right(k)
                    }
                }
                _ => Side::Centre,
            }
        })
        .collect()
}

/// Base names (without side suffixes); a right joint takes its left partner's.
fn base_names(skeleton: &Skeleton, side: &[Side], size: f32) -> Vec<String> {
    let n = skeleton.len();
    let p = &skeleton.positions;
    let children = skeleton.children();
    let mut names = vec![String::new(); n];
    let order = skeleton.topological_order();
    // Joints on the plane: the root, then up the body (spine, head) or down and back (tail).
    let root = order.first().copied();
    let (mut spine, mut tail) = (0, 0);
    for &j in &order {
        if side[j] != Side::Centre {
            continue;
        }
        names[j] = match skeleton.parents[j] {
            None if Some(j) == root => "root".into(),
            _ if p[j].y >= root.map_or(p[j].y, |r| p[r].y) => {
                spine += 1;
                format!("spine_{spine}")
            }
            _ => {
                tail += 1;
                format!("tail_{tail}")
            }
        };
    }
    let head = (0..n)
        .filter(|&j| side[j] == Side::Centre && children[j].iter().all(|&c| side[c] != Side::Centre))
        .filter(|&j| names[j].starts_with("spine"))
        .max_by(|&a, &b| p[a].y.total_cmp(&p[b].y));
    if let Some(h) = head {
        names[h] = "head".into();
    }
    // Left chains: each starts at a left joint whose parent is not a left joint.
    let starts: Vec<usize> = order
        .iter()
        .copied()
        .filter(|&j| {
            matches!(side[j], Side::Left(_))
                && !skeleton.parents[j].is_some_and(|q| matches!(side[q], Side::Left(_)))
        })
        .collect();
    let chain = |start: usize| {
        let mut members = vec![start];
        let mut i = 0;
        while i < members.len() {
            members
                .extend(children[members[i]].iter().copied().filter(|&c| matches!(side[c], Side::Left(_))));
            i += 1;
        }
        members
    };
    let chains: Vec<(usize, Vec<usize>)> = starts.iter().map(|&s| (s, chain(s))).collect();
    // A leg heads mostly down from where it hangs on the body to its farthest joint.
    let kind = |(start, members): &(usize, Vec<usize>)| {
        let from = p[skeleton.parents[*start].unwrap_or(*start)];
        let reach = members.iter().map(|&m| p[m] - from).max_by(|a, b| a.length().total_cmp(&b.length()));
        match reach {
            Some(d) if d.length() > 1e-3 * size && d.y < -0.5 * d.length() => "leg",
            _ => "arm",
        }
    };
    for k in ["arm", "leg"] {
        let mut of_kind: Vec<&(usize, Vec<usize>)> = chains.iter().filter(|c| kind(c) == k).collect();
        // Numbered front to back and top to bottom, so the same model always reads the same.
        of_kind.sort_by(|a, b| {
            (p[b.0].z, p[b.0].y).partial_cmp(&(p[a.0].z, p[a.0].y)).unwrap_or(std::cmp::Ordering::Equal)
        });
        let several = of_kind.len() > 1;
        for (c, (_, members)) in of_kind.iter().enumerate() {
            for (i, &m) in members.iter().enumerate() {
                names[m] = if several { format!("{k}{}_{}", c + 1, i + 1) } else { format!("{k}_{}", i + 1) };
            }
        }
    }
    for j in 0..n {
        if let Side::Right(k) = side[j] {
            names[j] = names[k].clone();
        }
    }
    names
}

/// Blender's way with repeated names: a second `spine_1` becomes `spine_1.001`, before the side.
fn make_unique(names: &mut [String]) {
    let mut seen = std::collections::HashSet::new();
    for name in names.iter_mut() {
        if !seen.insert(name.clone()) {
            let (stem, suffix) = match name.strip_suffix(".L").or_else(|| name.strip_suffix(".R")) {
                Some(stem) => (stem.to_string(), name[stem.len()..].to_string()),
                None => (name.clone(), String::new()),
            };
            let mut k = 1;
            while !seen.insert(format!("{stem}.{k:03}{suffix}")) {
                k += 1;
            }
            *name = format!("{stem}.{k:03}{suffix}");
        }
    }
}
