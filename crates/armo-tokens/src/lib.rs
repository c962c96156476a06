//! armo-tokens owns the skeleton token language of docs/protocol §4 (the paper's `[P1,J1,…,Pk,Jk]`):
//! 256-bin quantisation of model-space coordinates, the joint [`Ordering`]s, [`tokenize`] and
//! [`detokenize`], which snaps each parent triple to its nearest earlier joint and repairs or
//! rejects malformed sequences with a reason, never a panic, and the [`Grammar`] that says which
//! token may come next (what constrained decoding masks with).

mod grammar;
mod quantize;
mod sequence;
mod vocab;

pub use grammar::Grammar;
pub use quantize::Quantizer;
pub use sequence::{
    DetokenizeError, Detokenized, Ordering, Strictness, detokenize, joint_order, merge_shared_cells, tokenize,
};
pub use vocab::{TOKENS_PER_JOINT, Vocab};
