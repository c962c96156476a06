//! Any bytes read as a .stl file give a valid model or an error (never a panic), and a model
//! armo accepts writes as GLB and reads back.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = common::import_as("stl", data) {
        common::check_round_trip(&model);
    }
});
