//! A tiny ArAE memorises a handful of skeletons in seconds: loss falls and greedy decoding of
//! their latents gives their tokens back.

mod common;

use armo_core::{Skeleton, Vec3};
use armo_nn::{
    AdamW, AdamWSettings, ArAe, ArAeConfig, Batch, DecodeOptions, Example, ORDERING, Pick, Search,
    reconstruct,
};
use armo_train::train_step;
use burn::module::Module;
use burn::tensor::Device;

fn chain(n: usize, bend: f32, offset: f32) -> Skeleton {
    let positions: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(offset + bend * (i as f32 * 0.7).sin(), -0.8 + 0.3 * i as f32, 0.1 * i as f32))
        .collect();
    Skeleton {
        names: (0..n).map(|i| format!("j{i}")).collect(),
        positions,
        parents: (0..n).map(|i| i.checked_sub(1)).collect(),
    }
}

fn star() -> Skeleton {
    Skeleton {
        names: (0..5).map(|i| format!("s{i}")).collect(),
        positions: vec![Vec3::ZERO, Vec3::X * 0.5, -Vec3::X * 0.5, Vec3::Y * 0.6, Vec3::new(0.2, -0.5, 0.3)],
        parents: vec![None, Some(0), Some(0), Some(0), Some(0)],
    }
}

#[test]
fn tiny_model_memorises_four_skeletons() {
    let config = ArAeConfig::tiny();
    let device = Device::flex().autodiff();
    device.seed(3);
    let skeletons = [chain(4, 0.2, 0.0), chain(6, 0.4, -0.3), chain(3, -0.3, 0.5), star()];
    let examples: Vec<Example> =
        skeletons.iter().map(|s| Example::new(s, ORDERING, config.quantizer())).collect();
    let batch = Batch::new(&examples, config.vocab(), config.frequency_bands, &device);
    let mut model = ArAe::new(&config, &device);
    let mut optimizer =
        AdamW::new(AdamWSettings { beta1: 0.9, beta2: 0.99, epsilon: 1e-8, weight_decay: 0.0 });
    let mut first = None;
    let mut last = f64::NAN;
    for _ in 0..300 {
        let (m, loss, _) = train_step(model, &mut optimizer, std::slice::from_ref(&batch), 3e-3, 1.0);
        model = m;
        first.get_or_insert(loss);
        last = loss;
        if loss < 0.01 {
            break;
        }
    }
    let first = first.unwrap();
    assert!(last < 0.05 && last < first / 50.0, "loss {first} → {last}");
    let options = DecodeOptions::greedy(config.max_joints);
    let model = model.valid();
    let decoded = reconstruct(&model, &config, &examples, &options, &Device::flex());
    for (example, tokens) in examples.iter().zip(&decoded) {
        assert_eq!(*tokens, example.tokens);
    }
    // A beam's candidates picked by re-encoding: the memorised sequence encodes back to its own
    // latent, so it wins.
    let search = Search::Beam { width: 3, pick: Pick::Reencoding };
    let decoded =
        reconstruct(&model, &config, &examples, &DecodeOptions { search, ..options }, &Device::flex());
    for (example, tokens) in examples.iter().zip(&decoded) {
        assert_eq!(*tokens, example.tokens);
    }
}
