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
        );
        let to_latent = LinearConfig::new(config.d_model, arae_config.latent_channels).init(device);
        draw_parameters(&shape);
        draw_parameters(&to_latent);
        Self { shape, to_latent, arae }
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
