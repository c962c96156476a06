//! The grammar of the token language (`docs/protocol` §4) as a state machine over one sequence:
//! which token may come next. Decoders mask their logits with it, so every decoded sequence
//! detokenises: the root's parent triple is itself, each later parent triple names a joint
//! already written, no joint is written twice, EOS only between joints and within the joint range.

use crate::{TOKENS_PER_JOINT, Vocab};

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

    pub fn into_tokens(self) -> Vec<u32> {
        self.tokens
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
        self.push_unchecked(token);
    }

    /// Records `token` whether or not the grammar allows it (unconstrained decoding keeps its
    /// sequence here too).
    pub fn push_unchecked(&mut self, token: u32) {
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
