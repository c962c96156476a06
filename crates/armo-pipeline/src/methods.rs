//! Methods by name, from one registry per seam (as `armo_io::formats()` lists formats): each
//! method's name is the one its `name()` gives, written once, and the first entry is the default.

use anyhow::{Result, bail};
use armo_skeleton::{Geometric, SkeletonMethod};
use armo_skin::{GeodesicVoxelBinding, InverseDistance, NearestBone, SkinningMethod};

type SkeletonFactory = fn() -> Box<dyn SkeletonMethod>;
type SkinningFactory = fn(&SkinningOptions) -> Result<Box<dyn SkinningMethod>>;

/// Every skeleton method, the default first.
const SKELETON: &[SkeletonFactory] = &[|| Box::new(Geometric::default())];

/// Every skinning method, the default first.
const SKINNING: &[SkinningFactory] =
    &[gvb, |_| Ok(Box::new(InverseDistance::default())), |_| Ok(Box::new(NearestBone))];

/// Names accepted by [`skeleton_method`], the default first.
pub fn skeleton_methods() -> Vec<&'static str> {
    SKELETON.iter().map(|make| make().name()).collect()
}

/// Names accepted by [`skinning_method`], the default first.
pub fn skinning_methods() -> Vec<&'static str> {
    SKINNING
        .iter()
        .map(|make| make(&SkinningOptions::default()).expect("defaults are valid").name())
        .collect()
}

pub fn skeleton_method(name: &str) -> Result<Box<dyn SkeletonMethod>> {
    match SKELETON.iter().map(|make| make()).find(|m| m.name() == name) {
        Some(method) => Ok(method),
        None => bail!("unknown skeleton method {name:?}; choose one of {}", skeleton_methods().join(", ")),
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
    for make in SKINNING {
        if make(&SkinningOptions::default())?.name() == name {
            return make(options);
        }
    }
    bail!("unknown skinning method {name:?}; choose one of {}", skinning_methods().join(", "))
}

fn gvb(options: &SkinningOptions) -> Result<Box<dyn SkinningMethod>> {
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
