//! A run folder survives a kill at any point: before its first checkpoint (resume starts over,
//! and so does a plain restart), between the two renames of a checkpoint swap (the previous
//! checkpoint is put back), and in the middle of writing a checkpoint (the half is dropped).
//! (One test in this binary: burn's seed is global.)

mod common;

use armo_nn::ORDERING;
use armo_train::TrainingSet;

#[test]
fn runs_resume_or_restart_from_any_kill_point() {
    let run = common::tiny_run(4);
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, Vec::new());
    let tmp = tempfile::tempdir().unwrap();
    let straight = tmp.path().join("straight");
    common::train(&run, &data, &straight, false, None).unwrap();

    // Killed before its first checkpoint: config and some log rows, no checkpoint/.
    let early = tmp.path().join("early");
    common::train(&run, &data, &early, false, Some(2)).unwrap();
    std::fs::remove_dir_all(early.join("checkpoint")).unwrap();
    let resumed = common::train(&run, &data, &early, true, None).unwrap();
    assert_eq!(resumed.step, 4);
    assert_eq!(
        common::losses(&early),
        common::losses(&straight),
        "--resume starts such a run over from step 0"
    );
    let restart = tmp.path().join("restart");
    common::train(&run, &data, &restart, false, Some(2)).unwrap();
    std::fs::remove_dir_all(restart.join("checkpoint")).unwrap();
    assert_eq!(common::train(&run, &data, &restart, false, None).unwrap().step, 4);

    // Killed between the swap's two renames: only checkpoint.old/ (and a half-written .new).
    let swap = tmp.path().join("swap");
    common::train(&run, &data, &swap, false, Some(2)).unwrap();
    std::fs::rename(swap.join("checkpoint"), swap.join("checkpoint.old")).unwrap();
    std::fs::create_dir(swap.join("checkpoint.new")).unwrap();
    std::fs::write(swap.join("checkpoint.new/model.safetensors"), b"half").unwrap();
    let resumed = common::train(&run, &data, &swap, true, None).unwrap();
    assert_eq!(resumed.step, 4);
    assert_eq!(
        common::losses(&swap),
        common::losses(&straight),
        "resumed from the restored step-2 checkpoint"
    );
    assert!(!swap.join("checkpoint.old").exists() && !swap.join("checkpoint.new").exists());
    // A finished run without its checkpoint is left alone, with or without --resume.
    std::fs::remove_dir_all(straight.join("checkpoint")).unwrap();
    let log = std::fs::read(straight.join("log.csv")).unwrap();
    assert!(common::train(&run, &data, &straight, false, None).is_err());
    assert!(common::train(&run, &data, &straight, true, None).is_err());
    assert_eq!(std::fs::read(straight.join("log.csv")).unwrap(), log, "the finished run's log was touched");

    let weights = |dir: &std::path::Path| common::parameters(&run.model, &dir.join("model.safetensors"));
    assert!(weights(&straight) == weights(&swap), "final weights differ from the uninterrupted run");
}
