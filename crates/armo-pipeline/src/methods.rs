use anyhow::{Result, bail};
use armo_rig::{Geometric, SkeletonMethod};
use armo_skin::{GeodesicVoxelBinding, InverseDistance, NearestBone, SkinningMethod};

/// Names accepted by [`skeleton_method`], the default first.
pub const SKELETON_METHODS: &[&str] = &["geometric"];
/// Names accepted by [`skinning_method`], the default first.
pub const SKINNING_METHODS: &[&str] = &["gvb", "inverse-distance", "nearest-bone"];

pub fn skeleton_method(name: &str) -> Result<Box<dyn SkeletonMethod>> {
    match name {
        "geometric" => Ok(Box::new(Geometric::default())),
        other => bail!("unknown skeleton method {other:?}; choose one of {}", SKELETON_METHODS.join(", ")),
    }
}

/// Overrides of a skinning method's defaults (today only GVB has options).
#[derive(Clone, Debug, Default)]
pub struct SkinningOptions {
    pub resolution: Option<usize>,
    pub falloff: Option<f32>,
    pub max_influences: Option<usize>,
}

pub fn skinning_method(name: &str, options: &SkinningOptions) -> Result<Box<dyn SkinningMethod>> {
    match name {
        "gvb" => {
            let mut gvb = GeodesicVoxelBinding::default();
            gvb.resolution = options.resolution.unwrap_or(gvb.resolution);
            gvb.falloff = options.falloff.unwrap_or(gvb.falloff);
            gvb.max_influences = options.max_influences.unwrap_or(gvb.max_influences);
            if !(8..=1024).contains(&gvb.resolution) {
                bail!("GVB resolution must be between 8 and 1024 voxels");
            }
            if !(0.0..=1.0).contains(&gvb.falloff) {
                bail!("GVB falloff must be in [0, 1]");
            }
            if !(1..=8).contains(&gvb.max_influences) {
                bail!("GVB max influences must be between 1 and 8");
            }
            Ok(Box::new(gvb))
        }
        "inverse-distance" => Ok(Box::new(InverseDistance::default())),
        "nearest-bone" => Ok(Box::new(NearestBone)),
        other => bail!("unknown skinning method {other:?}; choose one of {}", SKINNING_METHODS.join(", ")),
    }
}
