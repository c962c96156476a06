use armo_core::{Skeleton, Vec3};
use armo_geom::segment::PointColumns;
use rayon::prelude::*;

/// A bone segment and the joint whose rotation moves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub joint: u32,
    pub a: Vec3,
    pub b: Vec3,
}

impl Segment {
    pub fn distance(&self, p: Vec3) -> f32 {
        armo_geom::segment::segment_distance(p, self.a, self.b)
    }
}

/// How far a leaf joint's bone extends past it, as a fraction of its parent bone.
///
/// A leaf joint (a head, a tail tip) still moves the geometry beyond it. Giving it a short
/// bone along its parent's direction, as Blender bones have tails, lets the vertices past the
/// joint follow it; with a bare point they tie with the parent bone's end and go to the parent.
/// Measured on the shared real models (nearest-bone skinning given the GT skeleton): L1 1.293 →
/// 0.889, influence precision 42.6% → 62.1%; 0.25 and 0.5 score alike.
pub const LEAF_TAIL: f32 = 0.25;

/// The joint owning the segment nearest `p`; on a tie, the lowest joint (segments come in joint
/// order from [`owned_segments`]). The rigid assignment of [`crate::NearestBone`].
pub fn nearest_joint(p: Vec3, segments: &[Segment]) -> u32 {
    segments
        .iter()
        .map(|s| (s.distance(p), s.joint))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("a skeleton has segments")
        .1
}

/// [`nearest_joint`] of each of `points`, the same joints: measured segment by segment over
/// columns of points, which vectorises (`auto` skinning asks this of four points per triangle).
pub fn nearest_joints(points: &[Vec3], segments: &[Segment]) -> Vec<u32> {
    assert!(!segments.is_empty(), "a skeleton has segments");
    let ends: Vec<(Vec3, Vec3)> = segments.iter().map(|s| (s.a, s.b)).collect();
    points
        .par_chunks(4096)
        .flat_map_iter(|chunk| {
            let owners = PointColumns::new(chunk).nearest_segments(&ends).expect("segments");
            owners.into_iter().map(|k| segments[k].joint)
        })
        .collect()
}

/// The segments each joint owns: `j → child` for each child; a leaf owns a short bone past
/// itself along its parent's direction ([`LEAF_TAIL`]), or its own point for a lone root.
pub fn owned_segments(skeleton: &Skeleton) -> Vec<Segment> {
    let children = skeleton.children();
    let mut out = Vec::new();
    for (j, kids) in children.iter().enumerate() {
        let a = skeleton.positions[j];
        if kids.is_empty() {
            let tail = match skeleton.parents[j] {
                Some(p) => a + (a - skeleton.positions[p]) * LEAF_TAIL,
                None => a,
            };
            out.push(Segment { joint: j as u32, a, b: tail });
        }
        out.extend(kids.iter().map(|&c| Segment { joint: j as u32, a, b: skeleton.positions[c] }));
    }
    out
}
