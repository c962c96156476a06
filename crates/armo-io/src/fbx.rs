//! FBX (binary and ASCII) reading through `ufbx`, with the same semantics as glTF: all mesh
//! instances merged in world space (right-handed, Y up, metres), skinned meshes placed in their
//! bind pose by the skin clusters' geometry-to-world matrices, joints at the clusters'
//! bind-to-world translations. The skeleton is every bone node plus every cluster's node; a
//! joint's parent is its nearest ancestor node that is also a joint. Vertices are FBX control
//! points (`ufbx` `vertices`, which skin weights index) in their order, and a control point used
//! with several UVs or normals is split after its mesh's control points (the copy keeps the
//! weights), as glTF files are split at seams.
//!
//! Looks are kept as glTF's: UV set 0 (flipped to glTF's top-left origin), normals, one group of
//! triangles per material, materials translated once into glTF PBR (base colour and its texture,
//! metallic, roughness, normal map, emission, opacity), their images embedded in the file or
//! beside it ([`crate::resource`]: only the model's folder). Animation stacks are baked to
//! per-frame skinning transforms as glTF clips are ([`armo_core::Animation`]), at the file's frame
//! rate and at least 30 frames a second.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use armo_core::{
    Animation, Appearance, Image, Influence, Mesh, MeshGroup, Model, Rig, Skeleton, Skin, Vec2, Vec3,
};
use glam::{Affine3A, Mat3};
use serde_json::{Value, json};

use crate::limits::{Limits, read_regular_file};
use crate::resource::read_uri;
use crate::{Format, Imported, IoError};

/// Most frames × joints the clips of one file may bake to (as glTF's cap).
const MAX_BAKED_TRANSFORMS: usize = 20_000_000;
/// Most scene evaluations (frames of all clips together) one file may cost.
const MAX_BAKED_FRAMES: usize = 5_000;
/// Fewest baked frames per second of a clip.
const MIN_FPS: f64 = 30.0;

pub struct Fbx;

impl Format for Fbx {
    fn name(&self) -> &'static str {
        "FBX"
    }
    fn extensions(&self) -> &'static [&'static str] {
        &["fbx"]
    }
    fn carries_rig(&self) -> bool {
        true
    }
    fn read(&self, path: &Path, limits: &Limits) -> Result<Imported, IoError> {
        let bytes = read_regular_file(path, limits.max_file_bytes)?;
        let opts = ufbx::LoadOpts {
            target_axes: ufbx::CoordinateAxes::right_handed_y_up(),
            target_unit_meters: 1.0,
            space_conversion: ufbx::SpaceConversion::ModifyGeometry,
            ..Default::default()
        };
        let scene = ufbx::load_memory(&bytes, opts)
            .map_err(|e| IoError::parse(path, "FBX", e.description.to_string()))?;
        check_budget(&scene, limits).map_err(|m| IoError::parse(path, "FBX", m))?;
        Ok(build(&scene, crate::folder_of(path), limits))
    }
}

/// Refuses a scene whose mesh instances would decode to more than `limits` allow (a mesh counts
/// once per node that holds it), before anything is built.
fn check_budget(scene: &ufbx::Scene, limits: &Limits) -> Result<(), String> {
    let (mut vertices, mut triangles) = (0usize, 0usize);
    for mesh in scene.nodes.iter().filter_map(|n| n.mesh.as_ref()) {
        vertices = vertices.saturating_add(mesh.vertices.len());
        triangles = triangles.saturating_add(mesh.num_triangles);
    }
    limits.check_mesh(vertices, triangles)
}

fn v3(v: ufbx::Vec3) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

fn affine(m: &ufbx::Matrix) -> Affine3A {
    let c = |x: f64, y: f64, z: f64| glam::Vec3A::new(x as f32, y as f32, z as f32);
    Affine3A {
        matrix3: glam::Mat3A::from_cols(
            c(m.m00, m.m10, m.m20),
            c(m.m01, m.m11, m.m21),
            c(m.m02, m.m12, m.m22),
        ),
        translation: c(m.m03, m.m13, m.m23),
    }
}

fn build(scene: &ufbx::Scene, folder: &Path, limits: &Limits) -> Imported {
    let mut warnings = Vec::new();
    // Joints: bone nodes and cluster nodes, in scene node order, each with its bind matrix.
    let mut bind_of_node: HashMap<u32, Affine3A> = HashMap::new();
    for cluster in scene.skin_clusters.iter() {
        if let Some(bone) = &cluster.bone_node {
            bind_of_node.entry(bone.element.typed_id).or_insert_with(|| affine(&cluster.bind_to_world));
        }
    }
    let joint_nodes: Vec<&ufbx::Node> = scene
        .nodes
        .iter()
        .filter(|n| n.bone.is_some() || bind_of_node.contains_key(&n.element.typed_id))
        .map(|n| &**n)
        .collect();
    let joint_of_node: HashMap<u32, usize> =
        joint_nodes.iter().enumerate().map(|(j, n)| (n.element.typed_id, j)).collect();
    let bind: Vec<Affine3A> = joint_nodes
        .iter()
        .map(|n| bind_of_node.get(&n.element.typed_id).copied().unwrap_or_else(|| affine(&n.node_to_world)))
        .collect();
    let skeleton = Skeleton {
        names: joint_nodes.iter().map(|n| n.element.name.to_string()).collect(),
        positions: bind.iter().map(|b| Vec3::from(b.translation)).collect(),
        parents: joint_nodes
            .iter()
            .map(|n| {
                let mut up = n.parent.as_ref();
                while let Some(p) = up {
                    if let Some(&j) = joint_of_node.get(&p.element.typed_id) {
                        return Some(j);
                    }
                    up = p.parent.as_ref();
                }
                None
            })
            .collect(),
    };

    let mut builder = MeshBuilder::default();
    let mut looks = Looks::default();
    for node in scene.nodes.iter() {
        let Some(fbx_mesh) = &node.mesh else { continue };
        // An instance may draw its mesh with materials of its own (ufbx: the node's list, when it
        // has one, replaces the mesh's).
        let list = if node.materials.is_empty() { &fbx_mesh.materials } else { &node.materials };
        let materials: Vec<Option<usize>> =
            list.iter().map(|m| looks.material(m, folder, limits, &mut warnings)).collect();
        builder.add(node, fbx_mesh, &joint_of_node, &materials);
    }
    let (mut mesh, influences) = builder.finish();
    if looks.materials.is_empty() {
        mesh.groups.clear();
    } else {
        mesh.appearance = Some(Arc::new(Appearance {
            materials: looks.materials,
            textures: looks.textures,
            images: looks.images,
        }));
    }
    if mesh.positions.is_empty() {
        warnings.push("the FBX file holds no mesh".into());
    }
    let rig = (!skeleton.is_empty()).then(|| {
        let animations = bake_stacks(scene, &joint_nodes, &bind, &mut warnings);
        Rig { skeleton, skin: Skin { influences }, animations }
    });
    Imported { model: Model { mesh, rig }, warnings }
}

/// The merged mesh as it is built: control points first, seam copies after each mesh's.
#[derive(Default)]
struct MeshBuilder {
    positions: Vec<Vec3>,
    uvs: Vec<Vec2>,
    normals: Vec<Vec3>,
    influences: Vec<Vec<Influence>>,
    /// Triangles with the material each is drawn with.
    triangles: Vec<(Option<usize>, [u32; 3])>,
    all_have_uvs: bool,
    all_have_normals: bool,
    meshes: usize,
}

impl MeshBuilder {
    fn add(
        &mut self,
        node: &ufbx::Node,
        fbx_mesh: &ufbx::Mesh,
        joint_of_node: &HashMap<u32, usize>,
        materials: &[Option<usize>],
    ) {
        if self.meshes == 0 {
            (self.all_have_uvs, self.all_have_normals) = (true, true);
        }
        self.meshes += 1;
        let has_uvs = fbx_mesh.vertex_uv.exists;
        let has_normals = fbx_mesh.vertex_normal.exists;
        self.all_have_uvs &= has_uvs;
        self.all_have_normals &= has_normals;
        let offset = self.positions.len() as u32;
        let skin = fbx_mesh.skin_deformers.first();
        let to_world = affine(
            &skin
                .and_then(|s| s.clusters.first().map(|c| c.geometry_to_world))
                .unwrap_or(node.geometry_to_world),
        );
        let normal_matrix = Mat3::from(to_world.matrix3).inverse().transpose();
        for &v in fbx_mesh.vertices.iter() {
            self.positions.push(to_world.transform_point3(v3(v)));
        }
        for v in 0..fbx_mesh.vertices.len() {
            self.influences.push(skin.map(|s| weights_of(s, v, joint_of_node)).unwrap_or_default());
        }
        self.uvs.resize(self.positions.len(), Vec2::ZERO);
        self.normals.resize(self.positions.len(), Vec3::ZERO);
        // The (uv, normal) key each control point first had, and the copies made for others.
        let mut first_key: Vec<Option<(u32, u32)>> = vec![None; fbx_mesh.vertices.len()];
        let mut copies: HashMap<(u32, u32, u32), u32> = HashMap::new();
        let uv = |k: u32| {
            let t = fbx_mesh.vertex_uv.values[k as usize];
            Vec2::new(t.x as f32, 1.0 - t.y as f32)
        };
        let normal =
            |k: u32| (normal_matrix * v3(fbx_mesh.vertex_normal.values[k as usize])).normalize_or_zero();
        let mut corners = vec![0u32; 3 * 64];
        for (f, face) in fbx_mesh.faces.iter().enumerate() {
            let needed = 3 * (face.num_indices as usize).saturating_sub(2);
            if needed == 0 {
                continue;
            }
            if corners.len() < needed {
                corners.resize(needed, 0);
            }
            let material =
                fbx_mesh.face_material.get(f).and_then(|&m| materials.get(m as usize).copied().flatten());
            let count = fbx_mesh.triangulate_face(&mut corners, *face) as usize;
            for t in corners[..3 * count].chunks_exact(3) {
                let vertex = |i: u32| {
                    let point = fbx_mesh.vertex_indices[i as usize];
                    let key = (
                        if has_uvs { fbx_mesh.vertex_uv.indices[i as usize] } else { 0 },
                        if has_normals { fbx_mesh.vertex_normal.indices[i as usize] } else { 0 },
                    );
                    (point, key)
                };
                let mut triangle = [0u32; 3];
                for (k, &i) in t.iter().enumerate() {
                    let (point, key) = vertex(i);
                    let index = match first_key[point as usize] {
                        None => {
                            first_key[point as usize] = Some(key);
                            let at = (offset + point) as usize;
                            if has_uvs {
                                self.uvs[at] = uv(key.0);
                            }
                            if has_normals {
                                self.normals[at] = normal(key.1);
                            }
                            offset + point
                        }
                        Some(first) if first == key => offset + point,
                        Some(_) => *copies.entry((point, key.0, key.1)).or_insert_with(|| {
                            let from = (offset + point) as usize;
                            self.positions.push(self.positions[from]);
                            self.influences.push(self.influences[from].clone());
                            self.uvs.push(if has_uvs { uv(key.0) } else { Vec2::ZERO });
                            self.normals.push(if has_normals { normal(key.1) } else { Vec3::ZERO });
                            self.positions.len() as u32 - 1
                        }),
                    };
                    triangle[k] = index;
                }
                self.triangles.push((material, triangle));
            }
        }
    }

    /// The mesh (triangles grouped by material, in order of first use) and its weights.
    fn finish(mut self) -> (Mesh, Vec<Vec<Influence>>) {
        let mut order: Vec<Option<usize>> = Vec::new();
        for (m, _) in &self.triangles {
            if !order.contains(m) {
                order.push(*m);
            }
        }
        self.triangles.sort_by_key(|(m, _)| order.iter().position(|o| o == m));
        let mut groups: Vec<MeshGroup> = Vec::new();
        for (m, _) in &self.triangles {
            match groups.last_mut() {
                Some(g) if g.material == *m => g.triangles += 1,
                _ => groups.push(MeshGroup { triangles: 1, material: *m }),
            }
        }
        let mut mesh = Mesh::new(self.positions, self.triangles.into_iter().map(|(_, t)| t).collect());
        if self.meshes > 0 && self.all_have_uvs {
            mesh.uvs = vec![self.uvs];
        }
        if self.meshes > 0 && self.all_have_normals && self.normals.iter().all(|n| n.is_finite()) {
            mesh.normals = Some(self.normals);
        }
        mesh.groups = groups;
        (mesh, self.influences)
    }
}

/// Control point `v`'s weights on armo's joints, normalised.
fn weights_of(skin: &ufbx::SkinDeformer, v: usize, joint_of_node: &HashMap<u32, usize>) -> Vec<Influence> {
    let mut list = Vec::new();
    let Some(sv) = skin.vertices.get(v) else { return list };
    let start = sv.weight_begin as usize;
    for w in skin.weights.iter().skip(start).take(sv.num_weights as usize) {
        let cluster = &skin.clusters[w.cluster_index as usize];
        let joint = cluster.bone_node.as_ref().and_then(|b| joint_of_node.get(&b.element.typed_id));
        if let Some(&joint) = joint
            && w.weight > 0.0
        {
            list.push(Influence { joint: joint as u32, weight: w.weight as f32 });
        }
    }
    let sum: f32 = list.iter().map(|i| i.weight).sum();
    if sum > 0.0 {
        list.iter_mut().for_each(|i| i.weight /= sum);
    }
    list
}

/// FBX materials translated into glTF's, each once, with their textures and images.
#[derive(Default)]
struct Looks {
    materials: Vec<Value>,
    textures: Vec<Value>,
    images: Vec<Image>,
    material_of: HashMap<u32, usize>,
    texture_of: HashMap<u32, Option<usize>>,
}

impl Looks {
    fn material(
        &mut self,
        material: &ufbx::Material,
        folder: &Path,
        limits: &Limits,
        warnings: &mut Vec<String>,
    ) -> Option<usize> {
        if let Some(&m) = self.material_of.get(&material.element.typed_id) {
            return Some(m);
        }
        let (pbr, fbx) = (&material.pbr, &material.fbx);
        let value = |map: &ufbx::MaterialMap| map.has_value.then_some(map.value_vec4);
        let factor = |map: &ufbx::MaterialMap| value(map).map_or(1.0, |v| v.x);
        let (color, color_factor) = match value(&pbr.base_color) {
            Some(c) => (c, factor(&pbr.base_factor)),
            None => (
                value(&fbx.diffuse_color).unwrap_or(ufbx::Vec4 { x: 0.8, y: 0.8, z: 0.8, w: 1.0 }),
                factor(&fbx.diffuse_factor),
            ),
        };
        let opacity = value(&pbr.opacity).map_or(1.0, |v| v.x).clamp(0.0, 1.0);
        let unit = |x: f64| x.clamp(0.0, 1.0);
        let mut pbr_json = json!({
            "baseColorFactor": [unit(color.x * color_factor), unit(color.y * color_factor), unit(color.z * color_factor), opacity],
            "metallicFactor": unit(value(&pbr.metalness).map_or(0.0, |v| v.x)),
            "roughnessFactor": unit(value(&pbr.roughness).map_or(1.0, |v| v.x)),
        });
        let base_texture = pbr.base_color.texture.as_ref().or(fbx.diffuse_color.texture.as_ref());
        if let Some(t) = base_texture.and_then(|t| self.texture(t, folder, limits, warnings)) {
            pbr_json["baseColorTexture"] = json!({ "index": t });
        }
        let mut out = json!({ "name": material.element.name.to_string(), "pbrMetallicRoughness": pbr_json });
        if opacity < 1.0 {
            out["alphaMode"] = json!("BLEND");
        }
        let normal = pbr.normal_map.texture.as_ref().or(fbx.normal_map.texture.as_ref());
        if let Some(t) = normal.and_then(|t| self.texture(t, folder, limits, warnings)) {
            out["normalTexture"] = json!({ "index": t });
        }
        if let Some(e) = value(&pbr.emission_color) {
            let f = factor(&pbr.emission_factor);
            let emissive = [unit(e.x * f), unit(e.y * f), unit(e.z * f)];
            if emissive.iter().any(|&c| c > 0.0) {
                out["emissiveFactor"] = json!(emissive);
            }
        }
        self.materials.push(out);
        self.material_of.insert(material.element.typed_id, self.materials.len() - 1);
        Some(self.materials.len() - 1)
    }

    /// The glTF texture of `texture`: its embedded image, else the file it names, looked for in
    /// the model's folder (by its relative name, then by its bare file name, since artists'
    /// absolute paths point at their own disks).
    fn texture(
        &mut self,
        texture: &ufbx::Texture,
        folder: &Path,
        limits: &Limits,
        warnings: &mut Vec<String>,
    ) -> Option<usize> {
        let texture =
            if texture.type_ == ufbx::TextureType::File { texture } else { texture.file_textures.first()? };
        if let Some(&t) = self.texture_of.get(&texture.element.typed_id) {
            return t;
        }
        let name = texture.filename.to_string();
        let bytes = if texture.content.size > 0 {
            Ok(texture.content.to_vec())
        } else {
            let bare =
                Path::new(&name.replace('\\', "/")).file_name().map(|f| f.to_string_lossy().into_owned());
            let relative = texture.relative_filename.replace('\\', "/");
            read_uri(&relative, Some(folder), limits).or_else(|e| {
                bare.filter(|b| *b != relative).map_or(Err(e), |b| read_uri(&b, Some(folder), limits))
            })
        };
        let found = match bytes {
            Err(e) => {
                warnings.push(format!("texture {name:?}: {e}; left out"));
                None
            }
            Ok(bytes) => match Image::sniff_mime_type(&bytes) {
                None => {
                    warnings.push(format!("texture {name:?}: not a PNG, JPEG, WebP or KTX2 image; left out"));
                    None
                }
                Some(mime) => {
                    let file_name = Path::new(&name).file_name().map(|f| f.to_string_lossy().into_owned());
                    self.images.push(Image { name: file_name, mime_type: mime.to_owned(), bytes });
                    self.textures.push(json!({ "source": self.images.len() - 1 }));
                    Some(self.textures.len() - 1)
                }
            },
        };
        self.texture_of.insert(texture.element.typed_id, found);
        found
    }
}

/// Every animation stack baked to skinning transforms of `joints` (bind → pose, world): the
/// scene is evaluated at the file's frame rate, subdivided to at least [`MIN_FPS`].
fn bake_stacks(
    scene: &ufbx::Scene,
    joints: &[&ufbx::Node],
    bind: &[Affine3A],
    warnings: &mut Vec<String>,
) -> Vec<Animation> {
    let unbind: Vec<Affine3A> = bind.iter().map(|b| b.inverse()).collect();
    let file_fps = scene.settings.frames_per_second;
    let fps =
        if file_fps.is_finite() && file_fps > 0.0 { file_fps * (MIN_FPS / file_fps).ceil() } else { MIN_FPS };
    let (mut transforms, mut frames_left) = (MAX_BAKED_TRANSFORMS, MAX_BAKED_FRAMES);
    let mut clips = Vec::new();
    for stack in scene.anim_stacks.iter() {
        let name = stack.element.name.to_string();
        let duration = stack.time_end - stack.time_begin;
        if !(duration.is_finite() && duration > 0.0) {
            continue;
        }
        // In f64 first: a hostile frame rate or duration must not wrap the count.
        let wanted = (duration * fps - 1e-6).ceil() + 1.0;
        if !(wanted.is_finite() && wanted >= 2.0) || wanted > frames_left as f64 {
            warnings.push(format!("animation {name:?} skipped: too long to bake"));
            continue;
        }
        let frames = wanted as usize;
        if frames * joints.len() > transforms {
            warnings.push(format!("animation {name:?} skipped: too long to bake"));
            continue;
        }
        (frames_left, transforms) = (frames_left - frames, transforms - frames * joints.len());
        let mut times = Vec::with_capacity(frames);
        let mut poses = Vec::with_capacity(frames);
        for f in 0..frames {
            let t = (f as f64 / fps).min(duration);
            let Ok(evaluated) =
                ufbx::evaluate_scene(scene, &stack.anim, stack.time_begin + t, ufbx::EvaluateOpts::default())
            else {
                break;
            };
            let pose: Vec<Affine3A> = joints
                .iter()
                .zip(&unbind)
                .map(|(n, u)| affine(&evaluated.nodes[n.element.typed_id as usize].node_to_world) * *u)
                .collect();
            times.push(t as f32);
            poses.push(pose);
        }
        let clip = Animation { name, times, poses };
        if clip.poses.len() == frames && clip.fits(joints.len()) {
            clips.push(clip);
        } else {
            warnings.push(format!(
                "animation {:?} skipped: it does not evaluate to finite transforms",
                clip.name
            ));
        }
    }
    clips
}
