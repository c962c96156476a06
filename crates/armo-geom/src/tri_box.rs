//! Triangle / axis-aligned box overlap by the separating axis theorem (Akenine-Möller 2001):
//! the 3 box normals, the triangle normal and the 9 edge cross products.

use armo_core::Vec3;

pub(crate) fn triangle_overlaps_box(center: Vec3, half: Vec3, tri: [Vec3; 3]) -> bool {
    let v = tri.map(|p| p - center);
    let edges = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let axes = [Vec3::X, Vec3::Y, Vec3::Z];
    for e in edges {
        for a in axes {
            let axis = a.cross(e);
            if separated(axis, &v, half) {
                return false;
            }
        }
    }
    for a in axes {
        if separated(a, &v, half) {
            return false;
        }
    }
    !separated(edges[0].cross(edges[1]), &v, half)
}

fn separated(axis: Vec3, v: &[Vec3; 3], half: Vec3) -> bool {
    if axis.length_squared() < 1e-20 {
        return false;
    }
    let p = v.map(|x| x.dot(axis));
    let r = half.dot(axis.abs());
    p.iter().copied().fold(f32::INFINITY, f32::min) > r
        || p.iter().copied().fold(f32::NEG_INFINITY, f32::max) < -r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlap_cases() {
        let half = Vec3::splat(0.5);
        let tri = [Vec3::new(-2.0, 0.0, -2.0), Vec3::new(2.0, 0.0, -2.0), Vec3::new(0.0, 0.0, 2.0)];
        assert!(triangle_overlaps_box(Vec3::ZERO, half, tri));
        assert!(!triangle_overlaps_box(Vec3::new(0.0, 0.6, 0.0), half, tri));
        assert!(triangle_overlaps_box(Vec3::new(0.0, 0.4, 0.0), half, tri));
        // Diagonal plane near the box corner: only the edge-cross axes separate it.
        let far = [Vec3::new(1.2, 0.0, 0.0), Vec3::new(0.0, 1.2, 0.0), Vec3::new(0.0, 0.0, 1.2)]
            .map(|p| p + Vec3::splat(0.5));
        assert!(!triangle_overlaps_box(Vec3::ZERO, half, far));
    }
}
