//! The metrics on real data: ground truth against itself is perfect on every shared model, and
//! bone samples approximate exact point–segment distances within half a sampling step.

use armo_core::Vec3;
use armo_eval::{JointGraph, bone_samples, skeleton_metrics, skin_metrics};
use armo_io::read_model;
use armo_testkit::shared_manifest;

#[test]
fn ground_truth_against_itself_is_perfect() {
    let manifest = shared_manifest();
    for e in &manifest.entries {
        let model = read_model(&manifest.path_of(e)).unwrap();
        let rig = model.rig.as_ref().unwrap();
        let m = skeleton_metrics(&rig.skeleton, &rig.skeleton, &model.mesh);
        assert_eq!((m.iou, m.precision, m.recall), (1.0, 1.0, 1.0), "{}: {m:?}", e.id);
        assert!(
            m.joints == m.gt_joints && m.joints >= 1.0 && m.joints <= rig.skeleton.len() as f64,
            "{}: {m:?}",
            e.id
        );
        assert!(m.cd_j2j.max(m.cd_j2b).max(m.cd_b2b) < 1e-7, "{}: {m:?}", e.id);
        let s = skin_metrics(&rig.skin, &rig.skin, &rig.skeleton, &model.mesh);
        assert!(s.l1 < 1e-9 && s.deformation < 1e-9, "{}: {s:?}", e.id);
    }
}

fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let t =
        if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

#[test]
fn sampled_bone_distances_match_exact_segment_distances() {
    let manifest = shared_manifest();
    for e in manifest.entries.iter().step_by(10) {
        let model = read_model(&manifest.path_of(e)).unwrap();
        let space = armo_core::Normalization::eval_space(&model.mesh);
        let s = &model.rig.as_ref().unwrap().skeleton;
        let graph = JointGraph { joints: space.apply_all(&s.positions), bones: s.bones().collect() };
        let samples = bone_samples(&graph);
        // Query points: the mesh's vertices in evaluation space.
        for p in space.apply_all(&model.mesh.positions).iter().step_by(7) {
            // Joints no bone touches (roots of a forest) count as zero-length bones (docs/protocol §2.2).
            let lonely =
                (0..graph.joints.len()).filter(|&j| !graph.bones.iter().any(|&(a, b)| a == j || b == j));
            let exact = graph
                .bones
                .iter()
                .copied()
                .chain(lonely.map(|j| (j, j)))
                .map(|(a, b)| segment_distance(*p, graph.joints[a], graph.joints[b]))
                .fold(f32::INFINITY, f32::min);
            let sampled = samples.iter().map(|q| q.distance(*p)).fold(f32::INFINITY, f32::min);
            assert!(
                sampled >= exact - 1e-6 && sampled - exact <= 0.0025 + 1e-6,
                "{}: {sampled} vs {exact}",
                e.id
            );
        }
    }
}
