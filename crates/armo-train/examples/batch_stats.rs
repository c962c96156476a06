//! Diagnostic: how long drawing a training batch takes and how much of it is padding, for a run
//! config (synthetic skeletons only, as with no --data).
//!
//!     cargo run --release -p armo-train --example batch_stats -- configs/arae-small.json

use std::time::Instant;

use armo_nn::ORDERING;
use armo_train::RunConfig;
use armo_train::TrainingSet;

fn main() {
    let path = std::path::PathBuf::from(std::env::args().nth(1).expect("CONFIG"));
    let run = RunConfig::load(&path).unwrap();
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, Vec::new());
    let (mut real, mut padded, mut seconds) = (0usize, 0usize, 0.0);
    let steps = 50;
    for step in 1..=steps {
        let start = Instant::now();
        let batch = data.batch(run.train.seed, step, run.train.batch_size);
        seconds += start.elapsed().as_secs_f64();
        let longest = batch.iter().map(|e| e.tokens.len() + 1).max().unwrap();
        real += batch.iter().map(|e| e.tokens.len() + 1).sum::<usize>();
        padded += longest * batch.len();
    }
    println!(
        "{steps} batches of {}: {:.1} ms each to draw; real targets {:.0}% of the padded batch",
        run.train.batch_size,
        1000.0 * seconds / steps as f64,
        100.0 * real as f64 / padded as f64
    );
}
