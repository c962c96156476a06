//! Rigging the shipped example end to end: a valid single-root skeleton inside the mesh's box,
//! every vertex weighted, and a GLB that reads back the same.

use std::path::Path;

use armo_pipeline::{SkinningOptions, rig, skeleton_method, skinning_method};

#[test]
fn rigs_the_example_dino() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/dino.obj");
    let mesh = armo_io::read_model(&path).unwrap().mesh;
    let skeleton = skeleton_method("geometric").unwrap();
    let options = SkinningOptions { resolution: Some(96), ..Default::default() };
    let skinning = skinning_method("gvb", &options).unwrap();
    let model = rig(&mesh, skeleton.as_ref(), skinning.as_ref()).unwrap();
    let rig_ = model.rig.as_ref().unwrap();
    assert_eq!(rig_.skeleton.roots().len(), 1);
    assert!((4..=48).contains(&rig_.skeleton.len()), "{} joints", rig_.skeleton.len());
    assert_eq!(rig_.skin.unweighted_count(), 0);
    let (lo, hi) = mesh.bounds().unwrap();
    for p in &rig_.skeleton.positions {
        assert!(p.cmpge(lo).all() && p.cmple(hi).all(), "joint {p} outside the mesh box");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dino.glb");
    armo_io::write_model(&model, &out).unwrap();
    let back = armo_io::read_model(&out).unwrap();
    assert_eq!(back.skeleton().unwrap().len(), rig_.skeleton.len());
}

#[test]
fn unknown_method_names_are_clear_errors() {
    let err = skeleton_method("magic").err().unwrap().to_string();
    assert!(err.contains("geometric"), "{err}");
    assert!(skinning_method("heat", &SkinningOptions::default()).is_err());
    let bad = SkinningOptions { falloff: Some(2.0), ..Default::default() };
    assert!(skinning_method("gvb", &bad).is_err());
}
