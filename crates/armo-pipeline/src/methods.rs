//! Methods by name, from one registry per seam (as `armo_io::formats()` lists formats): each
//! skinning method's name is the one its `name()` gives, written once, and the first entry is the
//! default. Skeleton methods are listed with their names, since building the learned one loads a
//! model (a test checks the names against `name()`).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use armo_skeleton::{Geometric, Learned, SkeletonMethod};
use armo_skin::{
    BoneHeat, GeodesicVoxelBinding, InverseDistance, NearestBone, PartAware, RigidParts, SkinningMethod,
};

type SkeletonFactory = fn(&SkeletonOptions) -> Result<Box<dyn SkeletonMethod>>;
type SkinningFactory = fn(&SkinningOptions) -> Result<Box<dyn SkinningMethod>>;

/// Every skeleton method with its name, the default first.
const SKELETON: &[(&str, SkeletonFactory)] =
    &[("learned", learned), ("geometric", |_| Ok(Box::new(Geometric::default())))];

/// Overrides of the learned rigger's defaults.
#[derive(Clone, Debug)]
pub struct SkeletonOptions {
    /// A model folder (a `armo train rig` run); the shipped model without.
    pub model: Option<PathBuf>,
    /// Seeds the surface points and the diffusion noise.
    pub seed: u64,
    /// Surface points sampled from the mesh (default: the count the model trained with).
    pub points: Option<usize>,
    /// Latents sampled; the skeleton that fits the mesh best is kept.
    pub candidates: usize,
    /// Orientations the mesh is read in, the best-scoring one decoded (1: upright only;
    /// `Learned::orientations`).
    pub orientations: usize,
    /// Point clouds the candidates are shared among (`Learned::clouds`).
    pub clouds: usize,
    /// Added to a candidate's fit score per joint when one is picked.
    pub joint_cost: f32,
    /// Weight of a candidate's disagreement with the others when one is picked.
    pub consensus: f32,
    /// Radius within which the picked skeleton's joints are averaged with the others' (0: off).
    pub refine: f32,
    /// Largest turn (degrees) of the bones fitted to the mesh's pose (0: off; `Learned::pose_fit`).
    pub pose_fit: f32,
    /// What the geometric baseline's skeleton among the candidates adds to its pick score (none:
    /// not a candidate; `Learned::geometric_bias`).
    pub geometric_bias: Option<f32>,
    /// Sampling temperature of the candidates after the first (direct models).
    pub temperature: f32,
    /// DDIM steps.
    pub steps: usize,
    /// Classifier-free guidance scale (1 = none).
    pub guidance: f32,
    /// Joint count bounds of the decoded skeleton (at most: the model's cap without).
    pub min_joints: usize,
    pub max_joints: Option<usize>,
}

impl Default for SkeletonOptions {
    fn default() -> Self {
        let sampler = armo_nn::SamplerOptions::default();
        Self {
            model: None,
            seed: 0,
            points: None,
            candidates: armo_skeleton::learned::DEFAULT_CANDIDATES,
            orientations: armo_skeleton::learned::DEFAULT_ORIENTATIONS,
            clouds: armo_skeleton::learned::DEFAULT_CLOUDS,
            joint_cost: armo_skeleton::learned::DEFAULT_JOINT_COST,
            consensus: armo_skeleton::learned::DEFAULT_CONSENSUS,
            refine: armo_skeleton::learned::DEFAULT_REFINE_RADIUS,
            pose_fit: armo_skeleton::learned::DEFAULT_POSE_FIT,
            geometric_bias: None,
            temperature: armo_nn::CANDIDATE_TEMPERATURE,
            steps: sampler.steps,
            guidance: sampler.guidance,
            min_joints: 1,
            max_joints: None,
        }
    }
}

fn learned(options: &SkeletonOptions) -> Result<Box<dyn SkeletonMethod>> {
    Ok(Box::new(learned_method(options)?))
}

/// The learned rigger with `options` applied (what `--method learned` builds), for callers that
/// need more than [`SkeletonMethod`] (its stage timings).
pub fn learned_method(options: &SkeletonOptions) -> Result<Learned> {
    // The options that need no model are checked before one is loaded.
    if options.points.is_some_and(|n| !(64..=16384).contains(&n)) {
        bail!("--points must be between 64 and 16384");
    }
    if !(1..=64).contains(&options.candidates) {
        bail!("--candidates must be between 1 and 64");
    }
    if !(1..=armo_skeleton::learned::MAX_ORIENTATIONS).contains(&options.orientations) {
        bail!("--orientations must be between 1 and {}", armo_skeleton::learned::MAX_ORIENTATIONS);
    }
    if !(1..=armo_skeleton::learned::MAX_CLOUDS).contains(&options.clouds) {
        bail!("--clouds must be between 1 and {}", armo_skeleton::learned::MAX_CLOUDS);
    }
    if !(0.0..=1.0).contains(&options.joint_cost) {
        bail!("--joint-cost must be between 0 and 1");
    }
    if !(0.0..=10.0).contains(&options.consensus) {
        bail!("--consensus must be between 0 and 10");
    }
    if !(0.0..=0.5).contains(&options.refine) {
        bail!("--refine must be between 0 and 0.5");
    }
    if !(0.0..=45.0).contains(&options.pose_fit) {
        bail!("--pose-fit must be between 0 and 45 (degrees)");
    }
    if options.geometric_bias.is_some_and(|b| !(-1.0..=1.0).contains(&b)) {
        bail!("--geometric-candidate must be between -1 and 1");
    }
    if !(options.temperature > 0.0 && options.temperature <= 2.0) {
        bail!("--temperature must be above 0 and at most 2");
    }
    if !(1..=1000).contains(&options.steps) {
        bail!("--steps must be between 1 and 1000");
    }
    if !(0.0..=10.0).contains(&options.guidance) {
        bail!("--guidance must be between 0 and 10");
    }
    let mut method = match &options.model {
        Some(dir) => {
            Learned::load(dir).with_context(|| format!("{}: cannot load the model", dir.display()))?
        }
        None => Learned::shipped().context("the shipped model does not load (a bug; please report it)")?,
    };
    let cap = method.options.decode.max_joints;
    let max_joints = options.max_joints.unwrap_or(cap);
    if options.min_joints < 1 || options.min_joints > max_joints || max_joints > cap {
        bail!("joint counts need 1 ≤ --min-joints ≤ --max-joints ≤ {cap} (this model's cap)");
    }
    method.point_seed = options.seed;
    method.points = options.points.unwrap_or(method.points);
    method.options.candidates = options.candidates;
    method.orientations = options.orientations;
    method.clouds = options.clouds;
    method.joint_cost = options.joint_cost;
    method.consensus = options.consensus;
    method.refine_radius = options.refine;
    method.pose_fit = options.pose_fit;
    method.geometric_bias = options.geometric_bias;
    method.options.temperature = options.temperature;
    method.options.sampler =
        armo_nn::SamplerOptions { steps: options.steps, guidance: options.guidance, seed: options.seed };
    method.options.decode.min_joints = options.min_joints;
    method.options.decode.max_joints = max_joints;
    Ok(method)
}

/// Every skinning method, the default first.
const SKINNING: &[SkinningFactory] = &[
    part_aware,
    bone_heat,
    gvb,
    |_| Ok(Box::new(InverseDistance::default())),
    |_| Ok(Box::new(NearestBone)),
];

/// Names accepted by [`skeleton_method`], the default first.
pub fn skeleton_methods() -> Vec<&'static str> {
    SKELETON.iter().map(|(name, _)| *name).collect()
}

/// Names accepted by [`skinning_method`], the default first.
pub fn skinning_methods() -> Vec<&'static str> {
    SKINNING
        .iter()
        .map(|make| make(&SkinningOptions::default()).expect("defaults are valid").name())
        .collect()
}

pub fn skeleton_method(name: &str, options: &SkeletonOptions) -> Result<Box<dyn SkeletonMethod>> {
    match SKELETON.iter().find(|(n, _)| *n == name) {
        Some((_, make)) => make(options),
        None => bail!("unknown skeleton method {name:?}; choose one of {}", skeleton_methods().join(", ")),
    }
}

/// Overrides of the skinning methods' defaults.
#[derive(Clone, Debug, Default)]
pub struct SkinningOptions {
    /// GVB voxels along the longest side.
    pub resolution: Option<usize>,
    /// GVB falloff α.
    pub falloff: Option<f32>,
    /// Influences kept per vertex (GVB, bone heat).
    pub max_influences: Option<usize>,
    /// Bone heat's constant c.
    pub heat: Option<f32>,
    /// `auto`: which parts bind rigidly.
    pub rigid_parts: Option<RigidParts>,
    /// `auto`: area share of a part's winning joint that binds it rigidly.
    pub rigid_share: Option<f32>,
    /// `auto`: the method for the parts that are not rigid (a name of this registry).
    pub smooth: Option<String>,
}

pub fn skinning_method(name: &str, options: &SkinningOptions) -> Result<Box<dyn SkinningMethod>> {
    for make in SKINNING {
        if make(&SkinningOptions::default())?.name() == name {
            return make(options);
        }
    }
    bail!("unknown skinning method {name:?}; choose one of {}", skinning_methods().join(", "))
}

fn part_aware(options: &SkinningOptions) -> Result<Box<dyn SkinningMethod>> {
    let mut method = PartAware::default();
    method.rigid_parts = options.rigid_parts.unwrap_or(method.rigid_parts);
    method.rigid_share = options.rigid_share.unwrap_or(method.rigid_share);
    if !(0.0..=1.0).contains(&method.rigid_share) {
        bail!("--rigid-share must be in [0, 1]");
    }
    if let Some(name) = &options.smooth {
        if name == method.name() {
            bail!("--smooth must name another method than auto");
        }
        method.smooth = skinning_method(name, options)?;
    } else {
        method.smooth = bone_heat(options)?;
    }
    Ok(Box::new(method))
}

fn bone_heat(options: &SkinningOptions) -> Result<Box<dyn SkinningMethod>> {
    let mut method = BoneHeat::default();
    method.heat = options.heat.unwrap_or(method.heat);
    method.max_influences = options.max_influences.unwrap_or(method.max_influences);
    if !(method.heat > 0.0 && method.heat <= 1000.0) {
        bail!("--heat must be in (0, 1000]");
    }
    if !(1..=8).contains(&method.max_influences) {
        bail!("max influences must be between 1 and 8");
    }
    Ok(Box::new(method))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_skeleton_method_is_listed_under_its_own_name() {
        for (name, make) in SKELETON {
            assert_eq!(make(&SkeletonOptions::default()).unwrap().name(), *name);
        }
    }
}
