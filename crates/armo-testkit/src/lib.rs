//! armo-testkit owns what armo's tests share: the location of the real rigged models in
//! `shared/data/rigged` (docs/protocol §6) and small hand-built fixtures.

use std::path::{Path, PathBuf};
use std::process::Command;

use armo_core::{Influence, Mesh, Model, Rig, Skeleton, Skin, Vec3};
use armo_io::manifest::Manifest;

/// `shared/data/rigged` beside the checkout, or `$ARMO_SHARED_RIGGED`. Panics with a clear
/// message when absent: tests that need real data must not pass silently without it.
pub fn shared_rigged_dir() -> PathBuf {
    if let Ok(dir) = std::env::var("ARMO_SHARED_RIGGED") {
        return PathBuf::from(dir);
    }
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = workspace.join("../shared/data/rigged");
    assert!(
        dir.join("manifest.csv").is_file(),
        "shared models not found at {} (set ARMO_SHARED_RIGGED)",
        dir.display()
    );
    dir
}

pub fn shared_manifest() -> Manifest {
    Manifest::read(&shared_rigged_dir()).expect("shared manifest reads")
}

/// A closed axis-aligned box mesh from `lo` to `hi`, outward-facing.
pub fn box_mesh(lo: Vec3, hi: Vec3) -> Mesh {
    let p = |x: bool, y: bool, z: bool| {
        Vec3::new(if x { hi.x } else { lo.x }, if y { hi.y } else { lo.y }, if z { hi.z } else { lo.z })
    };
    let positions: Vec<Vec3> = (0..8).map(|i| p(i & 1 != 0, i & 2 != 0, i & 4 != 0)).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    Mesh::new(positions, triangles)
}

/// A box-section tube along +Y from 0 to `length` with `rings` cross-sections, rigged to a chain of
/// `joints` joints with weights blended linearly between neighbouring joints.
pub fn rigged_tube(length: f32, rings: usize, joints: usize) -> Model {
    let mut mesh = Mesh::default();
    let sides = 8;
    for r in 0..rings {
        let y = length * r as f32 / (rings - 1) as f32;
        for s in 0..sides {
            let a = std::f32::consts::TAU * s as f32 / sides as f32;
            mesh.positions.push(Vec3::new(0.1 * a.cos(), y, 0.1 * a.sin()));
        }
    }
    for r in 0..rings - 1 {
        for s in 0..sides {
            let (a, b) = ((r * sides + s) as u32, (r * sides + (s + 1) % sides) as u32);
            let (c, d) = (a + sides as u32, b + sides as u32);
            mesh.triangles.push([a, c, b]);
            mesh.triangles.push([b, c, d]);
        }
    }
    let skeleton = Skeleton {
        names: (0..joints).map(|j| format!("bone {j}")).collect(),
        positions: (0..joints)
            .map(|j| Vec3::new(0.0, length * j as f32 / (joints - 1) as f32, 0.0))
            .collect(),
        parents: (0..joints).map(|j| j.checked_sub(1)).collect(),
    };
    let influences = mesh
        .positions
        .iter()
        .map(|p| {
            let t = p.y / length * (joints - 1) as f32;
            let j = (t.floor() as usize).min(joints - 2);
            let f = t - j as f32;
            [(j, 1.0 - f), (j + 1, f)]
                .into_iter()
                .filter(|(_, w)| *w > 0.0)
                .map(|(j, w)| Influence { joint: j as u32, weight: w })
                .collect()
        })
        .collect();
    Model { mesh, rig: Some(Rig::new(skeleton, Skin { influences })) }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs tests/js/check_glb.mjs (Khronos gltf-validator + three.js GLTFLoader) on `files`: one
/// JSON report per file (`errors`, `warnings`, `messages`, `skinnedMeshes`, `bones`, `vertices`).
pub fn check_glbs_with_js(files: &[PathBuf]) -> Vec<serde_json::Value> {
    run_check_glb(&[], files)
}

/// [`check_glbs_with_js`] with each report's `motion`: per clip, every bone's world position
/// at five evenly spaced times as three.js plays the clip.
pub fn motion_with_js(files: &[PathBuf]) -> Vec<serde_json::Value> {
    run_check_glb(&["--motion"], files)
}

fn run_check_glb(flags: &[&str], files: &[PathBuf]) -> Vec<serde_json::Value> {
    let js = workspace_root().join("tests/js");
    assert!(
        js.join("node_modules/gltf-validator").is_dir() && js.join("node_modules/three").is_dir(),
        "run `npm ci --prefix tests/js` first (installs gltf-validator and three)"
    );
    let out = Command::new("node")
        .arg(js.join("check_glb.mjs"))
        .args(flags)
        .args(files)
        .output()
        .expect("node runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}
