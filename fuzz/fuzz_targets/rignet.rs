//! Any text given to the RigNet rig parser gives a rig or an error; never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let mut warnings = Vec::new();
        if let Ok(rig) = armo_io::parse_rig(text, 64, &mut warnings) {
            let _ = rig.skeleton.validate();
        }
    }
});
