//! Building a data set from a folder of good, duplicated and hostile files.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use armo_dataset::build::{Filters, assemble, examine_all, scan, unique_ids};
use armo_dataset::read_parquet;

fn build(input: &Path, out: &Path, shard: Option<(usize, usize)>) -> usize {
    let found = scan(&[input.to_path_buf()]).unwrap().into_iter().map(|f| (f, input.to_path_buf())).collect();
    let files = unique_ids(found);
    let files: Vec<_> = files
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard.is_none_or(|(i, n)| k % n == i))
        .map(|(_, f)| f)
        .collect();
    let labels = HashMap::from([("good/tube_a.glb".to_string(), "other".to_string())]);
    examine_all(&files, out, &labels, &Filters::default(), &|| {}).unwrap()
}

#[test]
fn a_build_keeps_good_models_drops_bad_ones_with_reasons_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir_all(input.join("good")).unwrap();
    std::fs::create_dir_all(input.join("bad")).unwrap();
    for (name, rings, joints) in [("tube_a", 9, 3), ("tube_b", 13, 4), ("tube_c", 17, 5)] {
        let tube = armo_testkit::rigged_tube(1.0 + rings as f32 * 0.1, rings, joints);
        armo_io::write_model(&tube, &input.join(format!("good/{name}.glb"))).unwrap();
    }
    std::fs::copy(input.join("good/tube_b.glb"), input.join("good/tube_b_copy.glb")).unwrap();
    let bytes = std::fs::read(input.join("good/tube_a.glb")).unwrap();
    std::fs::write(input.join("bad/truncated.glb"), &bytes[..bytes.len() / 2]).unwrap();
    std::fs::write(
        input.join("bad/random.glb"),
        (0..4000u32).map(|i| (i * 7919 % 251) as u8).collect::<Vec<_>>(),
    )
    .unwrap();
    std::fs::write(input.join("bad/empty.fbx"), b"").unwrap();
    std::fs::write(input.join("bad/nan_rig.txt"), "joints root nan 0 0\nroot root\n").unwrap();
    let unrigged = armo_core::Model::unrigged(armo_testkit::rigged_tube(1.0, 5, 2).mesh);
    armo_io::write_model(&unrigged, &input.join("bad/bare.glb")).unwrap();

    let out = dir.path().join("set");
    assert_eq!(build(&input, &out, None), 9);
    let summary = assemble(&out, 2, &HashSet::new(), None).unwrap();
    assert_eq!(summary.kept, 3, "{summary:?}");
    let reasons: HashMap<String, usize> = summary.rejected.iter().cloned().collect();
    assert_eq!(reasons.get("duplicate"), Some(&1), "{reasons:?}");
    assert_eq!(reasons.get("no_skeleton"), Some(&1), "{reasons:?}");
    assert_eq!(reasons.get("unreadable"), Some(&4), "{reasons:?}");
    // Every kept row reads back, in model space.
    let rows: Vec<_> = summary.shards.iter().flat_map(|s| read_parquet(s).unwrap()).collect();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let (lo, hi) = row.model.mesh.bounds().unwrap();
        assert!(((hi - lo).max_element() - 2.0).abs() < 1e-4 && (lo + hi).length() < 1e-4);
    }
    let index = std::fs::read_to_string(out.join("index.csv")).unwrap();
    assert!(index.contains("good/tube_a,") && index.contains(",other,labels,"), "{index}");
    assert!(index.contains(",guess,"), "unlabelled models get a guess, marked: {index}");
    let rejects = std::fs::read_to_string(out.join("rejects.csv")).unwrap();
    for name in ["truncated.glb", "random.glb", "empty.fbx", "nan_rig.txt", "bare.glb", "tube_b_copy.glb"] {
        assert!(rejects.contains(name), "{name} missing from {rejects}");
    }
    // A rerun does nothing again; two half jobs and a merge give the same set.
    assert_eq!(build(&input, &out, None), 0);
    let halves = dir.path().join("halves");
    assert_eq!(build(&input, &halves, Some((0, 2))) + build(&input, &halves, Some((1, 2))), 9);
    assemble(&halves, 2, &HashSet::new(), None).unwrap();
    assert_eq!(std::fs::read_to_string(halves.join("index.csv")).unwrap(), index);
    // A model rejected at review leaves the set; other filters need a fresh folder.
    let summary = assemble(&out, 2, &HashSet::from(["good/tube_c".to_string()]), None).unwrap();
    assert_eq!(summary.kept, 2);
    assert!(!std::fs::read_to_string(out.join("index.csv")).unwrap().contains("tube_c"));
    let strict = Filters { min_triangles: 1000, ..Filters::default() };
    let files = unique_ids(vec![(input.join("good/tube_a.glb"), input.clone())]);
    assert!(examine_all(&files, &out, &HashMap::new(), &strict, &|| {}).is_err());
    // Two files of one name get ids with their extensions.
    let ids =
        unique_ids(vec![(input.join("x/a.glb"), input.clone()), (input.join("x/a.fbx"), input.clone())]);
    assert_eq!(ids.iter().map(|(_, id)| id.as_str()).collect::<Vec<_>>(), ["x/a.glb", "x/a.fbx"]);
}

#[test]
fn a_model_standing_on_its_tail_is_flagged_and_fix_up_turns_it_onto_its_legs() {
    // The glTF reading of this Luanti horse stands on its tail (legs sticking out sideways);
    // a cow of the same game is boxy and taller than long but stands right.
    let shared = armo_testkit::shared_rigged_dir();
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir_all(&input).unwrap();
    for name in ["mobs_mc_horse", "mobs_mc_cow"] {
        std::fs::copy(shared.join(format!("luanti_mobs_mc/{name}.glb")), input.join(format!("{name}.glb")))
            .unwrap();
    }
    let labels = HashMap::from([
        ("mobs_mc_horse.glb".to_string(), "animal".to_string()),
        ("mobs_mc_cow.glb".to_string(), "animal".to_string()),
    ]);
    let files = unique_ids(
        scan(std::slice::from_ref(&input)).unwrap().into_iter().map(|f| (f, input.clone())).collect(),
    );
    let read = |fix_up_axis: bool| {
        let out = dir.path().join(format!("set-{fix_up_axis}"));
        let filters = Filters { fix_up_axis, ..Filters::default() };
        examine_all(&files, &out, &labels, &filters, &|| {}).unwrap();
        let summary = assemble(&out, 8, &HashSet::new(), None).unwrap();
        assert_eq!(summary.kept, 2);
        let index = std::fs::read_to_string(out.join("index.csv")).unwrap();
        let models: HashMap<String, armo_core::Model> =
            summary.shards.iter().flat_map(|s| read_parquet(s).unwrap()).map(|r| (r.id, r.model)).collect();
        (index, models)
    };
    let row = |index: &str, id: &str| index.lines().find(|l| l.starts_with(id)).unwrap().to_string();
    let (index, before) = read(false);
    assert!(row(&index, "mobs_mc_horse").contains("stands_tall"), "{index}");
    assert!(!row(&index, "mobs_mc_cow").contains("stands_tall"), "{index}");
    let (index, after) = read(true);
    let horse = row(&index, "mobs_mc_horse");
    assert!(!horse.contains("stands_tall") && horse.ends_with(",+z"), "{horse}");
    assert!(row(&index, "mobs_mc_cow").ends_with(','), "the cow is left as it was: {index}");
    assert_eq!(before["mobs_mc_cow"], after["mobs_mc_cow"]);
    // Turned, the horse is longer than tall, still in model space, and its hooves (the lowest
    // vertices) are under its legs' joints, not beside them.
    let horse = &after["mobs_mc_horse"];
    let (lo, hi) = horse.mesh.bounds().unwrap();
    let e = hi - lo;
    assert!(e.z.max(e.x) > e.y, "{e}");
    assert!(((hi - lo).max_element() - 2.0).abs() < 1e-4 && (lo + hi).length() < 1e-4);
    let skeleton = &horse.rig.as_ref().unwrap().skeleton;
    let root = skeleton.roots()[0];
    assert!(skeleton.positions[root].y > lo.y + 0.4 * e.y, "the body is above the ground");
}
