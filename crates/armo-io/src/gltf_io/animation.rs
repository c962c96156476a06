//! glTF animations, read and written as [`armo_core::Animation`]: baked to per-frame skinning
//! transforms, so a clip survives armo's own joint frames.
//!
//! Reading evaluates every channel (LINEAR, STEP, CUBICSPLINE; translation, rotation, scale) at
//! the union of the clip's key times, composes the node hierarchy (so animated non-joint
//! ancestors count too), and takes each joint's world matrix times its `IBM · reference⁻¹`.
//! Writing turns each frame back into local translation / rotation / scale channels of the
//! written joint nodes, LINEAR between the same times.

use armo_core::Animation;
use glam::{Affine3A, Mat4, Quat, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::animation::{Interpolation, Property};

use super::read::{Joints, check_accessor, compose};

/// Most frames × joints a file's clips may bake to together (about 3 GB of transforms is what
/// the cap prevents; real clips are a few hundred frames).
const MAX_BAKED_TRANSFORMS: usize = 20_000_000;

struct Track {
    node: usize,
    property: Property,
    interpolation: Interpolation,
    times: Vec<f32>,
    /// One value per key (three per key for CUBICSPLINE: in-tangent, value, out-tangent).
    values: Vec<Vec4>,
}

pub(crate) fn bake_all(
    doc: &gltf::Document,
    buffers: &[&[u8]],
    nodes: &[gltf::Node],
    parent: &[Option<usize>],
    order: &[usize],
    joints: &Joints,
    warnings: &mut Vec<String>,
) -> Vec<Animation> {
    let mut budget = MAX_BAKED_TRANSFORMS;
    let mut clips = Vec::new();
    // Each node's rest TRS, which its channels override.
    let rest: Vec<(Vec3, Quat, Vec3)> = nodes
        .iter()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            (Vec3::from(t), Quat::from_array(r), Vec3::from(s))
        })
        .collect();
    for animation in doc.animations() {
        let name = animation.name().map_or_else(|| format!("animation{}", animation.index()), str::to_owned);
        let tracks = match read_tracks(&animation, buffers) {
            Ok(tracks) => tracks,
            Err(e) => {
                warnings.push(format!("animation {name:?} skipped: {e}"));
                continue;
            }
        };
        let mut times: Vec<f32> = tracks.iter().flat_map(|t| t.times.iter().copied()).collect();
        times.sort_by(f32::total_cmp);
        times.dedup_by(|a, b| (*a - *b).abs() <= 1e-6);
        if times.is_empty() {
            continue;
        }
        let times = with_frames_between(&times);
        let cost = times.len().saturating_mul(joints.nodes.len().max(1));
        if cost > budget {
            warnings.push(format!("animation {name:?} skipped: more frames than armo bakes"));
            continue;
        }
        budget -= cost;
        let poses = times
            .iter()
            .map(|&t| {
                let mut local = rest.clone();
                for track in &tracks {
                    let v = sample(track, t);
                    let trs = &mut local[track.node];
                    match track.property {
                        Property::Translation => trs.0 = v.truncate(),
                        Property::Rotation => trs.1 = Quat::from_vec4(v).normalize(),
                        Property::Scale => trs.2 = v.truncate(),
                        Property::MorphTargetWeights => {}
                    }
                }
                let local: Vec<Mat4> =
                    local.iter().map(|&(t, r, s)| Mat4::from_scale_rotation_translation(s, r, t)).collect();
                let world = compose(&local, parent, order);
                joints
                    .nodes
                    .iter()
                    .zip(joints.unbind)
                    .map(|(&n, unbind)| Affine3A::from_mat4(world[n] * *unbind))
                    .collect()
            })
            .collect();
        let clip = Animation { name, times, poses };
        if clip.fits(joints.nodes.len()) {
            clips.push(clip);
        } else {
            warnings.push(format!("animation {:?} skipped: it bakes to non-finite transforms", clip.name));
        }
    }
    clips
}

/// Frames at least every 1/[`MIN_FPS`] s between the keys: a chain of animated nodes (helper
/// nodes between joints, as FBX converters write) composes to motion that is not linear
/// between keys, and the written channels are linear in armo's joint frames.
/// (A clip that would need more than [`MAX_DENSE_FRAMES`] keeps its keys alone.)
fn with_frames_between(keys: &[f32]) -> Vec<f32> {
    let duration = keys[keys.len() - 1] - keys[0];
    if keys.len() as f32 + duration * MIN_FPS > MAX_DENSE_FRAMES as f32 {
        return keys.to_vec();
    }
    let mut times = vec![keys[0]];
    for w in keys.windows(2) {
        // Keys already 1/30 s apart, give or take rounding, need no frame between them.
        let steps = ((w[1] - w[0]) * MIN_FPS - 1e-3).ceil().clamp(1.0, 10_000.0) as usize;
        times.extend(
            (1..=steps)
                .map(|k| if k == steps { w[1] } else { w[0] + (w[1] - w[0]) * k as f32 / steps as f32 }),
        );
    }
    times.dedup();
    times
}

/// Fewest baked frames per second of a clip.
const MIN_FPS: f32 = 30.0;

/// Most frames a clip is densified to (an hour at 30 fps).
const MAX_DENSE_FRAMES: usize = 108_000;

/// The channels of `animation` that move nodes, checked so that a corrupt file is an error.
fn read_tracks(animation: &gltf::Animation, buffers: &[&[u8]]) -> Result<Vec<Track>, String> {
    let mut tracks = Vec::new();
    for channel in animation.channels() {
        let property = channel.target().property();
        if property == Property::MorphTargetWeights {
            continue;
        }
        let sampler = channel.sampler();
        check_accessor(&sampler.input(), buffers, Dimensions::Scalar, &[DataType::F32])
            .map_err(|e| format!("channel {}: input: {e}", channel.index()))?;
        let (dims, types): (Dimensions, &[DataType]) = match property {
            Property::Rotation => {
                (Dimensions::Vec4, &[DataType::F32, DataType::I8, DataType::U8, DataType::I16, DataType::U16])
            }
            _ => (Dimensions::Vec3, &[DataType::F32]),
        };
        check_accessor(&sampler.output(), buffers, dims, types)
            .map_err(|e| format!("channel {}: output: {e}", channel.index()))?;
        let reader = channel.reader(|b| buffers.get(b.index()).copied());
        let times: Vec<f32> = reader.read_inputs().ok_or("missing input")?.collect();
        use gltf::animation::util::ReadOutputs as O;
        let values: Vec<Vec4> = match reader.read_outputs().ok_or("missing output")? {
            O::Translations(v) | O::Scales(v) => v.map(|x| Vec3::from(x).extend(0.0)).collect(),
            O::Rotations(r) => r.into_f32().map(Vec4::from).collect(),
            O::MorphTargetWeights(_) => continue,
        };
        let interpolation = sampler.interpolation();
        let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        if times.is_empty() || values.len() != times.len() * per_key {
            return Err(format!(
                "channel {}: {} keys but {} values",
                channel.index(),
                times.len(),
                values.len()
            ));
        }
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[0] > w[1]) {
            return Err(format!("channel {}: key times are not finite and increasing", channel.index()));
        }
        tracks.push(Track { node: channel.target().node().index(), property, interpolation, times, values });
    }
    Ok(tracks)
}

/// A track's value at `t` (held at the ends), as glTF's interpolation modes define it.
fn sample(track: &Track, t: f32) -> Vec4 {
    let times = &track.times;
    let cubic = track.interpolation == Interpolation::CubicSpline;
    let value = |k: usize| if cubic { track.values[3 * k + 1] } else { track.values[k] };
    let last = times.len() - 1;
    if t <= times[0] {
        return value(0);
    }
    if t >= times[last] {
        return value(last);
    }
    let k = times.partition_point(|&x| x <= t) - 1;
    let dt = times[k + 1] - times[k];
    let s = if dt > 0.0 { (t - times[k]) / dt } else { 0.0 };
    let rotation = track.property == Property::Rotation;
    match track.interpolation {
        Interpolation::Step => value(k),
        Interpolation::Linear if rotation => {
            Quat::from_vec4(value(k)).normalize().slerp(Quat::from_vec4(value(k + 1)).normalize(), s).into()
        }
        Interpolation::Linear => value(k).lerp(value(k + 1), s),
        Interpolation::CubicSpline => {
            let (p0, m0) = (value(k), track.values[3 * k + 2] * dt);
            let (p1, m1) = (value(k + 1), track.values[3 * (k + 1)] * dt);
            let (s2, s3) = (s * s, s * s * s);
            let v = p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
                + m0 * (s3 - 2.0 * s2 + s)
                + p1 * (-2.0 * s3 + 3.0 * s2)
                + m1 * (s3 - s2);
            if rotation { v.normalize_or(Vec4::W) } else { v }
        }
    }
}

/// A clip as local (translation, rotation, scale) keys of the written joints, one per frame:
/// joint j's world matrix at a frame is `pose · bind[j]`, taken relative to its parent's.
pub(crate) fn local_tracks(
    clip: &Animation,
    bind: &[Affine3A],
    parents: &[Option<usize>],
) -> Vec<(Vec<Vec3>, Vec<Quat>, Vec<Vec3>)> {
    let joints = bind.len();
    let mut out: Vec<(Vec<Vec3>, Vec<Quat>, Vec<Vec3>)> = vec![Default::default(); joints];
    for pose in &clip.poses {
        let world: Vec<Affine3A> = (0..joints).map(|j| pose[j] * bind[j]).collect();
        for j in 0..joints {
            let local = parents[j].map_or(world[j], |p| world[p].inverse() * world[j]);
            let (scale, mut rotation, translation) = local.to_scale_rotation_translation();
            // Consecutive keys in one hemisphere, so interpolation takes the short way.
            if let Some(previous) = out[j].1.last()
                && previous.dot(rotation) < 0.0
            {
                rotation = -rotation;
            }
            out[j].0.push(translation);
            out[j].1.push(rotation.normalize());
            out[j].2.push(scale);
        }
    }
    out
}
