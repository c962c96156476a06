//! Hostile files: each problem a probe of the release binary found, rebuilt from a small file
//! made here, with the behaviour armo has now. A file may read only what lies in its own folder,
//! never reaches a panic, cannot make armo build a mesh past its limits, and a multi-file output
//! is written all or nothing.

use std::path::{Path, PathBuf};

use armo_core::{Mesh, Model, Rig, Skeleton, Skin, Vec3};
use armo_io::{IoError, Limits, import, import_with};
use serde_json::{Value, json};

/// Three vertices of one triangle, as little-endian f32.
fn triangle_bytes() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// A glTF document with one triangle whose buffer is `uri`, drawn by `instances` nodes.
fn triangle_gltf(uri: &str, instances: usize) -> Value {
    json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36, "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": (0..instances).map(|_| json!({"mesh": 0})).collect::<Vec<_>>(),
        "scenes": [{"nodes": (0..instances).collect::<Vec<_>>()}]
    })
}

fn write(path: &Path, bytes: &[u8]) -> PathBuf {
    std::fs::write(path, bytes).unwrap();
    path.to_owned()
}

fn write_json(path: &Path, doc: &Value) -> PathBuf {
    write(path, doc.to_string().as_bytes())
}

/// The error text of reading `path`, which must fail and name the file.
fn refused(path: &Path, limits: &Limits) -> String {
    let err = import_with(path, limits).expect_err("must be refused");
    let text = err.to_string();
    assert!(text.contains(&path.display().to_string()), "the error must name the file: {text}");
    text
}

#[test]
fn external_buffers_resolve_only_inside_the_model_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let folder = tmp.path().join("model");
    std::fs::create_dir_all(folder.join("sub dir")).unwrap();
    // A "secret" outside the model's folder, 36 bytes like the buffer the file declares.
    let secret = write(&tmp.path().join("secret.bin"), b"SECRET-SECRET-SECRET-SECRET-SECRET!!");
    write(&folder.join("tri.bin"), &triangle_bytes());
    write(&folder.join("sub dir/tri.bin"), &triangle_bytes());
    std::os::unix::fs::symlink(&secret, folder.join("link.bin")).unwrap();

    // What a model may name: files in its folder, percent-encoded or not.
    for uri in ["tri.bin", "./tri.bin", "sub%20dir/tri.bin", "sub dir/tri.bin"] {
        let path = write_json(&folder.join("ok.gltf"), &triangle_gltf(uri, 1));
        let model = import(&path).unwrap_or_else(|e| panic!("{uri}: {e}")).model;
        assert_eq!(model.mesh.vertex_count(), 3, "{uri}");
    }

    let absolute = secret.display().to_string();
    let escapes = [
        "../secret.bin".to_string(),
        "sub%20dir/../../secret.bin".into(),
        "%2e%2e/secret.bin".into(),
        "..%2Fsecret.bin".into(),
        absolute.clone(),
        format!("file://{absolute}"),
        format!("%2F{}", absolute.trim_start_matches('/')),
        "/etc/passwd".into(),
        "/dev/zero".into(),
        "/proc/self/environ".into(),
        "C:/Windows/win.ini".into(),
        "..\\secret.bin".into(),
        "link.bin".into(),
        "sub%20dir".into(),
        "%FF".into(),
        "missing.bin".into(),
    ];
    for uri in escapes {
        let path = write_json(&folder.join("evil.gltf"), &triangle_gltf(&uri, 1));
        let text = refused(&path, &Limits::DEFAULT);
        assert!(text.contains("buffer 0"), "{uri}: {text}");
        assert!(!text.contains("SECRET") && !text.contains("root:"), "{uri}: the error leaks bytes: {text}");
    }
}

#[test]
fn buffers_and_files_over_the_size_limit_are_refused_before_reading() {
    let tmp = tempfile::tempdir().unwrap();
    // A buffer file larger than its declared 36 bytes (allowed) and than the limit.
    let mut big = triangle_bytes();
    big.resize(2000, 0);
    write(&tmp.path().join("big.bin"), &big);
    let small = Limits { max_file_bytes: 30, ..Limits::DEFAULT };
    let external = write_json(&tmp.path().join("external.gltf"), &triangle_gltf("big.bin", 1));
    assert!(std::fs::metadata(&external).unwrap().len() < 700);
    assert!(refused(&external, &Limits { max_file_bytes: 700, ..small }).contains("limit of 700"));
    // All buffers share the budget: two different 2000-byte files under a 3000-byte cap.
    std::fs::copy(tmp.path().join("big.bin"), tmp.path().join("big2.bin")).unwrap();
    let mut two = triangle_gltf("big.bin", 1);
    two["buffers"] = json!([{"byteLength": 36, "uri": "big.bin"}, {"byteLength": 36, "uri": "big2.bin"}]);
    let two = write_json(&tmp.path().join("two.gltf"), &two);
    assert!(refused(&two, &Limits { max_file_bytes: 3000, ..small }).contains("share a budget"));
    // The same file named many times is read once.
    let mut same = triangle_gltf("big.bin", 1);
    same["buffers"] = json!((0..16).map(|_| json!({"byteLength": 36, "uri": "big.bin"})).collect::<Vec<_>>());
    let same = write_json(&tmp.path().join("same.gltf"), &same);
    assert!(import_with(&same, &Limits { max_file_bytes: 3000, ..small }).is_ok());
    // The model file itself.
    assert!(refused(&external, &small).contains("limit of 30"));
    // Something that is not a regular file, named as the model.
    std::fs::create_dir(tmp.path().join("folder.glb")).unwrap();
    assert!(refused(&tmp.path().join("folder.glb"), &Limits::DEFAULT).contains("not a regular file"));
}

#[test]
fn tiny_files_that_panicked_inside_the_gltf_crates_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let mut stride = triangle_gltf("tri.bin", 1);
    stride["bufferViews"][0]["byteStride"] = json!(4);
    let mut count_zero = triangle_gltf("tri.bin", 1);
    count_zero["accessors"].as_array_mut().unwrap().push(json!({
        "bufferView": 0, "componentType": 5123, "count": 0, "type": "SCALAR"
    }));
    count_zero["meshes"][0]["primitives"][0]["indices"] = json!(1);
    write(&tmp.path().join("tri.bin"), &triangle_bytes());
    let cases = [
        (json!({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "%FF"}]}), "UTF-8"),
        (
            json!({"asset": {"version": "2.0"},
                   "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]}),
            "names accessor 0",
        ),
        (count_zero, "count of 0"),
        (stride, "stride"),
    ];
    for (doc, expected) in cases {
        let path = write_json(&tmp.path().join("tiny.gltf"), &doc);
        let text = refused(&path, &Limits::DEFAULT);
        assert!(text.contains(expected), "{text} should mention {expected:?}");
    }
}

#[test]
fn instancing_past_the_mesh_budget_is_refused_before_decoding() {
    let tmp = tempfile::tempdir().unwrap();
    write(&tmp.path().join("tri.bin"), &triangle_bytes());
    let path = write_json(&tmp.path().join("many.gltf"), &triangle_gltf("tri.bin", 50));
    assert_eq!(import(&path).unwrap().model.mesh.vertex_count(), 150);
    let text = refused(&path, &Limits { max_vertices: 100, ..Limits::DEFAULT });
    assert!(text.contains("150 vertices") && text.contains("--max-vertices"), "{text}");
    let text = refused(&path, &Limits { max_triangles: 49, ..Limits::DEFAULT });
    assert!(text.contains("50 triangles"), "{text}");
    // The same budget holds for OBJ, where one long face line makes many triangles.
    let fan: String = (1..=40).map(|i| format!(" {i}")).collect();
    let verts: String = (0..40).map(|i| format!("v {i} {} 0\n", i % 2)).collect();
    let obj = write(&tmp.path().join("fan.obj"), format!("{verts}f{fan}\n").as_bytes());
    assert!(refused(&obj, &Limits { max_triangles: 30, ..Limits::DEFAULT }).contains("38 triangles"));
}

#[test]
fn a_deep_node_chain_reads_with_the_right_placement() {
    // 100,000 nested nodes, each moving 1/1024 along x (exact in f32): the old reader walked
    // every node's ancestors (quadratic, 45 s); placement must still compose the whole chain.
    let depth = 100_000;
    let mut doc = triangle_gltf("tri.bin", 1);
    let nodes: Vec<Value> = (0..depth)
        .map(|i| {
            let mut node = json!({"translation": [1.0 / 1024.0, 0.0, 0.0]});
            if i + 1 < depth {
                node["children"] = json!([i + 1]);
            } else {
                node["mesh"] = json!(0);
            }
            node
        })
        .collect();
    doc["nodes"] = json!(nodes);
    doc["scenes"] = json!([{"nodes": [0]}]);
    let tmp = tempfile::tempdir().unwrap();
    write(&tmp.path().join("tri.bin"), &triangle_bytes());
    let model = import(&write_json(&tmp.path().join("deep.gltf"), &doc)).unwrap().model;
    assert_eq!(model.mesh.positions[0], Vec3::new(depth as f32 / 1024.0, 0.0, 0.0));

    // A cycle is still found.
    doc["nodes"][depth - 1]["children"] = json!([0]);
    let path = write_json(&tmp.path().join("cycle.gltf"), &doc);
    assert!(refused(&path, &Limits::DEFAULT).contains("cycle"));
}

fn two_joint_rig(vertices: usize) -> Rig {
    let skeleton = Skeleton {
        names: vec!["a".into(), "b".into()],
        positions: vec![Vec3::ZERO, Vec3::Y],
        parents: vec![None, Some(0)],
    };
    let mut skin = Skin::unweighted(vertices);
    for list in &mut skin.influences {
        list.push(armo_core::Influence { joint: 0, weight: 1.0 });
    }
    Rig::new(skeleton, skin)
}

fn triangle_model() -> Model {
    let mesh = Mesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
    Model { mesh, rig: Some(two_joint_rig(3)) }
}

#[test]
fn rignet_output_is_written_all_or_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let rig = tmp.path().join("x_rig.txt");
    let mesh = tmp.path().join("x.obj");
    assert_eq!(armo_io::output_paths(&rig).unwrap(), vec![rig.clone(), mesh.clone()]);

    // The rig's own path cannot be written (a folder holds it): the mesh beside it, which the
    // old writer replaced first, must come through unchanged.
    write(&mesh, b"v 0 0 0\n# the user's own mesh\n");
    std::fs::create_dir(&rig).unwrap();
    std::fs::write(rig.join("blocker"), b"").unwrap();
    assert!(armo_io::write_model(&triangle_model(), &rig).is_err());
    assert_eq!(std::fs::read(&mesh).unwrap(), b"v 0 0 0\n# the user's own mesh\n");
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".armo-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind: {leftovers:?}");

    // With nothing in the way both files are written and read back.
    std::fs::remove_dir_all(&rig).unwrap();
    armo_io::write_model(&triangle_model(), &rig).unwrap();
    let back = import(&rig).unwrap().model;
    assert_eq!(back.mesh.vertex_count(), 3);
    assert_eq!(back.skeleton().unwrap().len(), 2);
}

#[test]
fn rignet_weights_too_large_to_add_are_named_as_such() {
    let tmp = tempfile::tempdir().unwrap();
    write(&tmp.path().join("m.obj"), b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let path = write(
        &tmp.path().join("m.txt"),
        b"joints a 0 0 0\njoints b 0 1 0\nroot a\nhier a b\nskin 0 a 3e38 b 3e38\n",
    );
    let text = refused(&path, &Limits::DEFAULT);
    assert!(text.contains("more than a float holds"), "{text}");
}

#[test]
fn more_joints_than_gltf_indexes_is_a_write_error() {
    let count: usize = 70_000;
    let skeleton = Skeleton {
        names: (0..count).map(|j| format!("j{j}")).collect(),
        positions: (0..count).map(|j| Vec3::new(0.0, j as f32 * 1e-4, 0.0)).collect(),
        parents: (0..count).map(|j| j.checked_sub(1)).collect(),
    };
    let mut model = triangle_model();
    model.rig.as_mut().unwrap().skeleton = skeleton;
    let tmp = tempfile::tempdir().unwrap();
    let err = armo_io::write_model(&model, &tmp.path().join("big.glb")).unwrap_err();
    assert!(matches!(err, IoError::Write { .. }), "{err}");
    assert!(
        err.to_string().contains("cannot write GLB") && err.to_string().contains("70000 joints"),
        "{err}"
    );
}

#[test]
fn a_mesh_without_triangles_is_not_written_as_an_invalid_glb() {
    // glTF has no empty index accessor; the writer once wrote one (found by the obj fuzzer),
    // and the file failed to read back.
    let mut model = triangle_model();
    model.mesh.triangles.clear();
    let tmp = tempfile::tempdir().unwrap();
    let err = armo_io::write_model(&model, &tmp.path().join("points.glb")).unwrap_err();
    assert!(err.to_string().contains("no triangles"), "{err}");
    assert!(!tmp.path().join("points.glb").exists());
}

#[test]
fn stale_temporary_files_of_dead_processes_are_removed() {
    let tmp = tempfile::tempdir().unwrap();
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    let stale = |name: &str| {
        let path = write(&tmp.path().join(name), b"half a file");
        std::fs::File::options().write(true).open(&path).unwrap().set_modified(old).unwrap();
        path
    };
    // No process has id 4,000,000,000 (above Linux's pid_max); ours does.
    let dead = stale(".armo-4000000000-abc123.tmp");
    let ours = stale(&format!(".armo-{}-abc123.tmp", std::process::id()));
    let unrelated = stale("notes.tmp");
    armo_io::write_atomic(&tmp.path().join("out.txt"), |w| w.write_all(b"done")).unwrap();
    assert!(!dead.exists(), "a dead process's temporary file stays");
    assert!(ours.exists() && unrelated.exists());

    // A failed fill leaves no temporary file.
    let failed = armo_io::write_atomic(&tmp.path().join("fail.txt"), |_| Err(std::io::Error::other("no")));
    assert!(failed.is_err() && !tmp.path().join("fail.txt").exists());
    let temporaries = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".armo-"))
        .count();
    assert_eq!(temporaries, 1, "only our own (live) stale file remains");
}
