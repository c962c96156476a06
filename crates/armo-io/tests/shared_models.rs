//! Every real model in shared/data/rigged imports with the manifest's counts and survives
//! export → import (GLB and RigNet txt); exported GLBs pass Khronos gltf-validator and load in
//! three.js with one SkinnedMesh and the right bone count.

use std::path::PathBuf;

use armo_core::{MAX_GLTF_INFLUENCES, Model};
use armo_io::{read_model, write_model};
use armo_testkit::{check_glbs_with_js, motion_with_js, shared_manifest};

fn load_all() -> Vec<(String, Model)> {
    let manifest = shared_manifest();
    assert!(manifest.entries.len() >= 200, "expected the full shared set");
    manifest
        .entries
        .iter()
        .map(|e| {
            let model = read_model(&manifest.path_of(e)).unwrap_or_else(|err| panic!("{err}"));
            (e.id.clone(), model)
        })
        .collect()
}

#[test]
fn every_shared_model_imports_with_manifest_counts() {
    let manifest = shared_manifest();
    for e in &manifest.entries {
        let model = read_model(&manifest.path_of(e)).unwrap_or_else(|err| panic!("{err}"));
        assert_eq!(model.mesh.vertex_count(), e.vertices, "{}: vertices", e.id);
        assert_eq!(model.mesh.triangles.len(), e.triangles, "{}: triangles", e.id);
        assert_eq!(model.skeleton().map_or(0, |s| s.len()), e.joints, "{}: joints", e.id);
    }
}

/// Compares `back` with `original`: same topology, joints within 1e-5 of the bbox diagonal,
/// weights (top four, renormalised, as GLB stores them) within 1e-4.
fn assert_same_rig(id: &str, original: &Model, back: &Model) {
    assert_eq!(back.mesh.vertex_count(), original.mesh.vertex_count(), "{id}");
    assert_eq!(back.mesh.triangles, original.mesh.triangles, "{id}");
    let (lo, hi) = original.mesh.bounds().unwrap();
    let size = (hi - lo).length();
    let (a, b) = (original.rig.as_ref().unwrap(), back.rig.as_ref().unwrap());
    assert_eq!(a.skeleton.parents, b.skeleton.parents, "{id}: hierarchy");
    for (j, (p, q)) in a.skeleton.positions.iter().zip(&b.skeleton.positions).enumerate() {
        assert!(p.distance(*q) <= 1e-5 * size, "{id}: joint {j} moved {}", p.distance(*q) / size);
    }
    for (p, q) in original.mesh.positions.iter().zip(&back.mesh.positions) {
        assert!(p.distance(*q) <= 1e-5 * size, "{id}: vertex moved");
    }
    let expected = a.skin.top_k(MAX_GLTF_INFLUENCES);
    for v in 0..original.mesh.vertex_count() {
        for joint in 0..a.skeleton.len() as u32 {
            let (w, w2) = (expected.weight(v, joint), b.skin.weight(v, joint));
            assert!((w - w2).abs() <= 1e-4, "{id}: vertex {v} joint {joint}: {w} vs {w2}");
        }
    }
}

#[test]
fn glb_and_rignet_round_trips_preserve_the_rig() {
    let dir = tempfile::tempdir().unwrap();
    for (id, model) in load_all() {
        let name = id.replace('/', "_");
        let glb = dir.path().join(format!("{name}.glb"));
        write_model(&model, &glb).unwrap();
        assert_same_rig(&id, &model, &read_model(&glb).unwrap());

        let txt = dir.path().join(format!("{name}_rig.txt"));
        write_model(&model, &txt).unwrap();
        let back = read_model(&txt).unwrap();
        let single = model.skeleton().unwrap().with_single_root();
        assert_eq!(back.skeleton().unwrap().parents, single.parents, "{id}: RigNet hierarchy");
        let (lo, hi) = model.mesh.bounds().unwrap();
        for (p, q) in single.positions.iter().zip(&back.skeleton().unwrap().positions) {
            assert!(p.distance(*q) <= 1e-5 * (hi - lo).length(), "{id}: RigNet joint");
        }
        let (a, b) = (&model.rig.as_ref().unwrap().skin, &back.rig.as_ref().unwrap().skin);
        for v in 0..model.mesh.vertex_count() {
            for i in &a.influences[v] {
                assert!((b.weight(v, i.joint) - i.weight).abs() <= 1e-4, "{id}: RigNet weight");
            }
        }
    }
}

#[test]
fn exported_glbs_pass_gltf_validator_and_load_in_three_js() {
    let dir = tempfile::tempdir().unwrap();
    let models = load_all();
    let files: Vec<PathBuf> = models
        .iter()
        .map(|(id, model)| {
            let path = dir.path().join(format!("{}.glb", id.replace('/', "_")));
            write_model(model, &path).unwrap();
            path
        })
        .collect();
    let reports = check_glbs_with_js(&files);
    assert_eq!(reports.len(), models.len());
    // What the sources look like in three.js, to compare the looks with.
    let manifest = shared_manifest();
    let sources: Vec<PathBuf> = manifest.entries.iter().map(|e| manifest.path_of(e)).collect();
    let source_reports = check_glbs_with_js(&sources);
    let mut textured = 0;
    for (((id, model), report), source) in models.iter().zip(&reports).zip(&source_reports) {
        // Materials, textures and UVs survive: every source primitive's material is there, as
        // many primitives are textured, and at least as many carry UVs (the primitives share
        // one vertex set, so one without UVs in the source gets zeros).
        assert_eq!(report["materials"], source["materials"], "{id}: materials");
        assert_eq!(report["texturedPrimitives"], source["texturedPrimitives"], "{id}: textures");
        assert!(report["uvPrimitives"].as_u64() >= source["uvPrimitives"].as_u64(), "{id}: UVs");
        textured += (source["texturedPrimitives"].as_u64().unwrap() > 0) as usize;
        assert_eq!(report["errors"], 0, "{id}: {}", report["messages"]);
        assert_eq!(report["skinnedMeshes"], 1, "{id}: {report}");
        assert_eq!(report["bones"], model.skeleton().unwrap().len(), "{id}");
        assert_eq!(report["vertices"], model.mesh.vertex_count(), "{id}");
        // In the bind pose three.js puts every vertex where it is stored, and each joint's +Y
        // points at its main child (what Blender's importer reads as the bone's direction).
        assert!(report["restError"].as_f64().unwrap() < 1e-4, "{id}: {report}");
        assert!(report["boneAxisError"].as_f64().unwrap() < 1e-3, "{id}: {report}");
    }
    assert!(textured >= 2, "the shared set has textured models (khronos_fox, godot_robot)");
}

#[test]
fn converted_glbs_keep_every_animation_and_its_motion() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = shared_manifest();
    let (mut sources, mut outputs, mut sizes) = (Vec::new(), Vec::new(), Vec::new());
    for e in &manifest.entries {
        let model = read_model(&manifest.path_of(e)).unwrap();
        if model.rig.as_ref().is_none_or(|r| r.animations.is_empty()) {
            continue;
        }
        let path = dir.path().join(format!("{}.glb", e.id.replace('/', "_")));
        write_model(&model, &path).unwrap();
        let (lo, hi) = model.mesh.bounds().unwrap();
        sources.push(manifest.path_of(e));
        outputs.push(path);
        sizes.push((e.id.clone(), (hi - lo).length() as f64));
    }
    assert!(sources.len() >= 100, "{} animated shared models", sources.len());
    let (before, after) = (motion_with_js(&sources), motion_with_js(&outputs));
    for (((id, size), source), written) in sizes.iter().zip(&before).zip(&after) {
        assert_eq!(written["errors"], 0, "{id}: {}", written["messages"]);
        let names = |r: &serde_json::Value| -> Vec<String> {
            r["clips"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap().to_owned()).collect()
        };
        assert_eq!(names(written), names(source), "{id}: clips");
        // Every bone of the written file, at every sampled time of every clip, is where the
        // source's bone of that name is.
        let (mut worst, mut compared) = (0.0f64, 0usize);
        for (clip, frames) in source["motion"].as_object().unwrap() {
            for (k, frame) in frames.as_array().unwrap().iter().enumerate() {
                let ours = &written["motion"][clip][k];
                for (bone, p) in frame.as_object().unwrap() {
                    let Some(q) = ours.get(bone) else { continue };
                    let d: f64 =
                        (0..3).map(|i| (p[i].as_f64().unwrap() - q[i].as_f64().unwrap()).powi(2)).sum();
                    worst = worst.max(d.sqrt() / size);
                    compared += 1;
                }
            }
        }
        assert!(compared > 0, "{id}: no bone compared");
        assert!(worst < 1e-3, "{id}: a bone strays {worst} of the model's size from the source's motion");
    }
}
