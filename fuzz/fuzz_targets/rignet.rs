//! Any text read as a RigNet rig (beside a fixed mesh) gives a valid model or an error, never a
//! panic; a rig armo accepts survives writing as RigNet text and parsing again.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mesh = common::scratch().join("input.obj");
    if !mesh.exists() {
        let verts: String = (0..64).map(|i| format!("v {} {} 0\n", i % 8, i / 8)).collect();
        std::fs::write(&mesh, format!("{verts}f 1 2 9\n")).unwrap();
    }
    if let Ok(model) = common::import_as("txt", data) {
        common::check_round_trip(&model);
        let text = armo_io::rig_text(model.rig.as_ref().expect("a rig file gives a rig"));
        let mut warnings = Vec::new();
        armo_io::parse_rig(&text, model.mesh.vertex_count(), &mut warnings)
            .expect("armo reads its own rig text");
    }
});
