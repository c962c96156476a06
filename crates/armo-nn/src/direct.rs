//! The direct variant of the learned rigger: shape tokens from the point encoder, mapped to the
//! ArAE latent's size, are the prefix the ArAE's decoder reads (no diffusion). The decoder starts
//! from a trained ArAE and is fine-tuned with the encoder by next-token cross-entropy.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor};

use crate::ArAe;
use crate::batch::Batch;
use crate::config::{ArAeConfig, DirectConfig};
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

    /// Next-token cross-entropy of the skeletons of `batch` given their shapes' points.
    pub fn loss_sum(&self, points: Tensor<3>, batch: &Batch) -> Tensor<1> {
        self.arae.decoding_loss_sum(self.latent(points), batch)
    }
}
