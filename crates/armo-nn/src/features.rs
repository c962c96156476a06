//! The joint features both the encoder and its batches need: each (parent xyz, joint xyz)
//! pair embedded by sin/cos frequencies (the encoder's input layer is sized by them).

/// The features of one joint pair: for each of the 6 coordinates, x and sin/cos(2^k·π·x).
pub fn pair_features(pair: [f32; 6], bands: usize, out: &mut Vec<f32>) {
    for x in pair {
        out.push(x);
        for k in 0..bands {
            let a = (1u32 << k) as f32 * std::f32::consts::PI * x;
            out.push(a.sin());
            out.push(a.cos());
        }
    }
}

pub fn feature_width(bands: usize) -> usize {
    6 * (1 + 2 * bands)
}
