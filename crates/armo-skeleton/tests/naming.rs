//! Joint names of armo-made skeletons: sides from the mesh's symmetry, kinds from the tree.

use armo_skeleton::naming::name_joints;
use armo_synth::{Category, SynthConfig, generate};

#[test]
fn a_symmetric_generated_humanoid_gets_matching_left_and_right_names() {
    let config = SynthConfig::dense_smooth();
    let sample = generate(Category::SimpleCharacter, 3, &config);
    let mut skeleton = sample.model.rig.as_ref().unwrap().skeleton.clone();
    name_joints(&mut skeleton, &sample.model.mesh);
    let names = &skeleton.names;
    let lefts: Vec<&String> = names.iter().filter(|n| n.ends_with(".L")).collect();
    assert!(lefts.len() >= 4, "arms and legs are paired: {names:?}");
    assert_eq!(lefts.len(), names.iter().filter(|n| n.ends_with(".R")).count(), "{names:?}");
    for left in lefts {
        let right = format!("{}.R", left.trim_end_matches(".L"));
        let (l, r) = (names.iter().position(|n| n == left).unwrap(), names.iter().position(|n| n == &right));
        let r = r.unwrap_or_else(|| panic!("{left} has no {right}: {names:?}"));
        // Mirror partners: same height and depth, opposite sides of the centre (glTF's left is +X).
        let (pl, pr) = (skeleton.positions[l], skeleton.positions[r]);
        assert!((pl.y - pr.y).abs() < 0.05 && (pl.z - pr.z).abs() < 0.05, "{left} {pl} vs {right} {pr}");
        assert!(pl.x > pr.x, "{left} lies on the left (+X)");
    }
    assert!(
        names.iter().any(|n| n.starts_with("leg")) && names.iter().any(|n| n.starts_with("arm")),
        "{names:?}"
    );
    assert_eq!(names.iter().filter(|n| *n == "root").count(), 1);
    let unique: std::collections::HashSet<&String> = names.iter().collect();
    assert_eq!(unique.len(), names.len(), "names are unique: {names:?}");
}

#[test]
fn an_asymmetric_mesh_gets_no_sides() {
    // A generated humanoid with its mesh pushed out of balance: no mirror plane, no suffixes.
    let config = SynthConfig::dense_smooth();
    let mut sample = generate(Category::SimpleCharacter, 3, &config);
    for p in &mut sample.model.mesh.positions {
        if p.x > 0.0 {
            p.x *= 1.6;
            p.z += 0.3 * p.y;
        }
    }
    let mut skeleton = sample.model.rig.as_ref().unwrap().skeleton.clone();
    name_joints(&mut skeleton, &sample.model.mesh);
    assert!(skeleton.names.iter().all(|n| !n.ends_with(".L") && !n.ends_with(".R")), "{:?}", skeleton.names);
}
