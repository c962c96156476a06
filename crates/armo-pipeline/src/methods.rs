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

/// `resolution` overrides GVB's voxel resolution.
pub fn skinning_method(name: &str, resolution: Option<usize>) -> Result<Box<dyn SkinningMethod>> {
    match name {
        "gvb" => {
            let mut gvb = GeodesicVoxelBinding::default();
            if let Some(r) = resolution {
                gvb.resolution = r;
            }
            Ok(Box::new(gvb))
        }
        "inverse-distance" => Ok(Box::new(InverseDistance::default())),
        "nearest-bone" => Ok(Box::new(NearestBone)),
        other => bail!("unknown skinning method {other:?}; choose one of {}", SKINNING_METHODS.join(", ")),
    }
}
