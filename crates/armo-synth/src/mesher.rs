//! From a blueprint to a mesh and weights: soft-minimum blend of the parts' signed distances on
//! a grid, surface nets, and per-vertex joint shares of the blend.

use armo_core::{Influence, Mesh, Skin, Vec3, top_k_of};
use fast_surface_nets::ndshape::{RuntimeShape, Shape as _};
use fast_surface_nets::{SurfaceNetsBuffer, surface_nets};
use rand::RngExt;
use rand::rngs::StdRng;

use crate::{Blueprint, Part, SynthConfig};

/// Most triangles a sample may have.
const MAX_TRIANGLES: usize = 48_000;

/// Beyond this many blend radii a part's contribution to the soft minimum is negligible.
const REACH: f32 = 6.0;

pub(crate) fn mesh(blueprint: &Blueprint, rng: &mut StdRng, config: &SynthConfig) -> (Mesh, Skin) {
    let (lo_res, hi_res) = config.resolution;
    let mut resolution = rng.random_range(lo_res..=hi_res.max(lo_res)) as f32;
    let k = blueprint.blend.max(1e-3);
    let body: Vec<&Part> = blueprint.parts.iter().filter(|p| !p.separate).collect();
    let (lo, hi) = union_bounds(&body);
    let mut mesh = loop {
        let cell = (hi - lo).max_element() / resolution;
        let mut mesh = surface(&body, k, cell);
        // Separate parts: their own surfaces, overlapping the body (several components).
        for part in blueprint.parts.iter().filter(|p| p.separate) {
            mesh.append(&surface(&[part], k, cell));
        }
        // Stay within the triangle budget: coarser cells for large or spiky shapes.
        if mesh.triangles.len() <= MAX_TRIANGLES || resolution < 16.0 {
            break mesh;
        }
        resolution *= 0.8;
    };
    // Some assets are not watertight: cut a hole around a random vertex now and then.
    if rng.random_bool(0.15) && !mesh.positions.is_empty() {
        let centre = mesh.positions[rng.random_range(0..mesh.positions.len())];
        let radius = 0.04 * (hi - lo).max_element();
        let keep: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .copied()
            .filter(|t| t.iter().all(|&i| mesh.positions[i as usize].distance(centre) > radius))
            .collect();
        mesh.triangles = keep;
        mesh = compact(&mesh);
    }
    let skin = weights(blueprint, &mesh, k);
    (mesh, skin)
}

pub(crate) fn union_bounds(parts: &[&Part]) -> (Vec3, Vec3) {
    parts
        .iter()
        .map(|p| p.shape.bounds())
        .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), (a, b)| (lo.min(a), hi.max(b)))
}

/// The blended surface of `parts`, meshed with cells of size `cell`.
fn surface(parts: &[&Part], k: f32, cell: f32) -> Mesh {
    let (lo, hi) = union_bounds(parts);
    let margin = Vec3::splat(2.0 * cell + k);
    let origin = lo - margin;
    let dims = ((hi + margin - origin) / cell).to_array().map(|d| d.ceil() as u32 + 1);
    let shape = RuntimeShape::<u32, 3>::new(dims);
    // Σ exp(-d/k) per grid point, each part adding only where it can matter.
    let mut sum = vec![0.0f32; shape.size() as usize];
    for part in parts {
        let (a, b) = part.shape.bounds();
        let reach = Vec3::splat(REACH * k);
        let g0 = ((a - reach - origin) / cell).floor().max(Vec3::ZERO);
        let g1 = ((b + reach - origin) / cell).ceil();
        let (x0, y0, z0) = (g0.x as u32, g0.y as u32, g0.z as u32);
        let (x1, y1, z1) =
            ((g1.x as u32).min(dims[0] - 1), (g1.y as u32).min(dims[1] - 1), (g1.z as u32).min(dims[2] - 1));
        for z in z0..=z1 {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let p = origin + Vec3::new(x as f32, y as f32, z as f32) * cell;
                    let d = part.shape.distance(p);
                    if d < REACH * k {
                        sum[shape.linearize([x, y, z]) as usize] += (-d / k).exp();
                    }
                }
            }
        }
    }
    let sdf: Vec<f32> = sum.iter().map(|&s| if s > 0.0 { -k * s.ln() } else { REACH * k }).collect();
    let mut buffer = SurfaceNetsBuffer::default();
    surface_nets(&sdf, &shape, [0; 3], [dims[0] - 1, dims[1] - 1, dims[2] - 1], &mut buffer);
    let positions: Vec<Vec3> =
        buffer.positions.iter().map(|p| origin + Vec3::from_array(*p) * cell).collect();
    let mut triangles: Vec<[u32; 3]> = buffer.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    // Make the winding outward (positive signed volume).
    let volume: f32 = triangles
        .iter()
        .map(|t| positions[t[0] as usize].dot(positions[t[1] as usize].cross(positions[t[2] as usize])))
        .sum();
    if volume < 0.0 {
        triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    Mesh::new(positions, triangles)
}

/// Drops vertices no triangle uses.
fn compact(mesh: &Mesh) -> Mesh {
    let mut new_index = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| {
            t.map(|i| {
                if new_index[i as usize] == u32::MAX {
                    new_index[i as usize] = positions.len() as u32;
                    positions.push(mesh.positions[i as usize]);
                }
                new_index[i as usize]
            })
        })
        .collect();
    Mesh::new(positions, triangles)
}

/// Each joint's share of the soft minimum at each vertex, top four, normalised.
fn weights(blueprint: &Blueprint, mesh: &Mesh, k: f32) -> Skin {
    let influences = mesh
        .positions
        .iter()
        .map(|&p| {
            let mut share = vec![0.0f32; blueprint.len()];
            let mut nearest = (f32::INFINITY, 0);
            for part in &blueprint.parts {
                let d = part.shape.distance(p);
                if d < nearest.0 {
                    nearest = (d, part.owner);
                }
                if d < REACH * k {
                    share[part.owner] += (-d / k).exp();
                }
            }
            let list: Vec<Influence> = share
                .iter()
                .enumerate()
                .filter(|(_, w)| **w > 0.0)
                .map(|(j, &w)| Influence { joint: j as u32, weight: w })
                .collect();
            let top = top_k_of(&list, 4);
            if top.is_empty() { vec![Influence { joint: nearest.1 as u32, weight: 1.0 }] } else { top }
        })
        .collect();
    Skin { influences }
}
