//! Turning a latent back into skeleton tokens: incremental decoding with the key/value cache,
//! greedy / temperature / top-k / top-p sampling, and a grammar that only admits sequences the
//! detokeniser accepts as they are.
//!
//! The grammar, per 6-token pair: coordinates only inside a pair, EOS only at a pair boundary
//! (after at least one joint, and forced at the joint cap); the root's parent triple is the
//! root itself; every later parent triple is an earlier joint (a trie over the joints so far);
//! a joint never repeats an earlier joint's position.

use armo_tokens::{TOKENS_PER_JOINT, Vocab};
use burn::tensor::{Int, Tensor, TensorData};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::arae::{ArAe, DecoderCache};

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

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecodeOptions {
    pub sampling: Sampling,
    /// At least this many joints (EOS is refused before), capped by `max_joints`.
    pub min_joints: usize,
    /// At most this many joints (and never more than the model's positions allow).
    pub max_joints: usize,
    /// Apply the grammar (off only to measure what it saves).
    pub constrained: bool,
}

/// The token grammar's state for one sequence.
#[derive(Clone, Debug)]
pub struct Grammar {
    vocab: Vocab,
    min_joints: usize,
    max_joints: usize,
    tokens: Vec<u32>,
    /// Joint triples written so far.
    joints: Vec<[u32; 3]>,
}

impl Grammar {
    pub fn new(vocab: Vocab, max_joints: usize) -> Self {
        Self::with_joint_range(vocab, 1, max_joints)
    }

    /// A grammar that also refuses EOS before `min_joints` joints (joint-count control).
    pub fn with_joint_range(vocab: Vocab, min_joints: usize, max_joints: usize) -> Self {
        let max_joints = max_joints.max(1);
        Self {
            vocab,
            min_joints: min_joints.clamp(1, max_joints),
            max_joints,
            tokens: Vec::new(),
            joints: Vec::new(),
        }
    }

    pub fn tokens(&self) -> &[u32] {
        &self.tokens
    }

    /// Whether `token` may come next.
    pub fn allows(&self, token: u32) -> bool {
        let slot = self.tokens.len() % TOKENS_PER_JOINT;
        let pair = &self.tokens[self.tokens.len() - slot..];
        if token == self.vocab.eos() {
            return slot == 0 && self.joints.len() >= self.min_joints;
        }
        if !self.vocab.is_coordinate(token) {
            return false;
        }
        if slot == 0 && self.joints.len() >= self.max_joints {
            return false;
        }
        if self.joints.is_empty() {
            // The root: its parent triple is itself.
            return slot < 3 || token == pair[slot - 3];
        }
        match slot {
            0..=2 => self.joints.iter().any(|j| j[..slot] == pair[..slot] && j[slot] == token),
            5 => !self.joints.iter().any(|j| j[0] == pair[3] && j[1] == pair[4] && j[2] == token),
            _ => true,
        }
    }

    pub fn push(&mut self, token: u32) {
        debug_assert!(self.allows(token));
        if token == self.vocab.eos() {
            return;
        }
        self.tokens.push(token);
        if self.tokens.len().is_multiple_of(TOKENS_PER_JOINT) {
            let n = self.tokens.len();
            self.joints.push([self.tokens[n - 3], self.tokens[n - 2], self.tokens[n - 1]]);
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

/// Decodes each latent of `latent` `[B, M, C]` into coordinate tokens (no BOS, no EOS).
pub fn decode(model: &ArAe, latent: Tensor<3>, vocab: Vocab, options: &DecodeOptions) -> Vec<Vec<u32>> {
    let [b, _, _] = latent.dims();
    let device = latent.device();
    let positions = model.max_positions();
    let max_joints = options.max_joints.min((positions - 1) / TOKENS_PER_JOINT);
    let mut grammars: Vec<Grammar> =
        (0..b).map(|_| Grammar::with_joint_range(vocab, options.min_joints, max_joints)).collect();
    let mut done = vec![false; b];
    let mut rngs: Vec<StdRng> =
        (0..b).map(|i| StdRng::seed_from_u64(options.sampling.seed ^ i as u64)).collect();
    let mut cache = DecoderCache::default();
    let mut logits = model.start_decoding(latent, vocab.bos(), &mut cache);
    loop {
        let values: Vec<f32> = logits.into_data().try_to_vec::<f32>().expect("logits are f32");
        let v = values.len() / b;
        let mut next = Vec::with_capacity(b);
        for i in 0..b {
            let token = if done[i] {
                vocab.pad()
            } else {
                let g = &grammars[i];
                let row = &values[i * v..(i + 1) * v];
                let full = g.tokens().len() + 1 >= positions;
                let picked = if full {
                    None
                } else if options.constrained {
                    choose(row, |t| g.allows(t), &options.sampling, &mut rngs[i])
                } else {
                    choose(row, |_| true, &options.sampling, &mut rngs[i])
                };
                match picked {
                    Some(t) if t != vocab.eos() && t != vocab.pad() && t != vocab.bos() => {
                        if options.constrained {
                            grammars[i].push(t);
                        } else {
                            grammars[i].tokens.push(t);
                        }
                        t
                    }
                    _ => {
                        done[i] = true;
                        vocab.pad()
                    }
                }
            };
            next.push(token as i64);
        }
        if done.iter().all(|&d| d) {
            break;
        }
        let tokens = Tensor::<1, Int>::from_data(TensorData::new(next, [b]), &device);
        logits = model.decode_next(tokens, &mut cache);
    }
    grammars.into_iter().map(|g| g.tokens).collect()
}
