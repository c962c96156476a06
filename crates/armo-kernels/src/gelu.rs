//! GELU and its derivative over `f32` slices, branch-free so that the loops vectorise.
//!
//! `erf` is Abramowitz & Stegun 7.1.26 (absolute error below 1.5e-7), whose `e^(−z²)` is also the
//! Gaussian density the derivative needs, so one exponential serves both.

use crate::simd::{exp_nonpositive, with_avx2};

const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;
/// 1/√(2π).
const INV_SQRT_2PI: f32 = 0.398_942_3;

/// `(Φ(x), φ(x))`: the standard normal distribution function and density.
#[inline(always)]
fn cdf_and_density(x: f32) -> (f32, f32) {
    const P: f32 = 0.327_591_1;
    const A: [f32; 5] = [0.254_829_6, -0.284_496_74, 1.421_413_7, -1.453_152, 1.061_405_4];
    let z = x.abs() * FRAC_1_SQRT_2;
    let t = 1.0 / (1.0 + P * z);
    let poly = t * (A[0] + t * (A[1] + t * (A[2] + t * (A[3] + t * A[4]))));
    let gauss = exp_nonpositive(-z * z);
    let erf_abs = 1.0 - poly * gauss;
    let erf = erf_abs.copysign(x);
    (0.5 * (1.0 + erf), INV_SQRT_2PI * gauss)
}

#[inline(always)]
fn forward_scalar(values: &mut [f32]) {
    for v in values {
        *v *= cdf_and_density(*v).0;
    }
}

#[inline(always)]
fn backward_scalar(x: &[f32], grad: &mut [f32]) {
    for (g, &x) in grad.iter_mut().zip(x) {
        let (cdf, density) = cdf_and_density(x);
        *g *= cdf + x * density;
    }
}

/// `v ← v · Φ(v)`.
pub fn forward_in_place(values: &mut [f32]) {
    with_avx2(|| forward_scalar(values))
}

/// `g ← g · (Φ(x) + x · φ(x))`, element by element; `x` and `grad` have the same length.
pub fn backward_in_place(x: &[f32], grad: &mut [f32]) {
    assert_eq!(x.len(), grad.len());
    with_avx2(|| backward_scalar(x, grad))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Φ and φ in f64 from an erf accurate to 1e-15 (the complementary error function's
    /// continued-fraction-free series would do; std has none, so integrate φ).
    fn reference(x: f64) -> (f64, f64) {
        let density = (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
        // Φ(x) = 1/2 + ∫₀ˣ φ, by Simpson's rule on 4,000 intervals.
        let n = 4000;
        let h = x / n as f64;
        let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let mut sum = phi(0.0) + phi(x);
        for i in 1..n {
            sum += phi(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        (0.5 + sum * h / 3.0, density)
    }

    #[test]
    fn gelu_and_its_derivative_are_within_4e7_of_exact() {
        let xs: Vec<f32> = (-4000..=4000).map(|i| i as f32 / 400.0).collect();
        let mut forward = xs.clone();
        forward_in_place(&mut forward);
        let mut backward = vec![1.0; xs.len()];
        backward_in_place(&xs, &mut backward);
        for ((&x, &f), &b) in xs.iter().zip(&forward).zip(&backward) {
            let (cdf, density) = reference(x as f64);
            let (f_want, b_want) = (x as f64 * cdf, cdf + x as f64 * density);
            // A&S (Φ within 0.75e-7) plus f32 rounding in the polynomial, which cancels near 0.
            let tolerance = 4e-7 * (1.0 + x.abs() as f64);
            assert!((f as f64 - f_want).abs() < tolerance, "gelu({x}) = {f}, want {f_want}");
            assert!((b as f64 - b_want).abs() < tolerance, "gelu'({x}) = {b}, want {b_want}");
        }
        // Far tails: exactly x and 0, and no NaN or infinity anywhere.
        let mut tails = [-1e4, -100.0, 100.0, 1e4];
        forward_in_place(&mut tails);
        assert_eq!(tails, [-0.0, -0.0, 100.0, 1e4]);
    }

    #[test]
    fn the_vectorised_and_scalar_loops_agree() {
        let xs: Vec<f32> = (0..1037).map(|i| (i as f32 * 0.731).sin() * 6.0).collect();
        let (mut a, mut b) = (xs.clone(), xs.clone());
        forward_in_place(&mut a);
        forward_scalar(&mut b);
        for (p, q) in a.iter().zip(&b) {
            assert!((p - q).abs() <= 1e-6 * (1.0 + q.abs()));
        }
    }
}
