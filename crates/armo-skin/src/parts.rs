//! Part-aware binding: separate parts that one bone explains follow that bone rigidly, the rest
//! get smooth weights.
//!
//! Game models are box-built from separate, overlapping parts, and their artists bind each part
//! to one bone (122 of the 203 shared real rigs are rigid). Smooth weights on such a part bend a
//! box that should stay a box. The rule (`auto`): weld the mesh, find its connected parts, and
//! let area-weighted points over each part vote for the joint owning their nearest bone
//! segment (the [`crate::NearestBone`] assignment); a part whose winning joint holds at least
//! `rigid_share` of its area is bound to that joint alone. A welded organic body is one part that no single bone explains (and a part
//! holding almost the whole model never binds rigidly, [`WHOLE_MODEL`]), so it gets the smooth
//! method everywhere.

use std::str::FromStr;

use armo_core::{Influence, Mesh, Skeleton, Skin, Vec3, Welded};

use crate::{Segment, SkinningError, SkinningMethod, check, nearest_joint, nearest_joints, owned_segments};

/// Which parts are bound rigidly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RigidParts {
    /// Parts whose winning joint holds at least `rigid_share` of their area.
    Auto,
    /// Every part, to its winning joint.
    On,
    /// None: the smooth method everywhere.
    Off,
}

impl FromStr for RigidParts {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(Self::Auto),
            "on" => Ok(Self::On),
            "off" => Ok(Self::Off),
            _ => Err(format!("unknown rigid-parts mode {s:?}; choose auto, on or off")),
        }
    }
}

pub struct PartAware {
    pub rigid_parts: RigidParts,
    /// Share of a part's area its winning joint must hold for `auto` to bind it rigidly.
    pub rigid_share: f32,
    /// The method for every part that is not bound rigidly.
    pub smooth: Box<dyn SkinningMethod>,
}

impl Default for PartAware {
    fn default() -> Self {
        Self { rigid_parts: RigidParts::Auto, rigid_share: 0.5, smooth: Box::new(crate::BoneHeat::default()) }
    }
}

impl SkinningMethod for PartAware {
    fn name(&self) -> &'static str {
        "auto"
    }

    fn skin(&self, mesh: &Mesh, skeleton: &Skeleton) -> Result<Skin, SkinningError> {
        check(mesh, skeleton)?;
        let welded = Welded::new(mesh);
        let segments = owned_segments(skeleton);
        let votes = part_votes(&welded, &segments, skeleton.len());
        let model_area: f64 = votes.iter().flatten().sum();
        let rigid: Vec<Option<u32>> = votes.iter().map(|v| self.rigid_joint(v, model_area)).collect();
        let parts = welded.mesh_vertex_parts();
        let smooth = if parts.iter().any(|&p| rigid[p as usize].is_none()) {
            Some(self.smooth.skin(mesh, skeleton)?)
        } else {
            None
        };
        let influences = parts
            .iter()
            .enumerate()
            .map(|(v, &p)| match (rigid[p as usize], &smooth) {
                (Some(joint), _) => vec![Influence { joint, weight: 1.0 }],
                (None, Some(smooth)) => smooth.influences[v].clone(),
                (None, None) => unreachable!("a smooth skin exists whenever a part is not rigid"),
            })
            .collect();
        Ok(Skin { influences })
    }
}

impl PartAware {
    /// The joint a part with these votes is bound to rigidly, if any.
    fn rigid_joint(&self, votes: &[f64], model_area: f64) -> Option<u32> {
        let (winner, best) = votes.iter().copied().enumerate().rev().max_by(|a, b| a.1.total_cmp(&b.1))?;
        let total: f64 = votes.iter().sum();
        let rigid = match self.rigid_parts {
            RigidParts::On => true,
            RigidParts::Off => false,
            RigidParts::Auto => best >= self.rigid_share as f64 * total && total <= WHOLE_MODEL * model_area,
        };
        (rigid && best > 0.0).then_some(winner as u32)
    }
}

/// `auto` never binds rigidly a part holding more than this share of the model's area: a
/// model that is (almost) one welded part would otherwise follow one bone as a whole.
const WHOLE_MODEL: f64 = 0.9;

/// Per part, the area whose nearest bone segment each joint owns: four points per triangle
/// (its centroid and the midpoints between the centroid and each corner), each a quarter of its
/// area. A part without triangles (loose vertices) votes with its vertices, one unit each.
fn part_votes(welded: &Welded, segments: &[Segment], joints: usize) -> Vec<Vec<f64>> {
    let mut votes = vec![vec![0.0f64; joints]; welded.part_count];
    let corners = |t: &[u32; 3]| t.map(|i| welded.positions[i as usize]);
    let points: Vec<Vec3> = welded
        .triangles
        .iter()
        .flat_map(|t| {
            let [a, b, c] = corners(t);
            let centroid = (a + b + c) / 3.0;
            [centroid, (centroid + a) * 0.5, (centroid + b) * 0.5, (centroid + c) * 0.5]
        })
        .collect();
    // The nearest-segment searches dominate; the sums run in triangle order.
    let owners = nearest_joints(&points, segments);
    let mut has_area = vec![false; welded.part_count];
    for (t, joints) in welded.triangles.iter().zip(owners.chunks_exact(4)) {
        let [a, b, c] = corners(t);
        let area = 0.5 * (b - a).cross(c - a).length() as f64;
        let part = welded.part_of[t[0] as usize] as usize;
        for &j in joints {
            votes[part][j as usize] += area / 4.0;
        }
        has_area[part] |= area > 0.0;
    }
    for (v, &p) in welded.positions.iter().zip(&welded.part_of) {
        if !has_area[p as usize] {
            votes[p as usize][nearest_joint(*v, segments) as usize] += 1.0;
        }
    }
    votes
}
