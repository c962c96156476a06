//! Geodesic Voxel Binding (Dionne & de Lasa, SCA 2013), the skinning step of the paper.
//!
//! 1. Solid voxelisation of the mesh ([`VoxelGrid::solid`]: surface voxels by triangle–box
//!    test, interior by six-direction winding votes, so open, intersecting and multi-part
//!    meshes work).
//! 2. Each joint's bones are rasterised into the grid; a bone sample that falls outside the
//!    solid is snapped to the nearest solid voxel.
//! 3. Geodesic distance from the bones through the solid voxels (26-neighbourhood Dijkstra).
//!    One pass carries, per voxel, the `max_influences` nearest joints, which is all the weights
//!    need, instead of one pass per joint.
//! 4. Per vertex d = voxel distance + offset to the voxel centre, and
//!    w = (1 / ((1−α)·d + α·d²))², top K, normalised, influences under `prune` dropped.
//!    Distances are measured with the mesh's longest side = 100 (see `DISTANCE_UNITS`).
//!
//! Fallback: a vertex whose voxel no bone reaches through the solid (a separate part with no
//! bone inside, a sheet the bones do not touch) is weighted by straight-line distance to the
//! bones with the same falloff, so no vertex is left unweighted.

use armo_core::{Influence, Mesh, Normalization, Skeleton, Skin, Vec3, top_k_of};
use armo_geom::{BucketQueue, SurfaceQuery, VoxelGrid};

use crate::{Segment, SkinningError, SkinningMethod, check, owned_segments};

#[derive(Clone, Debug)]
pub struct GeodesicVoxelBinding {
    /// Voxels along the longest side (Maya's default is 256; armo's 128, see [`Default`]).
    pub resolution: usize,
    /// Falloff α (Maya's default 0.2).
    pub falloff: f32,
    /// Influences kept per vertex (glTF and three.js read four).
    pub max_influences: usize,
    /// After normalising, influences below this are dropped and the rest renormalised.
    pub prune: f32,
}

/// The falloff mixes d and d², so it depends on the unit of d. Maya scenes are in centimetres,
/// with characters some 100–200 units tall; measuring d with the mesh's longest side = 100 keeps
/// that behaviour on every model. Measured on the shared real models (GT skeletons, 64 voxels):
/// longest side 1 → 100 improves L1 1.158 → 1.072 and deformation error 6.48% → 5.88%.
const DISTANCE_UNITS: f32 = 100.0;

impl Default for GeodesicVoxelBinding {
    fn default() -> Self {
        // prune 0.15, measured: influence precision 41.4% → 48.8%, deformation 5.83% → 5.60%.
        // 128 voxels, measured on the shared models (GT skeletons): L1 0.993 vs 0.981 at 256,
        // deformation 5.38% vs 5.28%, in ~50 s instead of 2,027 s; rigging the 20k-triangle
        // benchmark creature takes ~0.1 s instead of ~1.5 s.
        Self { resolution: 128, falloff: 0.2, max_influences: 4, prune: 0.15 }
    }
}

const NO_SLOT: u32 = u32::MAX;

/// Per solid voxel, its `k` best (distance, joint) labels.
struct Labels {
    k: usize,
    dist: Vec<f32>,
    joint: Vec<u16>,
    count: Vec<u8>,
}

impl Labels {
    fn new(voxels: usize, k: usize) -> Self {
        Self { k, dist: vec![f32::INFINITY; voxels * k], joint: vec![0; voxels * k], count: vec![0; voxels] }
    }

    fn get(&self, v: usize) -> impl Iterator<Item = (f32, u16)> + '_ {
        let base = v * self.k;
        (0..self.count[v] as usize).map(move |i| (self.dist[base + i], self.joint[base + i]))
    }

    fn current(&self, v: usize, joint: u16) -> Option<f32> {
        self.get(v).find(|&(_, j)| j == joint).map(|(d, _)| d)
    }

    /// Records `d` for `joint` at `v` if it improves the voxel's labels.
    fn offer(&mut self, v: usize, joint: u16, d: f32) -> bool {
        let base = v * self.k;
        let n = self.count[v] as usize;
        if let Some(i) = (0..n).find(|&i| self.joint[base + i] == joint) {
            if d < self.dist[base + i] {
                self.dist[base + i] = d;
                return true;
            }
            return false;
        }
        if n < self.k {
            self.dist[base + n] = d;
            self.joint[base + n] = joint;
            self.count[v] += 1;
            return true;
        }
        let worst =
            (0..n).max_by(|&a, &b| self.dist[base + a].total_cmp(&self.dist[base + b])).expect("k ≥ 1");
        if d < self.dist[base + worst] {
            self.dist[base + worst] = d;
            self.joint[base + worst] = joint;
            return true;
        }
        false
    }
}

impl GeodesicVoxelBinding {
    fn weight(&self, d: f32) -> f32 {
        let d = (d * DISTANCE_UNITS).max(1e-4);
        let a = self.falloff;
        (1.0 / ((1.0 - a) * d + a * d * d)).powi(2)
    }

    fn weights_from(&self, candidates: impl Iterator<Item = (u32, f32)>) -> Vec<Influence> {
        let list: Vec<Influence> =
            candidates.map(|(joint, d)| Influence { joint, weight: self.weight(d) }).collect();
        let mut top = top_k_of(&list, self.max_influences);
        // The strongest influence always stays (sorted first), so no vertex is left unweighted.
        let strongest = top.first().map_or(0.0, |i| i.weight);
        top.retain(|i| i.weight >= self.prune.min(strongest));
        top_k_of(&top, self.max_influences)
    }
}

/// The solid voxel nearest `p`: searched in shells around its own voxel when one lies within a
/// few voxels (the usual case: vertices and bones in or on the mesh), else around the voxel of
/// the mesh point nearest `p` (the solid shell lies on the surface), so a bone far outside the
/// mesh costs one BVH query and a short search rather than a search of the whole grid.
fn solid_near(grid: &VoxelGrid, surface: Option<&SurfaceQuery>, p: Vec3) -> Option<usize> {
    const NEAR: usize = 4;
    let own = grid.voxel_of(p);
    if let Some(cell) = nearest_solid(grid, own, NEAR) {
        return Some(cell);
    }
    let start = surface.map_or(own, |s| grid.voxel_of(s.closest_point(p)));
    nearest_solid(grid, start, usize::MAX)
}

/// The nearest solid voxel to `c` within `max_r` voxels (searching cubic shells outwards).
fn nearest_solid(grid: &VoxelGrid, c: [usize; 3], max_r: usize) -> Option<usize> {
    if grid.is_solid(grid.index(c)) {
        return Some(grid.index(c));
    }
    let target = grid.center(c);
    let max_r = grid.dims.iter().copied().max().unwrap_or(0).min(max_r) as isize;
    for r in 1..=max_r {
        let mut best: Option<(f32, usize)> = None;
        for dz in -r..=r {
            for dy in -r..=r {
                for dx in -r..=r {
                    if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                        continue;
                    }
                    let q = [c[0] as isize + dx, c[1] as isize + dy, c[2] as isize + dz];
                    if (0..3).any(|a| q[a] < 0 || q[a] as usize >= grid.dims[a]) {
                        continue;
                    }
                    let q = q.map(|v| v as usize);
                    let i = grid.index(q);
                    if grid.is_solid(i) {
                        let d = grid.center(q).distance(target);
                        if best.is_none_or(|(bd, _)| d < bd) {
                            best = Some((d, i));
                        }
                    }
                }
            }
        }
        if let Some((_, i)) = best {
            return Some(i);
        }
    }
    None
}

impl SkinningMethod for GeodesicVoxelBinding {
    fn name(&self) -> &'static str {
        "gvb"
    }

    fn skin(&self, mesh: &Mesh, skeleton: &Skeleton) -> Result<Skin, SkinningError> {
        check(mesh, skeleton)?;

        let space = Normalization::fit(mesh, 1.0);
        let vertices = space.apply_all(&mesh.positions);
        let bones = Skeleton { positions: space.apply_all(&skeleton.positions), ..skeleton.clone() };
        let segments = owned_segments(&bones);
        let local = Mesh::new(vertices.clone(), mesh.triangles.clone());
        let grid = VoxelGrid::solid(&local, self.resolution);
        let surface = SurfaceQuery::new(&local);

        let mut slot = vec![NO_SLOT; grid.cells.len()];
        let mut cell_of_slot = Vec::new();
        for (i, s) in slot.iter_mut().enumerate() {
            if grid.is_solid(i) {
                *s = cell_of_slot.len() as u32;
                cell_of_slot.push(i);
            }
        }
        if cell_of_slot.is_empty() {
            // No solid at all (a mesh without triangles, or points only): nothing to search
            // (a search for the nearest solid voxel would scan the whole grid per sample).
            let influences =
                vertices.iter().map(|&p| self.weights_from(euclidean(&segments, bones.len(), p).into_iter()));
            return Ok(Skin { influences: influences.collect() });
        }
        let k = self.max_influences.max(1);
        let mut labels = Labels::new(cell_of_slot.len(), k);
        let mut queue = BucketQueue::new(0.25 * grid.voxel);
        for seg in &segments {
            for cell in rasterize(&grid, surface.as_ref(), seg) {
                let v = slot[cell] as usize;
                push(
                    &mut labels,
                    &mut queue,
                    v,
                    seg.joint as u16,
                    seg.distance(grid.center(grid.coords(cell))),
                );
            }
        }
        let offsets = grid.neighbour_offsets();
        while let Some((d, (v, joint))) = queue.pop() {
            if labels.current(v as usize, joint) != Some(d) {
                continue;
            }
            // Solid voxels are never on the border, so every neighbour index is in range.
            let cell = cell_of_slot[v as usize] as isize;
            for &(offset, len) in &offsets {
                let n = slot[(cell + offset) as usize];
                if n != NO_SLOT {
                    push(&mut labels, &mut queue, n as usize, joint, d + len);
                }
            }
        }

        let influences = vertices
            .iter()
            .map(|&p| {
                let reached = solid_near(&grid, surface.as_ref(), p).map(|cell| {
                    let offset = p.distance(grid.center(grid.coords(cell)));
                    labels.get(slot[cell] as usize).map(|(d, j)| (j as u32, d + offset)).collect::<Vec<_>>()
                });
                match reached {
                    Some(list) if !list.is_empty() => self.weights_from(list.into_iter()),
                    _ => self.weights_from(euclidean(&segments, bones.len(), p).into_iter()),
                }
            })
            .collect();
        Ok(Skin { influences })
    }
}

fn push(labels: &mut Labels, queue: &mut BucketQueue<(u32, u16)>, v: usize, joint: u16, d: f32) {
    if labels.offer(v, joint, d) {
        queue.push(d, (v as u32, joint));
    }
}

/// Each joint's straight-line distance to its nearest owned segment.
fn euclidean(segments: &[Segment], joints: usize, p: Vec3) -> Vec<(u32, f32)> {
    let mut d = vec![f32::INFINITY; joints];
    for s in segments {
        d[s.joint as usize] = d[s.joint as usize].min(s.distance(p));
    }
    d.into_iter().enumerate().map(|(j, d)| (j as u32, d)).collect()
}

/// Solid voxels covering a segment, sampled every half voxel; samples outside the solid snap
/// to the nearest solid voxel.
fn rasterize(grid: &VoxelGrid, surface: Option<&SurfaceQuery>, seg: &Segment) -> Vec<usize> {
    let n = ((seg.b - seg.a).length() / (0.5 * grid.voxel)).ceil().max(1.0) as usize;
    let mut cells: Vec<usize> = (0..=n)
        .filter_map(|i| solid_near(grid, surface, seg.a + (seg.b - seg.a) * (i as f32 / n as f32)))
        .collect();
    cells.sort_unstable();
    cells.dedup();
    cells
}
