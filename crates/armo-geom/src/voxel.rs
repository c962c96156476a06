use armo_core::{Mesh, Vec3};
use rayon::prelude::*;

use crate::tri_box::triangle_overlaps_box;

/// What one voxel is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    Outside,
    /// Touched by a triangle (triangle–box test).
    Surface,
    /// Enclosed by the surface (see [`VoxelGrid::solid`]).
    Interior,
}

/// A cubic-voxel grid over a mesh's bounding box (padded by at least 1.5 voxels on every side,
/// so no solid voxel lies on the grid's border).
#[derive(Clone, Debug)]
pub struct VoxelGrid {
    pub dims: [usize; 3],
    /// Corner of voxel (0,0,0).
    pub origin: Vec3,
    /// Edge length of a voxel.
    pub voxel: f32,
    pub cells: Vec<Cell>,
}

impl VoxelGrid {
    /// Solid voxelisation with `resolution` voxels along the longest side.
    ///
    /// Surface voxels come from an exact triangle–box test. Interior voxels come from voting
    /// along six ray directions (±x, ±y, ±z through voxel centres): each direction counts the
    /// signed crossings between the voxel and the outside (a winding number, so intersecting or
    /// overlapping closed parts stay solid) and votes "inside" when it is non-zero. A voxel with
    /// at least four of six votes is interior, so a hole lets only the few rays through it
    /// disagree — open meshes still fill.
    pub fn solid(mesh: &Mesh, resolution: usize) -> Self {
        let resolution = resolution.max(2);
        let (lo, hi) = mesh.bounds().unwrap_or((Vec3::ZERO, Vec3::ONE));
        let extent = (hi - lo).max_element().max(1e-6);
        let voxel = extent / resolution as f32;
        // At least 1.5 voxels of padding on every side, so the border layer is never solid and
        // neighbour walks need no bounds checks (see `neighbour_offsets`).
        let dims = ((hi - lo) / voxel).to_array().map(|d| d.ceil() as usize + 3);
        // Centre the grid on the box so a mirror-symmetric mesh gets a mirror-symmetric grid.
        let span = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) * voxel;
        let origin = (lo + hi) * 0.5 - span * 0.5;
        let mut grid = Self { dims, origin, voxel, cells: vec![Cell::Outside; dims[0] * dims[1] * dims[2]] };
        let triangles: Vec<[Vec3; 3]> =
            mesh.triangles.iter().map(|t| t.map(|i| mesh.positions[i as usize])).collect();
        let votes = grid.interior_votes(&triangles);
        for (cell, v) in grid.cells.iter_mut().zip(votes) {
            if v >= 4 {
                *cell = Cell::Interior;
            }
        }
        grid.mark_surface(&triangles);
        grid
    }

    pub fn index(&self, [x, y, z]: [usize; 3]) -> usize {
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    pub fn coords(&self, index: usize) -> [usize; 3] {
        let x = index % self.dims[0];
        let y = (index / self.dims[0]) % self.dims[1];
        [x, y, index / (self.dims[0] * self.dims[1])]
    }

    pub fn center(&self, c: [usize; 3]) -> Vec3 {
        self.origin + (Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) + 0.5) * self.voxel
    }

    /// The voxel containing `p`, clamped into the grid.
    pub fn voxel_of(&self, p: Vec3) -> [usize; 3] {
        let q = (p - self.origin) / self.voxel;
        [0, 1, 2].map(|a| (q[a].floor().max(0.0) as usize).min(self.dims[a] - 1))
    }

    /// Index offsets of the 26 neighbours with their lengths, for voxels off the border (every
    /// solid voxel is).
    pub fn neighbour_offsets(&self) -> Vec<(isize, f32)> {
        let (sx, sy) = (1isize, self.dims[0] as isize);
        let sz = sy * self.dims[1] as isize;
        crate::geodesic::neighbour_steps(self.voxel)
            .into_iter()
            .map(|(dx, dy, dz, len)| (dx * sx + dy * sy + dz * sz, len))
            .collect()
    }

    pub fn is_solid(&self, index: usize) -> bool {
        self.cells[index] != Cell::Outside
    }

    /// Per voxel, whether it is empty space joined to the grid's border through empty voxels
    /// (face to face): outside the shape, unlike an empty pocket the voting left inside it.
    pub fn open_space(&self) -> Vec<bool> {
        let mut open = vec![false; self.cells.len()];
        // The border layer is never solid (the padding), so its corner reaches all of it.
        let mut stack = vec![0usize];
        open[0] = !self.is_solid(0);
        while let Some(i) = stack.pop() {
            let c = self.coords(i);
            for (axis, step) in [0, 1, 2].into_iter().flat_map(|a| [(a, -1), (a, 1)]) {
                let Some(moved) = c[axis].checked_add_signed(step).filter(|&v| v < self.dims[axis]) else {
                    continue;
                };
                let mut n = c;
                n[axis] = moved;
                let j = self.index(n);
                if !open[j] && !self.is_solid(j) {
                    open[j] = true;
                    stack.push(j);
                }
            }
        }
        open
    }

    pub fn solid_count(&self) -> usize {
        self.cells.iter().filter(|c| **c != Cell::Outside).count()
    }

    fn mark_surface(&mut self, triangles: &[[Vec3; 3]]) {
        let half = Vec3::splat(self.voxel * 0.5);
        let hits: Vec<Vec<usize>> = triangles
            .par_iter()
            .map(|tri| {
                let lo = self.voxel_of(tri[0].min(tri[1]).min(tri[2]));
                let hi = self.voxel_of(tri[0].max(tri[1]).max(tri[2]));
                let mut out = Vec::new();
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            if triangle_overlaps_box(self.center([x, y, z]), half, *tri) {
                                out.push(self.index([x, y, z]));
                            }
                        }
                    }
                }
                out
            })
            .collect();
        for i in hits.into_iter().flatten() {
            self.cells[i] = Cell::Surface;
        }
    }

    /// Per voxel, how many of the six axis directions see it inside.
    fn interior_votes(&self, triangles: &[[Vec3; 3]]) -> Vec<u8> {
        let mut votes = vec![0u8; self.cells.len()];
        for axis in 0..3 {
            let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
            // Crossings of each column (b, c) with the surface: (coordinate along axis, sign).
            let columns = self.dims[b] * self.dims[c];
            let mut crossings: Vec<Vec<(f32, i8)>> = vec![Vec::new(); columns];
            // A tiny irrational offset keeps column lines off the edges and vertices of
            // grid-aligned (box-built) meshes, where a ray would count a crossing twice.
            let jitter = [0.000_137_2, 0.000_071_9];
            for tri in triangles {
                let p = tri.map(|v| [v[axis], v[b], v[c]]);
                let (lo_b, hi_b) = (
                    p.iter().map(|q| q[1]).fold(f32::INFINITY, f32::min),
                    p.iter().map(|q| q[1]).fold(f32::NEG_INFINITY, f32::max),
                );
                let (lo_c, hi_c) = (
                    p.iter().map(|q| q[2]).fold(f32::INFINITY, f32::min),
                    p.iter().map(|q| q[2]).fold(f32::NEG_INFINITY, f32::max),
                );
                let col = |v: f32, o: f32, k: usize| {
                    (((v - o) / self.voxel - 0.5).ceil().max(0.0) as usize).min(self.dims[k])
                };
                let (ob, oc) = (self.origin[b], self.origin[c]);
                for jb in col(lo_b, ob, b)..col(hi_b, ob, b).max(col(lo_b, ob, b)) + 1 {
                    if jb >= self.dims[b] {
                        break;
                    }
                    let ub = ob + (jb as f32 + 0.5 + jitter[0]) * self.voxel;
                    for jc in col(lo_c, oc, c)..col(hi_c, oc, c).max(col(lo_c, oc, c)) + 1 {
                        if jc >= self.dims[c] {
                            break;
                        }
                        let uc = oc + (jc as f32 + 0.5 + jitter[1]) * self.voxel;
                        if let Some((t, sign)) = column_hit(&p, ub, uc) {
                            crossings[jc * self.dims[b] + jb].push((t, sign));
                        }
                    }
                }
            }
            for (column, list) in crossings.iter_mut().enumerate() {
                if list.is_empty() {
                    continue;
                }
                list.sort_by(|x, y| x.0.total_cmp(&y.0));
                let total: i32 = list.iter().map(|x| x.1 as i32).sum();
                let (jb, jc) = (column % self.dims[b], column / self.dims[b]);
                let mut k = 0;
                let mut below = 0i32;
                for i in 0..self.dims[axis] {
                    let centre = self.origin[axis] + (i as f32 + 0.5) * self.voxel;
                    while k < list.len() && list[k].0 < centre {
                        below += list[k].1 as i32;
                        k += 1;
                    }
                    let mut cell = [0usize; 3];
                    cell[axis] = i;
                    cell[b] = jb;
                    cell[c] = jc;
                    let index = self.index(cell);
                    votes[index] += (below != 0) as u8 + (total - below != 0) as u8;
                }
            }
        }
        votes
    }
}

/// Where the line {b = ub, c = uc} crosses the triangle (points as [axis, b, c]): the axis
/// coordinate and the orientation sign of the projected triangle.
fn column_hit(p: &[[f32; 3]; 3], ub: f32, uc: f32) -> Option<(f32, i8)> {
    let area = (p[1][1] - p[0][1]) * (p[2][2] - p[0][2]) - (p[2][1] - p[0][1]) * (p[1][2] - p[0][2]);
    if area.abs() < 1e-20 {
        return None;
    }
    let edge = |a: &[f32; 3], bb: &[f32; 3]| (bb[1] - a[1]) * (uc - a[2]) - (ub - a[1]) * (bb[2] - a[2]);
    let w0 = edge(&p[1], &p[2]) / area;
    let w1 = edge(&p[2], &p[0]) / area;
    let w2 = 1.0 - w0 - w1;
    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
        return None;
    }
    Some((w0 * p[0][0] + w1 * p[1][0] + w2 * p[2][0], if area > 0.0 { 1 } else { -1 }))
}

#[cfg(test)]
mod tests {
    use armo_testkit::box_mesh as cube;

    use super::*;

    #[test]
    fn a_cube_fills_and_two_overlapping_cubes_stay_solid() {
        let grid = VoxelGrid::solid(&cube(Vec3::ZERO, Vec3::ONE), 10);
        let inside = grid.index(grid.voxel_of(Vec3::splat(0.5)));
        assert_eq!(grid.cells[inside], Cell::Interior);
        assert_eq!(grid.cells[0], Cell::Outside);
        // Solid voxels: 10³ inside plus the surface shell that the padding catches.
        let solid = grid.solid_count();
        assert!((1000..=12 * 12 * 12).contains(&solid), "{solid}");

        let mut two = cube(Vec3::ZERO, Vec3::ONE);
        two.append(&cube(Vec3::splat(0.5), Vec3::splat(1.5)));
        let grid = VoxelGrid::solid(&two, 12);
        let overlap = grid.index(grid.voxel_of(Vec3::splat(0.75)));
        assert_eq!(grid.cells[overlap], Cell::Interior, "parity would empty the overlap");
    }

    #[test]
    fn open_space_is_the_outside_and_not_a_sealed_pocket() {
        let grid = VoxelGrid::solid(&cube(Vec3::ZERO, Vec3::ONE), 10);
        let open = grid.open_space();
        assert!(open[0] && !open[grid.index(grid.voxel_of(Vec3::splat(0.5)))]);
        assert_eq!(open.iter().filter(|&&o| o).count(), grid.cells.len() - grid.solid_count());
        // An empty voxel sealed inside the solid is not open space.
        let mut sealed = grid.clone();
        let middle = sealed.index(sealed.voxel_of(Vec3::splat(0.5)));
        sealed.cells[middle] = Cell::Outside;
        assert!(!sealed.open_space()[middle]);
    }

    #[test]
    fn a_cube_with_a_missing_face_still_fills() {
        let mut open = cube(Vec3::ZERO, Vec3::ONE);
        open.triangles.truncate(10);
        let grid = VoxelGrid::solid(&open, 10);
        let inside = grid.index(grid.voxel_of(Vec3::splat(0.5)));
        assert_eq!(grid.cells[inside], Cell::Interior);
    }
}
