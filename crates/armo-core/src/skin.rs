use thiserror::Error;

/// glTF's set 0 holds four influences, and three.js reads no other set.
pub const MAX_GLTF_INFLUENCES: usize = 4;

/// One joint's share of a vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Influence {
    pub joint: u32,
    pub weight: f32,
}

/// Sparse skin weights: for each vertex, the joints that move it. An empty list is an
/// unweighted vertex (reported by `armo inspect`, bound to its nearest joint on GLB export).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skin {
    pub influences: Vec<Vec<Influence>>,
}

/// How far a vertex's weights may stray from summing to one and still be valid.
pub const WEIGHT_SUM_TOLERANCE: f32 = 1e-3;

#[derive(Debug, Error, PartialEq)]
pub enum SkinError {
    #[error("the skin has weights for {skin} vertices, but the mesh has {mesh}")]
    VertexCount { skin: usize, mesh: usize },
    #[error("vertex {vertex} names joint {joint}, but the skeleton has {count} joints")]
    JointOutOfRange { vertex: usize, joint: u32, count: usize },
    #[error("vertex {vertex} has weight {weight} for joint {joint} (weights must be finite and >= 0)")]
    BadWeight { vertex: usize, joint: u32, weight: f32 },
    #[error("vertex {vertex} names joint {joint} twice")]
    DuplicateJoint { vertex: usize, joint: u32 },
    #[error("the weights of vertex {vertex} sum to {sum}, not 1")]
    NotNormalized { vertex: usize, sum: f32 },
}

impl Skin {
    pub fn unweighted(vertex_count: usize) -> Self {
        Self { influences: vec![Vec::new(); vertex_count] }
    }

    /// Builds a skin from dense per-vertex weight rows, keeping entries above zero.
    pub fn from_dense(rows: &[Vec<f32>]) -> Self {
        let influences = rows
            .iter()
            .map(|row| {
                row.iter()
                    .enumerate()
                    .filter(|(_, w)| **w > 0.0)
                    .map(|(j, &weight)| Influence { joint: j as u32, weight })
                    .collect()
            })
            .collect();
        Self { influences }
    }

    pub fn validate(&self, vertex_count: usize, joint_count: usize) -> Result<(), SkinError> {
        if self.influences.len() != vertex_count {
            return Err(SkinError::VertexCount { skin: self.influences.len(), mesh: vertex_count });
        }
        for (vertex, list) in self.influences.iter().enumerate() {
            let mut sum = 0.0;
            for (k, inf) in list.iter().enumerate() {
                if inf.joint as usize >= joint_count {
                    return Err(SkinError::JointOutOfRange { vertex, joint: inf.joint, count: joint_count });
                }
                if !inf.weight.is_finite() || inf.weight < 0.0 {
                    return Err(SkinError::BadWeight { vertex, joint: inf.joint, weight: inf.weight });
                }
                if list[..k].iter().any(|o| o.joint == inf.joint) {
                    return Err(SkinError::DuplicateJoint { vertex, joint: inf.joint });
                }
                sum += inf.weight;
            }
            if !list.is_empty() && (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
                return Err(SkinError::NotNormalized { vertex, sum });
            }
        }
        Ok(())
    }

    pub fn unweighted_count(&self) -> usize {
        self.influences.iter().filter(|l| l.is_empty()).count()
    }

    pub fn max_influences(&self) -> usize {
        self.influences.iter().map(Vec::len).max().unwrap_or(0)
    }

    /// Per joint, whether any vertex has a positive weight for it.
    pub fn joints_used(&self, joint_count: usize) -> Vec<bool> {
        let mut used = vec![false; joint_count];
        for inf in self.influences.iter().flatten() {
            if inf.weight > 0.0 && (inf.joint as usize) < joint_count {
                used[inf.joint as usize] = true;
            }
        }
        used
    }

    /// Each vertex's `k` largest influences (ties: lower joint index), renormalised to sum to 1,
    /// sorted by decreasing weight.
    pub fn top_k(&self, k: usize) -> Skin {
        let influences = self.influences.iter().map(|list| top_k_of(list, k)).collect();
        Skin { influences }
    }

    /// The weight of `joint` on `vertex` (0 when absent).
    pub fn weight(&self, vertex: usize, joint: u32) -> f32 {
        self.influences[vertex].iter().find(|i| i.joint == joint).map_or(0.0, |i| i.weight)
    }

    /// Dense `vertices × joints` weights, row-major.
    pub fn to_dense(&self, joint_count: usize) -> Vec<f32> {
        let mut dense = vec![0.0; self.influences.len() * joint_count];
        for (v, list) in self.influences.iter().enumerate() {
            for inf in list {
                dense[v * joint_count + inf.joint as usize] += inf.weight;
            }
        }
        dense
    }
}

/// Sorts, drops non-positive weights, keeps `k` and renormalises one vertex's influences.
pub fn top_k_of(list: &[Influence], k: usize) -> Vec<Influence> {
    let mut sorted: Vec<Influence> = list.iter().copied().filter(|i| i.weight > 0.0).collect();
    sorted.sort_by(|a, b| b.weight.total_cmp(&a.weight).then(a.joint.cmp(&b.joint)));
    sorted.truncate(k);
    let sum: f32 = sorted.iter().map(|i| i.weight).sum();
    if sum > 0.0 {
        for i in &mut sorted {
            i.weight /= sum;
        }
    }
    sorted
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inf(joint: u32, weight: f32) -> Influence {
        Influence { joint, weight }
    }

    #[test]
    fn validation_catches_each_problem() {
        let ok = Skin { influences: vec![vec![inf(0, 0.25), inf(1, 0.75)], vec![]] };
        assert_eq!(ok.validate(2, 2), Ok(()));
        assert!(matches!(ok.validate(3, 2), Err(SkinError::VertexCount { .. })));
        assert!(matches!(ok.validate(2, 1), Err(SkinError::JointOutOfRange { joint: 1, .. })));
        let negative = Skin { influences: vec![vec![inf(0, -0.5), inf(1, 1.5)]] };
        assert!(matches!(negative.validate(1, 2), Err(SkinError::BadWeight { .. })));
        let short = Skin { influences: vec![vec![inf(0, 0.5)]] };
        assert!(matches!(short.validate(1, 1), Err(SkinError::NotNormalized { .. })));
        let twice = Skin { influences: vec![vec![inf(0, 0.5), inf(0, 0.5)]] };
        assert!(matches!(twice.validate(1, 1), Err(SkinError::DuplicateJoint { .. })));
    }

    #[test]
    fn top_k_keeps_largest_and_renormalises() {
        let skin = Skin {
            influences: vec![vec![inf(0, 0.1), inf(1, 0.2), inf(2, 0.3), inf(3, 0.15), inf(4, 0.25)]],
        };
        let top = skin.top_k(2);
        assert_eq!(top.influences[0].iter().map(|i| i.joint).collect::<Vec<_>>(), vec![2, 4]);
        assert!((top.influences[0][0].weight - 0.3 / 0.55).abs() < 1e-6);
        assert_eq!(skin.max_influences(), 5);
        assert_eq!(skin.joints_used(6), vec![true, true, true, true, true, false]);
    }
}
