//! Any bytes read as a .obj file give a valid model or an error (never a panic), and a model
//! armo accepts writes as GLB and reads back.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = common::import_as("obj", data) {
        common::check_round_trip(&model);
    }
});
