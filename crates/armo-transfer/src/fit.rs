//! Per-frame joint transforms from point motion: weighted Kabsch per joint, either free or with
//! each joint pinned where its parent carries it (bones stay attached).

use armo_core::{Skeleton, Skin};
use glam::{Affine3A, Mat3, Vec3};

/// What every frame's fit of one rig shares: which vertices each joint moves, and how much (the
/// skin inverted), which vertices each joint's subtree moves at all, and the joints top-down.
pub(crate) struct Fitter<'a> {
    skeleton: &'a Skeleton,
    motion: JointMotion,
    /// Parents before children.
    order: Vec<usize>,
    per_joint: Vec<Vec<(u32, f32)>>,
    /// Per joint: the sum of its weights.
    weight: Vec<f32>,
    /// Every vertex at weight 1 (what the root follows when it weights too little).
    everything: Vec<(u32, f32)>,
    /// Per joint: the vertices with weight on the joint or any joint below it.
    per_subtree: Vec<Vec<u32>>,
    /// Per joint: whether each joint is in its subtree (`in_subtree[j][k]`).
    in_subtree: Vec<Vec<bool>>,
    influences: Vec<Vec<(u32, f32)>>,
}

impl<'a> Fitter<'a> {
    pub(crate) fn new(skeleton: &'a Skeleton, skin: &Skin, motion: JointMotion) -> Self {
        let joints = skeleton.len();
        let mut per_joint = vec![Vec::new(); joints];
        let influences: Vec<Vec<(u32, f32)>> = skin
            .influences
            .iter()
            .map(|list| list.iter().filter(|i| i.weight > 0.0).map(|i| (i.joint, i.weight)).collect())
            .collect();
        for (v, list) in influences.iter().enumerate() {
            for &(j, w) in list {
                per_joint[j as usize].push((v as u32, w));
            }
        }
        let in_subtree: Vec<Vec<bool>> = (0..joints)
            .map(|j| (0..joints).map(|k| k == j || skeleton.ancestors(k).any(|a| a == j)).collect())
            .collect();
        let per_subtree = (0..joints)
            .map(|j| {
                (0..influences.len() as u32)
                    .filter(|&v| influences[v as usize].iter().any(|&(k, _)| in_subtree[j][k as usize]))
                    .collect()
            })
            .collect();
        Self {
            skeleton,
            motion,
            order: skeleton.topological_order(),
            weight: per_joint.iter().map(|points| points.iter().map(|p| p.1).sum()).collect(),
            everything: (0..influences.len() as u32).map(|v| (v, 1.0)).collect(),
            per_joint,
            per_subtree,
            in_subtree,
            influences,
        }
    }
}

/// The rotation `R` that best maps the weighted offsets `a` onto `b` (`Σ w |R a − b|²` least),
/// from the cross-covariance `h = Σ w a bᵀ`; `None` when the SVD fails (non-finite input).
fn best_rotation(h: Mat3) -> Option<Mat3> {
    let m = faer::Mat::<f64>::from_fn(3, 3, |i, j| h.col(j)[i] as f64);
    let svd = m.svd().ok()?;
    let (u, v) = (svd.U(), svd.V());
    let to_mat3 = |f: &dyn Fn(usize, usize) -> f64| {
        Mat3::from_cols_array(&std::array::from_fn(|k| f(k % 3, k / 3) as f32))
    };
    let u = to_mat3(&|i, j| u[(i, j)]);
    let v = to_mat3(&|i, j| v[(i, j)]);
    // R = V · diag(1, 1, d) · Uᵀ, with d making it a proper rotation rather than a mirror.
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Mat3::from_diagonal(Vec3::new(1.0, 1.0, d)) * u.transpose();
    r.is_finite().then_some(r)
}

/// How joints may move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointMotion {
    /// Each joint turns about its rest position as its parent carries it, so bones keep their
    /// lengths and stay attached (the root also translates): what an animator keys.
    Attached,
    /// Each joint's transform is fitted alone: lower error, but bones may stretch or detach.
    Free,
}

/// Sweeps of [`Fitter::refine`] after the per-joint fit.
const REFINE_SWEEPS: usize = 6;

impl Fitter<'_> {
    /// One frame's world transforms (bind → pose) of every joint such that the skinned `rest`
    /// points land near `moved`: each joint fitted to the points it weights, then
    /// [`Fitter::refine`]d on the skinned error itself.
    pub(crate) fn fit_frame(&self, rest: &[Vec3], moved: &[Vec3]) -> Vec<Affine3A> {
        let mut world = self.per_joint_fit(rest, moved);
        for _ in 0..REFINE_SWEEPS {
            self.refine(rest, moved, &mut world);
        }
        world
    }

    /// One sweep of block coordinate descent on the skinned error `Σ_v |Σ_j w_vj M_j x_v − y_v|²`:
    /// for each joint, top-down, the rigid motion of its whole subtree (a turn about the joint;
    /// [`JointMotion::Free`] joints and the root may also shift) that lowers the error most with
    /// every other joint held, solved exactly by Kabsch on the vertices the subtree moves.
    fn refine(&self, rest: &[Vec3], moved: &[Vec3], world: &mut [Affine3A]) {
        for &j in &self.order {
            let vertices = &self.per_subtree[j];
            if vertices.len() < 3 {
                continue;
            }
            let in_subtree = &self.in_subtree[j];
            let pivot = world[j].transform_point3(self.skeleton.positions[j]);
            // Per vertex: u = the subtree's part of the skinned position, relative to the pivot
            // (scaled by the subtree's weight), and z = where that part should go.
            let mut pairs = Vec::with_capacity(vertices.len());
            for &v in vertices {
                let x = rest[v as usize];
                let (mut inside, mut outside, mut share) = (Vec3::ZERO, Vec3::ZERO, 0.0);
                for &(k, w) in &self.influences[v as usize] {
                    let p = world[k as usize].transform_point3(x) * w;
                    if in_subtree[k as usize] {
                        inside += p;
                        share += w;
                    } else {
                        outside += p;
                    }
                }
                if share > 1e-6 {
                    pairs.push((inside - pivot * share, moved[v as usize] - outside - pivot * share, share));
                }
            }
            // Moving the subtree by `p ↦ R(p − pivot) + pivot + t` moves u to `R·u + s·t` (s: the
            // subtree's weight share at the vertex). Turning only (t = 0): Kabsch on (u, z). Shifting
            // too: `Σ s²·|R·(u/s) + t − z/s|²`, a Kabsch weighted by s² with t from the centroids.
            let shifts = self.motion == JointMotion::Free || self.skeleton.parents[j].is_none();
            let (h, centre_u, centre_z) = if shifts {
                let total: f32 = pairs.iter().map(|p| p.2 * p.2).sum();
                let cu = pairs.iter().map(|&(u, _, s)| u * s).sum::<Vec3>() / total;
                let cz = pairs.iter().map(|&(_, z, s)| z * s).sum::<Vec3>() / total;
                let h = pairs
                    .iter()
                    .fold(Mat3::ZERO, |h, &(u, z, s)| h + outer((u / s - cu) * (s * s), z / s - cz));
                (h, cu, cz)
            } else {
                (pairs.iter().fold(Mat3::ZERO, |h, &(u, z, _)| h + outer(u, z)), Vec3::ZERO, Vec3::ZERO)
            };
            let Some(r) = best_rotation(h) else { continue };
            let t = centre_z - r * centre_u;
            let step = Affine3A::from_translation(pivot + t)
                * Affine3A::from_mat3(r)
                * Affine3A::from_translation(-pivot);
            for (k, m) in world.iter_mut().enumerate() {
                if in_subtree[k] {
                    *m = step * *m;
                }
            }
        }
    }

    /// Each joint fitted alone to the points it weights. A joint without weight follows its parent
    /// (the root: all points).
    fn per_joint_fit(&self, rest: &[Vec3], moved: &[Vec3]) -> Vec<Affine3A> {
        let mut world = vec![Affine3A::IDENTITY; self.skeleton.len()];
        for &j in &self.order {
            let parent = self.skeleton.parents[j].map(|p| world[p]);
            let points = &self.per_joint[j];
            // Fewer than about three vertices' worth of weight cannot fix a rotation.
            let points = match (self.weight[j] >= 3.0, parent) {
                (true, _) => points.as_slice(),
                (false, Some(parent)) => {
                    world[j] = parent;
                    continue;
                }
                (false, None) => self.everything.as_slice(),
            };
            let prior = parent.map_or(Mat3::IDENTITY, |p| Mat3::from(p.matrix3));
            world[j] = match (self.motion, parent) {
                (JointMotion::Attached, Some(parent)) => {
                    let pivot = self.skeleton.positions[j];
                    let moved_pivot = parent.transform_point3(pivot);
                    rotation_about(points, rest, moved, pivot, moved_pivot, prior)
                }
                _ => {
                    let (a, b) = centroids(points, rest, moved);
                    rotation_about(points, rest, moved, a, b, prior)
                }
            };
        }
        world
    }
}

fn centroids(points: &[(u32, f32)], rest: &[Vec3], moved: &[Vec3]) -> (Vec3, Vec3) {
    let (mut a, mut b, mut w) = (Vec3::ZERO, Vec3::ZERO, 0.0);
    for &(v, weight) in points {
        a += rest[v as usize] * weight;
        b += moved[v as usize] * weight;
        w += weight;
    }
    (a / w, b / w)
}

/// `T(to) · R · T(−from)` with the `R` that best maps the points' offsets from `from` onto their
/// moved offsets from `to`. A weak pull towards `prior` (the parent's rotation) settles what the
/// points leave free, such as the twist of a thin limb.
fn rotation_about(
    points: &[(u32, f32)],
    rest: &[Vec3],
    moved: &[Vec3],
    from: Vec3,
    to: Vec3,
    prior: Mat3,
) -> Affine3A {
    let mut h = Mat3::ZERO;
    let mut spread = 0.0;
    for &(v, w) in points {
        let a = rest[v as usize] - from;
        let b = moved[v as usize] - to;
        h += outer(a * w, b);
        spread += w * a.length_squared();
    }
    // The prior as three unit points mapped by `prior`: adds λ·priorᵀ to h.
    h += prior.transpose() * (1e-3 * spread.max(f32::MIN_POSITIVE));
    let r = best_rotation(h).unwrap_or(prior);
    Affine3A::from_translation(to) * Affine3A::from_mat3(r) * Affine3A::from_translation(-from)
}

fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn best_rotation_recovers_a_rotation() {
        let r = Mat3::from_quat(Quat::from_euler(glam::EulerRot::XYZ, 0.4, -1.1, 2.0));
        let points = [Vec3::X, Vec3::Y * 2.0, Vec3::new(0.3, -0.2, 1.5), Vec3::new(-1.0, 0.5, 0.2)];
        let h = points.iter().fold(Mat3::ZERO, |h, &a| h + outer(a, r * a));
        let found = best_rotation(h).unwrap();
        assert!(found.abs_diff_eq(r, 1e-5), "{found:?} vs {r:?}");
        assert!((found.determinant() - 1.0).abs() < 1e-5);
    }
}
