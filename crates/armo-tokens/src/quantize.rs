/// Uniform bins over [-1, 1]: `bin = clamp(floor((x+1)/2·n), 0, n-1)`, `value = (bin+0.5)/n·2-1`.
/// Decode∘encode moves a coordinate inside [-1,1] by at most half a bin (1/n). Only floor is
/// used, never round (UniRig's half-bin offset bug).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Quantizer {
    pub bins: u32,
}

impl Default for Quantizer {
    fn default() -> Self {
        Self { bins: 256 }
    }
}

impl Quantizer {
    pub fn encode(&self, x: f32) -> u32 {
        let n = self.bins as f32;
        let b = ((x + 1.0) * 0.5 * n).floor();
        if b.is_nan() { 0 } else { b.clamp(0.0, n - 1.0) as u32 }
    }

    pub fn decode(&self, bin: u32) -> f32 {
        (bin.min(self.bins - 1) as f32 + 0.5) / self.bins as f32 * 2.0 - 1.0
    }

    /// Half the width of a bin: the largest error of a round trip inside [-1, 1].
    pub fn half_bin(&self) -> f32 {
        1.0 / self.bins as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_bins() {
        let q = Quantizer::default();
        assert_eq!(q.encode(-1.0), 0);
        assert_eq!(q.encode(1.0), 255);
        assert_eq!(q.encode(0.0), 128);
        assert_eq!(q.encode(-0.0001), 127);
        assert_eq!(q.decode(128), 0.5 / 128.0);
        assert_eq!(q.decode(0), -1.0 + 1.0 / 256.0);
        assert_eq!(q.encode(7.0), 255);
        assert_eq!(q.encode(f32::NAN), 0);
    }
}
