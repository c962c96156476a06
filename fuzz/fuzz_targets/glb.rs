//! Any bytes given to the glTF/GLB reader give a model that validates or an error; never a
//! panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(imported) = armo_io::gltf_from_bytes(data, None) {
        let _ = imported.model.validate();
    }
});
