//! FBX (binary and ASCII) reading through `ufbx`, with the same semantics as glTF: all mesh
//! instances merged in world space (right-handed, Y up, metres), skinned meshes placed in their
//! bind pose by the skin clusters' geometry-to-world matrices, joints at the clusters'
//! bind-to-world translations. The skeleton is every bone node plus every cluster's node; a
//! joint's parent is its nearest ancestor node that is also a joint. Vertices are FBX control
//! points (`ufbx` `vertices`), which is what skin weights index.

use std::collections::HashMap;
use std::path::Path;

use armo_core::{Influence, Mesh, Model, Rig, Skeleton, Skin, Vec3};

use crate::limits::{Limits, read_regular_file};
use crate::{Format, Imported, IoError};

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
            ignore_embedded: true,
            ..Default::default()
        };
        let scene = ufbx::load_memory(&bytes, opts)
            .map_err(|e| IoError::parse(path, "FBX", e.description.to_string()))?;
        check_budget(&scene, limits).map_err(|m| IoError::parse(path, "FBX", m))?;
        Ok(build(&scene))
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

fn translation(m: &ufbx::Matrix) -> Vec3 {
    Vec3::new(m.m03 as f32, m.m13 as f32, m.m23 as f32)
}

fn build(scene: &ufbx::Scene) -> Imported {
    let mut warnings = Vec::new();
    // Joints: bone nodes and cluster nodes, in scene node order.
    let mut bind_of_node: HashMap<u32, Vec3> = HashMap::new();
    for cluster in scene.skin_clusters.iter() {
        if let Some(bone) = &cluster.bone_node {
            bind_of_node.entry(bone.element.typed_id).or_insert_with(|| translation(&cluster.bind_to_world));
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
    let skeleton = Skeleton {
        names: joint_nodes.iter().map(|n| n.element.name.to_string()).collect(),
        positions: joint_nodes
            .iter()
            .map(|n| {
                bind_of_node
                    .get(&n.element.typed_id)
                    .copied()
                    .unwrap_or_else(|| translation(&n.node_to_world))
            })
            .collect(),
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

    let mut mesh = Mesh::default();
    let mut influences: Vec<Vec<Influence>> = Vec::new();
    let mut triangle = vec![0u32; 3 * 64];
    for node in scene.nodes.iter() {
        let Some(fbx_mesh) = &node.mesh else { continue };
        let offset = mesh.positions.len() as u32;
        let skin = fbx_mesh.skin_deformers.first();
        let to_world = skin
            .and_then(|s| s.clusters.first().map(|c| c.geometry_to_world))
            .unwrap_or(node.geometry_to_world);
        for &v in fbx_mesh.vertices.iter() {
            mesh.positions.push(v3(ufbx::transform_position(&to_world, v)));
        }
        for (v, _) in fbx_mesh.vertices.iter().enumerate() {
            let mut list = Vec::new();
            if let Some(skin) = skin
                && let Some(sv) = skin.vertices.get(v)
            {
                let start = sv.weight_begin as usize;
                for w in skin.weights.iter().skip(start).take(sv.num_weights as usize) {
                    let cluster = &skin.clusters[w.cluster_index as usize];
                    let joint =
                        cluster.bone_node.as_ref().and_then(|b| joint_of_node.get(&b.element.typed_id));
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
            }
            influences.push(list);
        }
        for face in fbx_mesh.faces.iter() {
            let needed = 3 * (face.num_indices as usize).saturating_sub(2);
            if needed == 0 {
                continue;
            }
            if triangle.len() < needed {
                triangle.resize(needed, 0);
            }
            let count = fbx_mesh.triangulate_face(&mut triangle, *face) as usize;
            for t in triangle[..3 * count].chunks_exact(3) {
                let corner = |i: u32| fbx_mesh.vertex_indices[i as usize] + offset;
                mesh.triangles.push([corner(t[0]), corner(t[1]), corner(t[2])]);
            }
        }
    }
    if mesh.positions.is_empty() {
        warnings.push("the FBX file holds no mesh".into());
    }
    let rig = (!skeleton.is_empty()).then_some(Rig::new(skeleton, Skin { influences }));
    Imported { model: Model { mesh, rig }, warnings }
}
