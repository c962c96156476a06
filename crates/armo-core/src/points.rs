//! Queries on small point sets, brute force: a skeleton's joints, where a tree would cost more
//! than it saves.

use glam::Vec3;

/// Index of the point of `points` nearest `p` (the first of equals); `None` when there is none.
pub fn nearest_point(p: Vec3, points: &[Vec3]) -> Option<usize> {
    // Each distance measured once (a comparison of two would measure both again).
    points
        .iter()
        .map(|q| q.distance_squared(p))
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_is_found_and_an_empty_set_has_none() {
        let points = [Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0)];
        assert_eq!(nearest_point(Vec3::new(1.4, 0.3, 0.0), &points), Some(1));
        assert_eq!(nearest_point(Vec3::new(-5.0, 0.0, 0.0), &points), Some(0));
        assert_eq!(nearest_point(Vec3::ZERO, &[]), None);
    }
}
