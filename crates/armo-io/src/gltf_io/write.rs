//! Rigged GLB writing, exactly as docs/protocol §5 says: one skinned mesh node at the scene root with an
//! identity transform, joint nodes as a hierarchy of local translations and rotations (each
//! joint's +Y along its bone, [`armo_core::Skeleton::bone_rotations`]), `inverseBindMatrices` =
//! inverse of each joint's world bind matrix (under one plain `armature` node), `JOINTS_0` as u8/u16, `WEIGHTS_0` as float with
//! the top four influences renormalised, `POSITION` min/max set.
//!
//! A vertex without weight is bound to its nearest joint (a zero weight sum is invalid glTF and
//! leaves the vertex behind in every engine).
//!
//! What the mesh looks like is written too: `TEXCOORD_n`, `COLOR_0`, one primitive per group
//! with its material (all sharing the vertex attributes), and the appearance's materials,
//! textures, samplers and images (embedded in the binary chunk) as the source had them, their
//! extensions declared in `extensionsUsed`.

use std::collections::BTreeMap;
use std::path::Path;

use armo_core::{Influence, MAX_GLTF_INFLUENCES, Model, Rig, Vec3, top_k_of};
use gltf_json as json;
use json::accessor::{ComponentType as C, Type as T};
use json::buffer::Target;
use json::validation::{Checked::Valid, USize64};

use crate::names::unique_names;
use crate::{IoError, write_atomic};

#[derive(Clone, Debug)]
pub struct GlbOptions {
    /// The `asset.generator` string.
    pub generator: String,
}

impl Default for GlbOptions {
    fn default() -> Self {
        Self { generator: format!("armo {}", env!("CARGO_PKG_VERSION")) }
    }
}

pub(crate) fn write_glb(model: &Model, path: &Path) -> Result<(), IoError> {
    let bytes = glb_bytes(model, &GlbOptions::default()).map_err(|message| IoError::Write {
        path: path.to_owned(),
        format: "GLB",
        message,
    })?;
    write_atomic(path, |w| w.write_all(&bytes))
}

/// Accumulates the binary chunk and the accessors that point into it.
struct BinBuilder {
    root: json::Root,
    bin: Vec<u8>,
    /// Top-level JSON arrays `gltf_json` cannot hold as they are (materials with extensions and
    /// extras), set into the JSON after it is serialised.
    raw: serde_json::Map<String, serde_json::Value>,
}

impl BinBuilder {
    /// The GLB: the JSON with one buffer holding the (padded) binary chunk.
    fn finish(mut self) -> Result<Vec<u8>, String> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.push(json::Buffer {
            byte_length: USize64::from(self.bin.len()),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        let mut json_bytes = self.root.to_vec().map_err(|e| e.to_string())?;
        if !self.raw.is_empty() {
            let mut value: serde_json::Value =
                serde_json::from_slice(&json_bytes).map_err(|e| e.to_string())?;
            let object = value.as_object_mut().ok_or("the glTF JSON is not an object")?;
            object.extend(self.raw);
            json_bytes = serde_json::to_vec(&value).map_err(|e| e.to_string())?;
        }
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
            json: json_bytes.into(),
            bin: Some(self.bin.into()),
        };
        glb.to_vec().map_err(|e| e.to_string())
    }

    /// A buffer view holding `data` (4-byte aligned), for accessors and images.
    fn view(&mut self, data: &[u8], target: Option<json::buffer::Target>) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let view = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(data.len()),
            byte_offset: Some(USize64::from(self.bin.len())),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        });
        self.bin.extend_from_slice(data);
        view
    }

    fn accessor(
        &mut self,
        data: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounds: Option<(serde_json::Value, serde_json::Value)>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(data, target);
        let (min, max) = bounds.map_or((None, None), |(lo, hi)| (Some(lo), Some(hi)));
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }
}

fn f32_bytes(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

type Attributes = BTreeMap<json::validation::Checked<json::mesh::Semantic>, json::Index<json::Accessor>>;

/// The GLB file for `model` (which must be valid): the mesh's attributes and indices, then the
/// skin's attributes and the joint nodes, then the mesh, its node and the scene.
pub fn glb_bytes(model: &Model, options: &GlbOptions) -> Result<Vec<u8>, String> {
    let mesh = &model.mesh;
    // glTF has no empty index accessor (count ≥ 1), and a triangle primitive without indices
    // would turn the vertices themselves into triangles.
    if mesh.triangles.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let mut b = BinBuilder {
        root: json::Root {
            asset: json::Asset { generator: Some(options.generator.clone()), ..Default::default() },
            ..Default::default()
        },
        bin: Vec::new(),
        raw: Default::default(),
    };
    let mut attributes = mesh_attributes(&mut b, mesh)?;
    let materials = mesh.appearance.as_ref().map_or(0, |a| a.materials.len());
    let mut first = 0;
    let mut primitives = Vec::new();
    for group in mesh.groups_or_whole() {
        let triangles = &mesh.triangles[first..first + group.triangles];
        first += group.triangles;
        if triangles.is_empty() {
            continue;
        }
        let indices = index_accessor(&mut b, mesh.vertex_count(), triangles);
        let material = group.material.filter(|&m| m < materials).map(|m| json::Index::new(m as u32));
        primitives.push((indices, material));
    }
    let mut mesh_node =
        json::Node { mesh: Some(json::Index::new(0)), name: Some("mesh".into()), ..Default::default() };
    let mut scene_nodes = vec![json::Index::new(0)];
    if let Some(rig) = &model.rig {
        attributes.extend(skin_attributes(&mut b, mesh, rig)?);
        let rotations = rig.skeleton.bone_rotations();
        let bind = bind_matrices(&rig.skeleton, &rotations);
        scene_nodes.push(skeleton_nodes(&mut b, &rig.skeleton, &rotations, &bind));
        mesh_node.skin = Some(json::Index::new(0));
        for clip in &rig.animations {
            write_animation(&mut b, clip, &bind, &rig.skeleton.parents);
        }
    }
    b.root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("mesh".into()),
        primitives: primitives
            .into_iter()
            .map(|(indices, material)| json::mesh::Primitive {
                attributes: attributes.clone(),
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material,
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            })
            .collect(),
        weights: None,
    });
    if let Some(appearance) = &mesh.appearance {
        write_appearance(&mut b, appearance);
    }
    // The mesh node must be node 0: joint nodes were numbered from 1.
    b.root.nodes.insert(0, mesh_node);
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some("scene".into()),
        nodes: scene_nodes,
    });
    b.root.scene = Some(scene);
    b.finish()
}

/// POSITION (with its min/max) and NORMAL (the mesh's own, else computed).
fn mesh_attributes(b: &mut BinBuilder, mesh: &armo_core::Mesh) -> Result<Attributes, String> {
    let n = mesh.vertex_count();
    let (lo, hi) = mesh.bounds().ok_or("the mesh has no vertices")?;
    let positions = b.accessor(
        &f32_bytes(mesh.positions.iter().flat_map(|p| p.to_array())),
        n,
        C::F32,
        T::Vec3,
        Some(Target::ArrayBuffer),
        Some((serde_json::json!(lo.to_array()), serde_json::json!(hi.to_array()))),
    );
    let normals: Vec<Vec3> = match &mesh.normals {
        Some(given) => given.iter().map(|v| v.try_normalize().unwrap_or(Vec3::Y)).collect(),
        None => mesh.compute_normals(),
    };
    let normals = b.accessor(
        &f32_bytes(normals.iter().flat_map(|p| p.to_array())),
        n,
        C::F32,
        T::Vec3,
        Some(Target::ArrayBuffer),
        None,
    );
    let mut attributes = BTreeMap::new();
    attributes.insert(Valid(json::mesh::Semantic::Positions), positions);
    attributes.insert(Valid(json::mesh::Semantic::Normals), normals);
    for (set, uvs) in mesh.uvs.iter().enumerate() {
        let data = f32_bytes(uvs.iter().flat_map(|uv| uv.to_array()));
        let uvs = b.accessor(&data, n, C::F32, T::Vec2, Some(Target::ArrayBuffer), None);
        attributes.insert(Valid(json::mesh::Semantic::TexCoords(set as u32)), uvs);
    }
    if let Some(colors) = &mesh.colors {
        let data = f32_bytes(colors.iter().flat_map(|c| c.to_array()));
        let colors = b.accessor(&data, n, C::F32, T::Vec4, Some(Target::ArrayBuffer), None);
        attributes.insert(Valid(json::mesh::Semantic::Colors(0)), colors);
    }
    Ok(attributes)
}

/// Images into the binary chunk, textures with their samplers split out again, and materials,
/// set as raw JSON (so extensions and extras survive), with every extension they use declared.
fn write_appearance(b: &mut BinBuilder, appearance: &armo_core::Appearance) {
    use serde_json::{Value, json};
    let mut images = Vec::new();
    for image in &appearance.images {
        let view = b.view(&image.bytes, None);
        let mut object = json!({ "bufferView": view.value(), "mimeType": image.mime_type });
        if let Some(name) = &image.name {
            object["name"] = json!(name);
        }
        images.push(object);
    }
    let mut samplers = Vec::new();
    let textures: Vec<Value> = appearance
        .textures
        .iter()
        .map(|texture| {
            let mut texture = texture.clone();
            if let Some(object) = texture.as_object_mut()
                && let Some(sampler) = object.remove("sampler")
            {
                samplers.push(sampler);
                object.insert("sampler".into(), json!(samplers.len() - 1));
            }
            texture
        })
        .collect();
    let mut used = std::collections::BTreeSet::new();
    for value in appearance.materials.iter().chain(&textures) {
        extensions_in(value, &mut used);
    }
    let raw = &mut b.raw;
    for (key, list) in [
        ("materials", appearance.materials.clone()),
        ("textures", textures),
        ("samplers", samplers),
        ("images", images),
    ] {
        if !list.is_empty() {
            raw.insert(key.into(), Value::Array(list));
        }
    }
    if !used.is_empty() {
        raw.insert("extensionsUsed".into(), json!(used));
    }
}

/// The names of every extension object inside `value`.
fn extensions_in(value: &serde_json::Value, used: &mut std::collections::BTreeSet<String>) {
    match value {
        serde_json::Value::Object(object) => {
            for (key, inner) in object {
                if key == "extensions"
                    && let Some(names) = inner.as_object()
                {
                    used.extend(names.keys().cloned());
                }
                extensions_in(inner, used);
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|v| extensions_in(v, used)),
        _ => {}
    }
}

/// `triangles` as u16 indices when the mesh's `vertices` allow, else u32.
fn index_accessor(
    b: &mut BinBuilder,
    vertices: usize,
    triangles: &[[u32; 3]],
) -> json::Index<json::Accessor> {
    let flat: Vec<u32> = triangles.iter().flatten().copied().collect();
    if vertices <= u16::MAX as usize {
        let data: Vec<u8> = flat.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
        b.accessor(&data, flat.len(), C::U16, T::Scalar, Some(Target::ElementArrayBuffer), None)
    } else {
        let data: Vec<u8> = flat.iter().flat_map(|&i| i.to_le_bytes()).collect();
        b.accessor(&data, flat.len(), C::U32, T::Scalar, Some(Target::ElementArrayBuffer), None)
    }
}

/// JOINTS_0 (u8 up to 256 joints, else u16) and WEIGHTS_0: each vertex's top four influences,
/// renormalised; a vertex without weight goes to its nearest joint.
fn skin_attributes(b: &mut BinBuilder, mesh: &armo_core::Mesh, rig: &Rig) -> Result<Attributes, String> {
    let (n, skeleton) = (mesh.vertex_count(), &rig.skeleton);
    let joint_count = skeleton.len();
    if joint_count > u16::MAX as usize {
        return Err(format!("{joint_count} joints do not fit glTF's 16-bit JOINTS_0"));
    }
    let mut joints_data = Vec::with_capacity(n * 8);
    let mut weights = Vec::with_capacity(n * 4);
    for (v, list) in rig.skin.influences.iter().enumerate() {
        let mut top = top_k_of(list, MAX_GLTF_INFLUENCES);
        if top.is_empty() {
            let joint = armo_core::nearest_point(mesh.positions[v], &skeleton.positions).unwrap_or(0) as u32;
            top.push(Influence { joint, weight: 1.0 });
        }
        let slots = gltf_weights(&top);
        for (joint, _) in slots {
            if joint_count <= 256 {
                joints_data.push(joint as u8);
            } else {
                joints_data.extend_from_slice(&(joint as u16).to_le_bytes());
            }
        }
        weights.extend(slots.iter().map(|s| s.1));
    }
    let component = if joint_count <= 256 { C::U8 } else { C::U16 };
    let joints = b.accessor(&joints_data, n, component, T::Vec4, Some(Target::ArrayBuffer), None);
    let weights = b.accessor(&f32_bytes(weights), n, C::F32, T::Vec4, Some(Target::ArrayBuffer), None);
    let mut attributes = BTreeMap::new();
    attributes.insert(Valid(json::mesh::Semantic::Joints(0)), joints);
    attributes.insert(Valid(json::mesh::Semantic::Weights(0)), weights);
    Ok(attributes)
}

/// The joint nodes (numbered from 1, local translations and rotations, named uniquely), the plain `armature`
/// node above the roots and the skin; returns the armature's index once the mesh node is node 0.
/// `rotations` and `world` are the joints' world bind rotations and matrices
/// ([`bind_matrices`]).
fn skeleton_nodes(
    b: &mut BinBuilder,
    skeleton: &armo_core::Skeleton,
    rotations: &[glam::Quat],
    world: &[glam::Affine3A],
) -> json::Index<json::Node> {
    let joint_count = skeleton.len();
    // Each joint's +Y points along its bone (Blender's importer reads bone directions so), and
    // each IBM is the inverse of the joint's world bind matrix. Affine inverses keep the bottom
    // row exactly (0, 0, 0, 1), which the validator checks.
    let ibm = f32_bytes(world.iter().flat_map(|w| glam::Mat4::from(w.inverse()).to_cols_array()));
    let ibm = b.accessor(&ibm, joint_count, C::F32, T::Mat4, None, None);

    // Engines and Blender address bones by name.
    let names = unique_names(&skeleton.names, str::to_owned);
    let children = skeleton.children();
    let first_joint_node = 1u32;
    for j in 0..joint_count {
        let (translation, rotation) = match skeleton.parents[j] {
            Some(p) => {
                let to_parent = rotations[p].inverse();
                (to_parent * (skeleton.positions[j] - skeleton.positions[p]), to_parent * rotations[j])
            }
            None => (skeleton.positions[j], rotations[j]),
        };
        let kids: Vec<json::Index<json::Node>> =
            children[j].iter().map(|&c| json::Index::new(first_joint_node + c as u32)).collect();
        b.root.push(json::Node {
            name: Some(names[j].clone()),
            translation: Some(translation.to_array()),
            rotation: Some(json::scene::UnitQuaternion(rotation.normalize().to_array())),
            children: (!kids.is_empty()).then_some(kids),
            ..Default::default()
        });
    }
    // The validator wants all skin joints under one node; a plain (non-joint) "armature"
    // node holds the roots, so a forest stays a forest when read back.
    let roots = skeleton.roots();
    let armature = b.root.push(json::Node {
        name: Some("armature".into()),
        children: Some(roots.iter().map(|&r| json::Index::new(first_joint_node + r as u32)).collect()),
        ..Default::default()
    });
    // Node indices shift by one when the mesh node is inserted at 0.
    let armature = json::Index::new(armature.value() as u32 + 1);
    b.root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm),
        joints: (0..joint_count).map(|j| json::Index::new(first_joint_node + j as u32)).collect(),
        name: Some("armature".into()),
        skeleton: Some(armature),
    });
    armature
}

/// Each joint's world bind matrix as written: at its position, turned by its
/// [`armo_core::Skeleton::bone_rotations`] (+Y along its bone).
fn bind_matrices(skeleton: &armo_core::Skeleton, rotations: &[glam::Quat]) -> Vec<glam::Affine3A> {
    (0..skeleton.len())
        .map(|j| glam::Affine3A::from_rotation_translation(rotations[j], skeleton.positions[j]))
        .collect()
}

/// One glTF animation for `clip`: a shared time accessor, and per joint LINEAR translation and
/// rotation channels (and scale where it is not 1 throughout) of its node (node 1 + j once
/// the mesh node is node 0).
fn write_animation(
    b: &mut BinBuilder,
    clip: &armo_core::Animation,
    bind: &[glam::Affine3A],
    parents: &[Option<usize>],
) {
    use json::animation::{Channel, Interpolation, Property, Sampler, Target as AnimTarget};
    let frames = clip.times.len();
    if frames == 0 {
        return;
    }
    let (t0, t1) = (clip.times[0], clip.times[frames - 1]);
    let input = b.accessor(
        &f32_bytes(clip.times.iter().copied()),
        frames,
        C::F32,
        T::Scalar,
        None,
        Some((serde_json::json!([t0]), serde_json::json!([t1]))),
    );
    let tracks = super::animation::local_tracks(clip, bind, parents);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut add =
        |b: &mut BinBuilder, joint: usize, path: Property, data: Vec<u8>, type_: json::accessor::Type| {
            let output = b.accessor(&data, frames, C::F32, type_, None, None);
            samplers.push(Sampler {
                input,
                interpolation: Valid(Interpolation::Linear),
                output,
                extensions: None,
                extras: Default::default(),
            });
            channels.push(Channel {
                sampler: json::Index::new(samplers.len() as u32 - 1),
                target: AnimTarget {
                    node: json::Index::new(1 + joint as u32),
                    path: Valid(path),
                    extensions: None,
                    extras: Default::default(),
                },
                extensions: None,
                extras: Default::default(),
            });
        };
    for (j, (translations, rotations, scales)) in tracks.iter().enumerate() {
        add(b, j, Property::Translation, f32_bytes(translations.iter().flat_map(|v| v.to_array())), T::Vec3);
        add(b, j, Property::Rotation, f32_bytes(rotations.iter().flat_map(|q| q.to_array())), T::Vec4);
        if scales.iter().any(|s| (*s - Vec3::ONE).abs().max_element() > 1e-4) {
            add(b, j, Property::Scale, f32_bytes(scales.iter().flat_map(|v| v.to_array())), T::Vec3);
        }
    }
    b.root.push(json::Animation {
        name: Some(clip.name.clone()),
        channels,
        samplers,
        extensions: None,
        extras: Default::default(),
    });
}

/// Four (joint, weight) slots; unused slots are joint 0 with weight 0. The largest weight absorbs
/// the float rounding so the sum is as close to 1 as f32 allows (the validator checks it).
fn gltf_weights(top: &[Influence]) -> [(u32, f32); 4] {
    let mut slots = [(0u32, 0.0f32); 4];
    for (slot, inf) in slots.iter_mut().zip(top) {
        *slot = (inf.joint, inf.weight);
    }
    let rest: f32 = slots[1..].iter().map(|s| s.1).sum();
    slots[0].1 = 1.0 - rest;
    slots
}
