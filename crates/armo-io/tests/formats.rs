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

/// A 1×1 white PNG.
const PNG: [u8; 68] = [
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
    0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0x1f, 0x15, 0xc4, 0x89, 0x00,
    0x00, 0x00, 0x0b, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0x0f, 0x04, 0x00, 0x09, 0xfb, 0x03,
    0xfd, 0xfb, 0x5e, 0x6b, 0x2b, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
];

#[test]
fn obj_keeps_its_uvs_normals_and_textured_materials_into_glb() {
    let dir = tempfile::tempdir().unwrap();
    // Two quads sharing an edge, with a UV seam along it: vertices 2 and 3 are used with two
    // texture coordinates each. The first quad is textured, the second plain red.
    std::fs::write(
        dir.path().join("quad.obj"),
        "mtllib quad.mtl\nmtllib ../outside.mtl\n\
         v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\nvn 0 0 1\n\
         usemtl wood\nf 1/1/1 2/2/1 3/3/1 4/4/1\nusemtl paint\nf 2/5/1 5/5/1 6/5/1 3/5/1\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("quad.mtl"),
        "newmtl wood\nKd 1 1 1\nmap_Kd -s 1 1 1 wood.png\nnewmtl paint\nKd 1 0 0\nd 0.5\n",
    )
    .unwrap();
    std::fs::write(dir.path().join("wood.png"), PNG).unwrap();
    let imported = armo_io::import(&dir.path().join("quad.obj")).unwrap();
    assert!(imported.warnings.iter().any(|w| w.contains("outside.mtl")), "{:?}", imported.warnings);
    let mesh = &imported.model.mesh;
    // The file's six vertices keep their indices; the seam adds two copies after them.
    assert_eq!(mesh.vertex_count(), 8);
    let file =
        [[0., 0.], [1., 0.], [1., 1.], [0., 1.], [2., 0.], [2., 1.]].map(|[x, y]| Vec3::new(x, y, 0.0));
    assert_eq!(&mesh.positions[..6], &file[..]);
    assert_eq!(mesh.positions[6], file[1]);
    assert_eq!(mesh.uvs.len(), 1);
    assert_eq!(mesh.uvs[0][2], armo_core::Vec2::new(1.0, 0.0), "v flipped to glTF's top-left origin");
    assert_eq!(mesh.groups.len(), 2);
    let looks = mesh.appearance.as_ref().unwrap();
    assert_eq!(looks.images.len(), 1);
    assert_eq!(
        looks.materials[1]["pbrMetallicRoughness"]["baseColorFactor"],
        serde_json::json!([1.0, 0.0, 0.0, 0.5])
    );
    let glb = dir.path().join("quad.glb");
    write_model(&imported.model, &glb).unwrap();
    let report = &armo_testkit::check_glbs_with_js(&[glb])[0];
    assert_eq!(report["errors"], 0, "{report}");
    assert_eq!(report["primitives"], 2);
    assert_eq!(report["texturedPrimitives"], 1);
    assert_eq!(report["materials"], serde_json::json!(["paint", "wood"]));
}
