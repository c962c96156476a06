//! Stopping a run and resuming it from its checkpoint gives bit-identical weights and the same
//! losses as running it straight through. (One test in this binary: burn's seed is global.)

mod common;

use armo_nn::ORDERING;
use armo_train::TrainingSet;

#[test]
fn resumed_run_matches_uninterrupted_run() {
    let run = common::tiny_run(6);
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, Vec::new());
    let tmp = tempfile::tempdir().unwrap();
    let (straight, split) = (tmp.path().join("straight"), tmp.path().join("split"));

    let a = common::train(&run, &data, &straight, false, None).unwrap();
    assert_eq!(a.step, 6);

    let first = common::train(&run, &data, &split, false, Some(3)).unwrap();
    assert_eq!(first.step, 3);
    assert!(!split.join("model.safetensors").exists(), "a paused run has no final weights");
    // Starting again without --resume must refuse rather than overwrite.
    assert!(common::train(&run, &data, &split, false, None).is_err());
    let b = common::train(&run, &data, &split, true, None).unwrap();
    assert_eq!(b.step, 6);

    assert_eq!(common::losses(&straight), common::losses(&split));
    let weights = |dir: &std::path::Path| common::parameters(&run.model, &dir.join("model.safetensors"));
    let (wa, wb) = (weights(&straight), weights(&split));
    assert_eq!(wa.len(), wb.len());
    for ((name, a), (_, b)) in wa.iter().zip(&wb) {
        assert!(a == b, "{name} differs after resume");
    }
    // The optimizer moments, too.
    let oa = std::fs::read(straight.join("checkpoint/optimizer.safetensors")).unwrap();
    let ob = std::fs::read(split.join("checkpoint/optimizer.safetensors")).unwrap();
    assert!(oa == ob, "optimizer state differs after resume");
}
