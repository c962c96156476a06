//! Training data for the skeleton auto-encoder: generated skeletons and real rigged models,
//! class-balanced, with the online pose augmentation of paper §5.1. A batch depends only on
//! (seed, step), so a resumed run sees exactly the batches it would have seen.

use armo_core::lbs::{deform, pose_and_scale_transforms, pose_transforms, posed_skeleton, random_rotations};
use armo_core::{LabelledModel, Mesh, Model, Normalization, Quat, Skeleton, Vec3, bounds_of};
use armo_synth::{Category, SynthConfig, generate_skeleton};
use armo_tokens::{Ordering, Quantizer};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};

use armo_nn::Example;

use crate::config::DataConfig;
use crate::sampler::RealSampler;

/// Generated validation skeletons use seeds from here up, far from any training seed.
pub const HELD_OUT_SEED: u64 = 1 << 40;

/// Everything a batch is drawn from.
pub struct TrainingSet {
    config: DataConfig,
    synth: SynthConfig,
    ordering: Ordering,
    quantizer: Quantizer,
    /// Real training models, drawn class-balanced.
    real: RealSampler,
}

impl TrainingSet {
    pub fn new(
        config: DataConfig,
        quantizer: Quantizer,
        ordering: Ordering,
        real: Vec<LabelledModel>,
    ) -> Self {
        // Skeletons only: the style does not matter.
        let synth =
            SynthConfig { max_joints: config.max_joints, rigs: config.rigs, ..SynthConfig::default() };
        let real = RealSampler::new(real, config.balance);
        Self { config, synth, ordering, quantizer, real }
    }

    pub fn real_models(&self) -> &RealSampler {
        &self.real
    }

    /// The examples of training step `step`: each is real with probability `real_fraction`
    /// (drawn by the config's [`Balance`](crate::sampler::Balance)), else generated (a category drawn
    /// uniformly); then posed with probability `pose_probability`.
    ///
    /// With `length_grouping` g > 1, steps come in groups of g: the group's g·size examples are
    /// drawn together, sorted by length, and step k of the group takes the k-th slice.
    pub fn batch(&self, seed: u64, step: u64, size: usize) -> Vec<Example> {
        let g = self.config.length_grouping.max(1);
        if g == 1 {
            return self.draw(seed, step, size);
        }
        let group = step.saturating_sub(1) / g;
        let mut pool = self.draw(seed ^ 0x5bd1_e995, group, size * g as usize);
        pool.sort_by_key(|e| e.tokens.len());
        let k = (step.saturating_sub(1) % g) as usize;
        pool.drain(k * size..(k + 1) * size).collect()
    }

    fn draw(&self, seed: u64, step: u64, size: usize) -> Vec<Example> {
        let mut rng = StdRng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ step);
        let mut out = Vec::with_capacity(size);
        while out.len() < size {
            let pose = rng.random_bool(self.config.pose_probability);
            let skeleton = if !self.real.is_empty() && rng.random_bool(self.config.real_fraction) {
                let model = self.real.draw(&mut rng);
                real_skeleton(&model.model, pose.then_some(self.pose_limit()), &mut rng)
            } else {
                let category = Category::ALL[rng.random_range(0..Category::ALL.len())];
                let synth_seed = rng.random_range(0..HELD_OUT_SEED);
                synth_skeleton(category, synth_seed, &self.synth, pose.then_some(self.pose_limit()), &mut rng)
            };
            if let Some(s) = skeleton.filter(|s| !s.is_empty() && s.len() <= self.config.max_joints) {
                let s = self.augment_shape(s, &mut rng);
                out.push(Example::new(&s, self.ordering, self.quantizer));
            }
        }
        out
    }

    /// The shape augmentations of the config (proportions, mirror, jitter), in model space. Draws
    /// nothing for those that are off, so runs without them see the batches they always did.
    fn augment_shape(&self, mut skeleton: Skeleton, rng: &mut StdRng) -> Skeleton {
        let c = &self.config;
        let mut scale = armo_core::Vec3::ONE;
        if c.axis_shrink > 0.0 {
            let shrink = c.axis_shrink.min(0.9);
            scale = armo_core::Vec3::from_array(std::array::from_fn(|_| 1.0 - rng.random_range(0.0..shrink)));
            scale /= scale.max_element();
        }
        if c.mirror_probability > 0.0 && rng.random_bool(c.mirror_probability) {
            scale.x = -scale.x;
        }
        let jitter = Normal::new(0.0, c.joint_jitter).ok().filter(|_| c.joint_jitter > 0.0);
        for p in &mut skeleton.positions {
            *p *= scale;
            if let Some(jitter) = &jitter {
                let noise: [f32; 3] = std::array::from_fn(|_| jitter.sample(rng));
                *p = (*p + armo_core::Vec3::from_array(noise))
                    .clamp(-armo_core::Vec3::ONE, armo_core::Vec3::ONE);
            }
        }
        skeleton
    }

    fn pose_limit(&self) -> f32 {
        self.config.pose_max_degrees.to_radians()
    }

    /// Held-out generated skeletons, unposed, in model space: `count` of them, categories in turn.
    pub fn generated_validation(&self, count: usize) -> Vec<HeldOut> {
        let mut rng = StdRng::seed_from_u64(0);
        (0..count)
            .filter_map(|i| {
                let category = Category::ALL[i % Category::ALL.len()];
                let seed = HELD_OUT_SEED + i as u64;
                let skeleton = synth_skeleton(category, seed, &self.synth, None, &mut rng)?;
                Some(HeldOut { label: format!("{} seed {seed}", category.as_str()), skeleton })
            })
            .collect()
    }
}

/// A held-out skeleton in model space, and what it is (a model id and pose, a generator seed).
#[derive(Clone, Debug)]
pub struct HeldOut {
    pub label: String,
    pub skeleton: Skeleton,
}

/// The held-out skeletons of `models` in model space: each at rest, then in `poses` random poses
/// ([`real_skeleton`] with `pose_degrees`, drawn from a fixed seed); those over `max_joints` are
/// left out. Training validation (rest only) and `armo eval --arae` measure the same set.
pub fn held_out_real(
    models: &[LabelledModel],
    poses: usize,
    pose_degrees: f32,
    max_joints: usize,
) -> Vec<HeldOut> {
    let mut rng = StdRng::seed_from_u64(0);
    let mut out = Vec::new();
    for m in models {
        for k in 0..=poses {
            let pose = (k > 0).then_some(pose_degrees.to_radians());
            let label = if k == 0 { format!("{} rest", m.id) } else { format!("{} pose {k}", m.id) };
            out.extend(real_skeleton(&m.model, pose, &mut rng).map(|skeleton| HeldOut { label, skeleton }));
        }
    }
    out.retain(|h| h.skeleton.len() <= max_joints);
    out
}

/// The skeleton of a real model in model space, posed by random joint rotations (each axis-angle
/// component uniform in ±limit, radians) when `pose` is given; the mesh is deformed by its own weights
/// and model space is fitted to the posed mesh.
pub fn real_skeleton(model: &Model, pose: Option<f32>, rng: &mut StdRng) -> Option<Skeleton> {
    posed_in_model_space(model, pose, rng).map(|(_, skeleton)| skeleton)
}

/// A rigged model's mesh and skeleton in model space, posed as [`real_skeleton`] describes.
pub fn posed_in_model_space(model: &Model, pose: Option<f32>, rng: &mut StdRng) -> Option<(Mesh, Skeleton)> {
    reshaped_in_model_space(model, Reshape { pose, ..Reshape::default() }, rng)
}

/// How a training example's rig is changed before it is put in model space; all off by default.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reshape {
    /// Largest rotation per joint of a random pose, radians (none: the rest pose).
    pub pose: Option<f32>,
    /// Each joint, with probability [`PART_SCALE_PROBABILITY`], scales its part (and all below
    /// it) about itself by a factor in [e^−this, e^this]: limbs, tails and heads change size.
    pub part_scale: f32,
    /// Each axis is shrunk by a random factor in [1 − this, 1] (proportions change).
    pub axis_shrink: f32,
}

/// The share of joints whose parts [`Reshape::part_scale`] resizes: a few parts per model, so
/// the scale does not compound down every long chain.
pub const PART_SCALE_PROBABILITY: f64 = 0.25;

/// A rigged model's mesh and skeleton, changed by `reshape` (the mesh deformed by its own
/// weights), in model space fitted to the changed mesh. Draws nothing for what is off, so
/// [`posed_in_model_space`] sees the draws it always did.
pub fn reshaped_in_model_space(
    model: &Model,
    reshape: Reshape,
    rng: &mut StdRng,
) -> Option<(Mesh, Skeleton)> {
    let rig = model.rig.as_ref()?;
    let joints = rig.skeleton.len();
    let (mut skeleton, mut positions) = if reshape.pose.is_none() && reshape.part_scale <= 0.0 {
        (rig.skeleton.clone(), model.mesh.positions.clone())
    } else {
        // The rotations are drawn first, as a pose alone always drew them.
        let rotations = match reshape.pose {
            Some(limit) => random_rotations(rng, joints, limit),
            None => vec![Quat::IDENTITY; joints],
        };
        let a = reshape.part_scale;
        let scales: Vec<f32> = (0..joints)
            .map(|_| {
                let resized = a > 0.0 && rng.random_bool(PART_SCALE_PROBABILITY);
                if resized { rng.random_range(-a..=a).exp() } else { 1.0 }
            })
            .collect();
        let transforms = pose_and_scale_transforms(&rig.skeleton, &rotations, &scales);
        (posed_skeleton(&rig.skeleton, &transforms), deform(&model.mesh.positions, &rig.skin, &transforms))
    };
    if reshape.axis_shrink > 0.0 {
        let shrink = reshape.axis_shrink.min(0.9);
        let scale = Vec3::from_array(std::array::from_fn(|_| 1.0 - rng.random_range(0.0..shrink)));
        positions.iter_mut().chain(&mut skeleton.positions).for_each(|p| *p *= scale);
    }
    let (lo, hi) = bounds_of(&positions)?;
    let space = Normalization::fit_bounds(lo, hi, 2.0);
    let mesh = Mesh {
        positions: space.apply_all(&positions),
        triangles: model.mesh.triangles.clone(),
        ..Mesh::default()
    };
    Some((mesh, in_space(&skeleton, space)))
}

/// A generated skeleton in model space (fitted to its shape's bounds), posed as
/// [`real_skeleton`] when `pose` is given. Without a mesh, the posed bounds keep the rest pose's
/// margins around the joints.
pub fn synth_skeleton(
    category: Category,
    seed: u64,
    config: &SynthConfig,
    pose: Option<f32>,
    rng: &mut StdRng,
) -> Option<Skeleton> {
    let sample = generate_skeleton(category, seed, config);
    let rest = sample.skeleton;
    let (joint_lo, joint_hi) = bounds_of(&rest.positions)?;
    let (lo_margin, hi_margin) = (joint_lo - sample.bounds.0, sample.bounds.1 - joint_hi);
    let skeleton = match pose {
        Some(limit) => {
            posed_skeleton(&rest, &pose_transforms(&rest, &random_rotations(rng, rest.len(), limit)))
        }
        None => rest,
    };
    let (lo, hi) = bounds_of(&skeleton.positions)?;
    Some(in_space(&skeleton, Normalization::fit_bounds(lo - lo_margin, hi + hi_margin, 2.0)))
}

fn in_space(skeleton: &Skeleton, space: Normalization) -> Skeleton {
    Skeleton { positions: space.apply_all(&skeleton.positions), ..skeleton.clone() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armo_core::lbs::random_pose;

    fn data(axis_shrink: f32, mirror_probability: f64, joint_jitter: f32) -> TrainingSet {
        let config = DataConfig {
            real_fraction: 0.0,
            balance: Default::default(),
            pose_probability: 0.0,
            pose_max_degrees: 0.0,
            max_joints: 64,
            length_grouping: 1,
            axis_shrink,
            mirror_probability,
            joint_jitter,
            rigs: armo_synth::RigDensity::Dense,
        };
        TrainingSet::new(config, Quantizer::default(), Ordering::default(), Vec::new())
    }

    #[test]
    fn shape_augmentation_keeps_the_tree_inside_model_space() {
        let mut rng = StdRng::seed_from_u64(5);
        let rest = synth_skeleton(Category::Animal, 3, &SynthConfig::dense_smooth(), None, &mut rng).unwrap();
        let off = data(0.0, 0.0, 0.0).augment_shape(rest.clone(), &mut rng);
        assert_eq!(off, rest, "all off: unchanged");
        let on = data(0.4, 1.0, 0.01);
        let mut moved = 0;
        for _ in 0..20 {
            let s = on.augment_shape(rest.clone(), &mut rng);
            assert_eq!(s.parents, rest.parents);
            assert!(s.positions.iter().all(|p| p.abs().max_element() <= 1.0));
            let mirrored = s.positions.iter().zip(&rest.positions).filter(|(a, b)| a.x * b.x < 0.0).count();
            assert!(mirrored > 0 || rest.positions.iter().all(|p| p.x.abs() < 0.02), "x is mirrored");
            moved += s.positions.iter().zip(&rest.positions).filter(|(a, b)| a.distance(**b) > 1e-4).count();
        }
        assert!(moved > 0);
    }

    #[test]
    fn reshaping_resizes_parts_and_keeps_mesh_and_skeleton_together() {
        let model = armo_testkit::rigged_tube(2.0, 9, 4);
        let draw = |reshape: Reshape, seed: u64| {
            reshaped_in_model_space(&model, reshape, &mut StdRng::seed_from_u64(seed)).unwrap()
        };
        // Off, it is the posing it always was (armo_core's random pose), draw for draw.
        let (posed, posed_positions) = random_pose(
            model.rig.as_ref().unwrap(),
            &model.mesh.positions,
            &mut StdRng::seed_from_u64(3),
            0.3,
        );
        let (lo, hi) = bounds_of(&posed_positions).unwrap();
        let space = Normalization::fit_bounds(lo, hi, 2.0);
        let (mesh, skeleton) = draw(Reshape { pose: Some(0.3), ..Reshape::default() }, 3);
        assert_eq!(mesh.positions, space.apply_all(&posed_positions));
        assert_eq!(skeleton.positions, space.apply_all(&posed.positions));
        let rest = draw(Reshape::default(), 0);
        let lengths = |s: &Skeleton| -> Vec<f32> {
            (1..s.len()).map(|j| s.positions[j].distance(s.positions[s.parents[j].unwrap()])).collect()
        };
        let mut resized = 0;
        for seed in 0..20 {
            let (mesh, skeleton) = draw(Reshape { pose: None, part_scale: 0.3, axis_shrink: 0.3 }, seed);
            assert_eq!(skeleton.parents, rest.1.parents);
            assert!(
                mesh.positions.iter().chain(&skeleton.positions).all(|p| p.abs().max_element() <= 1.0 + 1e-5)
            );
            // Bones keep the ratios of a uniform scale unless a part was resized.
            let (a, b) = (lengths(&skeleton), lengths(&rest.1));
            let ratios: Vec<f32> = a.iter().zip(&b).map(|(x, y)| x / y).collect();
            if ratios.iter().any(|r| (r - ratios[0]).abs() > 1e-3) {
                resized += 1;
            }
            // The mesh still wraps the joints: every joint is near some vertex ring's centre.
            for p in &skeleton.positions {
                let nearest = mesh.positions.iter().map(|v| v.distance(*p)).fold(f32::MAX, f32::min);
                assert!(nearest < 0.5, "a joint left its mesh: {nearest}");
            }
        }
        assert!(resized > 3, "{resized} of 20 draws resized a part");
    }

    #[test]
    fn held_out_poses_turn_joints_by_at_most_the_limit() {
        let model = armo_testkit::rigged_tube(2.0, 9, 3);
        let real =
            LabelledModel { id: "tube".into(), category: "other".into(), source: "test".into(), model };
        let held = held_out_real(&[real], 8, 10.0, 64);
        assert_eq!(held.len(), 9);
        assert_eq!(held[0].label, "tube rest");
        let bone = |s: &Skeleton| (s.positions[1] - s.positions[0]).normalize();
        let rest = bone(&held[0].skeleton);
        let turns: Vec<f32> =
            held[1..].iter().map(|h| rest.angle_between(bone(&h.skeleton)).to_degrees()).collect();
        // The first bone turns with the root alone: |axis-angle| ≤ 10°·√3.
        assert!(turns.iter().all(|&t| t <= 10.0 * 3f32.sqrt() + 0.1), "{turns:?}");
        assert!(turns.iter().any(|&t| t > 1.0), "{turns:?}");
    }
}
