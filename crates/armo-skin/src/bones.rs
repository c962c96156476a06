use armo_core::{Skeleton, Vec3};

/// A bone segment and the joint whose rotation moves it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub joint: u32,
    pub a: Vec3,
    pub b: Vec3,
}

impl Segment {
    pub fn distance(&self, p: Vec3) -> f32 {
        let ab = self.b - self.a;
        let len2 = ab.length_squared();
        let t = if len2 > 0.0 {
            ((p - self.a).dot(ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        p.distance(self.a + ab * t)
    }
}

/// The segments each joint owns: `j → child` for each child; a leaf owns the point `j → j`.
pub fn owned_segments(skeleton: &Skeleton) -> Vec<Segment> {
    let children = skeleton.children();
    let mut out = Vec::new();
    for (j, kids) in children.iter().enumerate() {
        let a = skeleton.positions[j];
        if kids.is_empty() {
            out.push(Segment {
                joint: j as u32,
                a,
                b: a,
            });
        }
        out.extend(kids.iter().map(|&c| Segment {
            joint: j as u32,
            a,
            b: skeleton.positions[c],
        }));
    }
    out
}
