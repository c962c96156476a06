//! The geometric baseline: a skeleton from the mesh alone, no learning.
//!
//! 1. Solid voxelisation in model space ([`VoxelGrid::solid`]).
//! 2. Distance to the boundary through the solid; the deepest voxel of each connected part
//!    seeds that part (the most central point: the root of the main part).
//! 3. Geodesic distance from the seed through the solid, cut into bands of equal width; each
//!    connected piece of a band becomes a node at its centroid, linked to the touching node of
//!    the band before (a level-set / Reeb graph: one chain per limb, branching where limbs
//!    split).
//! 4. Simplification: branches shorter than `min_branch` are pruned, then interior nodes that lie
//!    within `straightness` of the segment joining their neighbours are removed, so joints stay
//!    where the shape bends or branches; the tolerance grows until at most `max_joints` remain.
//! 5. Extra parts hang from the nearest joint of the largest part: one tree, one root.

use armo_core::{Mesh, Normalization, Skeleton, UnionFind, Vec3};
use armo_geom::{VoxelGrid, geodesic};

use crate::{RigError, SkeletonMethod};

#[derive(Clone, Debug)]
pub struct Geometric {
    /// Voxels along the longest side.
    pub resolution: usize,
    /// Width of a geodesic band, model space (the mesh spans 2).
    pub band: f32,
    /// Leaf branches shorter than this are pruned, model space.
    pub min_branch: f32,
    /// A joint whose distance to the segment between its neighbours is below this goes.
    pub straightness: f32,
    pub max_joints: usize,
}

impl Default for Geometric {
    fn default() -> Self {
        Self { resolution: 64, band: 0.07, min_branch: 0.06, straightness: 0.03, max_joints: 48 }
    }
}

/// A node of the level-set graph.
struct Node {
    position: Vec3,
    parent: Option<usize>,
    /// The greatest depth (distance to the boundary) among the node's voxels: the local radius.
    radius: f32,
}

impl SkeletonMethod for Geometric {
    fn name(&self) -> &'static str {
        "geometric"
    }

    fn skeleton(&self, mesh: &Mesh) -> Result<Skeleton, RigError> {
        if mesh.positions.is_empty() {
            return Err(RigError::EmptyMesh);
        }
        let space = Normalization::model_space(mesh);
        let (lo, hi) = mesh.bounds().ok_or(RigError::EmptyMesh)?;
        let model = Mesh::new(space.apply_all(&mesh.positions), mesh.triangles.clone());
        let grid = VoxelGrid::solid(&model, self.resolution);
        if grid.solid_count() == 0 {
            return Err(RigError::NoVolume);
        }
        let mut nodes = self.level_set_graph(&grid);
        self.prune_short_branches(&mut nodes);
        let mut tolerance = self.straightness;
        let mut kept = self.straighten(&nodes, tolerance);
        // Roots, leaves and branch points always stay, so past the model's size (2) a larger
        // tolerance removes nothing more.
        while kept.iter().filter(|k| **k).count() > self.max_joints && tolerance < 2.0 {
            tolerance *= 1.25;
            kept = self.straighten(&nodes, tolerance);
        }
        let skeleton = Skeleton {
            names: (0..nodes.len()).map(|i| format!("joint{i}")).collect(),
            // Voxel centroids can sit up to half a voxel outside the surface; a joint outside
            // the mesh's box is never wanted, so clamp into it.
            positions: nodes.iter().map(|n| space.invert(n.position).clamp(lo, hi)).collect(),
            parents: nodes.iter().map(|n| n.parent).collect(),
        };
        let (mut skeleton, _) = skeleton.retain(&kept);
        skeleton.renumber_joints();
        Ok(skeleton.with_single_root())
    }
}

impl Geometric {
    /// Nodes in parent-before-child order; one tree per connected part of the solid, the
    /// largest part first.
    fn level_set_graph(&self, grid: &VoxelGrid) -> Vec<Node> {
        let solid: Vec<usize> = (0..grid.cells.len()).filter(|&i| grid.is_solid(i)).collect();
        let steps = geodesic::neighbour_steps(grid.voxel);
        let neighbours = |i: usize| {
            let [x, y, z] = grid.coords(i);
            steps.iter().filter_map(move |&(dx, dy, dz, _)| {
                let c = [x as isize + dx, y as isize + dy, z as isize + dz];
                let inside = (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < grid.dims[a]);
                inside.then(|| grid.index(c.map(|v| v as usize)))
            })
        };
        // Depth: distance to the nearest voxel that touches the outside.
        let boundary: Vec<(usize, f32)> = solid
            .iter()
            .filter(|&&i| neighbours(i).any(|j| !grid.is_solid(j)) || neighbours(i).count() < 26)
            .map(|&i| (i, 0.0))
            .collect();
        let depth = geodesic::distances(grid, &boundary);

        // Connected parts, largest first, each seeded at its deepest voxel.
        let mut parts = UnionFind::new(grid.cells.len());
        for &i in &solid {
            for j in neighbours(i) {
                if grid.is_solid(j) {
                    parts.union(i, j);
                }
            }
        }
        let mut members: std::collections::HashMap<usize, Vec<usize>> = Default::default();
        for &i in &solid {
            members.entry(parts.find(i)).or_default().push(i);
        }
        let mut groups: Vec<Vec<usize>> = members.into_values().collect();
        groups.sort_by_key(|g| std::cmp::Reverse(g.len()));
        // Seed: among the part's deep voxels (≥ 70% of its greatest depth), the one nearest its
        // centroid, so a uniform bar is seeded in the middle rather than at an end.
        let seeds: Vec<(usize, f32)> = groups
            .iter()
            .map(|g| {
                let deepest = g.iter().map(|&i| depth[i]).fold(0.0f32, f32::max);
                let centroid = g.iter().map(|&i| grid.center(grid.coords(i))).sum::<Vec3>() / g.len() as f32;
                let seed = g
                    .iter()
                    .copied()
                    .filter(|&i| depth[i] >= 0.7 * deepest)
                    .min_by(|&a, &b| {
                        let (da, db) = (
                            grid.center(grid.coords(a)).distance(centroid),
                            grid.center(grid.coords(b)).distance(centroid),
                        );
                        da.total_cmp(&db).then(a.cmp(&b))
                    })
                    .expect("the deepest voxel qualifies");
                (seed, 0.0)
            })
            .collect();
        let distance = geodesic::distances(grid, &seeds);

        // Band pieces: union of same-band neighbours.
        let band_of = |i: usize| (distance[i] / self.band) as usize;
        let mut pieces = UnionFind::new(grid.cells.len());
        for &i in &solid {
            if !distance[i].is_finite() {
                continue;
            }
            for j in neighbours(i) {
                if grid.is_solid(j) && distance[j].is_finite() && band_of(i) == band_of(j) {
                    pieces.union(i, j);
                }
            }
        }
        // Node per piece, ordered by band (so parents, one band lower, come first).
        let mut order: Vec<usize> = solid.iter().copied().filter(|&i| distance[i].is_finite()).collect();
        order.sort_by(|&a, &b| distance[a].total_cmp(&distance[b]));
        let mut node_of_piece: std::collections::HashMap<usize, usize> = Default::default();
        let mut sums: Vec<(Vec3, f32)> = Vec::new();
        let mut radii: Vec<f32> = Vec::new();
        let mut node_of_voxel = vec![usize::MAX; grid.cells.len()];
        for &i in &order {
            let piece = pieces.find(i);
            let n = *node_of_piece.entry(piece).or_insert_with(|| {
                sums.push((Vec3::ZERO, 0.0));
                radii.push(0.0);
                sums.len() - 1
            });
            node_of_voxel[i] = n;
            sums[n].0 += grid.center(grid.coords(i));
            sums[n].1 += 1.0;
            radii[n] = radii[n].max(depth[i]);
        }
        // Parent: the node of the previous band with the most contacts.
        let mut contacts: Vec<std::collections::HashMap<usize, usize>> = vec![Default::default(); sums.len()];
        for &i in &order {
            let n = node_of_voxel[i];
            for j in neighbours(i) {
                let m = node_of_voxel.get(j).copied().unwrap_or(usize::MAX);
                if m != usize::MAX && m != n && band_of(j) + 1 == band_of(i) {
                    *contacts[n].entry(m).or_default() += 1;
                }
            }
        }
        sums.iter()
            .zip(&contacts)
            .zip(&radii)
            .map(|(((sum, count), c), &radius)| Node {
                position: *sum / *count,
                parent: c.iter().max_by_key(|(m, k)| (**k, std::cmp::Reverse(**m))).map(|(m, _)| *m),
                radius,
            })
            .collect()
    }

    /// Removes leaf chains that hang off a branching node and are shorter than `min_branch` or
    /// than twice the local radius there (bumps and the corners of flat ends, not limbs).
    fn prune_short_branches(&self, nodes: &mut Vec<Node>) {
        loop {
            let n = nodes.len();
            let mut children = vec![Vec::new(); n];
            for (i, node) in nodes.iter().enumerate() {
                if let Some(p) = node.parent {
                    children[p].push(i);
                }
            }
            let mut remove = vec![false; n];
            for leaf in (0..n).filter(|&i| children[i].is_empty()) {
                // Walk up to the first branching ancestor, measuring the chain.
                let (mut length, mut chain, mut at) = (0.0, vec![leaf], leaf);
                while let Some(p) = nodes[at].parent {
                    length += nodes[at].position.distance(nodes[p].position);
                    if children[p].len() > 1 {
                        let grandparent = nodes[p].parent.map_or(0.0, |g| nodes[g].radius);
                        let radius = nodes[p].radius.max(grandparent);
                        if length < self.min_branch.max(2.0 * radius) {
                            chain.iter().for_each(|&c| remove[c] = true);
                        }
                        break;
                    }
                    chain.push(p);
                    at = p;
                }
            }
            if !remove.iter().any(|r| *r) {
                return;
            }
            let mut new_index = vec![None; n];
            let mut kept = Vec::new();
            for i in 0..n {
                if !remove[i] {
                    new_index[i] = Some(kept.len());
                    kept.push(i);
                }
            }
            *nodes = kept
                .iter()
                .map(|&i| Node {
                    position: nodes[i].position,
                    parent: nodes[i].parent.and_then(|p| new_index[p]),
                    radius: nodes[i].radius,
                })
                .collect();
        }
    }

    /// Which nodes survive: roots, leaves and branch points always; chain nodes only where the
    /// chain bends by more than `tolerance` (Douglas–Peucker along each chain).
    fn straighten(&self, nodes: &[Node], tolerance: f32) -> Vec<bool> {
        let n = nodes.len();
        let mut children = vec![Vec::new(); n];
        for (i, node) in nodes.iter().enumerate() {
            if let Some(p) = node.parent {
                children[p].push(i);
            }
        }
        let anchor = |i: usize| nodes[i].parent.is_none() || children[i].len() != 1;
        let mut keep: Vec<bool> = (0..n).map(anchor).collect();
        for start in (0..n).filter(|&i| anchor(i)) {
            for &first in &children[start] {
                let mut chain = vec![start];
                let mut at = first;
                while !anchor(at) {
                    chain.push(at);
                    at = children[at][0];
                }
                chain.push(at);
                douglas_peucker(&chain, nodes, tolerance, &mut keep);
            }
        }
        keep
    }
}

fn douglas_peucker(chain: &[usize], nodes: &[Node], tolerance: f32, keep: &mut [bool]) {
    if chain.len() < 3 {
        return;
    }
    let (a, b) = (nodes[chain[0]].position, nodes[*chain.last().expect("len ≥ 3")].position);
    let (far, distance) = chain[1..chain.len() - 1]
        .iter()
        .enumerate()
        .map(|(k, &i)| (k + 1, armo_geom::segment::segment_distance(nodes[i].position, a, b)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .expect("interior nodes");
    if distance > tolerance {
        keep[chain[far]] = true;
        douglas_peucker(&chain[..=far], nodes, tolerance, keep);
        douglas_peucker(&chain[far..], nodes, tolerance, keep);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box mesh from `lo` to `hi`.
    fn cuboid(lo: Vec3, hi: Vec3) -> Mesh {
        let p = |i: usize| {
            Vec3::new(
                if i & 1 != 0 { hi.x } else { lo.x },
                if i & 2 != 0 { hi.y } else { lo.y },
                if i & 4 != 0 { hi.z } else { lo.z },
            )
        };
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        Mesh::new(
            (0..8).map(p).collect(),
            quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect(),
        )
    }

    #[test]
    fn a_bar_gets_a_chain_along_its_axis() {
        let s = Geometric::default()
            .skeleton(&cuboid(Vec3::new(-0.1, -1.0, -0.1), Vec3::new(0.1, 1.0, 0.1)))
            .unwrap();
        s.validate().unwrap();
        assert!(s.len() >= 2 && s.len() <= 6, "{:?} {:?}", s.positions, s.parents);
        for p in &s.positions {
            assert!(p.x.abs() < 0.1 && p.z.abs() < 0.1, "{p}");
        }
        let ys: Vec<f32> = s.positions.iter().map(|p| p.y).collect();
        assert!(ys.iter().cloned().fold(f32::NEG_INFINITY, f32::max) > 0.7);
        assert!(ys.iter().cloned().fold(f32::INFINITY, f32::min) < -0.7);
    }

    #[test]
    fn a_cross_branches_and_separate_parts_join_one_tree() {
        let mut cross = cuboid(Vec3::new(-1.0, -0.1, -0.1), Vec3::new(1.0, 0.1, 0.1));
        cross.append(&cuboid(Vec3::new(-0.1, -1.0, -0.1), Vec3::new(0.1, 1.0, 0.1)));
        cross.append(&cuboid(Vec3::new(2.0, -0.1, -0.1), Vec3::new(2.6, 0.1, 0.1)));
        let s = Geometric::default().skeleton(&cross).unwrap();
        s.validate().unwrap();
        assert_eq!(s.roots().len(), 1);
        let tips = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y].map(|d| d * 0.85);
        for tip in tips {
            let near = s.positions.iter().map(|p| p.distance(tip)).fold(f32::INFINITY, f32::min);
            assert!(near < 0.2, "no joint near {tip}: {near}");
        }
        assert!(s.positions.iter().any(|p| p.x > 2.0), "the separate bar has joints");
    }
}
