use armo_core::{Influence, Mesh, Skeleton, Skin, top_k_of};

use crate::{SkinningError, SkinningMethod, check, nearest_joints, owned_segments};

/// Weights ∝ 1/d² to each joint's nearest owned segment, top `k`, normalised. Straight-line
/// distance: it bleeds across gaps (a hand near a thigh), which is what geodesics fix.
#[derive(Clone, Debug)]
pub struct InverseDistance {
    pub k: usize,
}

impl Default for InverseDistance {
    fn default() -> Self {
        Self { k: 4 }
    }
}

/// Every vertex follows the joint owning its nearest bone segment, with weight 1.
#[derive(Clone, Debug, Default)]
pub struct NearestBone;

/// Per vertex, each joint's distance to its nearest owned segment.
fn joint_distances(mesh: &Mesh, skeleton: &Skeleton) -> Vec<Vec<f32>> {
    let segments = owned_segments(skeleton);
    mesh.positions
        .iter()
        .map(|&p| {
            let mut d = vec![f32::INFINITY; skeleton.len()];
            for s in &segments {
                let j = s.joint as usize;
                d[j] = d[j].min(s.distance(p));
            }
            d
        })
        .collect()
}

impl SkinningMethod for InverseDistance {
    fn name(&self) -> &'static str {
        "inverse-distance"
    }

    fn skin(&self, mesh: &Mesh, skeleton: &Skeleton) -> Result<Skin, SkinningError> {
        check(mesh, skeleton)?;
        let scale = armo_core::Normalization::eval_space(mesh).scale;
        let influences = joint_distances(mesh, skeleton)
            .iter()
            .map(|d| {
                let list: Vec<Influence> = d
                    .iter()
                    .enumerate()
                    .map(|(j, &d)| Influence { joint: j as u32, weight: 1.0 / (d * scale).max(1e-4).powi(2) })
                    .collect();
                top_k_of(&list, self.k)
            })
            .collect();
        Ok(Skin { influences })
    }
}

impl SkinningMethod for NearestBone {
    fn name(&self) -> &'static str {
        "nearest-bone"
    }

    fn skin(&self, mesh: &Mesh, skeleton: &Skeleton) -> Result<Skin, SkinningError> {
        check(mesh, skeleton)?;
        let segments = owned_segments(skeleton);
        let influences = nearest_joints(&mesh.positions, &segments)
            .into_iter()
            .map(|joint| vec![Influence { joint, weight: 1.0 }])
            .collect();
        Ok(Skin { influences })
    }
}
