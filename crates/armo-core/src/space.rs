//! The coordinate spaces of docs/protocol §1. Model space: bounding-box centre at the origin, longest side
//! 2 (what networks see). Evaluation space: the same with longest side 1, always computed from
//! the ground-truth mesh (what metrics are reported in).

use glam::Vec3;

use crate::Mesh;

/// A uniform scale about a centre: `x' = (x - center) * scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Normalization {
    pub center: Vec3,
    pub scale: f32,
}

impl Normalization {
    pub const IDENTITY: Self = Self { center: Vec3::ZERO, scale: 1.0 };

    /// The transform that centres `mesh`'s bounding box and makes its longest side `side`.
    /// A degenerate (point-like) mesh gets scale 1.
    pub fn fit(mesh: &Mesh, side: f32) -> Self {
        match mesh.bounds() {
            Some((lo, hi)) => Self::fit_bounds(lo, hi, side),
            None => Self::IDENTITY,
        }
    }

    /// The transform that centres the box `lo..hi` and makes its longest side `side`.
    pub fn fit_bounds(lo: Vec3, hi: Vec3, side: f32) -> Self {
        let extent = (hi - lo).max_element();
        let scale = if extent > f32::MIN_POSITIVE { side / extent } else { 1.0 };
        Self { center: (lo + hi) * 0.5, scale }
    }

    /// docs/protocol §1 model space: longest side 2, the mesh inside [-1,1]³.
    pub fn model_space(mesh: &Mesh) -> Self {
        Self::fit(mesh, 2.0)
    }

    /// docs/protocol §1 evaluation space: longest side 1.
    pub fn eval_space(mesh: &Mesh) -> Self {
        Self::fit(mesh, 1.0)
    }

    pub fn apply(&self, p: Vec3) -> Vec3 {
        (p - self.center) * self.scale
    }

    pub fn invert(&self, p: Vec3) -> Vec3 {
        p / self.scale + self.center
    }

    pub fn apply_all(&self, points: &[Vec3]) -> Vec<Vec3> {
        points.iter().map(|&p| self.apply(p)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_longest_side() {
        let mesh = Mesh::new(vec![Vec3::new(0.0, 0.0, 0.0), Vec3::new(4.0, 2.0, 1.0)], vec![]);
        let n = Normalization::model_space(&mesh);
        assert_eq!(n.apply(Vec3::new(4.0, 2.0, 1.0)), Vec3::new(1.0, 0.5, 0.25));
        assert_eq!(n.apply(Vec3::ZERO), Vec3::new(-1.0, -0.5, -0.25));
        let p = Vec3::new(1.5, -3.0, 7.0);
        assert!((n.invert(n.apply(p)) - p).length() < 1e-6);
        assert_eq!(Normalization::eval_space(&mesh).scale, 0.25);
    }
}
