//! Turning a latent back into skeleton tokens: incremental decoding with the key/value cache,
//! greedy / temperature / top-k / top-p sampling or beam search, and a grammar that only admits
//! sequences the detokeniser accepts as they are.
//!
//! The grammar, per 6-token pair: coordinates only inside a pair, EOS only at a pair boundary
//! (after at least one joint, and forced at the joint cap); the root's parent triple is the
//! root itself; every later parent triple is an earlier joint (a trie over the joints so far);
//! a joint never repeats an earlier joint's position.

use armo_tokens::{Grammar, Quantizer, TOKENS_PER_JOINT, Vocab};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::arae::{ArAe, DecoderCache};
use crate::batch::{Batch, Example};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// 0 = greedy (argmax).
    pub temperature: f32,
    /// Keep only the k most likely tokens (0 = all).
    pub top_k: usize,
    /// Keep the smallest set of tokens whose probability reaches p (1 = all).
    pub top_p: f32,
    pub seed: u64,
}

impl Sampling {
    pub const GREEDY: Sampling = Sampling { temperature: 0.0, top_k: 0, top_p: 1.0, seed: 0 };
}

/// How each latent's sequence is searched for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Search {
    /// One sequence, token by token with `sampling` (greedy at temperature 0).
    Sample,
    /// Beam search keeping `width` sequences under the grammar; then one finished sequence is
    /// chosen by `pick`.
    Beam { width: usize, pick: Pick },
}

/// Which of a beam search's finished sequences is the answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    /// The most likely.
    Likelihood,
    /// The one whose re-encoding lies nearest the latent: the auto-encoder checks itself, since
    /// the sequence a latent was encoded from encodes back to exactly that latent.
    Reencoding,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodeOptions {
    pub search: Search,
    /// Used by [`Search::Sample`].
    pub sampling: Sampling,
    /// At least this many joints (EOS is refused before), capped by `max_joints`.
    pub min_joints: usize,
    /// At most this many joints (and never more than the model's positions allow).
    pub max_joints: usize,
    /// Apply the grammar (off only to measure what it saves).
    pub constrained: bool,
}

impl DecodeOptions {
    /// Greedy grammar-constrained decoding of up to `max_joints` joints.
    pub fn greedy(max_joints: usize) -> Self {
        Self {
            search: Search::Sample,
            sampling: Sampling::GREEDY,
            min_joints: 1,
            max_joints,
            constrained: true,
        }
    }
}

/// Picks a token from `logits` among those `allowed`.
pub fn choose(
    logits: &[f32],
    allowed: impl Fn(u32) -> bool,
    sampling: &Sampling,
    rng: &mut StdRng,
) -> Option<u32> {
    let mut candidates: Vec<(u32, f32)> =
        logits.iter().enumerate().filter(|(t, _)| allowed(*t as u32)).map(|(t, &l)| (t as u32, l)).collect();
    if candidates.is_empty() {
        return None;
    }
    candidates.sort_by(|a, b| b.1.total_cmp(&a.1));
    if sampling.temperature <= 0.0 {
        return Some(candidates[0].0);
    }
    if sampling.top_k > 0 {
        candidates.truncate(sampling.top_k);
    }
    let top = candidates[0].1;
    let mut probs: Vec<f32> = candidates.iter().map(|c| ((c.1 - top) / sampling.temperature).exp()).collect();
    let sum: f32 = probs.iter().sum();
    probs.iter_mut().for_each(|p| *p /= sum);
    if sampling.top_p < 1.0 {
        let mut mass = 0.0;
        let keep = probs.iter().position(|p| {
            mass += p;
            mass >= sampling.top_p
        });
        let keep = keep.map_or(probs.len(), |k| k + 1);
        candidates.truncate(keep);
        probs.truncate(keep);
    }
    let total: f32 = probs.iter().sum();
    let mut r = rng.random_range(0.0..total.max(f32::MIN_POSITIVE));
    for (c, p) in candidates.iter().zip(&probs) {
        if r < *p {
            return Some(c.0);
        }
        r -= p;
    }
    candidates.last().map(|c| c.0)
}

/// Decodes each latent of `latent` `[B, M, C]` into coordinate tokens (no BOS, no EOS). For a
/// decoder that reads a shape, each row is a condition instead: the latent with the shape tokens
/// beside it (see [`ArAe::logits`]); every routine here takes either.
pub fn decode(model: &ArAe, latent: Tensor<3>, vocab: Vocab, options: &DecodeOptions) -> Vec<Vec<u32>> {
    match options.search {
        Search::Sample => {
            // Row i draws from its own generator, seeded `seed ^ i`.
            let rows = latent.dims()[0];
            let samplings: Vec<Sampling> = (0..rows)
                .map(|i| Sampling { seed: options.sampling.seed ^ i as u64, ..options.sampling })
                .collect();
            decode_rows(model, latent, vocab, options, &samplings)
        }
        Search::Beam { width, pick } => {
            let beams = beam_search(model, latent.clone(), vocab, options, width);
            match pick {
                Pick::Likelihood => beams
                    .into_iter()
                    .map(|h| h.into_iter().next().map(|h| h.tokens).unwrap_or_default())
                    .collect(),
                Pick::Reencoding => nearest_reencoding(model, latent, vocab, beams),
            }
        }
    }
}

/// Decodes each latent of `latent` `[B, M, C]` as [`decode`] does with [`Search::Sample`], row i
/// with `samplings[i]` (its `seed` seeds that row's generator as it is): greedy and sampled
/// sequences in one batch, so no sequence waits for another batch to finish. `options.search`
/// and `options.sampling` are not used.
pub fn decode_rows(
    model: &ArAe,
    latent: Tensor<3>,
    vocab: Vocab,
    options: &DecodeOptions,
    samplings: &[Sampling],
) -> Vec<Vec<u32>> {
    assert_eq!(latent.dims()[0], samplings.len(), "one sampling per latent");
    debug_assert!(matches!(options.search, Search::Sample), "decode_rows samples; it does not search beams");
    let [b, _, _] = latent.dims();
    let device = latent.device();
    let positions = model.max_positions();
    let max_joints = options.max_joints.min((positions - 1) / TOKENS_PER_JOINT);
    let mut grammars: Vec<Grammar> =
        (0..b).map(|_| Grammar::with_joint_range(vocab, options.min_joints, max_joints)).collect();
    let mut rngs: Vec<StdRng> = samplings.iter().map(|s| StdRng::seed_from_u64(s.seed)).collect();
    // The sequences still decoding, by their row in the batch: a finished one leaves the batch
    // (and the cache), so the others do not carry it to the end of the longest.
    let mut live: Vec<usize> = (0..b).collect();
    let mut cache = DecoderCache::default();
    let mut logits = model.start_decoding(latent, vocab.bos(), &mut cache);
    loop {
        let values: Vec<f32> = logits.into_data().try_to_vec::<f32>().expect("logits are f32");
        let v = values.len() / live.len();
        let mut kept_rows = Vec::with_capacity(live.len());
        let mut next = Vec::with_capacity(live.len());
        for (row, &i) in live.iter().enumerate() {
            let g = &grammars[i];
            let logits = &values[row * v..(row + 1) * v];
            let full = g.tokens().len() + 1 >= positions;
            let picked = if full {
                None
            } else if options.constrained {
                choose(logits, |t| g.allows(t), &samplings[i], &mut rngs[i])
            } else {
                choose(logits, |_| true, &samplings[i], &mut rngs[i])
            };
            if let Some(t) = picked.filter(|&t| t != vocab.eos() && t != vocab.pad() && t != vocab.bos()) {
                if options.constrained {
                    grammars[i].push(t);
                } else {
                    grammars[i].push_unchecked(t);
                }
                kept_rows.push(row as i64);
                next.push(t as i64);
            }
        }
        if next.is_empty() {
            break;
        }
        if next.len() < live.len() {
            cache.reorder(Tensor::<1, Int>::from_data(
                TensorData::new(kept_rows.clone(), [kept_rows.len()]),
                &device,
            ));
            live = kept_rows.iter().map(|&row| live[row as usize]).collect();
        }
        let tokens = Tensor::<1, Int>::from_data(TensorData::new(next, [live.len()]), &device);
        logits = model.decode_next(tokens, &mut cache);
    }
    grammars.into_iter().map(Grammar::into_tokens).collect()
}

/// A finished sequence of a beam search.
#[derive(Clone, Debug, PartialEq)]
pub struct Hypothesis {
    pub tokens: Vec<u32>,
    /// The summed log-probability of its tokens and its EOS.
    pub log_prob: f32,
}

struct Beam {
    grammar: Grammar,
    /// −∞ for a row that holds no live sequence.
    log_prob: f32,
}

impl Beam {
    fn live(&self) -> bool {
        self.log_prob > f32::NEG_INFINITY
    }
}

/// Grammar-constrained beam search (`options.constrained` is implied; `sampling` is unused): for
/// each latent of `latent` `[B, M, C]`, up to `width` finished sequences, most likely first.
pub fn beam_search(
    model: &ArAe,
    latent: Tensor<3>,
    vocab: Vocab,
    options: &DecodeOptions,
    width: usize,
) -> Vec<Vec<Hypothesis>> {
    let [b, m, c] = latent.dims();
    let k = width.max(1);
    let device = latent.device();
    let positions = model.max_positions();
    let max_joints = options.max_joints.min((positions - 1) / TOKENS_PER_JOINT);
    let fresh = Grammar::with_joint_range(vocab, options.min_joints, max_joints);
    let dead = || Beam { grammar: fresh.clone(), log_prob: f32::NEG_INFINITY };
    // Row i·k + j holds beam j of latent i. Only beam 0 starts live, so the first step's k best
    // tokens become k distinct beams.
    let mut beams: Vec<Beam> = (0..b * k)
        .map(|r| if r % k == 0 { Beam { grammar: fresh.clone(), log_prob: 0.0 } } else { dead() })
        .collect();
    let mut finished: Vec<Vec<Hypothesis>> = vec![Vec::new(); b];
    let latent = latent.reshape([b, 1, m, c]).repeat_dim(1, k).reshape([b * k, m, c]);
    let mut cache = DecoderCache::default();
    let mut logits = model.start_decoding(latent, vocab.bos(), &mut cache);
    loop {
        let values: Vec<f32> = logits.into_data().try_to_vec::<f32>().expect("logits are f32");
        let v = values.len() / (b * k);
        let mut next: Vec<Beam> = Vec::with_capacity(b * k);
        let mut sources = Vec::with_capacity(b * k);
        let mut tokens = Vec::with_capacity(b * k);
        for (i, done) in finished.iter_mut().enumerate() {
            // (score, source row, token) of every extension of a live beam by one of its k best
            // allowed tokens: enough to hold the k best extensions overall.
            let mut candidates: Vec<(f32, usize, u32)> = Vec::new();
            for r in i * k..(i + 1) * k {
                let beam = &beams[r];
                if !beam.live() {
                    continue;
                }
                if beam.grammar.tokens().len() + 1 >= positions {
                    // No position left: the sequence ends here.
                    done.push(Hypothesis { tokens: beam.grammar.tokens().to_vec(), log_prob: beam.log_prob });
                    continue;
                }
                let row = log_softmax(&values[r * v..(r + 1) * v]);
                let mut allowed: Vec<(f32, u32)> =
                    row.into_iter().zip(0u32..).filter(|&(_, t)| beam.grammar.allows(t)).collect();
                allowed.sort_by(|a, b| b.0.total_cmp(&a.0));
                candidates.extend(allowed.into_iter().take(k).map(|(l, t)| (beam.log_prob + l, r, t)));
            }
            candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
            let first = next.len();
            for (score, r, t) in candidates {
                if next.len() - first == k {
                    break;
                }
                if t == vocab.eos() {
                    done.push(Hypothesis { tokens: beams[r].grammar.tokens().to_vec(), log_prob: score });
                } else {
                    let mut grammar = beams[r].grammar.clone();
                    grammar.push(t);
                    next.push(Beam { grammar, log_prob: score });
                    sources.push(r as i64);
                    tokens.push(t as i64);
                }
            }
            done.sort_by(|a, b| b.log_prob.total_cmp(&a.log_prob));
            done.truncate(k);
            // Extending a sequence only lowers its score: once k finished ones beat the best
            // live beam, this latent is settled.
            let settled =
                done.len() == k && next.get(first).is_none_or(|best| best.log_prob <= done[k - 1].log_prob);
            if settled {
                next[first..].iter_mut().for_each(|beam| beam.log_prob = f32::NEG_INFINITY);
            }
            while next.len() - first < k {
                next.push(dead());
                sources.push((i * k) as i64);
                tokens.push(vocab.pad() as i64);
            }
        }
        beams = next;
        if !beams.iter().any(Beam::live) {
            break;
        }
        cache.reorder(Tensor::<1, Int>::from_data(TensorData::new(sources, [b * k]), &device));
        let tokens = Tensor::<1, Int>::from_data(TensorData::new(tokens, [b * k]), &device);
        logits = model.decode_next(tokens, &mut cache);
    }
    finished
}

fn log_softmax(logits: &[f32]) -> Vec<f32> {
    let top = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let log_sum = logits.iter().map(|l| (l - top).exp()).sum::<f32>().ln() + top;
    logits.iter().map(|l| l - log_sum).collect()
}

/// For each condition's latent, the candidate whose re-encoding is nearest it (squared
/// distance); an empty sequence where a latent has no candidate.
fn nearest_reencoding(
    model: &ArAe,
    condition: Tensor<3>,
    vocab: Vocab,
    candidates: Vec<Vec<Hypothesis>>,
) -> Vec<Vec<u32>> {
    let quantizer = Quantizer { bins: vocab.bins };
    let owners: Vec<i64> =
        candidates.iter().enumerate().flat_map(|(i, c)| std::iter::repeat_n(i as i64, c.len())).collect();
    let mut best: Vec<(f32, Vec<u32>)> = vec![(f32::INFINITY, Vec::new()); candidates.len()];
    if owners.is_empty() {
        return best.into_iter().map(|b| b.1).collect();
    }
    let examples: Vec<Example> =
        candidates.iter().flatten().map(|h| Example::from_tokens(h.tokens.clone(), quantizer)).collect();
    let device = condition.device();
    let batch = Batch::new(&examples, vocab, model.frequency_bands(), &device);
    let encoded = model.encode(batch.features, batch.padding);
    let n = owners.len();
    let rows = Tensor::<1, Int>::from_data(TensorData::new(owners.clone(), [n]), &device);
    let target = model.latent_of(condition).select(0, rows);
    let distances: Vec<f32> =
        (encoded - target).powi_scalar(2).sum_dim(2).sum_dim(1).into_data().try_to_vec::<f32>().expect("f32");
    for ((owner, distance), example) in owners.into_iter().zip(distances).zip(examples) {
        let slot = &mut best[owner as usize];
        if distance < slot.0 {
            *slot = (distance, example.tokens);
        }
    }
    best.into_iter().map(|b| b.1).collect()
}

/// Encodes `examples` and decodes their latents back to tokens.
pub fn reconstruct(
    model: &ArAe,
    config: &crate::config::ArAeConfig,
    examples: &[Example],
    options: &DecodeOptions,
    device: &Device,
) -> Vec<Vec<u32>> {
    let batch = Batch::new(examples, config.vocab(), config.frequency_bands, device);
    let latent = model.encode(batch.features, batch.padding);
    decode(model, latent, config.vocab(), options)
}
