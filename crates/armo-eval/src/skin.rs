use armo_core::lbs::{deform, pose_transforms};
use armo_core::{Mesh, Normalization, Skeleton, Skin};
use glam::Quat;
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

/// Weights at or above this count as an influence (docs/protocol §3).
pub const INFLUENCE_THRESHOLD: f32 = 0.05;
/// Number of fixed random poses of the deformation error (seeds 0..8).
pub const POSES: u64 = 8;

/// Skinning metrics of one model against its GT weights (docs/protocol §3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SkinMetrics {
    /// Mean over vertices of Σ_j |W − W*|.
    pub l1: f64,
    pub precision: f64,
    pub recall: f64,
    /// Mean vertex distance between the two LBS deformations, evaluation space (fraction).
    pub deformation: f64,
    /// Share of vertices that `pred` leaves without any weight.
    pub unweighted: f64,
}

/// Joint rotations of pose `seed`: for each joint in index order, an axis-angle vector with
/// components uniform in ±45° (rand's `StdRng` seeded with `seed`).
pub fn random_pose(joints: usize, seed: u64) -> Vec<Quat> {
    armo_core::lbs::random_rotations(&mut StdRng::seed_from_u64(seed), joints, std::f32::consts::FRAC_PI_4)
}

fn influence_set(skin: &Skin, v: usize) -> Vec<u32> {
    skin.influences[v].iter().filter(|i| i.weight >= INFLUENCE_THRESHOLD).map(|i| i.joint).collect()
}

/// All skinning metrics of `pred` against `gt` on the same vertices, both bound to `skeleton`.
pub fn skin_metrics(pred: &Skin, gt: &Skin, skeleton: &Skeleton, mesh: &Mesh) -> SkinMetrics {
    let n = mesh.vertex_count();
    let mut l1 = 0.0f64;
    let (mut precision, mut recall) = (0.0f64, 0.0f64);
    for v in 0..n {
        let joints: std::collections::BTreeSet<u32> =
            pred.influences[v].iter().chain(&gt.influences[v]).map(|i| i.joint).collect();
        l1 += joints.iter().map(|&j| (pred.weight(v, j) - gt.weight(v, j)).abs() as f64).sum::<f64>();
        let (a, b) = (influence_set(pred, v), influence_set(gt, v));
        let common = a.iter().filter(|j| b.contains(j)).count() as f64;
        // An empty set matches nothing; it scores 0 (not skipped), so leaving vertices
        // unweighted is penalised.
        if !a.is_empty() {
            precision += common / a.len() as f64;
        }
        if !b.is_empty() {
            recall += common / b.len() as f64;
        }
    }
    let space = Normalization::eval_space(mesh);
    let rest = space.apply_all(&mesh.positions);
    let bones = Skeleton { positions: space.apply_all(&skeleton.positions), ..skeleton.clone() };
    let mut deformation = 0.0f64;
    for seed in 0..POSES {
        let transforms = pose_transforms(&bones, &random_pose(bones.len(), seed));
        let (a, b) = (deform(&rest, pred, &transforms), deform(&rest, gt, &transforms));
        deformation += a.iter().zip(&b).map(|(p, q)| p.distance(*q) as f64).sum::<f64>() / n as f64;
    }
    SkinMetrics {
        l1: l1 / n as f64,
        precision: precision / n as f64,
        recall: recall / n as f64,
        deformation: deformation / POSES as f64,
        unweighted: pred.unweighted_count() as f64 / n as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armo_core::Influence;

    #[test]
    fn hand_computed_skin_metrics() {
        let model = armo_testkit::rigged_tube(1.0, 3, 2);
        let rig = model.rig.as_ref().unwrap();
        let same = skin_metrics(&rig.skin, &rig.skin, &rig.skeleton, &model.mesh);
        assert_eq!((same.l1, same.precision, same.recall, same.deformation), (0.0, 1.0, 1.0, 0.0));
        // Rings at y = 0, 0.5, 1 → GT weights (1,0), (0.5,0.5), (0,1). Predict everything on
        // joint 0: L1 per ring 0, 1, 2 → mean 1; precision 1, 1, 0 → 2/3; recall 1, 0.5, 0 → 1/2.
        let all_root =
            Skin { influences: vec![vec![Influence { joint: 0, weight: 1.0 }]; model.mesh.vertex_count()] };
        let m = skin_metrics(&all_root, &rig.skin, &rig.skeleton, &model.mesh);
        assert!((m.l1 - 1.0).abs() < 1e-6, "{m:?}");
        assert!((m.precision - 2.0 / 3.0).abs() < 1e-6);
        assert!((m.recall - 0.5).abs() < 1e-6);
        assert!(m.deformation > 0.0);
    }

    #[test]
    fn poses_are_fixed_and_bounded() {
        assert_eq!(random_pose(5, 3), random_pose(5, 3));
        assert_ne!(random_pose(5, 3), random_pose(5, 4));
        for q in random_pose(50, 0) {
            assert!(q.to_scaled_axis().abs().max_element() <= std::f32::consts::FRAC_PI_4 + 1e-5);
        }
    }
}
