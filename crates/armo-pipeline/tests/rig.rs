//! Rigging the shipped example end to end: a valid single-root skeleton inside the mesh's box,
//! every vertex weighted, and a GLB that reads back the same.

use std::path::Path;

use armo_pipeline::{
    SkeletonOptions, SkinningOptions, learned_method, rig, skeleton_method, skinning_method,
};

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
    // Decoded joints are moved into the mesh's box (up to rounding).
    rigs_the_example_dino("learned", 1e-5);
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
    // Another seed samples other surface points (and noise): a valid skeleton still, though
    // it may quantise to the same tokens.
    assert!(run(4).validate().is_ok());
}

#[test]
fn orientations_rig_the_dino_inside_its_box_and_deterministically() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/dino.obj");
    let mesh = armo_io::read_model(&path).unwrap().mesh;
    let (lo, hi) = mesh.bounds().unwrap();
    let options = SkeletonOptions {
        orientations: armo_skeleton::learned::MAX_ORIENTATIONS,
        ..SkeletonOptions::default()
    };
    let method = skeleton_method("learned", &options).unwrap();
    let skeleton = method.skeleton(&mesh).unwrap();
    assert!(skeleton.validate().is_ok());
    let margin = 1e-4 * (hi - lo).max_element();
    for p in &skeleton.positions {
        assert!(p.cmpge(lo - margin).all() && p.cmple(hi + margin).all(), "{p} outside {lo}..{hi}");
    }
    assert_eq!(method.skeleton(&mesh).unwrap(), skeleton);
}

#[test]
fn unknown_method_names_are_clear_errors() {
    let err = skeleton_method("magic", &SkeletonOptions::default()).err().unwrap().to_string();
    assert!(err.contains("geometric"), "{err}");
    assert!(skinning_method("heat", &SkinningOptions::default()).is_err());
    let bad = SkinningOptions { falloff: Some(2.0), ..Default::default() };
    assert!(skinning_method("gvb", &bad).is_err());
}

#[test]
fn the_learned_rigger_refuses_a_mesh_without_surface() {
    use armo_core::{Mesh, Vec3};
    let method = skeleton_method("learned", &SkeletonOptions::default()).unwrap();
    let points = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![]);
    let flat = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0], vec![[0, 1, 2]]);
    for mesh in [points, flat] {
        let err = method.skeleton(&mesh).unwrap_err().to_string();
        assert!(err.contains("no triangle with an area"), "{err}");
    }
}

#[test]
fn joint_count_bounds_hold_and_bad_options_are_refused() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/dino.obj");
    let mesh = armo_io::read_model(&path).unwrap().mesh;
    let bounded = SkeletonOptions { min_joints: 3, max_joints: Some(6), ..SkeletonOptions::default() };
    let skeleton = skeleton_method("learned", &bounded).unwrap().skeleton(&mesh).unwrap();
    assert!((3..=6).contains(&skeleton.len()), "{} joints", skeleton.len());
    // A joint cost far above any fit score picks the candidate with the fewest joints, so never
    // more than with no cost.
    let joints = |joint_cost: f32| {
        let options = SkeletonOptions { joint_cost, ..SkeletonOptions::default() };
        skeleton_method("learned", &options).unwrap().skeleton(&mesh).unwrap().len()
    };
    assert!(joints(1.0) <= joints(0.0), "{} vs {}", joints(1.0), joints(0.0));
    // Surface points: the model's own count unless asked for another.
    assert_eq!(learned_method(&SkeletonOptions::default()).unwrap().points, 1024);
    let more = SkeletonOptions { points: Some(2048), ..SkeletonOptions::default() };
    assert_eq!(learned_method(&more).unwrap().points, 2048);
    for bad in [
        SkeletonOptions { min_joints: 7, max_joints: Some(6), ..SkeletonOptions::default() },
        SkeletonOptions { max_joints: Some(1000), ..SkeletonOptions::default() },
        SkeletonOptions { candidates: 0, ..SkeletonOptions::default() },
        SkeletonOptions { orientations: 0, ..SkeletonOptions::default() },
        SkeletonOptions { orientations: 6, ..SkeletonOptions::default() },
        SkeletonOptions { clouds: 0, ..SkeletonOptions::default() },
        SkeletonOptions { clouds: armo_skeleton::learned::MAX_CLOUDS + 1, ..SkeletonOptions::default() },
        SkeletonOptions { joint_cost: -0.1, ..SkeletonOptions::default() },
        SkeletonOptions { joint_cost: f32::NAN, ..SkeletonOptions::default() },
        SkeletonOptions { temperature: 0.0, ..SkeletonOptions::default() },
        SkeletonOptions { temperature: f32::NAN, ..SkeletonOptions::default() },
        SkeletonOptions { points: Some(10), ..SkeletonOptions::default() },
        SkeletonOptions { points: Some(1 << 20), ..SkeletonOptions::default() },
        SkeletonOptions { pose_fit: -1.0, ..SkeletonOptions::default() },
        SkeletonOptions { pose_fit: 90.0, ..SkeletonOptions::default() },
        SkeletonOptions { pose_fit: f32::NAN, ..SkeletonOptions::default() },
        SkeletonOptions { geometric_bias: Some(2.0), ..SkeletonOptions::default() },
        SkeletonOptions { geometric_bias: Some(f32::NAN), ..SkeletonOptions::default() },
    ] {
        assert!(skeleton_method("learned", &bad).is_err(), "{bad:?}");
    }
}

#[test]
fn a_model_folder_that_asks_for_too_much_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default");
    for file in ["latent_stats.json", "arae.json", "arae.safetensors", "model.safetensors"] {
        std::fs::copy(shipped.join(file), dir.path().join(file)).unwrap();
    }
    let config = std::fs::read_to_string(shipped.join("config.json")).unwrap();
    let huge = config.replacen("\"points\": 1024", "\"points\": 100000000", 1);
    assert_ne!(huge, config);
    std::fs::write(dir.path().join("config.json"), huge).unwrap();
    let options = SkeletonOptions { model: Some(dir.path().to_path_buf()), ..SkeletonOptions::default() };
    let err = format!("{:#}", skeleton_method("learned", &options).err().unwrap());
    assert!(err.contains("points 100000000 is more than"), "{err}");
}
