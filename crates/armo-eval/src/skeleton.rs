use armo_core::{Mesh, Normalization, Skeleton, UnionFind, Vec3};
use armo_geom::SurfaceQuery;
use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;
use serde::{Deserialize, Serialize};

/// Joints closer than this (evaluation space) are merged first (docs/protocol §2.1).
pub const MERGE_DISTANCE: f32 = 0.0025;
/// Bone sampling step (docs/protocol §2.2).
pub const SAMPLE_STEP: f32 = 0.005;
/// The fixed tolerance of the ray-free variant (docs/protocol §2.5).
pub const FIXED_TOLERANCE: f32 = 0.05;
const RAYS_PER_BONE: usize = 14;

/// Skeleton metrics of one model, as fractions and evaluation-space distances (tables print
/// them ×100 as %), plus the two joint counts (printed as they are).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SkeletonMetrics {
    pub iou: f64,
    pub precision: f64,
    pub recall: f64,
    pub iou_fixed: f64,
    pub precision_fixed: f64,
    pub recall_fixed: f64,
    pub cd_j2j: f64,
    pub cd_j2b: f64,
    pub cd_b2b: f64,
    /// Joints of the prediction after merging. The matching pairs up at most min(|P|, |G|)
    /// joints, so recall cannot pass |P| / |G|, nor precision |G| / |P|.
    pub joints: f64,
    /// Joints of the ground truth after merging.
    pub gt_joints: f64,
}

/// Joints and bones after merging: what the metrics work on.
#[derive(Clone, Debug, PartialEq)]
pub struct JointGraph {
    pub joints: Vec<Vec3>,
    pub bones: Vec<(usize, usize)>,
}

/// docs/protocol §2.1: union-find over pairs closer than [`MERGE_DISTANCE`]; a merged joint sits at the
/// mean of its members; bones are re-pointed, self-bones and repeats dropped.
pub fn merge_close_joints(positions: &[Vec3], bones: &[(usize, usize)]) -> JointGraph {
    let n = positions.len();
    let mut uf = UnionFind::new(n);
    for i in 0..n {
        for j in i + 1..n {
            if positions[i].distance(positions[j]) < MERGE_DISTANCE {
                uf.union(i, j);
            }
        }
    }
    let mut group = vec![usize::MAX; n];
    let mut sums: Vec<(Vec3, f32)> = Vec::new();
    for i in 0..n {
        let r = uf.find(i);
        if group[r] == usize::MAX {
            group[r] = sums.len();
            sums.push((Vec3::ZERO, 0.0));
        }
        group[i] = group[r];
        sums[group[i]].0 += positions[i];
        sums[group[i]].1 += 1.0;
    }
    let mut merged: Vec<(usize, usize)> = bones
        .iter()
        .map(|&(a, b)| (group[a], group[b]))
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    merged.sort_unstable();
    merged.dedup();
    JointGraph { joints: sums.iter().map(|(s, c)| *s / *c).collect(), bones: merged }
}

/// docs/protocol §2.2: n = max(1, round(|c−p| / 0.005)) + 1 evenly spaced points per bone, both ends
/// included; a joint no bone touches is one sample itself.
pub fn bone_samples(graph: &JointGraph) -> Vec<Vec3> {
    let mut samples = Vec::new();
    let mut touched = vec![false; graph.joints.len()];
    for &(a, b) in &graph.bones {
        touched[a] = true;
        touched[b] = true;
        let (p, c) = (graph.joints[a], graph.joints[b]);
        let n = ((c - p).length() / SAMPLE_STEP).round().max(1.0) as usize;
        samples.extend((0..=n).map(|i| p + (c - p) * (i as f32 / n as f32)));
    }
    samples.extend(graph.joints.iter().zip(&touched).filter(|(_, t)| !**t).map(|(p, _)| *p));
    samples
}

fn mean_nearest(from: &[Vec3], to: &[Vec3]) -> f64 {
    let total: f64 =
        from.iter().map(|p| to.iter().map(|q| p.distance(*q)).fold(f32::INFINITY, f32::min) as f64).sum();
    total / from.len() as f64
}

/// Symmetric Chamfer distance: the mean of the two directions (docs/protocol §2.3).
fn chamfer(a: &[Vec3], b: &[Vec3]) -> f64 {
    0.5 * (mean_nearest(a, b) + mean_nearest(b, a))
}

/// docs/protocol §2.4: per GT joint, the mean distance to the first mesh hit of 14 rays perpendicular
/// to each incident bone; where no ray hits, the distance to the closest surface point.
pub fn tolerances(graph: &JointGraph, surface: Option<&SurfaceQuery>) -> Vec<f32> {
    let mut incident: Vec<Vec<Vec3>> = vec![Vec::new(); graph.joints.len()];
    for &(a, b) in &graph.bones {
        let d = graph.joints[b] - graph.joints[a];
        incident[a].push(d);
        incident[b].push(-d);
    }
    graph
        .joints
        .iter()
        .zip(&incident)
        .map(|(&j, dirs)| {
            let Some(surface) = surface else {
                return FIXED_TOLERANCE;
            };
            let mut hits = Vec::new();
            for d in dirs {
                let Some(axis) = d.try_normalize() else {
                    continue;
                };
                let (u, v) = axis.any_orthonormal_pair();
                for k in 0..RAYS_PER_BONE {
                    let angle = std::f32::consts::TAU * k as f32 / RAYS_PER_BONE as f32;
                    let dir = u * angle.cos() + v * angle.sin();
                    if let Some(t) = surface.ray_hit(j, dir, 10.0) {
                        hits.push(t);
                    }
                }
            }
            if hits.is_empty() {
                surface.closest_point(j).distance(j)
            } else {
                hits.iter().sum::<f32>() / hits.len() as f32
            }
        })
        .collect()
}

/// Hungarian assignment minimising total distance; min(|P|,|G|) pairs (i, k).
fn assignment(pred: &[Vec3], gt: &[Vec3]) -> Vec<(usize, usize)> {
    let scale = 1e7f32;
    let cost = |i: usize, k: usize| (pred[i].distance(gt[k]) * scale).round() as i64;
    if pred.len() <= gt.len() {
        let m = Matrix::from_fn(pred.len(), gt.len(), |(i, k)| cost(i, k));
        kuhn_munkres_min(&m).1.into_iter().enumerate().collect()
    } else {
        let m = Matrix::from_fn(gt.len(), pred.len(), |(k, i)| cost(i, k));
        kuhn_munkres_min(&m).1.into_iter().enumerate().map(|(k, i)| (i, k)).collect()
    }
}

fn nearest(p: Vec3, set: &[Vec3]) -> (usize, f32) {
    set.iter()
        .enumerate()
        .map(|(i, q)| (i, p.distance(*q)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("non-empty")
}

/// IoU, precision, recall of docs/protocol §2.5 for one set of GT tolerances. "Within tolerance" is
/// `≤`, not `<`: a GT joint lying exactly on the surface has tolerance 0 and must still match
/// itself (the protocol's `<` differs only on that measure-zero case).
fn matching_scores(pred: &[Vec3], gt: &[Vec3], pairs: &[(usize, usize)], tol: &[f32]) -> (f64, f64, f64) {
    let matched = pairs.iter().filter(|&&(i, k)| pred[i].distance(gt[k]) <= tol[k]).count();
    let precise = pairs
        .iter()
        .filter(|&&(i, _)| {
            let (g, d) = nearest(pred[i], gt);
            d <= tol[g]
        })
        .count();
    let recalled = pairs.iter().filter(|&&(_, k)| nearest(gt[k], pred).1 <= tol[k]).count();
    let total = (pred.len() + gt.len()) as f64;
    (2.0 * matched as f64 / total, precise as f64 / pred.len() as f64, recalled as f64 / gt.len() as f64)
}

fn graph_in(space: &Normalization, skeleton: &Skeleton) -> JointGraph {
    let bones: Vec<(usize, usize)> = skeleton.bones().collect();
    merge_close_joints(&space.apply_all(&skeleton.positions), &bones)
}

/// CD-J2J alone (docs/protocol §2 steps 1 and 3) with both skeletons mapped by `space` into evaluation
/// space: how a reconstruction is judged where no mesh is at hand (the skeleton auto-encoder).
/// Not ×100. Both skeletons must be non-empty.
pub fn joint_chamfer(pred: &Skeleton, gt: &Skeleton, space: &Normalization) -> f64 {
    chamfer(&graph_in(space, pred).joints, &graph_in(space, gt).joints)
}

/// All skeleton metrics of `pred` against `gt` in the evaluation space of `gt_mesh` (docs/protocol §1).
/// Both skeletons must be non-empty.
pub fn skeleton_metrics(pred: &Skeleton, gt: &Skeleton, gt_mesh: &Mesh) -> SkeletonMetrics {
    let space = Normalization::eval_space(gt_mesh);
    let (p, g) = (graph_in(&space, pred), graph_in(&space, gt));
    let mesh = Mesh::new(space.apply_all(&gt_mesh.positions), gt_mesh.triangles.clone());
    let surface = SurfaceQuery::new(&mesh);
    let tol = tolerances(&g, surface.as_ref());
    let fixed = vec![FIXED_TOLERANCE; g.joints.len()];
    let pairs = assignment(&p.joints, &g.joints);
    let (iou, precision, recall) = matching_scores(&p.joints, &g.joints, &pairs, &tol);
    let (iou_fixed, precision_fixed, recall_fixed) = matching_scores(&p.joints, &g.joints, &pairs, &fixed);
    let (sp, sg) = (bone_samples(&p), bone_samples(&g));
    SkeletonMetrics {
        iou,
        precision,
        recall,
        iou_fixed,
        precision_fixed,
        recall_fixed,
        cd_j2j: chamfer(&p.joints, &g.joints),
        cd_j2b: 0.5 * (mean_nearest(&p.joints, &sg) + mean_nearest(&g.joints, &sp)),
        cd_b2b: chamfer(&sp, &sg),
        joints: p.joints.len() as f64,
        gt_joints: g.joints.len() as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(joints: &[[f32; 3]], bones: &[(usize, usize)]) -> JointGraph {
        JointGraph { joints: joints.iter().map(|p| Vec3::from_array(*p)).collect(), bones: bones.to_vec() }
    }

    #[test]
    fn merging_by_hand() {
        // 0 and 1 are 0.002 apart (merged, mean at x=0.001); 2 is 0.1 away.
        let g = merge_close_joints(
            &[Vec3::ZERO, Vec3::new(0.002, 0.0, 0.0), Vec3::new(0.1, 0.0, 0.0)],
            &[(0, 1), (1, 2)],
        );
        assert_eq!(g.joints.len(), 2);
        assert!((g.joints[0].x - 0.001).abs() < 1e-7);
        assert_eq!(g.bones, vec![(0, 1)]);
    }

    #[test]
    fn bone_samples_by_hand() {
        // A bone of length 0.0124: n = round(2.48) = 2 → 3 samples at 0, 0.0062, 0.0124; plus an
        // isolated joint.
        let g = graph(&[[0.0, 0.0, 0.0], [0.0124, 0.0, 0.0], [5.0, 0.0, 0.0]], &[(0, 1)]);
        let s = bone_samples(&g);
        assert_eq!(s.len(), 4);
        assert!((s[1].x - 0.0062).abs() < 1e-7);
        assert_eq!(s[3], Vec3::new(5.0, 0.0, 0.0));
        // A bone shorter than one step still gets both ends.
        assert_eq!(bone_samples(&graph(&[[0.0; 3], [0.001, 0.0, 0.0]], &[(0, 1)])).len(), 2);
    }

    #[test]
    fn chamfer_by_hand() {
        // a = {0, 1}, b = {0.25}: a→b mean (0.25 + 0.75)/2 = 0.5; b→a 0.25; CD = 0.375.
        let a = [Vec3::ZERO, Vec3::X];
        let b = [Vec3::new(0.25, 0.0, 0.0)];
        assert!((chamfer(&a, &b) - 0.375).abs() < 1e-7);
    }

    #[test]
    fn matching_by_hand() {
        // GT at 0 and 1 (tolerance 0.1 each); predictions at 0.05, 0.5 and 0.98.
        let gt = [Vec3::ZERO, Vec3::X];
        let pred = [Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0), Vec3::new(0.98, 0.0, 0.0)];
        let pairs = assignment(&pred, &gt);
        let mut sorted = pairs.clone();
        sorted.sort();
        assert_eq!(sorted, vec![(0, 0), (2, 1)]);
        let (iou, p, r) = matching_scores(&pred, &gt, &pairs, &[0.1, 0.1]);
        assert!((iou - 2.0 * 2.0 / 5.0).abs() < 1e-12);
        assert!((p - 2.0 / 3.0).abs() < 1e-12);
        assert!((r - 1.0).abs() < 1e-12);
        // Tighter tolerance on joint 1 (0.01): the 0.98 prediction misses it.
        let (iou, p, r) = matching_scores(&pred, &gt, &pairs, &[0.1, 0.01]);
        assert!((iou - 2.0 / 5.0).abs() < 1e-12);
        assert!((p - 1.0 / 3.0).abs() < 1e-12);
        assert!((r - 0.5).abs() < 1e-12);
    }

    #[test]
    fn tolerance_inside_a_tube_is_its_radius() {
        // An 8-sided tube of radius 0.1 along y; a joint on the axis with a bone along y.
        let model = armo_testkit::rigged_tube(1.0, 11, 3);
        let surface = SurfaceQuery::new(&model.mesh).unwrap();
        let g = graph(&[[0.0, 0.4, 0.0], [0.0, 0.6, 0.0]], &[(0, 1)]);
        let tol = tolerances(&g, Some(&surface));
        // The octagon's inner radius is 0.1·cos(π/8) ≈ 0.0924; its rays hit between that and 0.1.
        for t in tol {
            assert!((0.0923..=0.1001).contains(&t), "{t}");
        }
    }
}
