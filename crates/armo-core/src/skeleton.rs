use glam::{Quat, Vec3};
use thiserror::Error;

/// A joint hierarchy in its bind (rest) pose: world-space joint positions and a parent per joint.
///
/// Files may hold a forest (several root joints, e.g. a character plus a detached IK target); the
/// type keeps it as read, so joint counts match the source and evaluation sees exactly the
/// artist's joints (docs/protocol §2 treats an isolated root as a zero-length bone). Consumers that need a
/// single tree (tokens, training) call [`Skeleton::with_single_root`], which attaches every extra
/// root to the nearest joint of the largest tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skeleton {
    pub names: Vec<String>,
    pub positions: Vec<Vec3>,
    pub parents: Vec<Option<usize>>,
}

#[derive(Debug, Error, PartialEq)]
pub enum SkeletonError {
    #[error("the skeleton has no joints")]
    Empty,
    #[error("the skeleton has {names} names, {positions} positions and {parents} parents")]
    LengthMismatch { names: usize, positions: usize, parents: usize },
    #[error("joint {joint} ({name}) has a non-finite position")]
    NonFinitePosition { joint: usize, name: String },
    #[error("joint {joint} ({name}) has parent {parent}, but there are {count} joints")]
    ParentOutOfRange { joint: usize, name: String, parent: usize, count: usize },
    #[error("joint {joint} ({name}) is its own ancestor: the hierarchy has a cycle")]
    Cycle { joint: usize, name: String },
}

impl Skeleton {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    pub fn validate(&self) -> Result<(), SkeletonError> {
        let count = self.positions.len();
        if self.names.len() != count || self.parents.len() != count {
            return Err(SkeletonError::LengthMismatch {
                names: self.names.len(),
                positions: count,
                parents: self.parents.len(),
            });
        }
        if count == 0 {
            return Err(SkeletonError::Empty);
        }
        for joint in 0..count {
            let name = || self.names[joint].clone();
            if !self.positions[joint].is_finite() {
                return Err(SkeletonError::NonFinitePosition { joint, name: name() });
            }
            if let Some(parent) = self.parents[joint]
                && parent >= count
            {
                return Err(SkeletonError::ParentOutOfRange { joint, name: name(), parent, count });
            }
        }
        // Walking up from each joint must reach a root within `count` steps.
        for joint in 0..count {
            let mut current = joint;
            for _ in 0..=count {
                match self.parents[current] {
                    None => break,
                    Some(p) if p == joint => {
                        return Err(SkeletonError::Cycle { joint, name: self.names[joint].clone() });
                    }
                    Some(p) => current = p,
                }
            }
            if self.parents[current].is_some() {
                return Err(SkeletonError::Cycle { joint, name: self.names[joint].clone() });
            }
        }
        Ok(())
    }

    pub fn roots(&self) -> Vec<usize> {
        (0..self.len()).filter(|&j| self.parents[j].is_none()).collect()
    }

    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut children = vec![Vec::new(); self.len()];
        for (j, p) in self.parents.iter().enumerate() {
            if let Some(p) = *p {
                children[p].push(j);
            }
        }
        children
    }

    /// Number of joints on the longest root-to-leaf path (a lone root has depth 1). Requires a
    /// valid skeleton.
    pub fn depth(&self) -> usize {
        (0..self.len()).map(|j| self.ancestors(j).count() + 1).max().unwrap_or(0)
    }

    /// Parents of `joint`, nearest first.
    pub fn ancestors(&self, joint: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(self.parents[joint], |&j| self.parents[j])
    }

    /// The bones as `(parent, child)` joint index pairs.
    pub fn bones(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.parents.iter().enumerate().filter_map(|(c, p)| p.map(|p| (p, c)))
    }

    /// Each joint's segment in joint order, from its parent to it; a root's is its own point. So
    /// every joint lies on some segment, a root with no children too: what "the nearest bone"
    /// of a point means to measures that must not skip a lone joint.
    pub fn segments(&self) -> impl Iterator<Item = (Vec3, Vec3)> + '_ {
        self.parents.iter().enumerate().map(|(j, p)| (self.positions[p.unwrap_or(j)], self.positions[j]))
    }

    /// Joint indices ordered so every parent precedes its children (depth-first from each root in
    /// index order). Requires a valid skeleton.
    pub fn topological_order(&self) -> Vec<usize> {
        let children = self.children();
        let mut order = Vec::with_capacity(self.len());
        let mut stack: Vec<usize> = self.roots().into_iter().rev().collect();
        while let Some(j) = stack.pop() {
            order.push(j);
            stack.extend(children[j].iter().rev());
        }
        order
    }

    /// A copy with exactly one root: each extra root is re-parented to the closest joint of the
    /// tree with the most joints (ties: the first root). Positions and names are unchanged.
    pub fn with_single_root(&self) -> Skeleton {
        let roots = self.roots();
        let mut out = self.clone();
        if roots.len() <= 1 {
            return out;
        }
        let tree_of: Vec<usize> = (0..self.len()).map(|j| self.ancestors(j).last().unwrap_or(j)).collect();
        let main = *roots
            .iter()
            .max_by_key(|&&r| (tree_of.iter().filter(|&&t| t == r).count(), std::cmp::Reverse(r)))
            .expect("roots is non-empty");
        let main_joints: Vec<usize> = (0..self.len()).filter(|&j| tree_of[j] == main).collect();
        for &r in roots.iter().filter(|&&r| r != main) {
            let nearest = main_joints
                .iter()
                .copied()
                .min_by(|&a, &b| {
                    let da = self.positions[a].distance_squared(self.positions[r]);
                    let db = self.positions[b].distance_squared(self.positions[r]);
                    da.total_cmp(&db)
                })
                .expect("the main tree has its root");
            out.parents[r] = Some(nearest);
        }
        out
    }

    /// World rotations of the bind pose that point each joint's +Y axis along its bone, the
    /// convention of Blender's glTF importer and most tools (a bone's direction is its joint's
    /// +Y): toward its child, or, with several children, toward the one heading the most joints
    /// (the spine rather than a leg at the hips). A leaf continues its parent's direction; a lone
    /// root keeps the identity. Each rotation is the parent's turned by the shortest arc, so
    /// chains do not twist. Requires a valid skeleton.
    pub fn bone_rotations(&self) -> Vec<Quat> {
        let children = self.children();
        let order = self.topological_order();
        let mut descendants = vec![0usize; self.len()];
        for &j in order.iter().rev() {
            descendants[j] += children[j].iter().map(|&c| descendants[c] + 1).sum::<usize>();
        }
        let mut rotations = vec![Quat::IDENTITY; self.len()];
        for j in order {
            let parent = self.parents[j].map_or(Quat::IDENTITY, |p| rotations[p]);
            let main_child =
                children[j].iter().copied().max_by_key(|&c| (descendants[c], std::cmp::Reverse(c)));
            let direction = main_child.and_then(|c| (self.positions[c] - self.positions[j]).try_normalize());
            rotations[j] = match direction {
                Some(d) => (Quat::from_rotation_arc(parent * Vec3::Y, d) * parent).normalize(),
                None => parent,
            };
        }
        rotations
    }

    /// Names the joints joint0, joint1, … in order: the names armo gives the joints it makes.
    pub fn renumber_joints(&mut self) {
        self.names = (0..self.len()).map(|i| format!("joint{i}")).collect();
    }

    /// Keeps the joints for which `keep` is true; a dropped joint's children move to its nearest
    /// kept ancestor. Returns the new skeleton and, for each old joint, its new index if kept.
    pub fn retain(&self, keep: &[bool]) -> (Skeleton, Vec<Option<usize>>) {
        let mut new_index = vec![None; self.len()];
        let mut out = Skeleton::default();
        for j in 0..self.len() {
            if keep[j] {
                new_index[j] = Some(out.len());
                out.names.push(self.names[j].clone());
                out.positions.push(self.positions[j]);
                out.parents.push(None);
            }
        }
        for j in 0..self.len() {
            if let Some(n) = new_index[j] {
                out.parents[n] = self.ancestors(j).find_map(|a| new_index[a]);
            }
        }
        (out, new_index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(parents: Vec<Option<usize>>) -> Skeleton {
        let n = parents.len();
        Skeleton {
            names: (0..n).map(|i| format!("j{i}")).collect(),
            positions: (0..n).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect(),
            parents,
        }
    }

    #[test]
    fn bone_rotations_point_each_joint_at_its_main_child() {
        // Hips with a short leg and a longer spine; the spine heads more joints, so it wins.
        let s = Skeleton {
            names: (0..5).map(|i| format!("j{i}")).collect(),
            positions: vec![
                Vec3::ZERO,
                Vec3::new(0.3, -1.0, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(0.0, 0.0, 2.0),
                Vec3::new(0.0, -1.0, 2.0),
            ],
            parents: vec![None, Some(0), Some(0), Some(2), Some(3)],
        };
        let r = s.bone_rotations();
        let y = |j: usize| r[j] * Vec3::Y;
        assert!(y(0).distance(Vec3::Z) < 1e-5);
        assert!(y(2).distance(Vec3::Z) < 1e-5);
        assert!(y(3).distance(-Vec3::Y) < 1e-5);
        // Leaves continue their parent's direction.
        assert!(y(1).distance(y(0)) < 1e-5);
        assert!(y(4).distance(y(3)) < 1e-5);
        assert!(r.iter().all(|q| q.is_normalized()));
    }

    #[test]
    fn detects_cycles_and_bad_parents() {
        assert!(chain(vec![None, Some(0), Some(1)]).validate().is_ok());
        assert!(matches!(chain(vec![None, Some(2), Some(1)]).validate(), Err(SkeletonError::Cycle { .. })));
        assert!(matches!(chain(vec![Some(0)]).validate(), Err(SkeletonError::Cycle { .. })));
        assert!(matches!(
            chain(vec![None, Some(7)]).validate(),
            Err(SkeletonError::ParentOutOfRange { parent: 7, .. })
        ));
        let mut s = chain(vec![None]);
        s.positions[0].x = f32::NAN;
        assert!(matches!(s.validate(), Err(SkeletonError::NonFinitePosition { .. })));
    }

    #[test]
    fn depth_order_and_single_root() {
        // Tree 0-1-2 plus a lone root 3 at x=3 (nearest joint of the main tree: 2).
        let s = chain(vec![None, Some(0), Some(1), None]);
        assert_eq!(s.depth(), 3);
        assert_eq!(s.roots(), vec![0, 3]);
        assert_eq!(s.topological_order(), vec![0, 1, 2, 3]);
        let single = s.with_single_root();
        assert_eq!(single.roots(), vec![0]);
        assert_eq!(single.parents[3], Some(2));
        single.validate().unwrap();
    }

    #[test]
    fn retain_reparents_to_kept_ancestor() {
        let s = chain(vec![None, Some(0), Some(1), Some(2)]);
        let (kept, map) = s.retain(&[true, false, true, true]);
        assert_eq!(kept.parents, vec![None, Some(0), Some(1)]);
        assert_eq!(map, vec![Some(0), None, Some(1), Some(2)]);
    }
}
