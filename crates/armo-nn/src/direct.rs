//! The direct variant of the learned rigger: shape tokens from the point encoder, mapped to the
//! ArAE latent's size, are the prefix the ArAE's decoder reads (no diffusion). The decoder starts
//! from a trained ArAE and is fine-tuned with the encoder by next-token cross-entropy.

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
        Self { shape, to_latent, arae }
    }

    /// The rigger with its point encoder's rereads silenced (see
    /// [`PointEncoder::with_silent_rereads`]): what a trained rigger with fewer rereads grows into.
    pub fn with_silent_rereads(mut self) -> Self {
        self.shape = self.shape.with_silent_rereads();
        self
    }

    /// The decoder prefix `[B, M, C]` of point features `[B, N, F]`.
    pub fn latent(&self, points: Tensor<3>) -> Tensor<3> {
        self.to_latent.forward(self.shape.forward(points))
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
        let latent = self.latent(points);
        let tokens = self.arae.decoding_loss_sum(latent.clone(), batch);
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
    use burn::tensor::Distribution;

    use super::*;
    use crate::points::point_feature_width;

    fn config(point_rereads: usize) -> DirectConfig {
        DirectConfig {
            points: 16,
            point_bands: 2,
            d_model: 16,
            heads: 2,
            point_layers: 1,
            point_rereads,
            mlp_ratio: 2,
            latent_loss: 0.0,
        }
    }

    fn rigger(config: &DirectConfig, device: &Device) -> DirectRigger {
        let arae_config = ArAeConfig::tiny();
        DirectRigger::new(config, &arae_config, ArAe::new(&arae_config, device), device)
    }

    #[test]
    fn a_rigger_grown_with_silent_rereads_starts_as_the_one_it_grew_from() {
        let device = Device::flex();
        device.seed(3);
        let trained = rigger(&config(0), &device);
        let path = std::env::temp_dir().join(format!("armo-grown-{}.safetensors", std::process::id()));
        std::fs::write(&path, crate::weights_bytes(&trained).unwrap()).unwrap();
        let rereads = |path: &str| path.starts_with("shape.rereads.");
        let grown =
            crate::load_grown_module(rigger(&config(2), &device).with_silent_rereads(), &path, rereads);
        let loud = crate::load_grown_module(rigger(&config(2), &device), &path, rereads);
        // Loaded as it is, the file lacks the rereads' tensors.
        let strict = crate::load_module(rigger(&config(2), &device), &path);
        std::fs::remove_file(&path).unwrap();
        assert!(strict.is_err());
        let (grown, loud) = (grown.unwrap(), loud.unwrap());
        let points =
            Tensor::<3>::random([2, 16, point_feature_width(2)], Distribution::Normal(0.0, 1.0), &device);
        let before: Vec<f32> = trained.latent(points.clone()).into_data().iter::<f32>().collect();
        let after: Vec<f32> = grown.latent(points.clone()).into_data().iter::<f32>().collect();
        let unsilenced: Vec<f32> = loud.latent(points).into_data().iter::<f32>().collect();
        let gap = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max);
        assert!(gap(&before, &after) < 1e-5, "{}", gap(&before, &after));
        assert!(gap(&before, &unsilenced) > 1e-2, "rereads that are not silenced change the latent");
    }
}
