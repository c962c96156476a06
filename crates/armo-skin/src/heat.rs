//! Bone heat (Baran & Popović, "Automatic Rigging and Animation of 3D Characters", 2007): the
//! skinning of Pinocchio and of Blender's "automatic weights".
//!
//! Each joint's weight is the equilibrium of heat diffusing over the surface from that joint's
//! bones: `(L + A·H) w_j = A·H·p_j`, with `L` the cotangent stiffness of the welded mesh, `A`
//! the vertex areas, `H_i = c / d_i²` for `d_i` the distance from vertex `i` to its nearest
//! *visible* bone (a segment from which a straight line reaches the vertex without crossing the
//! surface; looked for among the vertex's three nearest segments, past which a vertex takes its
//! heat from its neighbours), and `p_j(i) = 1` where that bone is one of `j`'s. One sparse Cholesky factorisation
//! (faer) serves every joint.
//!
//! Where Blender leaves vertices without weight, armo does not:
//! - a connected part from which no bone is visible (a hat, a separate eye) is heated by its
//!   nearest bones regardless of visibility;
//! - a vertex that diffusion leaves at zero (it lies on no usable triangle) takes its nearest
//!   bone, as [`crate::NearestBone`] would.

use armo_core::{Influence, Mesh, Skeleton, Skin, Vec3, Welded, top_k_of};
use armo_geom::SurfaceQuery;
use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use rayon::prelude::*;

use crate::{Segment, SkinningError, SkinningMethod, check, nearest_joint, owned_segments};

#[derive(Clone, Debug)]
pub struct BoneHeat {
    /// Heat constant `c` of `H = c / d²` (Pinocchio's is 1): larger keeps weights nearer
    /// their own bone, smaller spreads them. armo's 3, measured on the shared real models with
    /// their GT skeletons, before ties were shared (bone heat alone, L1 / deformation): c = 1
    /// 0.851 / 5.10%, c = 3 0.822 / 4.96%; as `auto`'s smooth method 0.572 / 3.50% against
    /// 0.557 / 3.44%.
    pub heat: f32,
    /// Influences kept per vertex (glTF and three.js read four).
    pub max_influences: usize,
    /// After normalising, influences below this are dropped and the rest renormalised.
    pub prune: f32,
}

impl Default for BoneHeat {
    fn default() -> Self {
        Self { heat: 3.0, max_influences: 4, prune: 0.05 }
    }
}

/// Relative regularisation of the stiffness diagonal: keeps the factorisation definite where a
/// vertex touches only degenerate triangles, at a heat loss far below any weight that matters.
const REGULARISATION: f64 = 1e-9;

/// Cap of a cotangent edge weight: a sliver triangle's near-zero angle would otherwise put
/// weights of 1e12 beside weights of 1 and cost the factorisation its precision.
const MAX_EDGE_WEIGHT: f64 = 1e4;

impl SkinningMethod for BoneHeat {
    fn name(&self) -> &'static str {
        "bone-heat"
    }

    fn skin(&self, mesh: &Mesh, skeleton: &Skeleton) -> Result<Skin, SkinningError> {
        check(mesh, skeleton)?;
        let welded = Welded::new(mesh);
        let segments = owned_segments(skeleton);
        let query = SurfaceQuery::new(mesh);
        let scale = welded_extent(&welded.positions);
        let mut sources: Vec<Option<Source>> = welded
            .positions
            .par_iter()
            .map(|&p| nearest_visible(p, &segments, query.as_ref(), scale))
            .collect();
        // A part that sees no bone is heated by its nearest bones, visible or not.
        let mut heated = vec![false; welded.part_count];
        for (v, s) in sources.iter().enumerate() {
            heated[welded.part_of[v] as usize] |= s.is_some();
        }
        for (v, s) in sources.iter_mut().enumerate() {
            if !heated[welded.part_of[v] as usize] {
                *s = Some(nearest(welded.positions[v], &segments));
            }
        }
        let heat: Vec<(f64, Vec<u32>)> = sources
            .into_iter()
            .map(|s| {
                s.map_or((0.0, Vec::new()), |s| {
                    (self.heat as f64 / (s.distance as f64).max(1e-6 * scale).powi(2), s.joints)
                })
            })
            .collect();
        let weights = solve(&welded, &heat, skeleton.len())?;
        let influences: Vec<Vec<Influence>> = (0..welded.positions.len())
            .map(|v| {
                let row: Vec<Influence> = weights
                    .iter()
                    .filter_map(|(joint, w)| {
                        let w = w[v].clamp(0.0, 1.0) as f32;
                        (w > 0.0).then_some(Influence { joint: *joint, weight: w })
                    })
                    .collect();
                let kept = prune(top_k_of(&row, self.max_influences), self.prune);
                if kept.is_empty() {
                    vec![Influence { joint: nearest_joint(welded.positions[v], &segments), weight: 1.0 }]
                } else {
                    kept
                }
            })
            .collect();
        Ok(Skin { influences: welded.vertex_of.iter().map(|&w| influences[w as usize].clone()).collect() })
    }
}

/// The bones a vertex takes heat from: their joints (sharing the heat) and the distance.
#[derive(Clone, Debug)]
struct Source {
    joints: Vec<u32>,
    distance: f32,
}

/// Bones within this factor of the nearest one's distance tie and share the heat (Pinocchio's
/// rule): a vertex beside a joint, as far from the bone ending there as from the one starting
/// there, is then not decided by rounding (which made mirror-image vertices differ).
const TIE: f32 = 1.0 + 1e-3;

fn welded_extent(points: &[Vec3]) -> f64 {
    armo_core::bounds_of(points)
        .map_or(1.0, |(lo, hi)| ((hi - lo).max_element() as f64).max(f64::MIN_POSITIVE))
}

/// Segments tried for visibility per vertex, nearest first: a vertex that sees none of its three
/// nearest takes its heat by diffusion from its neighbours instead of from a farther bone. Trying
/// every segment cost a vertex hidden from all of them one ray cast each, most of `auto`
/// skinning's time on a 55-joint rig (`armo bench rig --candidates 1`: 252–262 ms → 109–120 ms),
/// and the far bones it found were worse heat sources. Chosen on the 256 generated tuning models
/// with their exact weights (`armo eval --skin-method`; L1 / deformation %): `auto` 0.476 / 2.24
/// with every segment, 0.473 / 2.18 with 1, 0.478 / 2.21 with 2, 0.474 / 2.22 with 3; bone heat
/// alone 0.916 / 3.70 against 0.917 / 3.61 with 3. One try lost influence recall there (83.5
/// against 84.3) and deformation on the shared real models (3.49 against 3.42), so three, which is
/// level for `auto` on 512 held-out generated models (0.471 / 2.29 → 0.472 / 2.29) and the shared
/// ones (0.552 / 3.42 → 0.554 / 3.42; docs/RESULTS.md, session 31).
const VISIBILITY_TRIES: usize = 3;

/// The nearest bones of `p` among those `usable` accepts (given the distance and the segment),
/// ties included, looking no further than the nearest `tries` segments for the first; `None`
/// when it accepts none of those.
fn nearest_bones(
    p: Vec3,
    segments: &[Segment],
    tries: usize,
    usable: impl Fn(f32, &Segment) -> bool,
) -> Option<Source> {
    let mut by_distance: Vec<(f32, &Segment)> = segments.iter().map(|s| (s.distance(p), s)).collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.joint.cmp(&b.1.joint)));
    let mut found: Option<Source> = None;
    for (tried, (d, s)) in by_distance.into_iter().enumerate() {
        if found.as_ref().is_some_and(|f| d > f.distance * TIE) || (found.is_none() && tried == tries) {
            break;
        }
        if usable(d, s) {
            let source = found.get_or_insert(Source { joints: Vec::new(), distance: d });
            if !source.joints.contains(&s.joint) {
                source.joints.push(s.joint);
            }
        }
    }
    found
}

fn nearest(p: Vec3, segments: &[Segment]) -> Source {
    nearest_bones(p, segments, usize::MAX, |_, _| true).expect("a skeleton has segments")
}

/// The nearest bones from whose closest point a straight line reaches `p` without crossing the
/// surface first, among the [`VISIBILITY_TRIES`] nearest segments; `None` when those are hidden
/// (or the mesh has no surface).
fn nearest_visible(
    p: Vec3,
    segments: &[Segment],
    query: Option<&SurfaceQuery>,
    scale: f64,
) -> Option<Source> {
    let Some(query) = query else {
        return Some(nearest(p, segments));
    };
    // The surface the ray ends on counts as reached: a hit within this of `p` is `p`'s own.
    let tolerance = (1e-4 * scale) as f32;
    nearest_bones(p, segments, VISIBILITY_TRIES, |d, s| {
        let from = s.a + (s.b - s.a) * armo_geom::segment::closest_parameter(p, s.a, s.b);
        d <= tolerance || query.ray_hit(from, (p - from) / d, d).is_none_or(|hit| hit >= d - tolerance)
    })
}

/// Drops influences below `threshold` of the total and renormalises the rest.
fn prune(mut list: Vec<Influence>, threshold: f32) -> Vec<Influence> {
    let total: f32 = list.iter().map(|i| i.weight).sum();
    if total <= 0.0 {
        return Vec::new();
    }
    list.retain(|i| i.weight / total >= threshold);
    let kept: f32 = list.iter().map(|i| i.weight).sum();
    for i in &mut list {
        i.weight /= kept;
    }
    list
}

/// Solves `(L + A·H) w_j = A·H·p_j` for every joint that heats some vertex; returns each such
/// joint with its weight per welded vertex.
fn solve(
    welded: &Welded,
    heat: &[(f64, Vec<u32>)],
    joints: usize,
) -> Result<Vec<(u32, Vec<f64>)>, SkinningError> {
    let n = welded.positions.len();
    let Stiffness { mut diagonal, off_diagonal, area } = stiffness(welded);
    let mean_diagonal = diagonal.iter().sum::<f64>() / n as f64;
    for (v, d) in diagonal.iter_mut().enumerate() {
        *d += area[v] * heat[v].0 + REGULARISATION * mean_diagonal.max(f64::MIN_POSITIVE);
    }
    let mut used: Vec<Option<usize>> = vec![None; joints];
    let mut columns = Vec::new();
    for &j in heat.iter().filter(|(h, _)| *h > 0.0).flat_map(|(_, js)| js) {
        if used[j as usize].is_none() {
            used[j as usize] = Some(columns.len());
            columns.push(j);
        }
    }
    let mut rhs = Mat::<f64>::zeros(n, columns.len());
    for (v, (h, js)) in heat.iter().enumerate() {
        for &j in js.iter().filter(|_| *h > 0.0) {
            rhs[(v, used[j as usize].expect("recorded above"))] = area[v] * h / js.len() as f64;
        }
    }
    let mut triplets: Vec<Triplet<usize, usize, f64>> =
        diagonal.iter().enumerate().map(|(v, &d)| Triplet::new(v, v, d)).collect();
    triplets.extend(off_diagonal.iter().map(|&(row, col, w)| Triplet::new(row, col, -w)));
    let matrix = SparseColMat::try_new_from_triplets(n, n, &triplets).map_err(|_| SkinningError::Solver)?;
    let llt = matrix.sp_cholesky(Side::Lower).map_err(|_| SkinningError::Solver)?;
    llt.solve_in_place(rhs.as_mut());
    Ok(columns.iter().enumerate().map(|(c, &j)| (j, (0..n).map(|v| rhs[(v, c)]).collect())).collect())
}

/// The cotangent stiffness matrix of the welded mesh, split into its diagonal and its strictly
/// lower entries, and the barycentric vertex areas.
struct Stiffness {
    diagonal: Vec<f64>,
    /// `(row, col, weight)` with row > col, each pair once; the matrix entry is `-weight`.
    off_diagonal: Vec<(usize, usize, f64)>,
    area: Vec<f64>,
}

/// Assembles [`Stiffness`].
///
/// Negative edge weights (across obtuse angles) are clamped to zero: the matrix stays an
/// M-matrix, so it is positive definite once heated and its solutions stay within [0, 1] (no
/// weight overshoots or turns negative on badly shaped game meshes).
fn stiffness(welded: &Welded) -> Stiffness {
    let n = welded.positions.len();
    let mut diagonal = vec![0.0; n];
    let mut area = vec![0.0; n];
    let mut edges: Vec<(usize, usize, f64)> = Vec::with_capacity(welded.triangles.len() * 3);
    let p = |i: u32| welded.positions[i as usize].as_dvec3();
    for t in &welded.triangles {
        let corners = t.map(p);
        let double_area = (corners[1] - corners[0]).cross(corners[2] - corners[0]).length();
        if double_area <= f64::EPSILON * (corners[1] - corners[0]).length_squared().max(f64::MIN_POSITIVE) {
            continue;
        }
        for (v, corner) in t.iter().enumerate() {
            area[*corner as usize] += double_area / 6.0;
            // The angle at `v` is opposite the edge between the other two corners.
            let (a, b) = (t[(v + 1) % 3] as usize, t[(v + 2) % 3] as usize);
            let (ea, eb) = (corners[(v + 1) % 3] - corners[v], corners[(v + 2) % 3] - corners[v]);
            let cot = ea.dot(eb) / double_area;
            edges.push((a.max(b), a.min(b), cot / 2.0));
        }
    }
    // Sorted, so that sums run in one order and the weights are the same on every run.
    edges.sort_unstable_by_key(|&(row, col, _)| (row, col));
    let mut off_diagonal: Vec<(usize, usize, f64)> = Vec::with_capacity(edges.len());
    for chunk in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
        let (row, col) = (chunk[0].0, chunk[0].1);
        let w = chunk.iter().map(|e| e.2).sum::<f64>().clamp(0.0, MAX_EDGE_WEIGHT);
        if w > 0.0 {
            diagonal[row] += w;
            diagonal[col] += w;
            off_diagonal.push((row, col, w));
        }
    }
    Stiffness { diagonal, off_diagonal, area }
}
