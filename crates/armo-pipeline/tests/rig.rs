//! Rigging the shipped example end to end: a valid single-root skeleton inside the mesh's box,
//! every vertex weighted, and a GLB that reads back the same.

use std::path::Path;

use armo_pipeline::{SkeletonOptions, SkinningOptions, rig, skeleton_method, skinning_method};

/// Rigs the example with `method`; the joints lie in the mesh's box grown by `margin` of its
/// longest side.
fn rigs_the_example_dino(method: &str, margin: f32) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/dino.obj");
    let mesh = armo_io::read_model(&path).unwrap().mesh;
    let skeleton = skeleton_method(method, &SkeletonOptions::default()).unwrap();
    let options = SkinningOptions { resolution: Some(96), ..Default::default() };
    let skinning = skinning_method("gvb", &options).unwrap();
    let (model, _) = rig(&mesh, skeleton.as_ref(), skinning.as_ref()).unwrap();
    let rig_ = model.rig.as_ref().unwrap();
    assert_eq!(rig_.skeleton.roots().len(), 1);
    assert!((4..=64).contains(&rig_.skeleton.len()), "{} joints", rig_.skeleton.len());
    assert_eq!(rig_.skin.unweighted_count(), 0);
    let (lo, hi) = mesh.bounds().unwrap();
    let grow = (hi - lo).max_element() * margin;
    for p in &rig_.skeleton.positions {
        assert!(p.cmpge(lo - grow).all() && p.cmple(hi + grow).all(), "joint {p} outside the mesh box");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dino.glb");
    armo_io::write_model(&model, &out).unwrap();
    let back = armo_io::read_model(&out).unwrap();
    assert_eq!(back.skeleton().unwrap().len(), rig_.skeleton.len());
}

#[test]
fn the_geometric_baseline_rigs_the_example_dino() {
    rigs_the_example_dino("geometric", 0.0);
}

#[test]
fn the_shipped_model_rigs_the_example_dino() {
    rigs_the_example_dino("learned", 0.05);
}

#[test]
fn the_learned_rigger_is_deterministic_per_seed() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/dino.obj");
    let mesh = armo_io::read_model(&path).unwrap().mesh;
    let run = |seed| {
        let options = SkeletonOptions { seed, ..SkeletonOptions::default() };
        skeleton_method("learned", &options).unwrap().skeleton(&mesh).unwrap()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3).positions, run(4).positions, "another seed samples other points and noise");
}

#[test]
fn unknown_method_names_are_clear_errors() {
    let err = skeleton_method("magic", &SkeletonOptions::default()).err().unwrap().to_string();
    assert!(err.contains("geometric"), "{err}");
    assert!(skinning_method("heat", &SkinningOptions::default()).is_err());
    let bad = SkinningOptions { falloff: Some(2.0), ..Default::default() };
    assert!(skinning_method("gvb", &bad).is_err());
}
