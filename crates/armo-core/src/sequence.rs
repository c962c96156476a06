//! A deforming mesh: the source of motion transfer (paper §6).

use glam::Vec3;
use thiserror::Error;

use crate::Mesh;

/// One triangle list whose vertices move: `frames[f][v]` is vertex `v` at `times[f]` seconds.
/// DeformingThings4D's `.anime` files, folders of per-frame OBJ files and baked glTF clips all
/// read into this.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshSequence {
    pub triangles: Vec<[u32; 3]>,
    pub times: Vec<f32>,
    pub frames: Vec<Vec<Vec3>>,
}

#[derive(Debug, Error, PartialEq)]
pub enum SequenceError {
    #[error("the sequence has no frames")]
    Empty,
    #[error("the sequence has {times} frame times but {frames} frames")]
    TimeCount { times: usize, frames: usize },
    #[error("frame {frame} has {len} vertices, but the first frame has {count}")]
    VertexCount { frame: usize, len: usize, count: usize },
    #[error("frame times must be finite and increasing (frame {frame})")]
    Times { frame: usize },
    #[error("frame {frame}: {source}")]
    Frame { frame: usize, source: crate::MeshError },
}

impl MeshSequence {
    /// `frames` played at `fps` frames per second from time 0.
    pub fn at_fps(triangles: Vec<[u32; 3]>, frames: Vec<Vec<Vec3>>, fps: f32) -> Self {
        let times = (0..frames.len()).map(|f| f as f32 / fps).collect();
        Self { triangles, times, frames }
    }

    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    pub fn vertex_count(&self) -> usize {
        self.frames.first().map_or(0, Vec::len)
    }

    /// Frame `f` as a mesh (positions and triangles only).
    pub fn frame_mesh(&self, f: usize) -> Mesh {
        Mesh::new(self.frames[f].clone(), self.triangles.clone())
    }

    /// Every frame a valid mesh of the same vertex count, one increasing time per frame.
    pub fn validate(&self) -> Result<(), SequenceError> {
        let count = self.vertex_count();
        if self.frames.is_empty() {
            return Err(SequenceError::Empty);
        }
        if self.times.len() != self.frames.len() {
            return Err(SequenceError::TimeCount { times: self.times.len(), frames: self.frames.len() });
        }
        for (frame, vertices) in self.frames.iter().enumerate() {
            if vertices.len() != count {
                return Err(SequenceError::VertexCount { frame, len: vertices.len(), count });
            }
            if !self.times[frame].is_finite() || (frame > 0 && self.times[frame] <= self.times[frame - 1]) {
                return Err(SequenceError::Times { frame });
            }
        }
        // Triangles are shared, so checking them once against the first frame covers all; every
        // frame's positions are checked for finiteness.
        self.frame_mesh(0).validate().map_err(|source| SequenceError::Frame { frame: 0, source })?;
        for (frame, vertices) in self.frames.iter().enumerate().skip(1) {
            if let Some(vertex) = vertices.iter().position(|p| !p.is_finite()) {
                let position = vertices[vertex].to_array();
                return Err(SequenceError::Frame {
                    frame,
                    source: crate::MeshError::NonFinitePosition { vertex, position },
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle_sequence(frames: usize) -> MeshSequence {
        let base = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let frames = (0..frames).map(|f| base.iter().map(|&p| p + Vec3::Z * f as f32).collect()).collect();
        MeshSequence::at_fps(vec![[0, 1, 2]], frames, 30.0)
    }

    #[test]
    fn a_consistent_sequence_validates() {
        let s = triangle_sequence(3);
        assert_eq!(s.validate(), Ok(()));
        assert_eq!(s.times, vec![0.0, 1.0 / 30.0, 2.0 / 30.0]);
    }

    #[test]
    fn frames_of_other_sizes_or_nan_are_refused() {
        let mut s = triangle_sequence(3);
        s.frames[2].pop();
        assert_eq!(s.validate(), Err(SequenceError::VertexCount { frame: 2, len: 2, count: 3 }));
        let mut s = triangle_sequence(3);
        s.frames[1][0].x = f32::NAN;
        assert!(matches!(s.validate(), Err(SequenceError::Frame { frame: 1, .. })));
        let mut s = triangle_sequence(2);
        s.times[1] = 0.0;
        assert_eq!(s.validate(), Err(SequenceError::Times { frame: 1 }));
        assert_eq!(MeshSequence::default().validate(), Err(SequenceError::Empty));
    }
}
