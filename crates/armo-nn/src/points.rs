//! The shape half of the learned rigger: a mesh's surface as points with normals, their
//! features, and the perceiver-style point encoder that turns them into shape tokens.
//!
//! The paper freezes a pre-trained ShapeLLM/ReCon++ encoder, which armo cannot download; this
//! one is trained with the denoiser: Fourier-embedded xyz plus the normal, learnable queries
//! that cross-attend to the points, then self-attention among the queries.

use armo_core::{Mesh, Vec3};
use burn::module::{Module, Param};
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData};

use crate::features::{fourier_features, fourier_width};
use crate::nn::{Block, CrossBlock};

/// Surface points of a mesh in model space, each with its unit normal.
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
}

impl PointCloud {
    /// `count` area-weighted points of `mesh` (already in model space) for `seed`; `None` when
    /// the mesh has no area.
    pub fn sample(mesh: &Mesh, count: usize, seed: u64) -> Option<Self> {
        let points = armo_geom::sample_surface(mesh, count, seed)?;
        Some(Self {
            positions: points.iter().map(|p| p.position).collect(),
            normals: points.iter().map(|p| p.normal).collect(),
        })
    }

    /// The points of `clouds` in order, one cloud: several samplings of a surface read together.
    pub fn merged(clouds: &[PointCloud]) -> Self {
        Self {
            positions: clouds.iter().flat_map(|c| c.positions.iter().copied()).collect(),
            normals: clouds.iter().flat_map(|c| c.normals.iter().copied()).collect(),
        }
    }

    /// Left–right mirror (x → −x), as the skeleton's mirror augmentation does.
    pub fn mirrored(mut self) -> Self {
        for p in self.positions.iter_mut().chain(self.normals.iter_mut()) {
            p.x = -p.x;
        }
        self
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Appends each point's features: for each coordinate x, x and sin/cos(2^k·π·x); then
    /// the normal.
    pub fn features(&self, bands: usize, out: &mut Vec<f32>) {
        for (p, n) in self.positions.iter().zip(&self.normals) {
            fourier_features(&p.to_array(), bands, out);
            out.extend(n.to_array());
        }
    }
}

pub fn point_feature_width(bands: usize) -> usize {
    fourier_width(3, bands) + 3
}

/// Features `[B, N, F]` of equally sized point clouds.
pub fn point_batch(clouds: &[&PointCloud], bands: usize, device: &Device) -> Tensor<3> {
    let n = clouds.first().map_or(0, |c| c.len());
    assert!(clouds.iter().all(|c| c.len() == n), "point clouds of one batch have one size");
    let width = point_feature_width(bands);
    let mut data = Vec::with_capacity(clouds.len() * n * width);
    for cloud in clouds {
        cloud.features(bands, &mut data);
    }
    Tensor::from_data(TensorData::new(data, [clouds.len(), n, width]), device)
}

/// Learnable queries cross-attending to point features, then self-attending: `[B, N, F]` →
/// shape tokens `[B, Q, D]`; then, with rereads, the tokens attend to the points again (a
/// perceiver's iterated read: what the first look found tells the next where to look).
#[derive(Module, Debug)]
pub struct PointEncoder {
    embedding: Linear,
    queries: Param<Tensor<2>>,
    cross: CrossBlock,
    blocks: Vec<Block>,
    rereads: Vec<Reread>,
    norm: LayerNorm,
}

/// One more look at the points: cross-attention from the shape tokens, then self-attention.
#[derive(Module, Debug)]
struct Reread {
    cross: CrossBlock,
    blocks: Vec<Block>,
}

impl PointEncoder {
    pub fn new(
        bands: usize,
        d: usize,
        heads: usize,
        tokens: usize,
        layers: usize,
        mlp_ratio: usize,
        device: &Device,
    ) -> Self {
        let small = burn::module::Initializer::Normal { mean: 0.0, std: 0.02 };
        Self {
            embedding: LinearConfig::new(point_feature_width(bands), d).init(device),
            queries: small.init([tokens, d], device),
            cross: CrossBlock::new(d, heads, mlp_ratio, device),
            blocks: (0..layers).map(|_| Block::new(d, heads, mlp_ratio, device)).collect(),
            rereads: Vec::new(),
            norm: LayerNormConfig::new(d).init(device),
        }
    }

    /// The encoder with `count` rereads after its first read, each with as many self-attention
    /// layers as the first.
    pub fn with_rereads(mut self, count: usize, heads: usize, mlp_ratio: usize, device: &Device) -> Self {
        let [_, d] = self.queries.dims();
        let layers = self.blocks.len();
        self.rereads = (0..count)
            .map(|_| Reread {
                cross: CrossBlock::new(d, heads, mlp_ratio, device),
                blocks: (0..layers).map(|_| Block::new(d, heads, mlp_ratio, device)).collect(),
            })
            .collect();
        self
    }

    /// The encoder with its rereads [silenced](Block::silenced): it computes what the encoder
    /// without them does, so rereads can be grown onto a trained encoder.
    pub fn with_silent_rereads(mut self) -> Self {
        self.rereads = std::mem::take(&mut self.rereads)
            .into_iter()
            .map(|r| Reread {
                cross: r.cross.silenced(),
                blocks: r.blocks.into_iter().map(Block::silenced).collect(),
            })
            .collect();
        self
    }

    pub fn forward(&self, features: Tensor<3>) -> Tensor<3> {
        let [b, _, _] = features.dims();
        let [q, d] = self.queries.dims();
        let points = self.embedding.forward(features);
        let queries = self.queries.val().reshape([1, q, d]).repeat_dim(0, b);
        let mut h = self.cross.forward(queries, points.clone(), None);
        for block in &self.blocks {
            h = block.forward(h, false);
        }
        for reread in &self.rereads {
            h = reread.cross.forward(h, points.clone(), None);
            for block in &reread.blocks {
                h = block.forward(h, false);
            }
        }
        self.norm.forward(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_clouds_keep_every_point_with_its_normal_in_order() {
        let cloud =
            |x: f32| PointCloud { positions: vec![Vec3::new(x, 0.0, 0.0)], normals: vec![Vec3::Y * x] };
        let merged = PointCloud::merged(&[cloud(1.0), cloud(2.0), cloud(3.0)]);
        assert_eq!(merged.positions, [1.0, 2.0, 3.0].map(|x| Vec3::new(x, 0.0, 0.0)));
        assert_eq!(merged.normals, [1.0, 2.0, 3.0].map(|x| Vec3::Y * x));
        assert_eq!(PointCloud::merged(&[cloud(1.0)]), cloud(1.0), "one cloud is itself");
    }
}
