//! Geodesic distances through the solid voxels of a [`VoxelGrid`]: multi-source Dijkstra over
//! the 26-neighbourhood, with edge lengths 1, √2 and √3 voxels (times the voxel size).

use crate::{BucketQueue, VoxelGrid};

/// Distances (in model units) from `sources` (voxel index, initial distance) to every solid
/// voxel; `f32::INFINITY` where unreachable or not solid. Non-solid sources are ignored.
pub fn distances(grid: &VoxelGrid, sources: &[(usize, f32)]) -> Vec<f32> {
    let mut dist = vec![f32::INFINITY; grid.cells.len()];
    let mut queue = BucketQueue::new(0.25 * grid.voxel);
    for &(s, d) in sources {
        if grid.is_solid(s) && d < dist[s] {
            dist[s] = d;
            queue.push(d, s);
        }
    }
    let offsets = grid.neighbour_offsets();
    while let Some((d, i)) = queue.pop() {
        if d > dist[i] {
            continue;
        }
        // Solid voxels are never on the border, so every neighbour index is in range.
        for &(offset, len) in &offsets {
            let j = (i as isize + offset) as usize;
            if !grid.is_solid(j) {
                continue;
            }
            let nd = d + len;
            if nd < dist[j] {
                dist[j] = nd;
                queue.push(nd, j);
            }
        }
    }
    dist
}

/// The 26 neighbour offsets with their lengths.
pub fn neighbour_steps(voxel: f32) -> Vec<(isize, isize, isize, f32)> {
    let mut steps = Vec::with_capacity(26);
    for dz in -1..=1isize {
        for dy in -1..=1isize {
            for dx in -1..=1isize {
                let n = dx.abs() + dy.abs() + dz.abs();
                if n > 0 {
                    steps.push((dx, dy, dz, voxel * (n as f32).sqrt()));
                }
            }
        }
    }
    steps
}
