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
    let commands = [
        "rig", "skin", "eval", "synth", "render", "view", "inspect", "convert", "bench", "train", "transfer",
        "animate", "dataset", "compare",
    ];
    let mut all = vec![vec!["--help"]];
    all.extend(commands.iter().map(|c| vec![*c, "--help"]));
    for cmd in all {
        let out = armo(&cmd);
        assert!(out.status.success());
        assert!(text(&out.stdout).contains("Usage"), "{cmd:?}");
    }
}

#[test]
fn rig_help_names_the_default_candidate_count() {
    // The long help's prose names it, and clap does not fill it in.
    let rig = text(&armo(&["rig", "--help"]).stdout).split_whitespace().collect::<Vec<_>>().join(" ");
    let count = armo_skeleton::learned::DEFAULT_CANDIDATES;
    assert!(
        rig.contains(&format!(" {count} skeletons (--candidates)")),
        "rig --help states {count} candidates: {rig}"
    );
}

/// An ArAE run of 6 steps that trains in seconds.
const TINY_ARAE: &str = r#"{
  "model": { "bins": 256, "max_joints": 24, "d_model": 32, "heads": 2, "encoder_layers": 1,
             "decoder_layers": 1, "latent_tokens": 4, "latent_channels": 8, "frequency_bands": 4,
             "mlp_ratio": 2 },
  "data": { "real_fraction": 0.0, "pose_probability": 0.5, "pose_max_degrees": 20.0, "max_joints": 24 },
  "train": { "seed": 1, "steps": 6, "batch_size": 4, "learning_rate": 0.003, "warmup_steps": 2,
             "min_learning_rate": 0.0001, "weight_decay": 0.01, "beta1": 0.9, "beta2": 0.99,
             "clip_norm": 1.0, "log_every": 1, "validate_every": 3, "checkpoint_every": 2,
             "validation_skeletons": 4, "parallel_shards": 2 }
}"#;

#[test]
fn train_resume_and_evaluate_a_tiny_arae() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("tiny.json");
    std::fs::write(&config, TINY_ARAE).unwrap();
    let run = dir.path().join("run");
    let (config, run) = (config.to_str().unwrap(), run.to_str().unwrap());
    let first = armo(&["train", "arae", "--config", config, "--out", run, "--stop-after", "3"]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let again = armo(&["train", "arae", "--config", config, "--out", run]);
    assert!(!again.status.success(), "a second run into the same folder is refused");
    assert!(text(&again.stderr).contains("--resume"));
    let resumed = armo(&["train", "arae", "--config", config, "--out", run, "--resume"]);
    assert!(resumed.status.success(), "{}", text(&resumed.stderr));
    let run_dir = Path::new(run);
    for file in ["model.safetensors", "log.csv", "validation.csv", "loss.png", "checkpoint/state.json"] {
        assert!(run_dir.join(file).is_file(), "{file}");
    }
    let log = std::fs::read_to_string(run_dir.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 1 + 6, "one row per step, none repeated by the resume");

    let eval = armo(&["eval", "--arae", run, "--generated", "5"]);
    assert!(eval.status.success(), "{}", text(&eval.stderr));
    let table = text(&eval.stdout);
    assert!(table.contains("| generated | 5 |"), "{table}");

    let missing = armo(&["eval", "--arae", dir.path().to_str().unwrap()]);
    assert!(!missing.status.success());
    assert!(text(&missing.stderr).contains("config.json"), "{}", text(&missing.stderr));
}

#[test]
fn outputs_never_replace_the_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("dino.obj");
    std::fs::copy(example("dino.obj"), &mesh).unwrap();
    let original = std::fs::read(&mesh).unwrap();
    let m = mesh.to_str().unwrap();
    let rig_txt = dir.path().join("dino_rig.txt");
    let skeleton = example("dino_rig.txt");
    let cases: [Vec<&str>; 4] = [
        vec!["rig", m, "-o", m],
        // RigNet output writes dino.obj beside dino_rig.txt: the input itself.
        vec!["rig", m, "-o", rig_txt.to_str().unwrap()],
        vec!["skin", "--mesh", m, "--skeleton", skeleton.to_str().unwrap(), "-o", m],
        vec!["convert", m, m],
    ];
    for args in cases {
        let out = armo(&args);
        assert!(!out.status.success(), "{args:?}");
        let stderr = text(&out.stderr);
        assert!(stderr.contains("would replace the input"), "{args:?}: {stderr}");
    }
    assert_eq!(std::fs::read(&mesh).unwrap(), original, "the input was changed");
    assert!(!rig_txt.exists());
}

#[test]
fn a_folder_batch_reports_hostile_files_and_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let inputs = dir.path().join("in");
    std::fs::create_dir(&inputs).unwrap();
    std::fs::copy(example("dino.obj"), inputs.join("dino.obj")).unwrap();
    // A buffer outside the folder, and a mesh naming an accessor that does not exist.
    std::fs::write(
        inputs.join("escape.gltf"),
        r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"../../../../etc/passwd"}]}"#,
    )
    .unwrap();
    std::fs::write(
        inputs.join("tiny.gltf"),
        r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]}"#,
    )
    .unwrap();
    let out_dir = dir.path().join("out");
    let args =
        ["rig", inputs.to_str().unwrap(), "-o", out_dir.to_str().unwrap(), "--skinning", "nearest-bone"];
    let out = armo(&args);
    let stderr = text(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("rigged 1 of 3 meshes"), "{stderr}");
    assert!(stderr.contains("escape.gltf") && stderr.contains("tiny.gltf"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out_dir.join("dino.glb").is_file());
}

#[test]
fn errors_say_each_thing_once_and_limits_can_be_raised() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    // A joint that lists itself as its parent's child makes an invalid skeleton.
    let rig = dir.path().join("m.txt");
    std::fs::write(&rig, "joints a 0 0 0\njoints b 0 1 0\nhier b a\nhier a b\n").unwrap();
    let out = armo(&["inspect", rig.to_str().unwrap()]);
    let stderr = text(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(stderr.matches("cycle").count(), 1, "{stderr}");

    let obj = example("dino.obj");
    let out = armo(&["inspect", obj.to_str().unwrap(), "--max-vertices", "100"]);
    let stderr = text(&out.stderr);
    assert!(!out.status.success() && stderr.contains("limit of 100"), "{stderr}");
    assert!(armo(&["inspect", obj.to_str().unwrap(), "--max-vertices", "5000"]).status.success());
}

/// A tiny ArAE run (6 steps) in `dir`, for the rigger tests.
fn tiny_arae(dir: &Path) -> PathBuf {
    let config = dir.join("arae.json");
    std::fs::write(&config, TINY_ARAE).unwrap();
    let run = dir.join("arae");
    let out = armo(&["train", "arae", "--config", config.to_str().unwrap(), "--out", run.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    run
}

#[test]
fn train_a_tiny_rigger_then_rig_a_file_and_a_folder_with_it() {
    let dir = tempfile::tempdir().unwrap();
    let arae = tiny_arae(dir.path());
    let config = dir.path().join("rig.json");
    std::fs::write(
        &config,
        format!(
            r#"{{
  "model": {{ "points": 64, "point_bands": 2, "d_model": 16, "heads": 2, "point_tokens": 4, "point_layers": 1,
             "layers": 1, "mlp_ratio": 2, "latent_tokens": 4, "latent_channels": 8, "timesteps": 50,
             "condition_dropout": 0.1 }},
  "arae": {arae:?},
  "data": {{ "real_fraction": 0.0, "pose_probability": 0.5, "pose_max_degrees": 20.0, "max_joints": 24,
            "mirror_probability": 0.5, "lowpoly_share": 0.5, "stats_examples": 8,
            "synth_resolution": [16, 20] }},
  "train": {{ "seed": 1, "steps": 4, "batch_size": 4, "learning_rate": 0.003, "warmup_steps": 1,
             "min_learning_rate": 0.0001, "weight_decay": 0.01, "beta1": 0.9, "beta2": 0.99,
             "clip_norm": 1.0, "log_every": 1, "validate_every": 4, "checkpoint_every": 2,
             "validation_skeletons": 2, "parallel_shards": 2 }}
}}"#
        ),
    )
    .unwrap();
    let run = dir.path().join("rig");
    let (config, run_str) = (config.to_str().unwrap(), run.to_str().unwrap());
    let first = armo(&["train", "rig", "--config", config, "--out", run_str, "--stop-after", "2"]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let resumed = armo(&["train", "rig", "--config", config, "--out", run_str, "--resume"]);
    assert!(resumed.status.success(), "{}", text(&resumed.stderr));
    for file in ["model.safetensors", "arae.safetensors", "arae.json", "latent_stats.json", "validation.csv"]
    {
        assert!(run.join(file).is_file(), "{file}");
    }
    let log = std::fs::read_to_string(run.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 1 + 4, "one row per step, none repeated by the resume");

    // One file, then a folder of two, rigged with the tiny model.
    let out_file = dir.path().join("dino.glb");
    let mesh = example("dino.obj");
    let rigged = armo(&["rig", mesh.to_str().unwrap(), "--model", run_str, "-o", out_file.to_str().unwrap()]);
    assert!(rigged.status.success(), "{}", text(&rigged.stderr));
    let back = armo(&["inspect", out_file.to_str().unwrap(), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&back.stdout).unwrap();
    assert_eq!(json["vertices"], 3067);
    assert_eq!(json["unweighted_vertices"], 0, "{json}");
    let inputs = dir.path().join("meshes");
    std::fs::create_dir(&inputs).unwrap();
    std::fs::copy(&mesh, inputs.join("a.obj")).unwrap();
    std::fs::copy(&mesh, inputs.join("b.obj")).unwrap();
    let outputs = dir.path().join("rigged");
    let batch = armo(&["rig", inputs.to_str().unwrap(), "--model", run_str, "-o", outputs.to_str().unwrap()]);
    assert!(batch.status.success(), "{}", text(&batch.stderr));
    assert!(outputs.join("a.glb").is_file() && outputs.join("b.glb").is_file());

    // A folder that is not a model is a clear error, and nothing is written.
    let not_model = dir.path().join("nothing.glb");
    let bad = armo(&[
        "rig",
        mesh.to_str().unwrap(),
        "--model",
        dir.path().to_str().unwrap(),
        "-o",
        not_model.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(text(&bad.stderr).contains("config.json"), "{}", text(&bad.stderr));
    assert!(!not_model.exists());
}

/// A tiny direct-variant rig run config: `rereads` further reads of the points, a decoder that
/// reads the shape tokens and points that carry their depth when `shape_and_depth`, 2 steps, from
/// `init_from` when given (what it grows then learns at 10× the rate).
fn tiny_direct(arae: &Path, rereads: usize, shape_and_depth: bool, init_from: Option<&Path>) -> String {
    let init = init_from
        .map_or(String::new(), |p| format!(r#", "init_from": {p:?}, "grown_learning_rate_scale": 10.0"#));
    format!(
        r#"{{
  "model": {{ "points": 64, "point_bands": 2, "d_model": 16, "heads": 2, "point_layers": 1,
             "point_rereads": {rereads}, "decoder_reads_shape": {shape_and_depth},
             "point_depth": {shape_and_depth}, "mlp_ratio": 2,
             "latent_loss": 1.0 }},
  "arae": {arae:?},
  "data": {{ "real_fraction": 0.0, "pose_probability": 0.5, "pose_max_degrees": 20.0, "max_joints": 24,
            "mirror_probability": 0.5, "stats_examples": 8, "synth_resolution": [16, 20] }},
  "train": {{ "seed": 1, "steps": 2, "batch_size": 4, "learning_rate": 0.003, "warmup_steps": 1,
             "min_learning_rate": 0.0001, "weight_decay": 0.01, "beta1": 0.9, "beta2": 0.99,
             "clip_norm": 1.0, "log_every": 1, "validate_every": 2, "checkpoint_every": 2,
             "validation_skeletons": 2, "parallel_shards": 2{init} }}
}}"#
    )
}

#[test]
fn a_direct_rigger_grows_rereads_decoder_reads_and_depth_from_a_trained_one_and_rigs() {
    let dir = tempfile::tempdir().unwrap();
    let arae = tiny_arae(dir.path());
    let train = |name: &str, config: String| {
        let path = dir.path().join(format!("{name}.json"));
        std::fs::write(&path, config).unwrap();
        let run = dir.path().join(name);
        let out = armo(&["train", "rig", "--config", path.to_str().unwrap(), "--out", run.to_str().unwrap()]);
        (run, out)
    };
    let (small, out) = train("small", tiny_direct(&arae, 0, false, None));
    assert!(out.status.success(), "{}", text(&out.stderr));
    let (grown, out) = train("grown", tiny_direct(&arae, 2, true, Some(&small)));
    assert!(out.status.success(), "{}", text(&out.stderr));
    // The grown tensors learn faster: the optimizer found each (a path it does not know is refused).
    let stderr = text(&out.stderr);
    let line = stderr.lines().find(|l| l.contains("grown parameter tensors learn at 10× the rate"));
    let count: usize = line.and_then(|l| l.split(' ').next()?.parse().ok()).unwrap_or(0);
    assert!(count > 0, "{stderr}");
    let mesh = example("dino.obj");
    let rigged = dir.path().join("dino.glb");
    let out = armo(&[
        "rig",
        mesh.to_str().unwrap(),
        "--model",
        grown.to_str().unwrap(),
        "-o",
        rigged.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(rigged.is_file());
    // A run that is not a smaller direct rigger is no start: here the grown one into fewer rereads.
    let (_, out) = train("shrunk", tiny_direct(&arae, 1, true, Some(&grown)));
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("does not fit"), "{}", text(&out.stderr));
}

#[test]
fn rig_a_file_into_a_glb_that_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("dino_rigged.glb");
    let mesh = example("dino.obj");
    let out = armo(&[
        "rig",
        mesh.to_str().unwrap(),
        "-o",
        out_path.to_str().unwrap(),
        "--skinning",
        "nearest-bone",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let back = armo(&["inspect", out_path.to_str().unwrap(), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&back.stdout).unwrap();
    assert_eq!(json["vertices"], 3067);
    assert!(json["joints"].as_u64().unwrap() >= 2, "{json}");
    assert_eq!(json["unweighted_vertices"], 0, "{json}");
}

#[test]
fn rig_refuses_a_geometric_candidate_bias_out_of_range_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("dino_rigged.glb");
    let mesh = example("dino.obj");
    let (mesh, out) = (mesh.to_str().unwrap(), out_path.to_str().unwrap());
    let refused = armo(&["rig", mesh, "-o", out, "--geometric-candidate=-2"]);
    assert!(!refused.status.success());
    assert!(
        text(&refused.stderr).contains("--geometric-candidate must be between -1 and 1"),
        "{}",
        text(&refused.stderr)
    );
    assert!(!out_path.exists());
}

#[test]
fn a_folder_batch_never_writes_one_output_twice_or_over_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("assets");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(example("dino.obj"), folder.join("hero.obj")).unwrap();
    std::fs::copy(example("dino_gt.glb"), folder.join("hero.glb")).unwrap();
    let before = std::fs::read(folder.join("hero.glb")).unwrap();
    // hero.obj would be rigged into hero.glb: an input.
    let out = armo(&["rig", folder.to_str().unwrap(), "-o", folder.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("hero"), "{}", text(&out.stderr));
    assert_eq!(std::fs::read(folder.join("hero.glb")).unwrap(), before);
    // Two inputs with one stem would race for one output.
    std::fs::remove_file(folder.join("hero.glb")).unwrap();
    std::fs::copy(example("dino.obj"), folder.join("hero.stl.obj")).unwrap();
    std::fs::write(folder.join("hero.ply"), b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    let out_dir = dir.path().join("out");
    let out = armo(&["rig", folder.to_str().unwrap(), "-o", out_dir.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("would both be written"), "{}", text(&out.stderr));
}

#[test]
fn skin_leaves_the_helper_joints_of_a_real_rig_without_weight() {
    // platformer_robot's skin holds 27 joints, of which its artist weighted 14 (the rest are IK
    // and control targets, and a floor-level MASTER root).
    let robot = armo_testkit::shared_rigged_dir().join("godot_demos/platformer_robot.glb");
    let source = armo_io::read_model(&robot).unwrap().rig.unwrap();
    let deforming = source.skin.joints_used(source.skeleton.len());
    assert_eq!(deforming.iter().filter(|&&d| d).count(), 14);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("robot.glb");
    let (r, o) = (robot.to_str().unwrap(), out.to_str().unwrap());
    let run = armo(&["skin", "--mesh", r, "--skeleton", r, "-o", o]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let rig = armo_io::read_model(&out).unwrap().rig.unwrap();
    assert_eq!(rig.skeleton.len(), 27, "helper joints stay in the skeleton");
    let used = rig.skin.joints_used(rig.skeleton.len());
    for (j, name) in rig.skeleton.names.iter().enumerate() {
        assert!(!used[j] || deforming[j], "helper joint {name} got weight");
    }
    assert_eq!(rig.skin.unweighted_count(), 0);
    // --all-joints turns the rule off: helpers take weight again.
    let run = armo(&["skin", "--mesh", r, "--skeleton", r, "--all-joints", "-o", o]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let rig = armo_io::read_model(&out).unwrap().rig.unwrap();
    let used = rig.skin.joints_used(rig.skeleton.len());
    assert!((0..27).any(|j| used[j] && !deforming[j]));
}

#[test]
fn rig_skin_and_convert_keep_textures_materials_and_animations() {
    let shared = armo_testkit::shared_rigged_dir();
    let dir = tempfile::tempdir().unwrap();
    // A textured model rigged from its mesh still shows its texture through its UVs.
    let fox = shared.join("godot_demos/khronos_fox.glb");
    let rigged = dir.path().join("fox.glb");
    let run = armo(&["rig", fox.to_str().unwrap(), "-o", rigged.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    // platformer_robot: 8 clips, 2 materials; convert and skin keep both.
    let robot = shared.join("godot_demos/platformer_robot.glb");
    let (converted, skinned) = (dir.path().join("robot.glb"), dir.path().join("robot_skinned.glb"));
    let run = armo(&["convert", robot.to_str().unwrap(), converted.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let r = robot.to_str().unwrap();
    let run = armo(&["skin", "--mesh", r, "--skeleton", r, "-o", skinned.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let run = armo(&["inspect", converted.to_str().unwrap()]);
    let said = text(&run.stdout);
    assert!(said.contains("materials:        2") && said.contains("animations:       8"), "{said}");
    let reports = armo_testkit::check_glbs_with_js(&[fox, rigged, robot, converted, skinned]);
    for report in &reports {
        assert_eq!(report["errors"], 0, "{report}");
    }
    let [fox, rigged, robot, converted, skinned] = &reports[..] else { unreachable!() };
    assert_eq!(rigged["texturedPrimitives"], fox["texturedPrimitives"]);
    assert_eq!(rigged["uvPrimitives"], fox["uvPrimitives"]);
    assert_eq!(rigged["materials"], serde_json::json!(["fox_material"]));
    assert_eq!(robot["clips"].as_array().unwrap().len(), 8);
    assert_eq!(robot["materials"].as_array().unwrap().len(), 2);
    for out in [converted, skinned] {
        assert_eq!(out["materials"], robot["materials"]);
        let names = |r: &serde_json::Value| -> Vec<serde_json::Value> {
            r["clips"].as_array().unwrap().iter().map(|c| c["name"].clone()).collect()
        };
        assert_eq!(names(out), names(robot));
    }
}

/// The skinned vertices of `model`'s clip `name` at every frame, read back from its file.
fn clip_frames(model: &armo_core::Model, name: &str) -> Vec<Vec<armo_core::Vec3>> {
    let rig = model.rig.as_ref().unwrap();
    rig.clip_vertices(&model.mesh.positions, rig.animation(name).unwrap())
}

#[test]
fn transfer_a_real_clip_and_sequences_from_anime_and_obj_frames() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name);
    // A real model's clip onto its own rig: the written clip, read back, moves the mesh as the
    // source moves it, and the file plays in three.js.
    let wuson = armo_testkit::shared_rigged_dir().join("assimp/wuson.glb");
    let w = wuson.to_str().unwrap();
    let out = d("wuson_run.glb");
    let run =
        armo(&["transfer", "--source", w, "--target", w, "-o", out.to_str().unwrap(), "--free", "--json"]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(report["correspondence"], "same mesh");
    assert!(report["mean_error_percent"].as_f64().unwrap() < 0.5, "{report}");
    let source = armo_io::read_sequence(&wuson, &Default::default()).unwrap();
    let written = armo_io::read_model(&out).unwrap();
    let frames = clip_frames(&written, "transfer");
    assert_eq!(frames.len(), source.len());
    let size = 1.0 / armo_core::Normalization::eval_space(&written.mesh).scale;
    for (a, b) in frames.iter().zip(&source.frames) {
        let mean = a.iter().zip(b).map(|(p, q)| p.distance(*q)).sum::<f32>() / a.len() as f32;
        assert!(mean < 0.01 * size, "{mean} of {size}");
    }
    let check = &armo_testkit::motion_with_js(std::slice::from_ref(&out))[0];
    assert_eq!(check["errors"], 0, "{check}");
    let clips = check["clips"].as_array().unwrap();
    assert_eq!(clips.len(), 4, "the source's three clips are kept beside the new one: {check}");
    assert!(clips.iter().any(|c| c["name"] == "transfer"));

    // A bent tube as .anime and as a folder of OBJ frames gives the same clip.
    let tube = armo_testkit::rigged_tube(2.0, 21, 4);
    let tube_glb = d("tube.glb");
    armo_io::write_model(&tube, &tube_glb).unwrap();
    let rig = tube.rig.as_ref().unwrap();
    let bent: Vec<_> = (0..5)
        .map(|f| {
            let turn = armo_core::Vec3::Z * 0.15 * f as f32;
            let rotations = vec![glam::Quat::from_scaled_axis(turn); 4];
            armo_core::lbs::deform(
                &tube.mesh.positions,
                &rig.skin,
                &armo_core::lbs::pose_transforms(&rig.skeleton, &rotations),
            )
        })
        .collect();
    let sequence = armo_core::MeshSequence::at_fps(tube.mesh.triangles.clone(), bent, 30.0);
    armo_io::write_anime(&sequence, &d("bend.anime")).unwrap();
    std::fs::create_dir(d("frames")).unwrap();
    for (f, frame) in sequence.frames.iter().enumerate() {
        let mesh = armo_core::Mesh::new(frame.clone(), sequence.triangles.clone());
        armo_io::write_model(&armo_core::Model::unrigged(mesh), &d(&format!("frames/bend_{f}.obj"))).unwrap();
    }
    let mut clips = Vec::new();
    for (source, out) in [("bend.anime", "from_anime.glb"), ("frames", "from_obj.glb")] {
        let run = armo(&[
            "transfer",
            "--source",
            d(source).to_str().unwrap(),
            "--target",
            tube_glb.to_str().unwrap(),
            "-o",
            d(out).to_str().unwrap(),
            "--name",
            "bend",
        ]);
        assert!(run.status.success(), "{}", text(&run.stderr));
        clips.push(clip_frames(&armo_io::read_model(&d(out)).unwrap(), "bend"));
    }
    assert_eq!(clips[0].len(), 5);
    for (a, b) in clips[0].iter().flatten().zip(clips[1].iter().flatten()) {
        assert!(a.distance(*b) < 1e-3);
    }
    // Every vertex follows the bend: off by a small part of how far the tip travelled.
    let largest = |a: &[armo_core::Vec3], b: &[armo_core::Vec3]| {
        a.iter().zip(b).map(|(p, q)| p.distance(*q)).fold(0.0, f32::max)
    };
    let (off, travel) =
        (largest(&clips[0][4], &sequence.frames[4]), largest(&tube.mesh.positions, &sequence.frames[4]));
    assert!(off < 0.1 * travel, "{off} vs {travel}");
    let run = armo(&[
        "animate",
        d("from_anime.glb").to_str().unwrap(),
        "--source",
        d("bend.anime").to_str().unwrap(),
        "-o",
        d("strip.png").to_str().unwrap(),
        "--frames",
        "3",
        "--size",
        "64",
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert!(std::fs::read(d("strip.png")).unwrap().starts_with(b"\x89PNG"));

    // Bad sources and targets: clear errors naming the file, no output.
    let bytes = std::fs::read(d("bend.anime")).unwrap();
    std::fs::write(d("cut.anime"), &bytes[..bytes.len() - 7]).unwrap();
    let bare = d("bare.obj");
    armo_io::write_model(&armo_core::Model::unrigged(tube.mesh.clone()), &bare).unwrap();
    for (source, target, says) in [
        (d("cut.anime"), tube_glb.clone(), "cut.anime"),
        (d("bend.anime"), bare.clone(), "no rig"),
        (d("nothing.anime"), tube_glb.clone(), "nothing.anime"),
    ] {
        let out = d("never.glb");
        let run = armo(&[
            "transfer",
            "--source",
            source.to_str().unwrap(),
            "--target",
            target.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(!run.status.success());
        let err = text(&run.stderr);
        assert!(err.contains(says) && !err.contains("panicked"), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn convert_an_fbx_keeps_its_texture_materials_and_clip() {
    let dir = tempfile::tempdir().unwrap();
    let fbx = Path::new(env!("CARGO_MANIFEST_DIR")).join("../armo-io/tests/data/dino_swing.fbx");
    let glb = dir.path().join("dino.glb");
    let run = armo(&["convert", fbx.to_str().unwrap(), glb.to_str().unwrap()]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let report = &armo_testkit::check_glbs_with_js(&[glb])[0];
    assert_eq!(report["errors"], 0, "{report}");
    assert_eq!(report["materials"], serde_json::json!(["dino_eyes", "dino_skin"]));
    assert_eq!(report["texturedPrimitives"], 1, "{report}");
    assert_eq!(report["uvPrimitives"], 2, "{report}");
    assert_eq!(report["clips"].as_array().unwrap().len(), 1, "{report}");
}

#[test]
fn dataset_review_draws_every_model_with_its_id_and_stats_draws_charts() {
    let dir = tempfile::tempdir().unwrap();
    let (generated, data) = (dir.path().join("gen"), dir.path().join("data"));
    let p = |path: &Path| path.to_str().unwrap().to_string();
    let out = armo(&["synth", "--count", "8", "--seed", "3", "--out", &p(&generated)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let labels = p(&generated.join("manifest.csv"));
    let out = armo(&["dataset", "build", "--input", &p(&generated), "--labels", &labels, "--out", &p(&data)]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let index = std::fs::read_to_string(data.join("index.csv")).unwrap();
    let ids: Vec<&str> = index.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(ids.len(), 8, "{index}");

    let sheets = dir.path().join("sheets");
    let args = ["--out", &p(&sheets), "--per-sheet", "5", "--columns", "3", "--size", "64"];
    let out = armo(&[&["dataset", "review", &p(&data)][..], &args].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    // 8 models, 5 a sheet: two sheets, each 3 panels wide (two 64-pixel views each), in rows of
    // 64 pixels plus a caption strip.
    let listing = std::fs::read_to_string(sheets.join("sheets.csv")).unwrap();
    let listed: Vec<&str> = listing.lines().skip(1).map(|l| l.split(',').nth(2).unwrap()).collect();
    assert_eq!(listed.len(), 8);
    assert!(ids.iter().all(|id| listed.contains(id)), "{listing}");
    for (name, panels) in [("sheet-0001.png", 5), ("sheet-0002.png", 3)] {
        assert_eq!(listing.lines().filter(|l| l.starts_with(name)).count(), panels);
        let sheet = image_size(&sheets.join(name));
        assert_eq!(sheet.0, 3 * 2 * 64, "{name}");
        let rows = (panels as u32).div_ceil(3);
        assert_eq!(sheet.1 % rows, 0, "{name}: {sheet:?}");
        assert!((64 + 8..=64 + 24).contains(&(sheet.1 / rows)), "{name}: {sheet:?}");
    }
    // Again with fewer sheets: the old second sheet goes, so every sheet is in sheets.csv.
    let again = armo(&["dataset", "review", &p(&data), "--out", &p(&sheets), "--per-sheet", "8"]);
    assert!(again.status.success(), "{}", text(&again.stderr));
    assert!(sheets.join("sheet-0001.png").exists() && !sheets.join("sheet-0002.png").exists());
    // A folder of the user's is not written into.
    let theirs = dir.path().join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("sheet-0001.png"), b"mine").unwrap();
    let refused = armo(&["dataset", "review", &p(&data), "--out", &p(&theirs)]);
    assert!(!refused.status.success() && text(&refused.stderr).contains("not empty"));
    assert_eq!(std::fs::read(theirs.join("sheet-0001.png")).unwrap(), b"mine");
    // A filter that matches nothing is an error, not an empty folder.
    let none = armo(&["dataset", "review", &p(&data), "--category", "no_such_thing", "--out", &p(&sheets)]);
    assert!(!none.status.success());
    assert!(text(&none.stderr).contains("no model matches"), "{}", text(&none.stderr));

    let out = armo(&["dataset", "stats", &p(&data)]);
    let elsewhere = armo(&["dataset", "stats", &p(&data), "--out", &p(&dir.path().join("stats"))]);
    assert!(elsewhere.status.success() && dir.path().join("stats/stats.md").exists());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let md = std::fs::read_to_string(data.join("stats.md")).unwrap();
    assert_eq!(md, text(&out.stdout));
    let all: usize = md
        .lines()
        .find(|l| l.starts_with("| all |"))
        .map(|l| l.split('|').filter_map(|c| c.trim().parse::<usize>().ok()).sum())
        .unwrap();
    assert_eq!(all, 8, "{md}");
    for chart in ["stats-categories.png", "stats-joints.png", "stats-triangles.png"] {
        let (w, h) = image_size(&data.join(chart));
        assert!(w >= 640 && h == 280, "{chart}: {w}×{h}");
    }
}

/// Width and height of a PNG, from its header.
fn image_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{}", path.display());
    let be = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn eval_writes_a_review_sheet_per_model_and_pose() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt");
    let made = armo(&["synth", "--count", "2", "--seed", "5", "--out", gt.to_str().unwrap()]);
    assert!(made.status.success(), "{}", text(&made.stderr));
    let sheets = dir.path().join("sheets");
    let args = ["eval", "--gt", gt.to_str().unwrap(), "--method", "geometric", "--poses", "1"];
    let out = armo(&[&args[..], &["--sheets", sheets.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&sheets)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // Two models, each at rest and in one pose.
    assert_eq!(names.len(), 4, "{names:?}");
    assert_eq!(names.iter().filter(|n| n.ends_with("_pose_1.png")).count(), 2, "{names:?}");
    for name in &names {
        // Two panels (GT and prediction) of two 256-pixel views, over a caption strip.
        assert_eq!(image_size(&sheets.join(name)), (1024, 270), "{name}");
    }
    // Sheets are of a method's predictions.
    let refused =
        armo(&["eval", "--gt", gt.to_str().unwrap(), "--pred", gt.to_str().unwrap(), "--sheets", "x"]);
    assert!(!refused.status.success());
    assert!(text(&refused.stderr).contains("--sheets needs --method"), "{}", text(&refused.stderr));
}

#[test]
fn eval_refuses_the_options_of_an_arae_measure_without_arae() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt");
    let made = armo(&["synth", "--count", "1", "--seed", "5", "--out", gt.to_str().unwrap()]);
    assert!(made.status.success(), "{}", text(&made.stderr));
    for option in [["--beam", "4"], ["--generated", "5"], ["--pick", "likelihood"]] {
        let out =
            armo(&[&["eval", "--gt", gt.to_str().unwrap(), "--method", "geometric"][..], &option].concat());
        assert!(!out.status.success(), "{option:?} was accepted");
        assert!(text(&out.stderr).contains("need --arae"), "{option:?}: {}", text(&out.stderr));
    }
    // --pick chooses among beams; sheets show a method's rigs, not an ArAE's reconstructions.
    let out = armo(&["eval", "--arae", "no-such-run", "--pick", "likelihood"]);
    assert!(text(&out.stderr).contains("--pick needs --beam 2 or more"), "{}", text(&out.stderr));
    let out = armo(&["eval", "--arae", "no-such-run", "--sheets", "x"]);
    assert!(
        !out.status.success() && text(&out.stderr).contains("cannot be used with"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn eval_over_several_seeds_reports_each_and_their_mean() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt");
    let made = armo(&["synth", "--count", "2", "--seed", "5", "--out", gt.to_str().unwrap()]);
    assert!(made.status.success(), "{}", text(&made.stderr));
    let eval = |extra: &[&str], json: &Path| {
        let mut args = vec!["eval", "--gt", gt.to_str().unwrap(), "--method", "learned", "--candidates", "3"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--json", json.to_str().unwrap()]);
        let out = armo(&args);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap();
        (text(&out.stdout), json)
    };
    let (stdout, both) = eval(&["--seeds", "2", "--seed", "3"], &dir.path().join("both.json"));
    assert!(stdout.contains("seed 3: IoU") && stdout.contains("seed 4: IoU"), "{stdout}");
    assert!(stdout.contains("| overall | 4/4 |"), "{stdout}");
    let (_, alone) = eval(&["--seed", "4"], &dir.path().join("alone.json"));

    // The second seed's rows are exactly what a run with that seed alone gives.
    let rows = both["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for row in alone["rows"].as_array().unwrap() {
        let id = format!("{} seed 4", row["id"].as_str().unwrap());
        let same = rows.iter().find(|r| r["id"] == id.as_str()).unwrap_or_else(|| panic!("no row {id}"));
        assert_eq!(same["skeleton"], row["skeleton"], "{id}");
    }
    assert_eq!(both["seeds"], serde_json::json!([3, 4]));
    let skeletons = |seed: u64| -> Vec<serde_json::Value> {
        let tail = format!(" seed {seed}");
        rows.iter()
            .filter(|r| r["id"].as_str().unwrap().ends_with(&tail))
            .map(|r| r["skeleton"].clone())
            .collect()
    };
    assert_ne!(skeletons(3), skeletons(4), "each seed rigs differently");
    // The summary is the plain mean over every model and seed.
    let iou = |r: &serde_json::Value| r["skeleton"]["iou"].as_f64().unwrap();
    let mean = rows.iter().map(iou).sum::<f64>() / 4.0;
    let overall = both["summaries"].as_array().unwrap().last().unwrap();
    assert!((iou(overall) - mean).abs() < 1e-9, "{overall} against {mean}");

    // Compared model by model: seed 4 alone against seeds 3 and 4 pairs both models; a file
    // against itself differs by nothing.
    let compare = |a: &str, b: &str| {
        let (a, b) = (dir.path().join(a), dir.path().join(b));
        armo(&["compare", a.to_str().unwrap(), b.to_str().unwrap()])
    };
    let out = compare("alone.json", "both.json");
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("2 models in both"), "{}", text(&out.stdout));
    let out = compare("both.json", "both.json");
    let same = text(&out.stdout);
    assert!(same.contains("| +0.00 | 0.00 | 0/2 | no |") && same.contains("| IoU |"), "{same}");
    std::fs::write(dir.path().join("other.json"), r#"{"weights": "x"}"#).unwrap();
    let out = compare("both.json", "other.json");
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("other.json: not an `armo eval --json` file"),
        "{}",
        text(&out.stderr)
    );

    // Predictions have no seed.
    let refused =
        armo(&["eval", "--gt", gt.to_str().unwrap(), "--pred", gt.to_str().unwrap(), "--seeds", "2"]);
    assert!(!refused.status.success());
    assert!(text(&refused.stderr).contains("--seeds needs --method"), "{}", text(&refused.stderr));
}
