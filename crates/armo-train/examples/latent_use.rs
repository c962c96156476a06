//! Diagnostic: teacher-forced loss of a checkpoint with each skeleton's own latent vs. with the
//! latents rolled by one across the batch. A model that ignores its latent scores the same.
//!
//!     cargo run --release -p armo-train --example latent_use -- RUN_DIR

use armo_nn::ORDERING;
use armo_nn::{Batch, load_weights};
use armo_train::RunConfig;
use armo_train::TrainingSet;
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor};

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).expect("RUN_DIR"));
    let run = RunConfig::load(&dir.join("config.json")).unwrap();
    let device = Device::flex();
    let model = load_weights(&run.model, &dir.join("checkpoint/model.safetensors"), &device).unwrap();
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, Vec::new());
    let examples = data.batch(99, 1, 32);
    let batch = Batch::new(&examples, run.model.vocab(), run.model.frequency_bands, &device);
    let latent = model.encode(batch.features.clone(), batch.padding.clone());
    let [b, m, c] = latent.dims();
    let rolled = Tensor::cat(
        vec![latent.clone().slice([1..b, 0..m, 0..c]), latent.clone().slice([0..1, 0..m, 0..c])],
        0,
    );
    for (name, l) in [("own latent", latent), ("rolled latent", rolled)] {
        let logits = model.logits(l, batch.inputs.clone());
        let [b, t, v] = logits.dims();
        let lp =
            log_softmax(logits.reshape([b * t, v]), 1).gather(1, batch.targets.clone().reshape([b * t, 1]));
        let loss =
            (lp * batch.target_weights.clone().reshape([b * t, 1])).sum().neg() / batch.target_count as f64;
        println!("{name}: loss {:.4}", loss.into_scalar::<f32>());
    }
}
