//! Any bytes read as glTF or GLB, in a folder with real files and a link out of it, give a valid
//! model or an error (never a panic, never a byte from outside the folder), and a model armo
//! accepts writes as GLB and reads back.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let extension = if data.starts_with(b"glTF") { "glb" } else { "gltf" };
    if let Ok(model) = common::import_as(extension, data) {
        common::check_round_trip(&model);
    }
});
