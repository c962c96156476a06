//! The `armo` binary end to end: the commands users type, their output and exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn armo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armo")).args(args).output().expect("armo runs")
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn inspect_reports_counts_as_text_and_json() {
    let glb = example("dino_gt.glb");
    let out = armo(&["inspect", glb.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("vertices:         3067"), "{stdout}");
    assert!(stdout.contains("joints:           43"), "{stdout}");

    let out = armo(&["inspect", glb.to_str().unwrap(), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["joints"], 43);
    assert_eq!(json["max_influences"], 4);
    let obj = armo(&["inspect", example("dino.obj").to_str().unwrap(), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&obj.stdout).unwrap();
    assert_eq!(json["vertices"], 3067);
    assert_eq!(json["joints"], 0);
}

#[test]
fn convert_between_formats() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("dino.glb");
    let out = armo(&["convert", example("dino_rig.txt").to_str().unwrap(), glb.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let back = armo(&["inspect", glb.to_str().unwrap(), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&back.stdout).unwrap();
    assert_eq!(json["joints"], 43);
    assert_eq!(json["vertices"], 3067);
}

#[test]
fn bad_input_fails_cleanly_without_touching_the_output() {
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.glb");
    std::fs::write(&broken, b"glTF\x02\x00\x00\x00garbage").unwrap();
    let out_path = dir.path().join("out.glb");
    let out = armo(&["convert", broken.to_str().unwrap(), out_path.to_str().unwrap()]);
    assert!(!out.status.success());
    let stderr = text(&out.stderr);
    assert!(stderr.contains("broken.glb") && stderr.starts_with("error:"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out_path.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temp files left");

    let unknown = armo(&["inspect", "model.blend"]);
    assert!(!unknown.status.success());
    assert!(text(&unknown.stderr).contains("unknown format"));
}

#[test]
fn every_command_has_help() {
    for cmd in [vec!["--help"], vec!["inspect", "--help"], vec!["convert", "--help"]] {
        let out = armo(&cmd);
        assert!(out.status.success());
        assert!(text(&out.stdout).contains("Usage"), "{cmd:?}");
    }
}
