//! Readers for the formats the shared models do not cover: FBX (a hand-written ASCII rig),
//! PLY and STL (small files written here), OBJ vertex order.

use std::path::Path;

use armo_core::Vec3;
use armo_io::{read_model, write_model};

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

#[test]
fn fbx_rig_reads_with_bones_and_cluster_weights() {
    let model = read_model(&data("two_bones.fbx")).unwrap();
    assert_eq!(model.mesh.vertex_count(), 6);
    assert_eq!(model.mesh.triangles.len(), 4);
    let rig = model.rig.as_ref().unwrap();
    assert_eq!(rig.skeleton.names, ["lower", "upper"]);
    assert_eq!(rig.skeleton.parents, [None, Some(0)]);
    assert!(rig.skeleton.positions[1].distance(Vec3::Y) < 1e-6);
    assert_eq!(model.mesh.positions[5], Vec3::new(1.0, 2.0, 0.0));
    assert!((rig.skin.weight(2, 0) - 0.5).abs() < 1e-6 && (rig.skin.weight(2, 1) - 0.5).abs() < 1e-6);
    assert_eq!(rig.skin.weight(0, 0), 1.0);
    assert_eq!(rig.skin.weight(5, 1), 1.0);
    // And it converts to a GLB that reads back the same.
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("two_bones.glb");
    write_model(&model, &glb).unwrap();
    assert_eq!(read_model(&glb).unwrap().rig.unwrap().skeleton.parents, [None, Some(0)]);
}

#[test]
fn ply_and_stl_meshes_read() {
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("quad.ply");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n",
    )
    .unwrap();
    let model = read_model(&ply).unwrap();
    assert_eq!(model.mesh.vertex_count(), 4);
    assert_eq!(model.mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);

    let stl = dir.path().join("tri.stl");
    std::fs::write(
        &stl,
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
    )
    .unwrap();
    let model = read_model(&stl).unwrap();
    assert_eq!((model.mesh.vertex_count(), model.mesh.triangles.len()), (3, 1));

    let bad = dir.path().join("bad.ply");
    std::fs::write(&bad, "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n")
        .unwrap();
    assert!(read_model(&bad).unwrap_err().to_string().contains("bad.ply"));
}

#[test]
fn obj_keeps_file_vertex_order_and_unused_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("m.obj");
    // Vertex 4 is unused; faces reference vertices out of order and with v/vt/vn syntax.
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 9 9 9\nf 3/1/1 2/2/2 1/3/3\nf -2 -4 -3\n")
        .unwrap();
    let model = read_model(&obj).unwrap();
    assert_eq!(model.mesh.vertex_count(), 5);
    assert_eq!(model.mesh.positions[4], Vec3::splat(9.0));
    assert_eq!(model.mesh.triangles, vec![[2, 1, 0], [3, 1, 2]]);
}
