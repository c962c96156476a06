//! glTF 2.0 reading (`.gltf` with external or embedded buffers, `.glb`).
//!
//! Semantics (docs/protocol §5): every triangle primitive of the default scene, merged, in world space; a
//! skinned primitive is placed by its skin, v' = Σ w_j · World(joint_j) · IBM_j · v, ignoring the
//! mesh node's own transform. The skeleton is the union of `skins[].joints`; a joint's parent is
//! its nearest ancestor node that is also a joint. Joint positions are the world translations of
//! the joint nodes when those nodes are in the bind pose (all skinning matrices World·IBM agree).
//! When they are not (the node TRS hold an animation frame) the bind pose is rebuilt from the
//! `inverseBindMatrices` around the skin's top joint, and vertices follow that joint's matrix.

use std::collections::HashMap;
use std::path::Path;

use std::sync::Arc;

use armo_core::{
    Appearance, Image, Influence, Mesh, MeshGroup, Model, Rig, Skeleton, Skin, Vec2, Vec3, Vec4,
};
use glam::Mat4;
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use crate::limits::{Limits, read_regular_file};
use crate::resource::read_uri;
use crate::{Format, Imported, IoError};

pub struct Gltf;

impl Format for Gltf {
    fn name(&self) -> &'static str {
        "glTF"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["glb", "gltf"]
    }

    fn carries_rig(&self) -> bool {
        true
    }

    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError> {
        let bytes = read_regular_file(path, limits.max_file_bytes)?;
        gltf_from_bytes(&bytes, Some(crate::folder_of(path)), limits)
            .map_err(|m| IoError::parse(path, "glTF", m))
    }

    fn write(&self, model: &Model, path: &Path) -> Result<(), IoError> {
        let is_glb = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
        if !is_glb {
            let what = "writing .gltf (write .glb instead)";
            return Err(IoError::Unsupported { path: path.to_owned(), format: "glTF", what });
        }
        crate::gltf_io::write::write_glb(model, path)
    }
}

/// Reads glTF or GLB from memory; external buffers are resolved inside the folder `base` (none:
/// only embedded and GLB buffers load), as [`crate::resource`] allows.
pub fn gltf_from_bytes(bytes: &[u8], base: Option<&Path>, limits: &Limits) -> Result<Imported, String> {
    check_glb_header(bytes)?;
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string())?;
    let json = document.into_json();
    check_before_validation(&json)?;
    let document = gltf::Document::from_json(json).map_err(|e| e.to_string())?;
    let (contents, which) = load_buffers(&document, blob, base, limits)?;
    let buffers: Vec<&[u8]> = which.iter().map(|&k| contents[k].as_slice()).collect();
    let mut imported = build(&document, &buffers, limits)?;
    // `gltf_json` drops what it has no type for (material extensions and extras), so the
    // materials are taken from the file's own JSON.
    let raw = raw_json(bytes)?;
    let appearance = appearance(&document, &raw, &buffers, base, limits, &mut imported.warnings);
    if let Some(appearance) = appearance {
        imported.model.mesh.appearance = Some(Arc::new(appearance));
    } else {
        // Groups name materials only when there are materials to name.
        imported.model.mesh.groups.iter_mut().for_each(|g| g.material = None);
    }
    Ok(imported)
}

/// The file's JSON as a plain value (the JSON chunk of a GLB, or the whole `.gltf`).
fn raw_json(bytes: &[u8]) -> Result<serde_json::Value, String> {
    let text: std::borrow::Cow<[u8]> = if bytes.starts_with(b"glTF") {
        gltf::binary::Glb::from_slice(bytes).map_err(|e| e.to_string())?.json
    } else {
        bytes.into()
    };
    serde_json::from_slice(&text).map_err(|e| e.to_string())
}

/// A 1×1 white PNG: stands in for an image that cannot be read, so texture indices stay valid.
const PLACEHOLDER_PNG: [u8; 68] = [
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00,
    0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0x1f, 0x15, 0xc4, 0x89, 0x00,
    0x00, 0x00, 0x0b, 0x49, 0x44, 0x41, 0x54, 0x78, 0x9c, 0x63, 0xf8, 0x0f, 0x04, 0x00, 0x09, 0xfb, 0x03,
    0xfd, 0xfb, 0x5e, 0x6b, 0x2b, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82,
];

/// Materials, textures (samplers inlined) and images (from buffer views, `data:` URIs or files
/// in the model's folder, as [`crate::resource`] allows, all within one budget of
/// `limits.max_file_bytes`); `None` when the file has no materials or textures.
fn appearance(
    doc: &gltf::Document,
    raw: &serde_json::Value,
    buffers: &[&[u8]],
    base: Option<&Path>,
    limits: &Limits,
    warnings: &mut Vec<String>,
) -> Option<Appearance> {
    let list = |key: &str| raw.get(key).and_then(|v| v.as_array()).cloned().unwrap_or_default();
    let (materials, samplers, mut textures) = (list("materials"), list("samplers"), list("textures"));
    if materials.is_empty() && textures.is_empty() {
        return None;
    }
    for texture in &mut textures {
        if let Some(object) = texture.as_object_mut() {
            match object.get("sampler").and_then(|s| s.as_u64()).and_then(|s| samplers.get(s as usize)) {
                Some(sampler) => object.insert("sampler".into(), sampler.clone()),
                None => object.remove("sampler"),
            };
        }
    }
    let mut left = limits.max_file_bytes;
    let images = doc
        .images()
        .map(|image| {
            let (bytes, declared) = match image.source() {
                gltf::image::Source::View { view, mime_type } => {
                    let bytes = buffers.get(view.buffer().index()).and_then(|b| {
                        b.get(view.offset()..view.offset().checked_add(view.length())?).map(<[u8]>::to_vec)
                    });
                    (
                        bytes.ok_or_else(|| format!("buffer view {} is out of range", view.index())),
                        Some(mime_type),
                    )
                }
                gltf::image::Source::Uri { uri, mime_type } => {
                    let budget = Limits { max_file_bytes: left, ..*limits };
                    (read_uri(uri, base, &budget), mime_type)
                }
            };
            let bytes = bytes.unwrap_or_else(|e| {
                warnings.push(format!("image {}: {e}; a blank image stands in", image.index()));
                PLACEHOLDER_PNG.to_vec()
            });
            left = left.saturating_sub(bytes.len() as u64);
            let mime_type = declared
                .map(str::to_owned)
                .or_else(|| Image::sniff_mime_type(&bytes).map(str::to_owned))
                .unwrap_or_else(|| "image/png".into());
            Image { name: image.name().map(str::to_owned), mime_type, bytes }
        })
        .collect();
    Some(Appearance { materials, textures, images })
}

/// `gltf`'s validation itself indexes `accessors` with a primitive's POSITION index unchecked;
/// check that index first.
fn check_before_validation(json: &gltf_json::Root) -> Result<(), String> {
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &primitive.attributes {
                if index.value() >= json.accessors.len() {
                    let name = match semantic {
                        gltf_json::validation::Checked::Valid(s) => s.to_string(),
                        gltf_json::validation::Checked::Invalid => "an attribute".into(),
                    };
                    return Err(format!(
                        "mesh {m} primitive {p}: {name} names accessor {}, but the file has {}",
                        index.value(),
                        json.accessors.len()
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Every buffer's bytes (the GLB blob, an embedded `data:` URI or a file inside `base`) as
/// (distinct contents, which of them each buffer is): buffers naming the same URI share one
/// read, and all external reads together stay within `limits.max_file_bytes`, so a small file
/// cannot name one large file many times.
fn load_buffers(
    document: &gltf::Document,
    mut blob: Option<Vec<u8>>,
    base: Option<&Path>,
    limits: &Limits,
) -> Result<(Vec<Vec<u8>>, Vec<usize>), String> {
    let mut contents: Vec<Vec<u8>> = Vec::new();
    let mut by_uri: HashMap<&str, usize> = HashMap::new();
    let mut which = Vec::new();
    let mut left = limits.max_file_bytes;
    for buffer in document.buffers() {
        let index = match buffer.source() {
            gltf::buffer::Source::Bin => {
                let data = blob.take().ok_or_else(|| {
                    format!("buffer {} names the GLB blob, which is missing", buffer.index())
                })?;
                contents.push(data);
                contents.len() - 1
            }
            gltf::buffer::Source::Uri(uri) => match by_uri.get(uri) {
                Some(&k) => k,
                None => {
                    let budget = Limits { max_file_bytes: left, ..*limits };
                    let data = read_uri(uri, base, &budget).map_err(|e| {
                        format!(
                            "buffer {}: {e} (all buffers share a budget of {} bytes)",
                            buffer.index(),
                            limits.max_file_bytes
                        )
                    })?;
                    left = left.saturating_sub(data.len() as u64);
                    contents.push(data);
                    by_uri.insert(uri, contents.len() - 1);
                    contents.len() - 1
                }
            },
        };
        let held = contents[index].len();
        if held < buffer.length() {
            return Err(format!(
                "buffer {} declares {} bytes but holds {held}",
                buffer.index(),
                buffer.length()
            ));
        }
        which.push(index);
    }
    Ok((contents, which))
}

/// `gltf` subtracts the header size from the declared length without checking it; reject such
/// files before they reach it.
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    if bytes.len() < 20 {
        return Err(format!("GLB is truncated ({} bytes)", bytes.len()));
    }
    let declared = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")) as usize;
    if declared < 20 || declared > bytes.len() {
        return Err(format!("GLB header declares {declared} bytes, file has {}", bytes.len()));
    }
    Ok(())
}

/// What the meshes need to know about one skin.
struct SkinInfo {
    /// Global joint index of each of the skin's joints.
    joints: Vec<usize>,
    /// World · IBM per skin joint.
    skinning: Vec<Mat4>,
    /// Whether all skinning matrices agree (joint nodes in the bind pose).
    in_bind_pose: bool,
    /// The skinning matrix of the skin's top joint.
    reference: Mat4,
}

fn build(doc: &gltf::Document, buffers: &[&[u8]], limits: &Limits) -> Result<Imported, String> {
    let mut warnings = Vec::new();
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let parent = node_parents(&nodes)?;
    let order = parents_first(&parent)?;
    let world = world_matrices(&nodes, &parent, &order);
    let depth = node_depths(&parent, &order);
    let scene = scene_nodes(doc, &nodes, &parent);
    check_budget(&scene, limits)?;

    // Skeleton: the union of all skins' joints, in order of first appearance.
    let mut joint_of_node: HashMap<usize, usize> = HashMap::new();
    let mut joint_nodes: Vec<usize> = Vec::new();
    for skin in doc.skins() {
        for j in skin.joints() {
            joint_of_node.entry(j.index()).or_insert_with(|| {
                joint_nodes.push(j.index());
                joint_nodes.len() - 1
            });
        }
    }
    let mut bind: Vec<Option<Mat4>> = vec![None; joint_nodes.len()];
    // IBM · reference⁻¹ per joint: a joint's world matrix at time t times this is the transform
    // that moves the vertices as read (placed by `reference`) with it.
    let mut unbind: Vec<Mat4> = vec![Mat4::IDENTITY; joint_nodes.len()];
    let mut skins = Vec::new();
    for skin in doc.skins() {
        let joints: Vec<usize> = skin.joints().map(|j| joint_of_node[&j.index()]).collect();
        let ibms: Vec<Mat4> = match skin.inverse_bind_matrices() {
            Some(acc) => {
                check_accessor(&acc, buffers, Dimensions::Mat4, &[DataType::F32])
                    .map_err(|e| format!("skin {}: {e}", skin.index()))?;
                let reader = skin.reader(|b| buffers.get(b.index()).copied());
                reader
                    .read_inverse_bind_matrices()
                    .map(|it| it.map(|m| Mat4::from_cols_array_2d(&m)).collect())
                    .unwrap_or_default()
            }
            None => vec![Mat4::IDENTITY; joints.len()],
        };
        if ibms.len() < joints.len() {
            return Err(format!(
                "skin {} has {} joints but {} inverse bind matrices",
                skin.index(),
                joints.len(),
                ibms.len()
            ));
        }
        let skinning: Vec<Mat4> = skin.joints().zip(&ibms).map(|(j, ibm)| world[j.index()] * *ibm).collect();
        // The top joint: the one with the fewest node ancestors.
        let top = (0..joints.len()).min_by_key(|&k| depth[joint_nodes[joints[k]]]).unwrap_or(0);
        let reference = skinning.get(top).copied().unwrap_or(Mat4::IDENTITY);
        let in_bind_pose = skinning.iter().all(|s| same_matrix(s, &reference));
        if !in_bind_pose {
            warnings.push(format!(
                "skin {}: joint nodes are not in the bind pose; joints placed from inverseBindMatrices",
                skin.index()
            ));
        }
        for (k, &j) in joints.iter().enumerate() {
            if bind[j].is_none() {
                bind[j] =
                    Some(if in_bind_pose { world[joint_nodes[j]] } else { reference * ibms[k].inverse() });
                unbind[j] = ibms[k] * reference.inverse();
            }
        }
        skins.push(SkinInfo { joints, skinning, in_bind_pose, reference });
    }

    // The nearest ancestor of each node that is a joint, parents before children.
    let mut joint_above: Vec<Option<usize>> = vec![None; nodes.len()];
    for &n in &order {
        joint_above[n] = parent[n].and_then(|p| joint_of_node.get(&p).copied().or(joint_above[p]));
    }
    let skeleton = Skeleton {
        names: joint_nodes
            .iter()
            .enumerate()
            .map(|(j, &n)| nodes[n].name().map_or_else(|| format!("joint{j}"), str::to_owned))
            .collect(),
        positions: bind.iter().map(|m| m.unwrap_or(Mat4::IDENTITY).w_axis.truncate()).collect(),
        parents: joint_nodes.iter().map(|&n| joint_above[n]).collect(),
    };

    let mut builder = MeshBuilder::default();
    for node in scene {
        let Some(mesh) = node.mesh() else { continue };
        let skin = node.skin().map(|s| &skins[s.index()]);
        for primitive in mesh.primitives() {
            let label = format!("mesh {} primitive {}", mesh.index(), primitive.index());
            builder
                .add(&primitive, buffers, (node.index(), world[node.index()]), skin, &mut warnings)
                .map_err(|e| format!("{label}: {e}"))?;
        }
    }
    if builder.unnormalized > 0 {
        warnings
            .push(format!("{} vertices had weights not summing to 1; renormalised", builder.unnormalized));
    }
    let normals = (!builder.missing_normals && builder.normals.len() == builder.positions.len())
        .then_some(builder.normals);
    // One group without material says nothing the default does not.
    let groups =
        if builder.groups.iter().all(|g| g.material.is_none()) { Vec::new() } else { builder.groups };
    let mesh = Mesh {
        positions: builder.positions,
        triangles: builder.triangles,
        normals,
        uvs: builder.uvs,
        colors: builder.colors,
        groups,
        appearance: None,
    };
    let rig = (!skeleton.is_empty()).then(|| {
        let joints = Joints { nodes: &joint_nodes, unbind: &unbind };
        let animations = crate::gltf_io::animation::bake_all(
            doc,
            buffers,
            &nodes,
            &parent,
            &order,
            &joints,
            &mut warnings,
        );
        Rig { skeleton, skin: Skin { influences: builder.influences }, animations }
    });
    Ok(Imported { model: Model { mesh, rig }, warnings })
}

/// The nodes that are the skeleton's joints and how each binds ([`crate::gltf_io::animation`]).
pub(crate) struct Joints<'a> {
    pub nodes: &'a [usize],
    pub unbind: &'a [Mat4],
}

#[derive(Default)]
struct MeshBuilder {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    normals: Vec<Vec3>,
    missing_normals: bool,
    influences: Vec<Vec<Influence>>,
    unnormalized: usize,
    /// Texture coordinate sets; a primitive without some set gets (0, 0) there.
    uvs: Vec<Vec<Vec2>>,
    /// Vertex colours; a primitive without them gets white (neutral under glTF's base colour).
    colors: Option<Vec<Vec4>>,
    groups: Vec<MeshGroup>,
    /// Vertex offset of each (node, attribute accessors) already read.
    shared: HashMap<(usize, Vec<(String, usize)>), u32>,
}

impl MeshBuilder {
    fn add(
        &mut self,
        primitive: &gltf::Primitive,
        buffers: &[&[u8]],
        (node, node_world): (usize, Mat4),
        skin: Option<&SkinInfo>,
        warnings: &mut Vec<String>,
    ) -> Result<(), String> {
        if !matches!(primitive.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            warnings.push(format!("skipped a {:?} primitive (not triangles)", primitive.mode()));
            return Ok(());
        }
        for (semantic, acc) in primitive.attributes() {
            use gltf::Semantic as S;
            let (dims, types): (Dimensions, &[DataType]) = match semantic {
                S::Positions | S::Normals => (Dimensions::Vec3, &[DataType::F32]),
                S::TexCoords(_) => (Dimensions::Vec2, &[DataType::F32, DataType::U8, DataType::U16]),
                S::Colors(0) if acc.dimensions() == Dimensions::Vec3 => {
                    (Dimensions::Vec3, &[DataType::F32, DataType::U8, DataType::U16])
                }
                S::Colors(0) => (Dimensions::Vec4, &[DataType::F32, DataType::U8, DataType::U16]),
                S::Joints(_) => (Dimensions::Vec4, &[DataType::U8, DataType::U16]),
                S::Weights(_) => (Dimensions::Vec4, &[DataType::F32, DataType::U8, DataType::U16]),
                _ => continue,
            };
            check_accessor(&acc, buffers, dims, types).map_err(|e| format!("{semantic:?}: {e}"))?;
        }
        if let Some(acc) = primitive.indices() {
            check_accessor(&acc, buffers, Dimensions::Scalar, &[DataType::U8, DataType::U16, DataType::U32])
                .map_err(|e| format!("indices: {e}"))?;
        }
        let reader = primitive.reader(|b| buffers.get(b.index()).copied());
        let Some(positions) = reader.read_positions() else {
            warnings.push("skipped a primitive without POSITION".into());
            return Ok(());
        };
        let local: Vec<Vec3> = positions.map(Vec3::from).collect();
        let count = local.len();
        let indices: Vec<u32> = match reader.read_indices() {
            Some(ix) => ix.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= count) {
            return Err(format!("index {bad} is out of range for {count} vertices"));
        }

        // Primitives of one node that share their vertex attributes (one per material, as armo
        // writes them) share their vertices.
        let key =
            (node, primitive.attributes().map(|(s, a)| (format!("{s:?}"), a.index())).collect::<Vec<_>>());
        let offset = match self.shared.get(&key) {
            Some(&offset) => offset,
            None => {
                let offset = self.add_vertices(&reader, &local, node_world, skin)?;
                self.shared.insert(key, offset);
                offset
            }
        };

        let corners = |i: usize| indices[i] + offset;
        let before = self.triangles.len();
        match primitive.mode() {
            Mode::Triangles => {
                for t in indices.chunks_exact(3) {
                    self.triangles.push([t[0] + offset, t[1] + offset, t[2] + offset]);
                }
            }
            Mode::TriangleStrip => {
                for i in 2..indices.len() {
                    let t = if i % 2 == 0 { [i - 2, i - 1, i] } else { [i - 1, i - 2, i] };
                    self.triangles.push(t.map(corners));
                }
            }
            _ => {
                for i in 2..indices.len() {
                    self.triangles.push([0, i - 1, i].map(corners));
                }
            }
        }
        let triangles = self.triangles.len() - before;
        if triangles > 0 {
            self.groups.push(MeshGroup { triangles, material: primitive.material().index() });
        }
        Ok(())
    }

    /// Appends a primitive's vertices (`local`, in its node's space), placed in world space by its
    /// skin or node, with their normals, influences, texture coordinates and colours; returns the
    /// index of the first.
    fn add_vertices<'a, 's, F>(
        &mut self,
        reader: &gltf::mesh::Reader<'a, 's, F>,
        local: &[Vec3],
        node_world: Mat4,
        skin: Option<&SkinInfo>,
    ) -> Result<u32, String>
    where
        F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
    {
        let count = local.len();
        let offset = self.positions.len() as u32;
        let normals: Option<Vec<Vec3>> = reader.read_normals().map(|n| n.map(Vec3::from).collect());
        // Influences in skin-local joint indices, from every JOINTS_n/WEIGHTS_n pair.
        let mut influences: Vec<Vec<Influence>> = vec![Vec::new(); count];
        if let Some(skin) = skin {
            let mut set = 0;
            while let (Some(joints), Some(weights)) = (reader.read_joints(set), reader.read_weights(set)) {
                for (v, (js, ws)) in joints.into_u16().zip(weights.into_f32()).enumerate().take(count) {
                    for (&joint, &weight) in js.iter().zip(&ws) {
                        if weight == 0.0 {
                            continue;
                        }
                        if joint as usize >= skin.joints.len() {
                            return Err(format!(
                                "JOINTS_{set} of vertex {v} names joint {joint}, but the skin has {} joints",
                                skin.joints.len()
                            ));
                        }
                        if !weight.is_finite() || weight < 0.0 {
                            return Err(format!("WEIGHTS_{set} of vertex {v} holds {weight}"));
                        }
                        let list = &mut influences[v];
                        match list.iter_mut().find(|i| i.joint == joint as u32) {
                            Some(i) => i.weight += weight,
                            None => list.push(Influence { joint: joint as u32, weight }),
                        }
                    }
                }
                set += 1;
            }
        }

        self.add_looks(reader, count, offset as usize);
        for (v, p) in local.iter().enumerate() {
            let list = &mut influences[v];
            let sum: f32 = list.iter().map(|i| i.weight).sum();
            if sum > 0.0 {
                if (sum - 1.0).abs() > 1e-2 {
                    self.unnormalized += 1;
                }
                list.iter_mut().for_each(|i| i.weight /= sum);
            }
            let matrix = match skin {
                Some(s) if s.in_bind_pose && sum > 0.0 => blend(&s.skinning, list),
                Some(s) if sum > 0.0 => s.reference,
                _ => node_world,
            };
            self.positions.push(matrix.transform_point3(*p));
            if let Some(n) = normals.as_ref().and_then(|n| n.get(v)) {
                let normal_matrix = glam::Mat3::from_mat4(matrix).inverse().transpose();
                self.normals.push((normal_matrix * *n).try_normalize().unwrap_or(Vec3::Y));
            }
            let global = list
                .iter()
                .map(|i| Influence {
                    joint: skin.map_or(0, |s| s.joints[i.joint as usize]) as u32,
                    weight: i.weight,
                })
                .collect();
            self.influences.push(global);
        }
        // A part without normals drops them for the whole mesh rather than mixing.
        if normals.as_ref().is_none_or(|n| n.len() != count) {
            self.missing_normals = true;
        }
        Ok(offset)
    }

    /// The primitive's texture coordinates and colours for its `count` vertices (the mesh had
    /// `before` until now), padding whichever side lacks a set.
    fn add_looks<'a, 's, F>(&mut self, reader: &gltf::mesh::Reader<'a, 's, F>, count: usize, before: usize)
    where
        F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
    {
        let mut sets: Vec<Vec<Vec2>> = Vec::new();
        while let Some(uv) = reader.read_tex_coords(sets.len() as u32) {
            let mut uv: Vec<Vec2> = uv.into_f32().map(Vec2::from).collect();
            uv.resize(count, Vec2::ZERO);
            sets.push(uv);
        }
        while self.uvs.len() < sets.len() {
            self.uvs.push(vec![Vec2::ZERO; before]);
        }
        for (k, set) in self.uvs.iter_mut().enumerate() {
            match sets.get(k) {
                Some(given) => set.extend_from_slice(given),
                None => set.resize(before + count, Vec2::ZERO),
            }
        }
        let colors: Option<Vec<Vec4>> =
            reader.read_colors(0).map(|c| c.into_rgba_f32().map(Vec4::from).collect());
        if colors.is_some() && self.colors.is_none() {
            self.colors = Some(vec![Vec4::ONE; before]);
        }
        if let Some(all) = &mut self.colors {
            let mut given = colors.unwrap_or_default();
            given.resize(count, Vec4::ONE);
            all.extend(given);
        }
    }
}

fn blend(skinning: &[Mat4], influences: &[Influence]) -> Mat4 {
    influences.iter().fold(Mat4::ZERO, |acc, i| acc + skinning[i.joint as usize] * i.weight)
}

fn same_matrix(a: &Mat4, b: &Mat4) -> bool {
    let scale = 1.0 + a.to_cols_array().iter().chain(&b.to_cols_array()).fold(0.0f32, |m, x| m.max(x.abs()));
    a.to_cols_array().iter().zip(b.to_cols_array()).all(|(x, y)| (x - y).abs() <= 1e-4 * scale)
}

fn node_parents(nodes: &[gltf::Node]) -> Result<Vec<Option<usize>>, String> {
    let mut parent = vec![None; nodes.len()];
    for node in nodes {
        for child in node.children() {
            if parent[child.index()].replace(node.index()).is_some() {
                return Err(format!("node {} has more than one parent", child.index()));
            }
        }
    }
    Ok(parent)
}

/// All nodes, each after its parent; an error if the hierarchy has a cycle. Linear in the
/// number of nodes however deep the hierarchy (a 100,000-node chain is a legal file).
fn parents_first(parent: &[Option<usize>]) -> Result<Vec<usize>, String> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        OnPath,
        Done,
    }
    let mut mark = vec![Mark::New; parent.len()];
    let mut order = Vec::with_capacity(parent.len());
    let mut path = Vec::new();
    for start in 0..parent.len() {
        // Climb until a node already placed (or a root), then place the path top-down.
        let mut node = Some(start);
        while let Some(n) = node {
            match mark[n] {
                Mark::Done => break,
                Mark::OnPath => {
                    return Err(format!("node {n} is its own ancestor: the node hierarchy has a cycle"));
                }
                Mark::New => {
                    mark[n] = Mark::OnPath;
                    path.push(n);
                    node = parent[n];
                }
            }
        }
        for n in path.drain(..).rev() {
            mark[n] = Mark::Done;
            order.push(n);
        }
    }
    Ok(order)
}

/// World matrices of all nodes; `order` lists parents before children.
fn world_matrices(nodes: &[gltf::Node], parent: &[Option<usize>], order: &[usize]) -> Vec<Mat4> {
    let local: Vec<Mat4> = nodes.iter().map(|n| Mat4::from_cols_array_2d(&n.transform().matrix())).collect();
    compose(&local, parent, order)
}

/// World matrices from each node's `local` matrix; `order` lists parents before children.
pub(crate) fn compose(local: &[Mat4], parent: &[Option<usize>], order: &[usize]) -> Vec<Mat4> {
    let mut world = vec![Mat4::IDENTITY; local.len()];
    for &n in order {
        world[n] = parent[n].map_or(local[n], |p| world[p] * local[n]);
    }
    world
}

/// Number of ancestors of each node; `order` lists parents before children.
fn node_depths(parent: &[Option<usize>], order: &[usize]) -> Vec<usize> {
    let mut depth = vec![0; parent.len()];
    for &n in order {
        depth[n] = parent[n].map_or(0, |p| depth[p] + 1);
    }
    depth
}

/// Counts the vertices and triangles the scene would decode to (a mesh counts once per node
/// that instances it) and refuses the file before anything is allocated if they exceed
/// `limits`: a small file can instance one big mesh thousands of times.
fn check_budget(scene: &[gltf::Node], limits: &Limits) -> Result<(), String> {
    let (mut vertices, mut triangles) = (0usize, 0usize);
    for mesh in scene.iter().filter_map(|n| n.mesh()) {
        for primitive in mesh.primitives() {
            let count = primitive.get(&gltf::Semantic::Positions).map_or(0, |a| a.count());
            let corners = primitive.indices().map_or(count, |a| a.count());
            let made = match primitive.mode() {
                Mode::Triangles => corners / 3,
                Mode::TriangleStrip | Mode::TriangleFan => corners.saturating_sub(2),
                _ => 0,
            };
            vertices = vertices.saturating_add(count);
            triangles = triangles.saturating_add(made);
        }
    }
    limits.check_mesh(vertices, triangles)
}

/// Nodes of the default scene (or the first scene, or every root node), depth-first.
fn scene_nodes<'a>(
    doc: &'a gltf::Document,
    nodes: &[gltf::Node<'a>],
    parent: &[Option<usize>],
) -> Vec<gltf::Node<'a>> {
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => nodes.iter().filter(|n| parent[n.index()].is_none()).cloned().collect(),
    };
    let mut out = Vec::new();
    let mut stack: Vec<gltf::Node> = roots.into_iter().rev().collect();
    let mut seen = vec![false; nodes.len()];
    while let Some(node) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            continue;
        }
        let mut children: Vec<gltf::Node> = node.children().collect();
        children.reverse();
        out.push(node);
        stack.extend(children);
    }
    out
}

/// The `gltf` reader indexes buffers without bounds checks and asserts element types; make sure
/// an accessor has the type its use needs and every byte it covers exists, so a truncated or
/// corrupt file is an error, not a crash.
pub(crate) fn check_accessor(
    acc: &gltf::Accessor,
    buffers: &[&[u8]],
    dims: Dimensions,
    types: &[DataType],
) -> Result<(), String> {
    if acc.dimensions() != dims || !types.contains(&acc.data_type()) {
        return Err(format!(
            "accessor {} is {:?} {:?}; expected {dims:?} of {types:?}",
            acc.index(),
            acc.dimensions(),
            acc.data_type()
        ));
    }
    if acc.sparse().is_some() {
        return Err(format!("accessor {} is sparse, which armo does not read", acc.index()));
    }
    let Some(view) = acc.view() else {
        return Ok(());
    };
    let buffer = buffers.get(view.buffer().index()).ok_or("missing buffer")?;
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|end| end > buffer.len()) {
        return Err(format!("buffer view {} runs past the end of its buffer", view.index()));
    }
    let elem = acc.size();
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(format!(
            "buffer view {} has a stride of {stride} bytes, less than accessor {}'s {elem}-byte elements",
            view.index(),
            acc.index()
        ));
    }
    // glTF requires count ≥ 1, and the `gltf` reader computes `count - 1`.
    if acc.count() == 0 {
        return Err(format!("accessor {} has a count of 0", acc.index()));
    }
    {
        let end = (acc.count() - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(acc.offset()))
            .and_then(|x| x.checked_add(elem));
        if end.is_none_or(|end| end > view.length()) {
            return Err(format!(
                "accessor {} runs past the end of buffer view {}",
                acc.index(),
                view.index()
            ));
        }
    }
    Ok(())
}
