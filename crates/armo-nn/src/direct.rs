//! The direct variant of the learned rigger: shape tokens from the point encoder, mapped to the
//! ArAE latent's size, are the prefix the ArAE's decoder reads (no diffusion). The decoder starts
//! from a trained ArAE and is fine-tuned with the encoder by next-token cross-entropy. With
//! `decoder_reads_shape`, each decoder layer also cross-attends to the shape tokens. With
//! `offset_loss`, a training-only head asks the shape tokens for each point's offset to the
//! nearest bone.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor};

use crate::ArAe;
use crate::batch::Batch;
use crate::config::{ArAeConfig, DirectConfig};
use crate::diffusion::LatentStats;
use crate::nn::{CrossBlock, draw_parameters};
use crate::points::PointEncoder;

#[derive(Module, Debug)]
pub struct DirectRigger {
    shape: PointEncoder,
    to_latent: Linear,
    /// The shape tokens at the decoder's width, when its layers read them.
    to_decoder: Option<Linear>,
    /// The ArAE whose decoder turns the prefix into tokens (its encoder is not used).
    pub arae: ArAe,
    /// The auxiliary bone-offset head (training only), with `offset_loss` > 0.
    offsets: Option<OffsetHead>,
}

/// Points the bone-offset loss is measured on: the first of each cloud, whose points are drawn
/// in random order, so a random subset (a quarter of 1,024 costs a quarter of the head).
pub const OFFSET_POINTS: usize = 256;

/// Offsets are learnt in model space × this, so that a typical one (a tenth of the model's
/// half-size) is of order 1, as the normalised latents are.
const OFFSET_SCALE: f32 = 10.0;

/// Each point's query (its embedding) cross-attends to the shape tokens; a linear map gives
/// its offset to the nearest bone. What the point encoder must then keep in its tokens is
/// where the skeleton runs near every part of the surface.
#[derive(Module, Debug)]
struct OffsetHead {
    read: CrossBlock,
    out: Linear,
}

impl DirectRigger {
    /// A fresh point encoder before `arae` (whose weights the caller chose).
    pub fn new(config: &DirectConfig, arae_config: &ArAeConfig, arae: ArAe, device: &Device) -> Self {
        let shape = PointEncoder::new(
            config.point_features(),
            config.d_model,
            config.heads,
            arae_config.latent_tokens,
            config.point_layers,
            config.mlp_ratio,
            device,
        )
        .with_rereads(config.point_rereads, config.heads, config.mlp_ratio, device);
        let to_latent = LinearConfig::new(config.d_model, arae_config.latent_channels).init(device);
        draw_parameters(&shape);
        draw_parameters(&to_latent);
        let (to_decoder, arae) = if config.decoder_reads_shape {
            let to_decoder = LinearConfig::new(config.d_model, arae_config.d_model).init(device);
            draw_parameters(&to_decoder);
            (Some(to_decoder), arae.with_shape_reads(arae_config.mlp_ratio, device))
        } else {
            (None, arae)
        };
        let offsets = (config.offset_loss > 0.0).then(|| {
            let head = OffsetHead {
                read: CrossBlock::new(config.d_model, config.heads, 1, device),
                out: LinearConfig::new(config.d_model, 3).init(device),
            };
            draw_parameters(&head);
            head
        });
        Self { shape, to_latent, to_decoder, arae, offsets }
    }

    /// The rigger with every part a run may grow silenced (point-encoder rereads and depth
    /// embedding, see [`PointEncoder::with_silent_growth`]; decoder shape reads, see
    /// [`ArAe::with_silent_shape_reads`]): a trained rigger that lacks some of them, loaded into
    /// this, computes what it did, and the parts it lacked start as the identity.
    pub fn with_silent_growth(mut self) -> Self {
        self.shape = self.shape.with_silent_growth();
        self.arae = self.arae.with_silent_shape_reads();
        self
    }

    /// Whether the tensor at `path` belongs to a part a run may grow onto a trained rigger
    /// without it (see [`with_silent_growth`](Self::with_silent_growth)).
    pub fn is_growable(path: &str) -> bool {
        ["shape.rereads.", "shape.depth_embedding.", "arae.shape_reads.", "to_decoder.", "offsets."]
            .iter()
            .any(|part| path.starts_with(part))
    }

    /// Whether the tensor at `path` belongs to a part only training uses (the offset head): a
    /// rigger built without it loads a trained one's weights and leaves those out.
    pub fn is_training_only(path: &str) -> bool {
        path.starts_with("offsets.")
    }

    /// The decoder's condition of point features `[B, N, F]`: the prefix latent `[B, M, C]`,
    /// with the shape tokens beside it when the decoder reads them (see [`ArAe::logits`]).
    pub fn condition(&self, points: Tensor<3>) -> Tensor<3> {
        self.condition_of(self.shape.forward(points))
    }

    fn condition_of(&self, shape: Tensor<3>) -> Tensor<3> {
        let latent = self.to_latent.forward(shape.clone());
        match &self.to_decoder {
            Some(to_decoder) => Tensor::cat(vec![latent, to_decoder.forward(shape)], 2),
            None => latent,
        }
    }

    /// Next-token cross-entropy of the skeletons of `batch` given their shapes' points, summed
    /// over the targets; with `target` (normalised latents of the true skeletons, `stats` and a
    /// weight), plus weight × each example's mean squared distance of the normalised prefix to
    /// its latent, once per target token of that example; with `offsets` (`[B, K, 3]`, the
    /// first K points' [bone offsets](crate::points::bone_offsets), K ≤ [`OFFSET_POINTS`]) and
    /// the offset head, plus `offset_loss` × each example's mean squared error of them, in the
    /// same way. So the sum over a batch is the same however the batch is split into shards.
    pub fn loss_sum(
        &self,
        points: Tensor<3>,
        batch: &Batch,
        target: Option<(Tensor<3>, &LatentStats, f32)>,
        offsets: Option<(Tensor<3>, f32)>,
    ) -> Tensor<1> {
        let (shape, embedded) = self.shape.forward_with_points(points);
        let condition = self.condition_of(shape.clone());
        let latent = self.arae.latent_of(condition.clone());
        let mut tokens = self.arae.decoding_loss_sum(condition, batch);
        let targets_per_example = || batch.target_weights.clone().sum_dim(1);
        if let (Some(head), Some((offsets, weight))) = (&self.offsets, offsets)
            && weight > 0.0
        {
            let [b, k, _] = offsets.dims();
            let [_, _, d] = embedded.dims();
            let queries = embedded.slice([0..b, 0..k, 0..d]);
            let predicted = head.out.forward(head.read.forward(queries, shape, None));
            let error =
                (predicted - offsets * OFFSET_SCALE as f64).powi_scalar(2).reshape([b, k * 3]).mean_dim(1);
            tokens = tokens + (error * targets_per_example()).sum() * weight as f64;
        }
        match target {
            Some((target, stats, weight)) if weight > 0.0 => {
                let [b, m, c] = target.dims();
                let distance =
                    (stats.normalize(latent) - target).powi_scalar(2).reshape([b, m * c]).mean_dim(1);
                tokens + (distance * targets_per_example()).sum() * weight as f64
            }
            _ => tokens,
        }
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::{Distribution, Int, TensorData};

    use super::*;
    use crate::batch::Example;
    fn config(point_rereads: usize, decoder_reads_shape: bool, point_depth: bool) -> DirectConfig {
        DirectConfig {
            points: 16,
            point_bands: 2,
            point_depth,
            d_model: 16,
            heads: 2,
            point_layers: 1,
            point_rereads,
            decoder_reads_shape,
            mlp_ratio: 2,
            latent_loss: 0.0,
            offset_loss: 0.0,
        }
    }

    fn rigger(config: &DirectConfig, device: &Device) -> DirectRigger {
        let arae_config = ArAeConfig::tiny();
        DirectRigger::new(config, &arae_config, ArAe::new(&arae_config, device), device)
    }

    /// The decoder's next-token logits for a few tokens after the rigger's condition of `points`.
    fn logits(rigger: &DirectRigger, points: Tensor<3>) -> Vec<f32> {
        let device = points.device();
        let bos = ArAeConfig::tiny().vocab().bos() as i64;
        let tokens = TensorData::new(vec![bos, 5, 9, 200, 7, bos, 40, 41, 42, 3], [2, 5]);
        let inputs = Tensor::<2, Int>::from_data(tokens, &device);
        rigger.arae.logits(rigger.condition(points), inputs).into_data().iter::<f32>().collect()
    }

    #[test]
    fn a_rigger_grown_with_silent_parts_starts_as_the_one_it_grew_from() {
        let device = Device::flex();
        device.seed(3);
        let trained = rigger(&config(0, false, false), &device);
        let path = std::env::temp_dir().join(format!("armo-grown-{}.safetensors", std::process::id()));
        std::fs::write(&path, crate::weights_bytes(&trained).unwrap()).unwrap();
        let with_depth = config(0, false, true).point_features();
        let all_points =
            Tensor::<3>::random([2, 16, with_depth.width()], Distribution::Normal(0.0, 1.0), &device);
        let base_points = all_points.clone().slice([0..2, 0..16, 0..with_depth.base_width()]);
        let before = logits(&trained, base_points.clone());
        let gap = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
        // Rereads alone, decoder shape reads alone, depth alone, and all three with the offset head.
        let all = DirectConfig { offset_loss: 1.0, ..config(2, true, true) };
        for grown_config in [config(2, false, false), config(0, true, false), config(0, false, true), all] {
            let points = if grown_config.point_depth { all_points.clone() } else { base_points.clone() };
            let load =
                |model| crate::load_grown_module(model, &path, DirectRigger::is_growable, |_| false).unwrap();
            let (grown, mut grown_paths) = load(rigger(&grown_config, &device).with_silent_growth());
            let (loud, _) = load(rigger(&grown_config, &device));
            // The grown parts are named as the optimizer names parameters (it may scale their rate).
            let new: Vec<String> = crate::optim::parameter_paths(&grown)
                .difference(&crate::optim::parameter_paths(&trained))
                .cloned()
                .collect();
            grown_paths.sort();
            assert!(!new.is_empty());
            assert_eq!(grown_paths, new, "{grown_config:?}");
            // Loaded as it is, the file lacks the new parts' tensors.
            assert!(crate::load_module(rigger(&grown_config, &device), &path).is_err());
            let after = logits(&grown, points.clone());
            assert!(gap(&before, &after) < 1e-4, "{grown_config:?}: {}", gap(&before, &after));
            let unsilenced = logits(&loud, points.clone());
            assert!(
                gap(&before, &unsilenced) > 1e-2,
                "{grown_config:?}: parts not silenced change the output"
            );
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_rigger_without_the_offset_head_loads_one_trained_with_it_and_computes_the_same() {
        let device = Device::flex();
        device.seed(4);
        let plain = config(1, true, false);
        let trained = rigger(&DirectConfig { offset_loss: 1.0, ..plain.clone() }, &device);
        let path = std::env::temp_dir().join(format!("armo-offsets-{}.safetensors", std::process::id()));
        std::fs::write(&path, crate::weights_bytes(&trained).unwrap()).unwrap();
        let width = plain.point_features().width();
        let points = Tensor::<3>::random([2, 16, width], Distribution::Normal(0.0, 1.0), &device);
        // Loaded exactly, the head's tensors have no place; as training-only parts they are left out.
        assert!(crate::load_module(rigger(&plain, &device), &path).is_err());
        let (loaded, grown) = crate::load_grown_module(
            rigger(&plain, &device),
            &path,
            DirectRigger::is_growable,
            DirectRigger::is_training_only,
        )
        .unwrap();
        assert!(grown.is_empty());
        assert_eq!(logits(&trained, points.clone()), logits(&loaded, points));
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_batch_loses_the_sum_of_its_shards_losses() {
        let device = Device::flex();
        device.seed(5);
        let arae_config = ArAeConfig::tiny();
        let config = DirectConfig { latent_loss: 1.0, offset_loss: 0.5, ..config(1, true, true) };
        let rigger = rigger(&config, &device);
        // Chains of 1 to 4 joints: examples of different lengths, as training shards them.
        let examples: Vec<Example> = (1..=4usize)
            .map(|joints| {
                let skeleton = armo_core::Skeleton {
                    names: (0..joints).map(|j| format!("j{j}")).collect(),
                    positions: (0..joints)
                        .map(|j| armo_core::Vec3::new(0.1, 0.3 * j as f32 - 0.5, 0.0))
                        .collect(),
                    parents: (0..joints).map(|j| j.checked_sub(1)).collect(),
                };
                Example::new(&skeleton, crate::ORDERING, arae_config.quantizer())
            })
            .collect();
        let width = config.point_features().width();
        let points = Tensor::<3>::random([4, 16, width], Distribution::Normal(0.0, 1.0), &device);
        let [m, c] = [arae_config.latent_tokens, arae_config.latent_channels];
        let latents = Tensor::<3>::random([4, m, c], Distribution::Normal(0.0, 1.0), &device);
        let offsets = Tensor::<3>::random([4, 5, 3], Distribution::Normal(0.0, 0.1), &device);
        let stats = LatentStats { mean: vec![0.1; c], std: vec![2.0; c] };
        let loss = |from: usize, to: usize| {
            let batch =
                Batch::new(&examples[from..to], arae_config.vocab(), arae_config.frequency_bands, &device);
            let target = latents.clone().slice(from..to);
            let offsets = Some((offsets.clone().slice(from..to), 0.5));
            rigger
                .loss_sum(points.clone().slice(from..to), &batch, Some((target, &stats, 1.0)), offsets)
                .into_scalar::<f32>()
        };
        let whole = loss(0, 4);
        let batch = Batch::new(&examples, arae_config.vocab(), arae_config.frequency_bands, &device);
        let without_offsets = rigger
            .loss_sum(points.clone(), &batch, Some((latents.clone(), &stats, 1.0)), None)
            .into_scalar::<f32>();
        assert!(whole > without_offsets + 1e-3, "the offset term counts: {whole} against {without_offsets}");
        for cut in 1..4 {
            let shards = loss(0, cut) + loss(cut, 4);
            assert!((whole - shards).abs() < 1e-3 * whole.abs(), "cut at {cut}: {whole} against {shards}");
        }
    }
}
