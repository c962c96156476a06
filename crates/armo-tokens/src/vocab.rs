/// Tokens per joint: parent xyz, then joint xyz.
pub const TOKENS_PER_JOINT: usize = 6;

/// Token ids: coordinate bins first, then PAD, BOS, EOS, then control tokens (reserved for
/// conditioning such as a joint-count target).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Vocab {
    pub bins: u32,
    pub control_tokens: u32,
}

impl Default for Vocab {
    fn default() -> Self {
        Self { bins: 256, control_tokens: 0 }
    }
}

impl Vocab {
    pub fn pad(&self) -> u32 {
        self.bins
    }
    pub fn bos(&self) -> u32 {
        self.bins + 1
    }
    pub fn eos(&self) -> u32 {
        self.bins + 2
    }
    /// The id of control token `k`.
    pub fn control(&self, k: u32) -> u32 {
        assert!(k < self.control_tokens, "control token {k} of {}", self.control_tokens);
        self.bins + 3 + k
    }
    pub fn size(&self) -> u32 {
        self.bins + 3 + self.control_tokens
    }
    pub fn is_coordinate(&self, token: u32) -> bool {
        token < self.bins
    }
}
