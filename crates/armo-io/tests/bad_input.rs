//! Broken files give an error that names the file and the problem, never a panic.

use std::path::Path;

use armo_io::{IoError, read_model};
use armo_testkit::{rigged_tube, shared_manifest};

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn error_text(path: &Path) -> String {
    let err = read_model(path).expect_err("must be rejected");
    let text = err.to_string();
    assert!(text.contains(&path.display().to_string()), "error must name the file: {text}");
    text
}

#[test]
fn truncated_and_corrupted_glbs_are_errors() {
    let manifest = shared_manifest();
    let entry = &manifest.entries[1];
    let bytes = std::fs::read(manifest.path_of(entry)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for cut in [0, 4, 11, 12, 19, 20, 64, bytes.len() / 3, bytes.len() / 2, bytes.len() - 1] {
        let path = write(dir.path(), "cut.glb", &bytes[..cut]);
        error_text(&path);
    }
    // Flip bytes across the file: each result is an error or a valid model, never a crash.
    for k in 0..200 {
        let mut damaged = bytes.clone();
        let at = (k * 7919) % damaged.len();
        damaged[at] ^= 0xA5;
        let path = write(dir.path(), "flip.glb", &damaged);
        if let Ok(model) = read_model(&path) {
            model.validate().unwrap();
        }
    }
}

#[test]
fn unknown_format_and_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "model.xyz", b"hello");
    assert!(matches!(read_model(&path), Err(IoError::UnknownFormat { .. })));
    assert!(matches!(read_model(&dir.path().join("none.glb")), Err(IoError::Io { .. })));
}

#[test]
fn bad_obj_contents() {
    let dir = tempfile::tempdir().unwrap();
    let nan = write(dir.path(), "nan.obj", b"v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
    assert!(error_text(&nan).contains("non-finite"));
    let range = write(dir.path(), "range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    assert!(error_text(&range).contains("no vertex"));
    let empty = write(dir.path(), "empty.obj", b"# nothing\n");
    assert!(error_text(&empty).contains("no vertices"));
}

#[test]
fn bad_rignet_rigs() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "m.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let cases: [(&str, &str); 7] = [
        ("joints a 0 0 0\njoints b 0 1 0\nroot a\nhier a b\nhier b a\n", "root a has a parent"),
        ("joints a 0 0 0\njoints b 0 1 0\njoints c 0 2 0\nhier a c\nhier b c\n", "two parents"),
        ("joints a 0 0 0\njoints b 0 1 0\nroot a\nhier a b\nskin 0 c 1\n", "no joint named c"),
        ("joints a 0 0 0\nroot a\nskin 7 a 1\n", "does not exist"),
        ("joints a 0 0 inf\nroot a\n", "not finite"),
        ("joints a 0 0 0\njoints b 0 1 0\nhier b a\nhier a b\n", "cycle"),
        ("joints a 0 0 0\nroot a\nskin 0 a -1\n", "negative"),
    ];
    for (text, expected) in cases {
        let path = write(dir.path(), "m.txt", text.as_bytes());
        let message = error_text(&path);
        assert!(message.contains(expected), "{message:?} should mention {expected:?}");
    }
    std::fs::remove_file(dir.path().join("m.obj")).unwrap();
    let lonely = write(dir.path(), "m.txt", b"joints a 0 0 0\nroot a\n");
    assert!(error_text(&lonely).contains("no mesh beside the rig"));
}

#[test]
fn invalid_models_are_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.glb");
    std::fs::write(&out, b"precious").unwrap();
    let mut model = rigged_tube(1.0, 4, 3);
    model.rig.as_mut().unwrap().skeleton.parents[0] = Some(2);
    assert!(matches!(armo_io::write_model(&model, &out), Err(IoError::Invalid { .. })));
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    let mut model = rigged_tube(1.0, 4, 3);
    model.rig.as_mut().unwrap().skin.influences[0][0].joint = 9;
    assert!(armo_io::write_model(&model, &out).is_err());
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
}

/// Inputs that once crashed a reader (found by the fuzzer or by probing, see fuzz/): each is a
/// clean error naming the file, or a valid model.
#[test]
fn fuzz_regressions_are_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if let Err(e) = read_model(&path) {
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        }
    }
}
