//! The shape half of the learned rigger: a mesh's surface as points with normals, their
//! features, and the perceiver-style point encoder that turns them into shape tokens.
//!
//! The paper freezes a pre-trained ShapeLLM/ReCon++ encoder, which armo cannot download; this
//! one is trained with the denoiser: Fourier-embedded xyz plus the normal, learnable queries
//! that cross-attend to the points, then self-attention among the queries. Optionally each point
//! also carries its depth (the part's thickness behind it) and the medial point halfway through:
//! local structure a global read of the points does not give directly.

use armo_core::{Mesh, Vec3};
use armo_geom::SurfacePoint;
use burn::module::{Module, Param};
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData};

use crate::features::{fourier_features, fourier_width};
use crate::nn::{Block, CrossBlock};

/// Surface points of a mesh in model space, each with its unit normal and, for networks that
/// read them, its [depth](armo_geom::SurfaceQuery::depth).
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub depths: Option<Vec<f32>>,
}

/// How a network samples a shape's surface: how many points, and whether with their depths
/// (a ray cast each, which networks without depth features do not pay for).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    pub points: usize,
    pub depth: bool,
}

impl Sampling {
    /// The cloud of `mesh` (in model space) for `seed`; `None` when the mesh has no area.
    pub fn cloud(&self, mesh: &Mesh, seed: u64) -> Option<PointCloud> {
        let cloud = PointCloud::sample(mesh, self.points, seed)?;
        Some(if self.depth { cloud.with_depths(mesh) } else { cloud })
    }
}

/// What the point encoder reads of each point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointFeatures {
    /// Sin/cos frequency bands per coordinate.
    pub bands: usize,
    /// Whether the depth and the medial point (embedded with the same bands) follow.
    pub depth: bool,
}

impl PointFeatures {
    /// Features of xyz and the normal, which every encoder reads.
    pub fn base_width(&self) -> usize {
        fourier_width(3, self.bands) + 3
    }

    /// Features of the depth and the medial point, 0 without them.
    pub fn depth_width(&self) -> usize {
        if self.depth { fourier_width(3, self.bands) + 1 } else { 0 }
    }

    pub fn width(&self) -> usize {
        self.base_width() + self.depth_width()
    }
}

/// Farthest a depth is looked for: the diagonal of model space's [-1, 1] box is 2√3, and a part
/// thicker than 2 is the whole model.
const MAX_DEPTH: f32 = 2.0;

impl PointCloud {
    /// `count` area-weighted points of `mesh` (already in model space) for `seed`, without
    /// depths; `None` when the mesh has no area.
    pub fn sample(mesh: &Mesh, count: usize, seed: u64) -> Option<Self> {
        let points = armo_geom::sample_surface(mesh, count, seed)?;
        Some(Self {
            positions: points.iter().map(|p| p.position).collect(),
            normals: points.iter().map(|p| p.normal).collect(),
            depths: None,
        })
    }

    /// The cloud with each point's depth in `mesh`, the mesh it was sampled from.
    pub fn with_depths(mut self, mesh: &Mesh) -> Self {
        let depths = match armo_geom::SurfaceQuery::new(mesh) {
            Some(query) => self
                .positions
                .iter()
                .zip(&self.normals)
                .map(|(&position, &normal)| query.depth(&SurfacePoint { position, normal }, MAX_DEPTH))
                .collect(),
            None => vec![0.0; self.len()],
        };
        self.depths = Some(depths);
        self
    }

    /// The points of `clouds` in order, one cloud: several samplings of a surface read together.
    pub fn merged(clouds: &[PointCloud]) -> Self {
        Self {
            positions: clouds.iter().flat_map(|c| c.positions.iter().copied()).collect(),
            normals: clouds.iter().flat_map(|c| c.normals.iter().copied()).collect(),
            depths: clouds.iter().map(|c| c.depths.clone()).collect::<Option<Vec<_>>>().map(|d| d.concat()),
        }
    }

    /// Left–right mirror (x → −x), as the skeleton's mirror augmentation does (depths stay).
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
    /// the normal; then, if `features.depth`, the medial point's coordinates so embedded, and
    /// the depth (which the cloud must then have).
    pub fn features(&self, features: PointFeatures, out: &mut Vec<f32>) {
        for (i, (p, n)) in self.positions.iter().zip(&self.normals).enumerate() {
            fourier_features(&p.to_array(), features.bands, out);
            out.extend(n.to_array());
            if features.depth {
                let depth =
                    self.depths.as_ref().expect("a cloud read with its depths was sampled with them")[i];
                fourier_features(&(*p - *n * (depth / 2.0)).to_array(), features.bands, out);
                out.push(depth);
            }
        }
    }
}

/// For each of `points`, the offset to the nearest point of `skeleton`'s
/// [segments](armo_core::Skeleton::segments) (so a joint on no bone counts as a bone of its own):
/// RigNet's displacement target. Empty for an empty skeleton.
pub fn bone_offsets(points: &[Vec3], skeleton: &armo_core::Skeleton) -> Vec<Vec3> {
    let segments: Vec<(Vec3, Vec3)> = skeleton.segments().collect();
    let Some(nearest) = armo_geom::segment::PointColumns::new(points).nearest_segments(&segments) else {
        return Vec::new();
    };
    points
        .iter()
        .zip(nearest)
        .map(|(&p, s)| {
            let (a, b) = segments[s];
            a + (b - a) * armo_geom::segment::closest_parameter(p, a, b) - p
        })
        .collect()
}

/// Features `[B, N, F]` of equally sized point clouds.
pub fn point_batch(clouds: &[&PointCloud], features: PointFeatures, device: &Device) -> Tensor<3> {
    let n = clouds.first().map_or(0, |c| c.len());
    assert!(clouds.iter().all(|c| c.len() == n), "point clouds of one batch have one size");
    let width = features.width();
    let mut data = Vec::with_capacity(clouds.len() * n * width);
    for cloud in clouds {
        cloud.features(features, &mut data);
    }
    Tensor::from_data(TensorData::new(data, [clouds.len(), n, width]), device)
}

/// Learnable queries cross-attending to point features, then self-attending: `[B, N, F]` →
/// shape tokens `[B, Q, D]`; then, with rereads, the tokens attend to the points again (a
/// perceiver's iterated read: what the first look found tells the next where to look).
#[derive(Module, Debug)]
pub struct PointEncoder {
    embedding: Linear,
    /// The depth features' embedding, added to the base features' (so it can be grown onto a
    /// trained encoder: zeroed, it adds nothing).
    depth_embedding: Option<Linear>,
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
        features: PointFeatures,
        d: usize,
        heads: usize,
        tokens: usize,
        layers: usize,
        mlp_ratio: usize,
        device: &Device,
    ) -> Self {
        let small = burn::module::Initializer::Normal { mean: 0.0, std: 0.02 };
        Self {
            embedding: LinearConfig::new(features.base_width(), d).init(device),
            depth_embedding: features
                .depth
                .then(|| LinearConfig::new(features.depth_width(), d).init(device)),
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

    /// The encoder with its rereads [silenced](Block::silenced) and its depth embedding zeroed:
    /// it computes what the encoder without them does, so they can be grown onto a trained one.
    pub fn with_silent_growth(mut self) -> Self {
        self.depth_embedding = self.depth_embedding.map(crate::nn::zeroed);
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
        self.forward_with_points(features).0
    }

    /// The shape tokens `[B, Q, D]` and the embedded points `[B, N, D]` they were read from.
    pub fn forward_with_points(&self, features: Tensor<3>) -> (Tensor<3>, Tensor<3>) {
        let [b, n, width] = features.dims();
        let [q, d] = self.queries.dims();
        let base = self.embedding.weight.dims()[0];
        let points = match &self.depth_embedding {
            Some(depth) => {
                let local = features.clone().slice([0..b, 0..n, base..width]);
                self.embedding.forward(features.slice([0..b, 0..n, 0..base])) + depth.forward(local)
            }
            None => self.embedding.forward(features),
        };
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
        (self.norm.forward(h), points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bone_offset_reaches_the_nearest_point_of_the_nearest_bone() {
        // An L: root at the origin, a bone up to (0, 1, 0), then one along x to (1, 1, 0).
        let skeleton = armo_core::Skeleton {
            names: vec!["a".into(), "b".into(), "c".into()],
            positions: vec![Vec3::ZERO, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
            parents: vec![None, Some(0), Some(1)],
        };
        let points = [
            Vec3::new(0.2, 0.5, 0.0),  // beside the first bone
            Vec3::new(0.5, 1.3, 0.1),  // above the second
            Vec3::new(1.5, 1.0, 0.0),  // past the last joint
            Vec3::new(0.0, -0.4, 0.0), // below the root
        ];
        let expected = [Vec3::new(-0.2, 0.0, 0.0), Vec3::new(0.0, -0.3, -0.1), Vec3::X * -0.5, Vec3::Y * 0.4];
        for (offset, want) in bone_offsets(&points, &skeleton).iter().zip(expected) {
            assert!(offset.distance(want) < 1e-6, "{offset} against {want}");
        }
        // A joint on no bone, beside a bone far away.
        let lone = armo_core::Skeleton {
            names: vec!["a".into(), "b".into(), "c".into()],
            positions: vec![Vec3::Y, Vec3::new(5.0, 0.0, 0.0), Vec3::new(6.0, 0.0, 0.0)],
            parents: vec![None, None, Some(1)],
        };
        assert_eq!(bone_offsets(&[Vec3::ZERO], &lone), vec![Vec3::Y], "a joint on no bone is its own bone");
        let empty = armo_core::Skeleton { names: vec![], positions: vec![], parents: vec![] };
        assert!(bone_offsets(&points, &empty).is_empty());
    }

    #[test]
    fn merged_clouds_keep_every_point_with_its_normal_in_order() {
        let cloud = |x: f32| PointCloud {
            positions: vec![Vec3::new(x, 0.0, 0.0)],
            normals: vec![Vec3::Y * x],
            depths: Some(vec![x / 10.0]),
        };
        let merged = PointCloud::merged(&[cloud(1.0), cloud(2.0), cloud(3.0)]);
        assert_eq!(merged.positions, [1.0, 2.0, 3.0].map(|x| Vec3::new(x, 0.0, 0.0)));
        assert_eq!(merged.normals, [1.0, 2.0, 3.0].map(|x| Vec3::Y * x));
        assert_eq!(merged.depths, Some(vec![0.1, 0.2, 0.3]));
        let without = PointCloud { depths: None, ..cloud(4.0) };
        assert_eq!(
            PointCloud::merged(&[cloud(1.0), without]).depths,
            None,
            "depths of some points only are none"
        );
        assert_eq!(PointCloud::merged(&[cloud(1.0)]), cloud(1.0), "one cloud is itself");
    }

    #[test]
    fn a_sampling_casts_depths_only_for_networks_that_read_them() {
        // A closed box, 2 × 2 wide and 0.4 thick.
        let mesh = armo_testkit::box_mesh(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.4));
        let plain = Sampling { points: 64, depth: false }.cloud(&mesh, 3).unwrap();
        assert_eq!(plain, PointCloud::sample(&mesh, 64, 3).unwrap());
        assert_eq!(plain.depths, None);
        let deep = Sampling { points: 64, depth: true }.cloud(&mesh, 3).unwrap();
        assert_eq!((&deep.positions, &deep.normals), (&plain.positions, &plain.normals));
        // Through the box: 0.4 from the top or bottom, 2 from a side.
        for (p, depth) in deep.positions.iter().zip(deep.depths.unwrap()) {
            let expected = if p.z.abs() < 1e-5 || (p.z - 0.4).abs() < 1e-5 { 0.4 } else { 2.0 };
            assert!((depth - expected).abs() < 1e-3, "{p}: {depth}");
        }
    }

    #[test]
    fn depth_features_follow_the_base_ones_and_place_the_medial_point_inside() {
        let cloud = PointCloud {
            positions: vec![Vec3::new(0.5, 0.2, 0.0)],
            normals: vec![Vec3::Y],
            depths: Some(vec![0.4]),
        };
        let (mut base, mut all) = (Vec::new(), Vec::new());
        cloud.features(PointFeatures { bands: 2, depth: false }, &mut base);
        let with_depth = PointFeatures { bands: 2, depth: true };
        cloud.features(with_depth, &mut all);
        assert_eq!((base.len(), all.len()), (with_depth.base_width(), with_depth.width()));
        assert_eq!(all[..base.len()], base[..], "the base features come first, unchanged");
        let mut medial = Vec::new();
        fourier_features(&[0.5, 0.0, 0.0], 2, &mut medial);
        medial.push(0.4);
        assert_eq!(all[base.len()..], medial[..]);
    }
}
