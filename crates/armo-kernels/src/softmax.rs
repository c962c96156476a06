//! Attention-weight softmax over rows and its backward pass, for `f32` slices. Each pass over a
//! row is branch-free so that it vectorises; masked keys get weight exactly 0.

use crate::simd::{exp_nonpositive, with_avx2};

/// Which keys a row of attention weights may see.
#[derive(Clone, Copy, Debug)]
pub struct Visibility<'a> {
    /// Per score, nonzero where the key is hidden (same layout as the scores).
    pub mask: Option<&'a [u8]>,
    /// Causal attention: query `i` (of `queries` per head) sees keys `..= i + offset`.
    pub causal: Option<(usize, isize)>,
}

/// Each row (of `keys` scores): `softmax(scale · s)` over the visible keys, 0 elsewhere; a row
/// with no visible key is all 0.
pub fn softmax_rows(scores: &mut [f32], keys: usize, scale: f32, visibility: Visibility) {
    with_avx2(|| {
        for (r, row) in scores.chunks_exact_mut(keys).enumerate() {
            let visible = match visibility.causal {
                Some((queries, offset)) => {
                    ((r % queries) as isize + offset + 1).clamp(0, keys as isize) as usize
                }
                None => keys,
            };
            let mask = visibility.mask.map(|m| &m[r * keys..(r + 1) * keys]);
            softmax_row(row, visible, scale, mask);
        }
    })
}

#[inline(always)]
fn softmax_row(row: &mut [f32], visible: usize, scale: f32, mask: Option<&[u8]>) {
    row[visible..].fill(f32::NEG_INFINITY);
    let row_visible = &mut row[..visible];
    match mask {
        Some(mask) => {
            for (s, &m) in row_visible.iter_mut().zip(mask) {
                *s = if m != 0 { f32::NEG_INFINITY } else { *s * scale };
            }
        }
        None => row_visible.iter_mut().for_each(|s| *s *= scale),
    }
    let max = row.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
    if max == f32::NEG_INFINITY {
        row.fill(0.0);
        return;
    }
    for s in row.iter_mut() {
        // exp(−∞) would be clamped to a tiny positive number: hidden keys are set to 0.
        *s = if *s == f32::NEG_INFINITY { 0.0 } else { exp_nonpositive(*s - max) };
    }
    let inverse = 1.0 / sum(row);
    row.iter_mut().for_each(|s| *s *= inverse);
}

/// Each row: `grad ← scale · p ⊙ (grad − Σ p ⊙ grad)`, the gradient of the scores (before the
/// scale) from that of the weights `p`.
pub fn softmax_backward_rows(weights: &[f32], grad: &mut [f32], keys: usize, scale: f32) {
    assert_eq!(weights.len(), grad.len());
    with_avx2(|| {
        for (p, g) in weights.chunks_exact(keys).zip(grad.chunks_exact_mut(keys)) {
            let dot = dot(p, g);
            for (g, &p) in g.iter_mut().zip(p) {
                *g = scale * p * (*g - dot);
            }
        }
    })
}

/// A sum in eight lanes, so that it vectorises (the order differs from a serial sum).
#[inline(always)]
fn sum(values: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let chunks = values.chunks_exact(8);
    let rest: f32 = chunks.remainder().iter().sum();
    for chunk in chunks {
        for (l, v) in lanes.iter_mut().zip(chunk) {
            *l += v;
        }
    }
    lanes.iter().sum::<f32>() + rest
}

#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let rest: f32 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for i in 0..8 {
            lanes[i] += x[i] * y[i];
        }
    }
    lanes.iter().sum::<f32>() + rest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(row: &[f32], scale: f32, hidden: &[bool]) -> Vec<f32> {
        let s: Vec<f64> = row.iter().map(|&x| x as f64 * scale as f64).collect();
        let max = s.iter().zip(hidden).filter(|(_, h)| !**h).map(|(x, _)| *x).fold(f64::MIN, f64::max);
        let e: Vec<f64> = s.iter().zip(hidden).map(|(x, h)| if *h { 0.0 } else { (x - max).exp() }).collect();
        let total: f64 = e.iter().sum();
        e.iter().map(|x| if total > 0.0 { (x / total) as f32 } else { 0.0 }).collect()
    }

    #[test]
    fn rows_match_a_double_precision_softmax_with_masks_and_causality() {
        let (queries, keys) = (5, 13);
        let scores: Vec<f32> =
            (0..2 * queries * keys).map(|i| ((i * 7919) % 101) as f32 / 10.0 - 5.0).collect();
        let mask: Vec<u8> = (0..scores.len()).map(|i| (i % 4 == 1) as u8).collect();
        let mut got = scores.clone();
        let visibility = Visibility { mask: Some(&mask), causal: Some((queries, 2)) };
        softmax_rows(&mut got, keys, 0.5, visibility);
        for (r, (row, out)) in scores.chunks(keys).zip(got.chunks(keys)).enumerate() {
            let hidden: Vec<bool> =
                (0..keys).map(|j| mask[r * keys + j] != 0 || j > r % queries + 2).collect();
            for (a, b) in out.iter().zip(reference(row, 0.5, &hidden)) {
                assert!((a - b).abs() < 1e-6, "row {r}: {a} vs {b}");
            }
        }
        // A row that sees nothing is all zero, not NaN.
        let mut blind = vec![1.0; keys];
        softmax_rows(&mut blind, keys, 1.0, Visibility { mask: Some(&[1; 13]), causal: None });
        assert!(blind.iter().all(|&w| w == 0.0));
    }

    #[test]
    fn backward_is_the_softmax_jacobian() {
        let keys = 11;
        let scores: Vec<f32> = (0..keys).map(|i| (i as f32 * 0.37).sin() * 3.0).collect();
        let upstream: Vec<f32> = (0..keys).map(|i| (i as f32 * 1.3).cos()).collect();
        let scale = 0.7;
        let weights = {
            let mut w = scores.clone();
            softmax_rows(&mut w, keys, scale, Visibility { mask: None, causal: None });
            w
        };
        let mut grad = upstream.clone();
        softmax_backward_rows(&weights, &mut grad, keys, scale);
        // Finite differences of Σ upstream · softmax(scale · s) in double precision.
        let loss = |s: &[f32]| -> f64 {
            let w = reference(s, scale, &vec![false; keys]);
            w.iter().zip(&upstream).map(|(a, b)| *a as f64 * *b as f64).sum()
        };
        for j in 0..keys {
            let (mut plus, mut minus) = (scores.clone(), scores.clone());
            plus[j] += 1e-3;
            minus[j] -= 1e-3;
            let numeric = (loss(&plus) - loss(&minus)) / 2e-3;
            assert!((grad[j] as f64 - numeric).abs() < 1e-3, "key {j}: {} vs {numeric}", grad[j]);
        }
    }
}
