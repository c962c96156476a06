//! The constrained decoder only emits sequences the detokeniser accepts without repair, for any
//! model (random weights, random latents, sampling at temperature 1); and the grammar admits
//! every real token sequence.

use armo_nn::decode::{DecodeOptions, Pick, Sampling, Search, beam_search, decode, decode_rows};
use armo_nn::{ArAe, ArAeConfig, Example, ORDERING};
use armo_synth::{Category, SynthConfig, generate_skeleton};
use armo_tokens::{Grammar, Strictness, TOKENS_PER_JOINT, detokenize};
use burn::tensor::{Device, Distribution, Tensor};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    #[test]
    fn random_models_decode_valid_sequences(seed in 0u64..1_000_000, cap in 1usize..10, top_k in 0usize..20) {
        let (config, model, latent) = tiny_model_and_latents(seed, 3, 3.0);
        let options = DecodeOptions {
            search: Search::Sample,
            sampling: Sampling { temperature: 1.0, top_k, top_p: 0.95, seed },
            min_joints: 1,
            max_joints: cap,
            constrained: true,
        };
        for tokens in decode(&model, latent, config.vocab(), &options) {
            prop_assert_eq!(tokens.len() % TOKENS_PER_JOINT, 0);
            prop_assert!(tokens.len() / TOKENS_PER_JOINT <= cap);
            let d = detokenize(&tokens, config.vocab(), config.quantizer(), Strictness::Reject);
            prop_assert!(d.is_ok(), "{:?}", d);
            prop_assert_eq!(d.unwrap().skeleton.len(), tokens.len() / TOKENS_PER_JOINT);
        }
    }
}

/// A tiny ArAe with random weights (seeded) and `rows` random latents of standard deviation `std`.
fn tiny_model_and_latents(seed: u64, rows: usize, std: f64) -> (ArAeConfig, ArAe, Tensor<3>) {
    let config = ArAeConfig::tiny();
    let device = Device::flex();
    device.seed(seed);
    let model = ArAe::new(&config, &device);
    let latent = Tensor::<3>::random(
        [rows, config.latent_tokens, config.latent_channels],
        Distribution::Normal(0.0, std),
        &device,
    );
    (config, model, latent)
}

/// [`tiny_model_and_latents`], then the same with a decoder that also reads a shape: a tiny ArAe
/// with shape reads, whose conditions carry random shape tokens beside the latents.
fn both_decoder_kinds(seed: u64, rows: usize, std: f64) -> [(ArAeConfig, ArAe, Tensor<3>); 2] {
    let (config, model, latent) = tiny_model_and_latents(seed, rows, std);
    let device = latent.device();
    let reading = ArAe::new(&config, &device).with_shape_reads(config.mlp_ratio, &device);
    let shape = Tensor::<3>::random(
        [rows, config.latent_tokens, config.d_model],
        Distribution::Normal(0.0, 1.0),
        &device,
    );
    let condition = Tensor::cat(vec![latent.clone(), shape], 2);
    [(config.clone(), model, latent), (config, reading, condition)]
}

#[test]
fn each_sequence_of_a_batch_decodes_as_it_would_alone() {
    // Sequences finish at different lengths and leave the batch (and its cache) as they do; the
    // others must decode on as if alone. Sequence i of a batch draws from seed ^ i.
    for (config, model, latent) in both_decoder_kinds(7, 6, 3.0) {
        each_sequence_decodes_alone(&config, &model, latent);
    }
}

fn each_sequence_decodes_alone(config: &ArAeConfig, model: &ArAe, latent: Tensor<3>) {
    let options = |seed| DecodeOptions {
        search: Search::Sample,
        sampling: Sampling { temperature: 1.0, top_k: 0, top_p: 0.95, seed },
        min_joints: 1,
        max_joints: 12,
        constrained: true,
    };
    let batch = decode(model, latent.clone(), config.vocab(), &options(99));
    let lengths: std::collections::BTreeSet<usize> = batch.iter().map(Vec::len).collect();
    assert!(
        lengths.len() > 1,
        "every sequence has the same length, so none left the batch early: {lengths:?}"
    );
    for (i, tokens) in batch.iter().enumerate() {
        let alone = decode(model, latent.clone().narrow(0, i, 1), config.vocab(), &options(99 ^ i as u64));
        assert_eq!(&alone[0], tokens, "sequence {i}");
    }
}

#[test]
fn greedy_and_sampled_rows_of_one_batch_decode_as_they_would_alone() {
    // The rigger decodes each point cloud's greedy skeleton and the sampled ones in one batch.
    let (config, model, latent) = tiny_model_and_latents(11, 5, 3.0);
    let options = DecodeOptions::greedy(12);
    let sampled = |seed| Sampling { temperature: 1.0, top_k: 0, top_p: 0.95, seed };
    let samplings = [Sampling::GREEDY, Sampling::GREEDY, sampled(5), sampled(6), sampled(7)];
    let batch = decode_rows(&model, latent.clone(), config.vocab(), &options, &samplings);
    assert_eq!(batch.len(), 5);
    for (i, (tokens, sampling)) in batch.iter().zip(&samplings).enumerate() {
        // `decode` seeds a batch's row 0 with its sampling's seed as it is.
        let alone = DecodeOptions { sampling: *sampling, ..options };
        assert_eq!(
            &decode(&model, latent.clone().narrow(0, i, 1), config.vocab(), &alone)[0],
            tokens,
            "row {i}"
        );
    }
    // Each sampled row differs from what greedy decoding gives its latent somewhere: the rows'
    // own samplings were used, not the batch's options.
    let changed = (2..5)
        .filter(|&i| decode(&model, latent.clone().narrow(0, i, 1), config.vocab(), &options)[0] != batch[i])
        .count();
    assert!(changed > 0, "temperature 1 changed none of three sequences");
}

#[test]
fn grammar_admits_generated_skeletons() {
    let config = ArAeConfig::tiny();
    let vocab = config.vocab();
    let q = config.quantizer();
    for (i, category) in Category::ALL.iter().cycle().take(40).enumerate() {
        let s = generate_skeleton(*category, i as u64, &SynthConfig::default()).skeleton;
        let space = armo_core::Normalization::fit_bounds(
            armo_core::bounds_of(&s.positions).unwrap().0,
            armo_core::bounds_of(&s.positions).unwrap().1,
            2.0,
        );
        let s = armo_core::Skeleton { positions: space.apply_all(&s.positions), ..s };
        let example = Example::new(&s, ORDERING, q);
        let mut grammar = Grammar::new(vocab, 100);
        for &t in &example.tokens {
            assert!(
                grammar.allows(t),
                "{category:?} seed {i}: token {t} refused at {}",
                grammar.tokens().len()
            );
            grammar.push(t);
        }
        assert!(grammar.allows(vocab.eos()));
    }
}

#[test]
fn grammar_forces_root_parent_and_eos_at_the_cap() {
    let vocab = ArAeConfig::tiny().vocab();
    let mut g = Grammar::new(vocab, 1);
    assert!(!g.allows(vocab.eos()), "EOS before any joint");
    for t in [10, 20, 30] {
        g.push(t);
    }
    assert!(g.allows(10) && !g.allows(11), "the root's parent is the root");
    for t in [10, 20, 30] {
        g.push(t);
    }
    assert!(g.allows(vocab.eos()));
    assert!((0..vocab.bins).all(|t| !g.allows(t)), "the joint cap forces EOS");
}

#[test]
fn cached_decoding_matches_the_full_forward_pass() {
    for (config, model, latent) in both_decoder_kinds(11, 2, 1.0) {
        cached_decoding_matches(&config, &model, latent);
    }
}

fn cached_decoding_matches(config: &ArAeConfig, model: &ArAe, latent: Tensor<3>) {
    let device = latent.device();
    let tokens: Vec<i64> = vec![config.vocab().bos() as i64, 5, 9, 200, 5, 9, 200, 5, 9, 200, 17, 3, 88];
    let t = tokens.len();
    let both: Vec<i64> = tokens.iter().chain(&tokens).copied().collect();
    let inputs =
        Tensor::<2, burn::tensor::Int>::from_data(burn::tensor::TensorData::new(both, [2, t]), &device);
    let full: Vec<f32> = model.logits(latent.clone(), inputs).into_data().try_to_vec().unwrap();
    let mut cache = armo_nn::arae::DecoderCache::default();
    let mut steps = vec![model.start_decoding(latent, config.vocab().bos(), &mut cache)];
    for &token in &tokens[1..] {
        let next = burn::tensor::TensorData::new(vec![token; 2], [2]);
        steps.push(model.decode_next(Tensor::from_data(next, &device), &mut cache));
    }
    let v = config.vocab().size() as usize;
    for (i, step) in steps.into_iter().enumerate() {
        let cached: Vec<f32> = step.into_data().try_to_vec().unwrap();
        for row in 0..2 {
            let expected = &full[(row * t + i) * v..(row * t + i + 1) * v];
            let got = &cached[row * v..(row + 1) * v];
            let worst = expected.iter().zip(got).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
            assert!(worst < 1e-3, "position {i}, row {row}: logits differ by {worst}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]
    /// Beam search is exact bookkeeping: each finished sequence is valid and its score is the
    /// log-probability a full forward pass gives it (so the reordered cache is right), sequences
    /// come most likely first, a beam of one is greedy decoding, and the re-encoding pick is one
    /// of the finished sequences; for a decoder that reads a shape too.
    #[test]
    fn beam_search_scores_its_sequences_exactly(seed in 0u64..1_000_000, cap in 1usize..6) {
        for (config, model, latent) in both_decoder_kinds(seed, 2, 3.0) {
            beam_search_is_exact(&config, &model, latent, cap)?;
        }
    }
}

fn beam_search_is_exact(
    config: &ArAeConfig,
    model: &ArAe,
    latent: Tensor<3>,
    cap: usize,
) -> Result<(), TestCaseError> {
    let vocab = config.vocab();
    let greedy = DecodeOptions::greedy(cap);
    let beams = beam_search(model, latent.clone(), vocab, &greedy, 4);
    for (i, hypotheses) in beams.iter().enumerate() {
        prop_assert!(!hypotheses.is_empty() && hypotheses.len() <= 4);
        prop_assert!(hypotheses.windows(2).all(|w| w[0].log_prob >= w[1].log_prob));
        for h in hypotheses {
            let d = detokenize(&h.tokens, vocab, config.quantizer(), Strictness::Reject);
            prop_assert!(d.is_ok(), "{:?}", d);
            prop_assert!(h.tokens.len() / TOKENS_PER_JOINT <= cap);
            let expected = sequence_log_prob(model, latent.clone().narrow(0, i, 1), &h.tokens, vocab);
            prop_assert!(
                (h.log_prob - expected).abs() < 1e-3 * expected.abs().max(1.0),
                "{} vs {expected}",
                h.log_prob
            );
        }
    }
    let reencoding = DecodeOptions { search: Search::Beam { width: 4, pick: Pick::Reencoding }, ..greedy };
    for (picked, hypotheses) in decode(model, latent.clone(), vocab, &reencoding).iter().zip(&beams) {
        prop_assert!(hypotheses.iter().any(|h| &h.tokens == picked), "the pick is a finished sequence");
    }
    let one = DecodeOptions { search: Search::Beam { width: 1, pick: Pick::Likelihood }, ..greedy };
    prop_assert_eq!(decode(model, latent.clone(), vocab, &one), decode(model, latent, vocab, &greedy));
    Ok(())
}

/// log p(tokens, EOS | latent) from one full forward pass.
fn sequence_log_prob(model: &ArAe, latent: Tensor<3>, tokens: &[u32], vocab: armo_tokens::Vocab) -> f32 {
    let inputs: Vec<i64> =
        std::iter::once(vocab.bos()).chain(tokens.iter().copied()).map(i64::from).collect();
    let t = inputs.len();
    let device = latent.device();
    let inputs =
        Tensor::<2, burn::tensor::Int>::from_data(burn::tensor::TensorData::new(inputs, [1, t]), &device);
    let logits: Vec<f32> = model.logits(latent, inputs).into_data().try_to_vec().unwrap();
    let v = vocab.size() as usize;
    let targets = tokens.iter().copied().chain([vocab.eos()]);
    targets
        .enumerate()
        .map(|(i, target)| {
            let row = &logits[i * v..(i + 1) * v];
            let top = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let log_sum = row.iter().map(|l| (l - top).exp()).sum::<f32>().ln() + top;
            row[target as usize] - log_sum
        })
        .sum()
}
