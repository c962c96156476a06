use armo_core::{Skeleton, Vec3};
use glam::Quat;

/// A solid primitive with an (approximate) signed distance.
#[derive(Clone, Copy, Debug)]
pub enum Shape {
    /// A capsule whose radius goes linearly from `ra` at `a` to `rb` at `b`.
    Capsule {
        a: Vec3,
        b: Vec3,
        ra: f32,
        rb: f32,
    },
    Ellipsoid {
        center: Vec3,
        radii: Vec3,
        rotation: Quat,
    },
    /// A box with rounded edges of radius `round`.
    RoundBox {
        center: Vec3,
        half: Vec3,
        rotation: Quat,
        round: f32,
    },
}

impl Shape {
    /// Signed distance (negative inside), exact for capsules of constant radius and boxes, a
    /// close bound otherwise (Quílez's ellipsoid approximation).
    pub fn distance(&self, p: Vec3) -> f32 {
        match *self {
            Shape::Capsule { a, b, ra, rb } => {
                let ab = b - a;
                let len2 = ab.length_squared();
                let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
                p.distance(a + ab * t) - (ra + (rb - ra) * t)
            }
            Shape::Ellipsoid { center, radii, rotation } => {
                let q = rotation.inverse() * (p - center);
                let k0 = (q / radii).length();
                let k1 = (q / (radii * radii)).length();
                if k1 > 0.0 { k0 * (k0 - 1.0) / k1 } else { -radii.min_element() }
            }
            Shape::RoundBox { center, half, rotation, round } => {
                let q = (rotation.inverse() * (p - center)).abs() - half + Vec3::splat(round);
                q.max(Vec3::ZERO).length() + q.max_element().min(0.0) - round
            }
        }
    }

    /// The solid's volume (a capsule's radius taken as the mean of its ends).
    pub fn volume(&self) -> f32 {
        use std::f32::consts::PI;
        match *self {
            Shape::Capsule { a, b, ra, rb } => {
                let r = 0.5 * (ra + rb);
                PI * r * r * a.distance(b) + 4.0 / 3.0 * PI * r * r * r
            }
            Shape::Ellipsoid { radii, .. } => 4.0 / 3.0 * PI * radii.x * radii.y * radii.z,
            Shape::RoundBox { half, .. } => 8.0 * half.x * half.y * half.z,
        }
    }

    /// An axis-aligned box containing the shape.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Shape::Capsule { a, b, ra, rb } => {
                let r = Vec3::splat(ra.max(rb));
                (a.min(b) - r, a.max(b) + r)
            }
            Shape::Ellipsoid { center, radii, .. } => {
                let r = Vec3::splat(radii.max_element());
                (center - r, center + r)
            }
            Shape::RoundBox { center, half, .. } => {
                let r = Vec3::splat(half.length());
                (center - r, center + r)
            }
        }
    }
}

/// A primitive bound to the joint that moves it.
#[derive(Clone, Copy, Debug)]
pub struct Part {
    pub shape: Shape,
    pub owner: usize,
    /// Meshed on its own (a separate, intersecting part, as real assets have) instead of being
    /// blended into the body.
    pub separate: bool,
}

/// A skeleton with its primitives: what a category builder produces.
#[derive(Clone, Debug, Default)]
pub struct Blueprint {
    pub names: Vec<String>,
    pub positions: Vec<Vec3>,
    pub parents: Vec<Option<usize>>,
    pub parts: Vec<Part>,
    /// Blend radius of the soft minimum (model units; creatures span about 2): larger is
    /// smoother, both for the surface and the weights.
    pub blend: f32,
}

impl Blueprint {
    pub fn joint(&mut self, name: impl Into<String>, position: Vec3, parent: Option<usize>) -> usize {
        self.names.push(name.into());
        self.positions.push(position);
        self.parents.push(parent);
        self.positions.len() - 1
    }

    pub fn part(&mut self, owner: usize, shape: Shape) {
        self.parts.push(Part { shape, owner, separate: false });
    }

    /// A tapered capsule along the bone from `owner` to `child`.
    pub fn bone(&mut self, owner: usize, child: usize, ra: f32, rb: f32) {
        let (a, b) = (self.positions[owner], self.positions[child]);
        self.part(owner, Shape::Capsule { a, b, ra, rb });
    }

    pub fn skeleton(&self) -> Skeleton {
        Skeleton {
            names: self.names.clone(),
            positions: self.positions.clone(),
            parents: self.parents.clone(),
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// `j`, or its nearest ancestor in `parents` for which `keep` is true (roots are always kept).
pub(crate) fn kept_ancestor(parents: &[Option<usize>], keep: &[bool], mut j: usize) -> usize {
    while !keep[j] {
        j = parents[j].expect("roots are kept");
    }
    j
}
