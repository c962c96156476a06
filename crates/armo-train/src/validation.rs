//! Validation while training and in `armo eval --arae`: held-out skeletons encoded and decoded,
//! scored by CD-J2J in evaluation space (cross-entropy alone does not track skeleton quality).

use armo_core::{Normalization, Skeleton};
use armo_nn::{ArAe, ArAeConfig, DecodeOptions, Example, ORDERING, reconstruct};
use armo_tokens::{Strictness, detokenize};
use burn::tensor::Device;
use rayon::prelude::*;
use serde::Serialize;

use crate::training_set::HeldOut;

/// A named set of validation skeletons in model space.
pub struct ValidationSet {
    pub name: String,
    pub skeletons: Vec<HeldOut>,
}

/// Scores of one validation pass over one set.
#[derive(Clone, Debug, Serialize)]
pub struct ValidationScore {
    pub set: String,
    pub skeletons: usize,
    /// Mean CD-J2J of the reconstructions, evaluation space ×100 (docs/protocol §2).
    pub cd_j2j: f64,
    pub cd_j2j_median: f64,
    /// Share of skeletons whose tokens came back exactly.
    pub exact: f64,
    /// Mean |joints decoded − joints in the input's tokens|.
    pub joint_count_error: f64,
    /// Each skeleton of the set, in order.
    pub per_skeleton: Vec<Reconstruction>,
}

/// How one skeleton came back through the auto-encoder.
#[derive(Clone, Debug, Serialize)]
pub struct Reconstruction {
    pub label: String,
    /// Joints of the skeleton as tokens (joints sharing a bin cell merged into one).
    pub joints: usize,
    pub decoded_joints: usize,
    /// Evaluation space ×100.
    pub cd_j2j: f64,
    pub exact: bool,
}

/// Reconstruction of every validation skeleton, decoded with `options`.
pub fn validate(
    model: &ArAe,
    config: &ArAeConfig,
    sets: &[ValidationSet],
    options: &DecodeOptions,
) -> Vec<ValidationScore> {
    let device = Device::flex();
    sets.iter()
        .filter(|s| !s.skeletons.is_empty())
        .map(|set| {
            // Chunks decode on all cores.
            let scored: Vec<Reconstruction> = set
                .skeletons
                .par_chunks(16)
                .flat_map_iter(|chunk| {
                    let examples: Vec<Example> = chunk
                        .iter()
                        .map(|h| Example::new(&h.skeleton, ORDERING, config.quantizer()))
                        .collect();
                    let tokens = reconstruct(model, config, &examples, options, &device);
                    chunk
                        .iter()
                        .zip(tokens)
                        .map(|(held_out, tokens)| score(held_out, &tokens, config))
                        .collect::<Vec<_>>()
                })
                .collect();
            summarize(&set.name, scored)
        })
        .collect()
}

/// How decoded `tokens` compare with the held-out skeleton they should give back.
pub fn score(held_out: &HeldOut, tokens: &[u32], config: &ArAeConfig) -> Reconstruction {
    let eval_space = Normalization { center: armo_core::Vec3::ZERO, scale: 0.5 };
    let example = Example::new(&held_out.skeleton, ORDERING, config.quantizer());
    // Nothing decoded: score it as the root alone would.
    let decoded = detokenize(tokens, config.vocab(), config.quantizer(), Strictness::Repair)
        .map(|d| d.skeleton)
        .unwrap_or_else(|_| Skeleton {
            names: vec!["root".into()],
            positions: vec![armo_core::Vec3::ZERO],
            parents: vec![None],
        });
    Reconstruction {
        label: held_out.label.clone(),
        joints: example.joints(),
        decoded_joints: decoded.len(),
        cd_j2j: 100.0 * armo_eval::joint_chamfer(&decoded, &held_out.skeleton, &eval_space),
        exact: tokens == example.tokens,
    }
}

/// The scores of one set from its skeletons' reconstructions.
pub fn summarize(name: &str, scored: Vec<Reconstruction>) -> ValidationScore {
    let n = scored.len().max(1);
    let cds: Vec<f64> = scored.iter().map(|s| s.cd_j2j).collect();
    let exact = scored.iter().filter(|s| s.exact).count();
    let count_error: usize = scored.iter().map(|s| s.joints.abs_diff(s.decoded_joints)).sum();
    let mut sorted = cds.clone();
    sorted.sort_by(f64::total_cmp);
    ValidationScore {
        set: name.to_string(),
        skeletons: scored.len(),
        cd_j2j: cds.iter().sum::<f64>() / n as f64,
        cd_j2j_median: sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN),
        exact: exact as f64 / n as f64,
        joint_count_error: count_error as f64 / n as f64,
        per_skeleton: scored,
    }
}
