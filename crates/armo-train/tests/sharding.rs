//! A batch split into shards that run on separate threads gives the step one pass over the
//! whole batch gives (up to rounding).

mod common;

use armo_nn::{AdamW, AdamWSettings, ArAe, ArAeConfig, Batch, Example, ORDERING};
use armo_train::bench::bench_skeleton;
use armo_train::train_step;
use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor};

struct Values(Vec<f32>);

impl ModuleVisitor for Values {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.0.extend(param.val().into_data().try_to_vec::<f32>().unwrap());
    }
}

fn values(model: &ArAe) -> Vec<f32> {
    let mut v = Values(Vec::new());
    model.visit(&mut v);
    v.0
}

#[test]
fn sharded_step_matches_one_pass() {
    let config = ArAeConfig::tiny();
    let device = Device::flex().autodiff();
    // Different lengths, so the shards pad differently from the whole batch.
    let examples: Vec<Example> = [5, 9, 16, 7, 12]
        .iter()
        .enumerate()
        .map(|(v, &joints)| Example::new(&bench_skeleton(joints, v), ORDERING, config.quantizer()))
        .collect();
    let settings = AdamWSettings { beta1: 0.9, beta2: 0.99, epsilon: 1e-8, weight_decay: 0.01 };
    let mut outcomes = Vec::new();
    for parts in [1, 3] {
        device.seed(5);
        let model = ArAe::new(&config, &device);
        let shards = Batch::shards(&examples, parts, config.vocab(), config.frequency_bands, &device);
        assert_eq!(shards.len(), parts);
        let mut optimizer = AdamW::new(settings);
        let (model, loss, norm) = train_step(model, &mut optimizer, &shards, 1e-3, 1.0);
        outcomes.push((values(&model), loss, norm));
    }
    let (one, sharded) = (&outcomes[0], &outcomes[1]);
    assert!((one.1 - sharded.1).abs() < 1e-4 * one.1, "loss {} vs {}", one.1, sharded.1);
    assert!((one.2 - sharded.2).abs() < 1e-3 * one.2, "gradient norm {} vs {}", one.2, sharded.2);
    let worst = one.0.iter().zip(&sharded.0).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
    // Adam's first step moves each weight by ≈ lr·g/|g|: rounding of a tiny gradient can move
    // it a little differently, so the bound is a tenth of the learning rate.
    assert!(worst < 1e-4, "updated weights differ by {worst}");
}
