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

/// `dino_swing.fbx` and `dino_swing.glb` are one Blender 5 scene (the CC0 example dino,
/// decimated, a checker texture, two materials, a 24-frame clip) exported both ways by
/// tests/blender/make_fbx_fixture.py; the FBX must read as the glTF does.
#[test]
fn fbx_keeps_uvs_materials_textures_and_animation_as_its_gltf_twin() {
    let fbx = read_model(&data("dino_swing.fbx")).unwrap();
    let gltf = read_model(&data("dino_swing.glb")).unwrap();
    // Looks: the same materials (by name), the texture image, UVs at every position.
    let names = |m: &armo_core::Model| -> Vec<String> {
        let mut n: Vec<String> = m
            .mesh
            .appearance
            .as_ref()
            .unwrap()
            .materials
            .iter()
            .map(|v| v["name"].as_str().unwrap().to_owned())
            .collect();
        n.sort();
        n
    };
    assert_eq!(names(&fbx), names(&gltf));
    let looks = fbx.mesh.appearance.as_ref().unwrap();
    assert_eq!(looks.images.len(), 1);
    assert_eq!(looks.images[0].bytes, gltf.mesh.appearance.as_ref().unwrap().images[0].bytes);
    let skin = looks.materials.iter().find(|m| m["name"] == "dino_skin").unwrap();
    assert!(skin["pbrMetallicRoughness"]["baseColorTexture"]["index"].is_number(), "{skin}");
    assert_eq!(fbx.mesh.groups.len(), 2);
    let uv_at = |m: &armo_core::Model| -> std::collections::HashMap<[i32; 3], Vec<armo_core::Vec2>> {
        let mut at = std::collections::HashMap::new();
        for (p, uv) in m.mesh.positions.iter().zip(&m.mesh.uvs[0]) {
            at.entry((*p * 1000.0).round().as_ivec3().to_array()).or_insert_with(Vec::new).push(*uv);
        }
        at
    };
    let (a, b) = (uv_at(&fbx), uv_at(&gltf));
    assert_eq!(a.len(), b.len());
    for (p, uvs) in &a {
        for uv in uvs {
            assert!(b[p].iter().any(|w| w.distance(*uv) < 1e-4), "uv {uv} at {p:?}: {:?}", b[p]);
        }
    }
    // Motion: at every frame of the scene (24 a second) the clip holds every joint where the
    // glTF's does. (Blender's glTF export starts its clip at frame 0, the FBX stack at frame 1;
    // between frames the two formats interpolate differently, FBX curves against glTF's linear
    // channels.)
    let (fr, gr) = (fbx.rig.as_ref().unwrap(), gltf.rig.as_ref().unwrap());
    let (fc, gc) = (&fr.animations[0], &gr.animations[0]);
    assert_eq!(fr.animations.len(), 1);
    let size = 1.0 / armo_core::Normalization::eval_space(&gltf.mesh).scale;
    let mut compared = 0;
    let frame = 1.0 / 24.0;
    for (f, t) in fc.times.iter().enumerate() {
        if ((t / frame).round() - t / frame).abs() > 1e-3 {
            continue;
        }
        let Some(g) = gc.times.iter().position(|u| (u - t - frame).abs() < 1e-4) else { continue };
        let fj = armo_core::lbs::posed_skeleton(&fr.skeleton, &fc.poses[f]);
        let gj = armo_core::lbs::posed_skeleton(&gr.skeleton, &gc.poses[g]);
        for (name, p) in fj.names.iter().zip(&fj.positions) {
            let k = gj.names.iter().position(|n| n == name).unwrap();
            assert!(p.distance(gj.positions[k]) < 1e-3 * size, "{name} at {t} s: {p} vs {}", gj.positions[k]);
        }
        compared += 1;
    }
    assert_eq!(compared, 24, "every frame of the scene compared");
}
