//! The direct variant of the learned rigger: shape tokens from the point encoder, mapped to the
//! ArAE latent's size, are the prefix the ArAE's decoder reads (no diffusion). The decoder starts
//! from a trained ArAE and is fine-tuned with the encoder by next-token cross-entropy. With
//! `decoder_reads_shape`, each decoder layer also cross-attends to the shape tokens.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor};

use crate::ArAe;
use crate::batch::Batch;
use crate::config::{ArAeConfig, DirectConfig};
use crate::diffusion::LatentStats;
use crate::nn::draw_parameters;
use crate::points::PointEncoder;

#[derive(Module, Debug)]
pub struct DirectRigger {
    shape: PointEncoder,
    to_latent: Linear,
    /// The shape tokens at the decoder's width, when its layers read them.
    to_decoder: Option<Linear>,
    /// The ArAE whose decoder turns the prefix into tokens (its encoder is not used).
    pub arae: ArAe,
}

impl DirectRigger {
    /// A fresh point encoder before `arae` (whose weights the caller chose).
    pub fn new(config: &DirectConfig, arae_config: &ArAeConfig, arae: ArAe, device: &Device) -> Self {
        let shape = PointEncoder::new(
            config.point_bands,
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
        Self { shape, to_latent, to_decoder, arae }
    }

    /// The rigger with every part a run may grow silenced (point-encoder rereads, see
    /// [`PointEncoder::with_silent_rereads`]; decoder shape reads, see
    /// [`ArAe::with_silent_shape_reads`]): a trained rigger that lacks some of them, loaded into
    /// this, computes what it did, and the parts it lacked start as the identity.
    pub fn with_silent_growth(mut self) -> Self {
        self.shape = self.shape.with_silent_rereads();
        self.arae = self.arae.with_silent_shape_reads();
        self
    }

    /// Whether the tensor at `path` belongs to a part a run may grow onto a trained rigger
    /// without it (see [`with_silent_growth`](Self::with_silent_growth)).
    pub fn is_growable(path: &str) -> bool {
        ["shape.rereads.", "arae.shape_reads.", "to_decoder."].iter().any(|part| path.starts_with(part))
    }

    /// The decoder's condition of point features `[B, N, F]`: the prefix latent `[B, M, C]`,
    /// with the shape tokens beside it when the decoder reads them (see [`ArAe::logits`]).
    pub fn condition(&self, points: Tensor<3>) -> Tensor<3> {
        let shape = self.shape.forward(points);
        let latent = self.to_latent.forward(shape.clone());
        match &self.to_decoder {
            Some(to_decoder) => Tensor::cat(vec![latent, to_decoder.forward(shape)], 2),
            None => latent,
        }
    }

    /// Next-token cross-entropy of the skeletons of `batch` given their shapes' points, summed
    /// over the targets; with `target` (normalised latents of the true skeletons, `stats` and a
    /// weight), plus weight × the mean squared distance of the normalised prefix to them, per
    /// target token.
    pub fn loss_sum(
        &self,
        points: Tensor<3>,
        batch: &Batch,
        target: Option<(Tensor<3>, &LatentStats, f32)>,
    ) -> Tensor<1> {
        let condition = self.condition(points);
        let latent = self.arae.latent_of(condition.clone());
        let tokens = self.arae.decoding_loss_sum(condition, batch);
        match target {
            Some((target, stats, weight)) if weight > 0.0 => {
                let distance = (stats.normalize(latent) - target).powi_scalar(2).mean();
                tokens + distance * (weight as f64 * batch.target_count as f64)
            }
            _ => tokens,
        }
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::{Distribution, Int, TensorData};

    use super::*;
    use crate::points::point_feature_width;

    fn config(point_rereads: usize, decoder_reads_shape: bool) -> DirectConfig {
        DirectConfig {
            points: 16,
            point_bands: 2,
            d_model: 16,
            heads: 2,
            point_layers: 1,
            point_rereads,
            decoder_reads_shape,
            mlp_ratio: 2,
            latent_loss: 0.0,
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
        let trained = rigger(&config(0, false), &device);
        let path = std::env::temp_dir().join(format!("armo-grown-{}.safetensors", std::process::id()));
        std::fs::write(&path, crate::weights_bytes(&trained).unwrap()).unwrap();
        let points =
            Tensor::<3>::random([2, 16, point_feature_width(2)], Distribution::Normal(0.0, 1.0), &device);
        let before = logits(&trained, points.clone());
        let gap = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
        // Rereads alone, decoder shape reads alone, and both.
        for grown_config in [config(2, false), config(0, true), config(2, true)] {
            let load = |model| crate::load_grown_module(model, &path, DirectRigger::is_growable).unwrap();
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
}
