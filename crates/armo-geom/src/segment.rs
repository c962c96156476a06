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

/// Points stored by coordinate (every x, then every y, then every z), so that the distances of
/// many points to one segment run as a loop the compiler vectorises: the pose fit measures each
/// trial bone against every medial point, and the pick each candidate's bones against every
/// surface point, which point by point was most of `armo rig --candidates 1`'s pick stage.
/// The arithmetic is [`segment_distance`]'s, in its order, so each distance is the same number.
#[derive(Clone, Debug, Default)]
pub struct PointColumns {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
}

impl PointColumns {
    pub fn new(points: &[Vec3]) -> Self {
        Self {
            x: points.iter().map(|p| p.x).collect(),
            y: points.iter().map(|p| p.y).collect(),
            z: points.iter().map(|p| p.z).collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The distance from each point to the segment a→b.
    pub fn segment_distances(&self, a: Vec3, b: Vec3) -> Vec<f32> {
        let mut out = vec![0.0; self.len()];
        self.each_segment_distance(a, b, &mut out, |out, d| *out = d);
        out
    }

    /// Lowers each `nearest[i]` to point i's distance to the segment a→b where that is nearer.
    pub fn lower_to_segment(&self, a: Vec3, b: Vec3, nearest: &mut [f32]) {
        self.each_segment_distance(a, b, nearest, |n, d| *n = n.min(d));
    }

    /// For each point, the index in `segments` of the nearest segment (the first of equals);
    /// none without segments.
    pub fn nearest_segments(&self, segments: &[(Vec3, Vec3)]) -> Option<Vec<usize>> {
        if segments.is_empty() {
            return None;
        }
        let mut nearest = vec![f32::INFINITY; self.len()];
        let mut index = vec![0; self.len()];
        let mut distances = vec![0.0; self.len()];
        for (k, &(a, b)) in segments.iter().enumerate() {
            self.each_segment_distance(a, b, &mut distances, |out, d| *out = d);
            for ((n, i), &d) in nearest.iter_mut().zip(&mut index).zip(&distances) {
                // Strictly nearer: the first of equals stays, as with `Iterator::min_by`.
                if d < *n {
                    (*n, *i) = (d, k);
                }
            }
        }
        Some(index)
    }

    /// The index of the point nearest `p` (the first of equals), by squared distance; none when
    /// there are no points.
    pub fn nearest(&self, p: Vec3) -> Option<usize> {
        let squared: Vec<f32> = (self.x.iter().zip(&self.y).zip(&self.z))
            .map(|((&x, &y), &z)| {
                let (dx, dy, dz) = (x - p.x, y - p.y, z - p.z);
                dx * dx + dy * dy + dz * dz
            })
            .collect();
        // A strict `<` keeps the first of equals, as `Iterator::min_by` does.
        (0..squared.len()).reduce(|best, i| if squared[i] < squared[best] { i } else { best })
    }

    /// `apply(out[i], distance of point i to a→b)` for every point.
    #[inline(always)]
    fn each_segment_distance(&self, a: Vec3, b: Vec3, out: &mut [f32], apply: impl Fn(&mut f32, f32)) {
        assert_eq!(out.len(), self.len(), "one output per point");
        let ab = b - a;
        let len2 = ab.length_squared();
        let points = self.x.iter().zip(&self.y).zip(&self.z);
        if len2 > 0.0 {
            for (o, ((&x, &y), &z)) in out.iter_mut().zip(points) {
                let (px, py, pz) = (x - a.x, y - a.y, z - a.z);
                let t = ((px * ab.x + py * ab.y + pz * ab.z) / len2).clamp(0.0, 1.0);
                let (dx, dy, dz) = (x - (a.x + ab.x * t), y - (a.y + ab.y * t), z - (a.z + ab.z * t));
                apply(o, (dx * dx + dy * dy + dz * dz).sqrt());
            }
        } else {
            // A point segment: the distance to `a` (the parameter is 0, and `a + ab·0` is `a`).
            for (o, ((&x, &y), &z)) in out.iter_mut().zip(points) {
                let (dx, dy, dz) = (x - a.x, y - a.y, z - a.z);
                apply(o, (dx * dx + dy * dy + dz * dz).sqrt());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_give_each_points_segment_distance_to_the_bit() {
        let points: Vec<Vec3> = (0..37)
            .map(|i| {
                let f = i as f32;
                Vec3::new((f * 0.37).sin() * 1.3, (f * 0.71).cos() - 0.2, f * 0.05 - 0.9)
            })
            .collect();
        let columns = PointColumns::new(&points);
        let segments = [
            (Vec3::new(-0.5, 0.1, 0.2), Vec3::new(0.7, -0.3, 0.4)),
            (Vec3::new(0.3, 0.3, 0.3), Vec3::new(0.3, 0.3, 0.3)),
            (Vec3::new(1e-3, 0.0, 0.0), Vec3::new(0.0, 1e-3, 0.0)),
        ];
        let mut nearest = vec![f32::INFINITY; points.len()];
        for (a, b) in segments {
            let got = columns.segment_distances(a, b);
            for (p, d) in points.iter().zip(&got) {
                assert_eq!(d.to_bits(), segment_distance(*p, a, b).to_bits());
            }
            columns.lower_to_segment(a, b, &mut nearest);
        }
        for (p, n) in points.iter().zip(&nearest) {
            let want =
                segments.iter().map(|&(a, b)| segment_distance(*p, a, b)).fold(f32::INFINITY, f32::min);
            assert_eq!(*n, want);
        }
        let owners = columns.nearest_segments(&segments).unwrap();
        for (p, &k) in points.iter().zip(&owners) {
            let want = (0..segments.len())
                .min_by(|&i, &j| {
                    let (a, b) = (segments[i], segments[j]);
                    segment_distance(*p, a.0, a.1).total_cmp(&segment_distance(*p, b.0, b.1))
                })
                .unwrap();
            assert_eq!(k, want);
        }
        assert_eq!(columns.nearest_segments(&[]), None);
        let same = [segments[0], segments[0]];
        assert!(columns.nearest_segments(&same).unwrap().iter().all(|&k| k == 0), "the first of equals");
        let q = Vec3::new(0.2, -0.1, 0.0);
        let want = (0..points.len())
            .min_by(|&i, &j| points[i].distance_squared(q).total_cmp(&points[j].distance_squared(q)));
        assert_eq!(columns.nearest(q), want);
        assert_eq!(PointColumns::new(&[]).nearest(q), None);
        let twice = PointColumns::new(&[Vec3::ONE, Vec3::ZERO, Vec3::ZERO]);
        assert_eq!(twice.nearest(Vec3::splat(0.1)), Some(1), "the first of equals");
    }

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
