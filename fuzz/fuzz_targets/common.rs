//! What every fuzz target shares: small limits (so a run's memory stays bounded) and a scratch
//! folder per process, laid out as a hostile model's folder would be.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub const LIMITS: armo_io::Limits =
    armo_io::Limits { max_file_bytes: 1 << 20, max_vertices: 200_000, max_triangles: 400_000 };

/// A folder holding `tri.bin` (one triangle of f32 positions), `sub/tri.bin`, and `link.bin`,
/// a symbolic link to a file outside it, so URIs that the fuzzer makes up reach real files.
pub fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("armo-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let tri: Vec<u8> =
            [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect();
        std::fs::write(dir.join("tri.bin"), &tri).unwrap();
        std::fs::write(dir.join("sub/tri.bin"), &tri).unwrap();
        std::fs::write(std::env::temp_dir().join("armo-fuzz-outside.bin"), b"outside the model folder")
            .unwrap();
        let _ = std::os::unix::fs::symlink(
            std::env::temp_dir().join("armo-fuzz-outside.bin"),
            dir.join("link.bin"),
        );
        dir
    })
}

/// Writes `data` as `scratch()/input.<extension>` and imports it: a valid model or an error.
pub fn import_as(extension: &str, data: &[u8]) -> Result<armo_core::Model, armo_io::IoError> {
    let path = scratch().join(format!("input.{extension}"));
    std::fs::write(&path, data).unwrap();
    armo_io::import_with(&path, &LIMITS).map(|i| i.model)
}

/// A model armo accepted must be one it can write as GLB and read back.
pub fn check_round_trip(model: &armo_core::Model) {
    model.validate().expect("import returns valid models");
    // What GLB cannot hold (and `glb_bytes` says so): no triangles, more than 65,535 joints.
    if model.mesh.triangles.is_empty() || model.skeleton().is_some_and(|s| s.len() > u16::MAX as usize) {
        assert!(armo_io::glb_bytes(model, &armo_io::GlbOptions::default()).is_err());
        return;
    }
    let glb =
        armo_io::glb_bytes(model, &armo_io::GlbOptions::default()).expect("a valid model writes as GLB");
    let back =
        armo_io::gltf_from_bytes(&glb, None, &armo_io::Limits::DEFAULT).expect("armo reads its own GLB");
    assert_eq!(back.model.mesh.vertex_count(), model.mesh.vertex_count());
}
