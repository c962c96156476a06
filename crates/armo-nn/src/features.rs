//! The coordinate features armo's networks read: each coordinate embedded by sin/cos frequencies.
//! The ArAE's encoder reads (parent xyz, joint xyz) pairs, the point encoder surface points (the
//! input layers are sized by these widths).

/// Appends x and sin/cos(2^k·π·x) for k < `bands`, for each coordinate x of `coords`.
pub fn fourier_features(coords: &[f32], bands: usize, out: &mut Vec<f32>) {
    for &x in coords {
        out.push(x);
        for k in 0..bands {
            let a = (1u32 << k) as f32 * std::f32::consts::PI * x;
            out.push(a.sin());
            out.push(a.cos());
        }
    }
}

/// Features [`fourier_features`] gives `coords` coordinates.
pub fn fourier_width(coords: usize, bands: usize) -> usize {
    coords * (1 + 2 * bands)
}

/// The features of one joint pair.
pub fn pair_features(pair: [f32; 6], bands: usize, out: &mut Vec<f32>) {
    fourier_features(&pair, bands, out);
}

pub fn feature_width(bands: usize) -> usize {
    fourier_width(6, bands)
}
