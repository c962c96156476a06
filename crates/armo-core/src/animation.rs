//! Animation clips baked to skinning transforms: for each frame, each joint's world transform
//! from the bind pose to the pose at that time, the transforms linear blend skinning applies
//! ([`crate::lbs`]). A clip so held does not depend on how a file orients its joint frames,
//! so a writer with other frames (armo's joints point +Y along their bones) re-expresses it
//! exactly: joint j's world matrix at time t is `poses[t][j] * its own bind matrix`.

use glam::Affine3A;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Animation {
    pub name: String,
    /// Frame times in seconds, increasing.
    pub times: Vec<f32>,
    /// `poses[frame][joint]`: bind pose → pose at `times[frame]`, in world space.
    pub poses: Vec<Vec<Affine3A>>,
}

impl Animation {
    /// Seconds from the first frame to the last.
    pub fn duration(&self) -> f32 {
        match (self.times.first(), self.times.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Joints whose transform changes during the clip.
    pub fn moving_joints(&self) -> usize {
        let Some(first) = self.poses.first() else { return 0 };
        (0..first.len())
            .filter(|&j| self.poses.iter().any(|pose| !pose[j].abs_diff_eq(first[j], 1e-6)))
            .count()
    }

    /// Whether the clip fits a skeleton of `joints`: one pose per time, one transform per joint,
    /// finite and increasing times.
    pub fn fits(&self, joints: usize) -> bool {
        self.times.len() == self.poses.len()
            && self.poses.iter().all(|p| p.len() == joints && p.iter().all(|m| m.is_finite()))
            && self.times.iter().all(|t| t.is_finite())
            && self.times.windows(2).all(|w| w[0] < w[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_joints_counts_the_joints_whose_transform_changes() {
        let still = Affine3A::IDENTITY;
        let moved = Affine3A::from_translation(glam::Vec3::X);
        let clip = Animation {
            name: "wave".into(),
            times: vec![0.0, 0.5, 1.0],
            poses: vec![vec![still, still, still], vec![still, moved, still], vec![still, still, still]],
        };
        assert!(clip.fits(3));
        assert_eq!(clip.moving_joints(), 1);
        assert_eq!(clip.duration(), 1.0);
        assert!(!clip.fits(2), "one transform per joint");
    }
}
