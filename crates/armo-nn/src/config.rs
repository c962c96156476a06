//! The ArAE's sizes, read from the `model` section of a run config (`configs/*.json`).

use serde::{Deserialize, Serialize};

use crate::points::{PointFeatures, Sampling};

/// The ArAE's sizes (paper §4.2, Fig. 3a).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArAeConfig {
    /// Coordinate bins per axis (docs/protocol §4: 256).
    pub bins: u32,
    /// Joints per skeleton at most (docs/protocol §4: 100); sets the longest token sequence.
    pub max_joints: usize,
    /// Width of every transformer layer.
    pub d_model: usize,
    pub heads: usize,
    /// Self-attention layers over the latent queries after their cross-attention to the joints.
    pub encoder_layers: usize,
    pub decoder_layers: usize,
    /// M: learnable queries, and so latent tokens.
    pub latent_tokens: usize,
    /// D: channels of each latent token (the bottleneck the diffusion model will learn).
    pub latent_channels: usize,
    /// Sin/cos frequency bands per coordinate of the joint embedding.
    pub frequency_bands: usize,
    /// MLP hidden width = `mlp_ratio · d_model`.
    pub mlp_ratio: usize,
}

impl ArAeConfig {
    /// A network that trains in seconds on two cores: for tests and smoke runs, not for use.
    pub fn tiny() -> Self {
        ArAeConfig {
            bins: 256,
            max_joints: 16,
            d_model: 64,
            heads: 4,
            encoder_layers: 1,
            decoder_layers: 2,
            latent_tokens: 8,
            latent_channels: 16,
            frequency_bands: 6,
            mlp_ratio: 2,
        }
    }

    /// Decoder input positions: BOS and 6 tokens per joint (EOS is only ever a target).
    pub fn max_tokens(&self) -> usize {
        1 + armo_tokens::TOKENS_PER_JOINT * self.max_joints
    }

    pub fn vocab(&self) -> armo_tokens::Vocab {
        armo_tokens::Vocab { bins: self.bins, control_tokens: 0 }
    }

    pub fn quantizer(&self) -> armo_tokens::Quantizer {
        armo_tokens::Quantizer { bins: self.bins }
    }

    pub fn validate(&self) -> Result<(), String> {
        check_width(self.d_model, self.heads)?;
        if self.latent_tokens == 0 || self.latent_channels == 0 {
            return Err("latent_tokens and latent_channels must be positive".into());
        }
        if !(1..=100).contains(&self.max_joints) {
            return Err(format!("max_joints {} must be in 1..=100 (docs/protocol §4)", self.max_joints));
        }
        if self.bins < 2 || self.mlp_ratio == 0 || self.decoder_layers == 0 {
            return Err("bins ≥ 2, mlp_ratio ≥ 1 and decoder_layers ≥ 1 are required".into());
        }
        check_counts(&[
            ("bins", self.bins as usize, 4096),
            ("encoder_layers", self.encoder_layers, 64),
            ("decoder_layers", self.decoder_layers, 64),
            ("latent_tokens", self.latent_tokens, 1024),
            ("latent_channels", self.latent_channels, 4096),
            ("frequency_bands", self.frequency_bands, 16),
            ("mlp_ratio", self.mlp_ratio, 16),
        ])
    }
}

/// The learned rigger's sizes (paper §4.2, Fig. 3b): a point encoder over the mesh's surface
/// points, and a denoiser that predicts an ArAE latent from them by diffusion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DenoiserConfig {
    /// Surface points the encoder reads (paper: 1,024).
    pub points: usize,
    /// Sin/cos frequency bands per point coordinate.
    pub point_bands: usize,
    /// Width of every layer of the point encoder and the denoiser.
    pub d_model: usize,
    pub heads: usize,
    /// Learnable queries that cross-attend to the points: the shape's tokens.
    pub point_tokens: usize,
    /// Self-attention layers over the shape tokens.
    pub point_layers: usize,
    /// Denoiser layers (self-attention over the latent, cross-attention to the shape, MLP).
    pub layers: usize,
    pub mlp_ratio: usize,
    /// The ArAE latent's size (M × C); must match the ArAE the rigger decodes with.
    pub latent_tokens: usize,
    pub latent_channels: usize,
    /// Diffusion steps T of the forward process (cosine schedule).
    pub timesteps: usize,
    /// Probability that training drops the shape (classifier-free guidance learns the
    /// unconditional model from these).
    pub condition_dropout: f64,
}

impl DenoiserConfig {
    /// A network that trains in seconds: for tests and smoke runs.
    pub fn tiny(arae: &ArAeConfig) -> Self {
        DenoiserConfig {
            points: 128,
            point_bands: 4,
            d_model: 32,
            heads: 2,
            point_tokens: 8,
            point_layers: 1,
            layers: 2,
            mlp_ratio: 2,
            latent_tokens: arae.latent_tokens,
            latent_channels: arae.latent_channels,
            timesteps: 100,
            condition_dropout: 0.1,
        }
    }

    pub fn point_features(&self) -> PointFeatures {
        PointFeatures { bands: self.point_bands, depth: false }
    }

    pub fn sampling(&self) -> Sampling {
        Sampling { points: self.points, depth: false }
    }

    pub fn validate(&self) -> Result<(), String> {
        check_width(self.d_model, self.heads)?;
        if self.points == 0 || self.point_tokens == 0 || self.layers == 0 || self.mlp_ratio == 0 {
            return Err("points, point_tokens, layers and mlp_ratio must be positive".into());
        }
        if self.latent_tokens == 0 || self.latent_channels == 0 || self.timesteps < 2 {
            return Err("latent_tokens, latent_channels must be positive and timesteps ≥ 2".into());
        }
        if !(0.0..1.0).contains(&self.condition_dropout) {
            return Err("condition_dropout must be in [0, 1)".into());
        }
        check_counts(&[
            ("points", self.points, 1 << 16),
            ("point_bands", self.point_bands, 16),
            ("point_tokens", self.point_tokens, 1024),
            ("point_layers", self.point_layers, 64),
            ("layers", self.layers, 64),
            ("mlp_ratio", self.mlp_ratio, 16),
            ("latent_tokens", self.latent_tokens, 1024),
            ("latent_channels", self.latent_channels, 4096),
            ("timesteps", self.timesteps, 100_000),
        ])
    }

    /// Whether latents of `arae` are what this denoiser predicts.
    pub fn fits(&self, arae: &ArAeConfig) -> Result<(), String> {
        if (self.latent_tokens, self.latent_channels) != (arae.latent_tokens, arae.latent_channels) {
            return Err(format!(
                "the denoiser predicts {}×{} latents but the ArAE's are {}×{}",
                self.latent_tokens, self.latent_channels, arae.latent_tokens, arae.latent_channels
            ));
        }
        Ok(())
    }
}

/// The direct variant of the learned rigger (the paper's Table 2 "only GPT", MagicArticulate's
/// design): a point encoder whose shape tokens take the latent's place before the ArAE's decoder,
/// trained end to end by next-token cross-entropy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectConfig {
    pub points: usize,
    pub point_bands: usize,
    /// Each point also carries its depth and medial point ([`PointFeatures::depth`]). A run can
    /// grow their embedding onto a trained encoder without them (`train.init_from`): it starts at
    /// zero.
    #[serde(default)]
    pub point_depth: bool,
    pub d_model: usize,
    pub heads: usize,
    /// Self-attention layers over the shape tokens (as many tokens as the ArAE's latent has).
    pub point_layers: usize,
    /// Further reads of the points after the first (each a cross-attention from the shape
    /// tokens, then `point_layers` self-attention layers). A run can grow them onto a trained
    /// encoder with fewer (`train.init_from`): they start as the identity.
    #[serde(default)]
    pub point_rereads: usize,
    /// Each decoder layer also cross-attends to the shape tokens, so the decoder can look at the
    /// shape while it writes each joint, not only through the latent prefix. A run can grow these
    /// reads onto a trained rigger without them (`train.init_from`): they start as the identity.
    #[serde(default)]
    pub decoder_reads_shape: bool,
    pub mlp_ratio: usize,
    /// Weight of an auxiliary loss: the squared distance (per latent coordinate, normalised by the
    /// latent statistics) between the predicted prefix and the frozen ArAE's latent of the true
    /// skeleton, added to the per-token cross-entropy. It gives the new encoder a dense target from
    /// the first step. 0 = cross-entropy alone.
    #[serde(default)]
    pub latent_loss: f32,
    /// Weight of a dense auxiliary loss on the point encoder (RigNet's displacement target):
    /// from the shape tokens, a head predicts for [`OFFSET_POINTS`](crate::direct::OFFSET_POINTS)
    /// of the points the offset to the nearest bone, and its squared error (model space × 10)
    /// is added per target token. Every point then asks where the skeleton is near it, a local
    /// question a pose does not change the form of. 0 = no head (every run before it). A run can
    /// grow the head onto a trained rigger without it; inference does not use it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub offset_loss: f32,
}

fn is_zero(weight: &f32) -> bool {
    *weight == 0.0
}

impl DirectConfig {
    pub fn point_features(&self) -> PointFeatures {
        PointFeatures { bands: self.point_bands, depth: self.point_depth }
    }

    pub fn sampling(&self) -> Sampling {
        Sampling { points: self.points, depth: self.point_depth }
    }

    pub fn validate(&self) -> Result<(), String> {
        check_width(self.d_model, self.heads)?;
        if self.points == 0 || self.mlp_ratio == 0 {
            return Err("points and mlp_ratio must be positive".into());
        }
        if [self.latent_loss, self.offset_loss].iter().any(|w| !w.is_finite() || *w < 0.0) {
            return Err("latent_loss and offset_loss must be finite weights ≥ 0".into());
        }
        check_counts(&[
            ("points", self.points, 1 << 16),
            ("point_bands", self.point_bands, 16),
            ("point_layers", self.point_layers, 64),
            ("point_rereads", self.point_rereads, 16),
            ("mlp_ratio", self.mlp_ratio, 16),
        ])
    }
}

/// Every attention layer splits its width evenly over its heads; a width past 4,096 is no
/// network armo trains, and would only make a hostile config allocate without end.
fn check_width(d_model: usize, heads: usize) -> Result<(), String> {
    if d_model == 0 || heads == 0 || !d_model.is_multiple_of(heads) || d_model > 4096 {
        return Err(format!("d_model {d_model} must be a positive multiple of heads {heads}, at most 4096"));
    }
    Ok(())
}

/// Counts a config may hold (points, tokens, layers…): below `max`, so a config file cannot ask
/// for an allocation no machine has.
fn check_counts(counts: &[(&str, usize, usize)]) -> Result<(), String> {
    for &(name, value, max) in counts {
        if value > max {
            return Err(format!("{name} {value} is more than {max}"));
        }
    }
    Ok(())
}
