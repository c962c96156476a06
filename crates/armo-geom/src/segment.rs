//! Closest points on line segments (bones, capsules).

use armo_core::Vec3;

/// The parameter t ∈ [0, 1] of the point of segment a→b closest to `p` (0 when a = b).
#[inline]
pub fn closest_parameter(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    let ab = b - a;
    let len2 = ab.length_squared();
    if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 }
}

/// Distance from `p` to the segment a→b. Inlined: the pose fit and skinning call it in their
/// innermost loops, across crates.
#[inline]
pub fn segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f32 {
    p.distance(a + (b - a) * closest_parameter(p, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamps_to_the_ends_and_projects_between() {
        let (a, b) = (Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(closest_parameter(Vec3::new(-1.0, 1.0, 0.0), a, b), 0.0);
        assert_eq!(closest_parameter(Vec3::new(3.0, 1.0, 0.0), a, b), 1.0);
        assert_eq!(closest_parameter(Vec3::new(0.5, 1.0, 0.0), a, b), 0.25);
        assert_eq!(segment_distance(Vec3::new(1.0, 3.0, 4.0), a, b), 5.0);
        assert_eq!(segment_distance(Vec3::new(0.0, 1.0, 0.0), a, a), 1.0);
    }
}
