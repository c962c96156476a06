//! Plain facts about a model, as `armo inspect` prints them.

use serde::Serialize;

use crate::Model;

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub vertices: usize,
    pub triangles: usize,
    /// Connected parts after welding vertices at identical positions (seams do not split parts).
    pub components: usize,
    pub bbox_min: [f32; 3],
    pub bbox_max: [f32; 3],
    pub joints: usize,
    pub roots: Vec<String>,
    pub depth: usize,
    pub max_influences: usize,
    pub unweighted_vertices: usize,
    /// Joints that no vertex depends on (helpers, IK targets, end sites).
    pub non_influencing_joints: usize,
    /// Material names (`material K` for unnamed ones), in the file's order.
    pub materials: Vec<String>,
    pub textures: usize,
    /// Images with their MIME type and size in bytes.
    pub images: Vec<(String, usize)>,
    /// Texture coordinate sets per vertex.
    pub uv_sets: usize,
    pub vertex_colors: bool,
    /// Primitives (runs of triangles with one material).
    pub groups: usize,
    pub animations: Vec<ClipSummary>,
    pub warnings: Vec<String>,
}

/// One animation clip: its name, length, how many frames it was baked to, and how many joints
/// it moves (its channels, counted per joint).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ClipSummary {
    pub name: String,
    pub seconds: f32,
    pub frames: usize,
    pub moving_joints: usize,
}

pub fn summarize(model: &Model) -> Summary {
    let mesh = &model.mesh;
    let (lo, hi) = mesh.bounds().unwrap_or_default();
    let mut warnings = Vec::new();
    let (joints, roots, depth, max_influences, unweighted, non_influencing) = match &model.rig {
        None => (0, Vec::new(), 0, 0, 0, 0),
        Some(rig) => {
            let s = &rig.skeleton;
            let roots: Vec<String> = s.roots().iter().map(|&r| s.names[r].clone()).collect();
            let unused = rig.skin.joints_used(s.len()).iter().filter(|u| !**u).count();
            let unweighted = rig.skin.unweighted_count();
            if roots.len() > 1 {
                warnings.push(format!("{} root joints (a forest, not one tree)", roots.len()));
            }
            if unweighted > 0 {
                warnings.push(format!("{unweighted} vertices have no skin weight"));
            }
            if unused > 0 {
                warnings.push(format!("{unused} joints influence no vertex"));
            }
            (s.len(), roots, s.depth(), rig.skin.max_influences(), unweighted, unused)
        }
    };
    if mesh.triangles.is_empty() {
        warnings.push("the mesh has no triangles".into());
    }
    let looks = mesh.appearance.as_deref();
    Summary {
        vertices: mesh.vertex_count(),
        triangles: mesh.triangles.len(),
        components: crate::Welded::new(mesh).part_count,
        bbox_min: lo.to_array(),
        bbox_max: hi.to_array(),
        joints,
        roots,
        depth,
        max_influences,
        unweighted_vertices: unweighted,
        non_influencing_joints: non_influencing,
        materials: looks.map_or_else(Vec::new, |a| {
            a.materials
                .iter()
                .enumerate()
                .map(|(k, material)| {
                    material
                        .get("name")
                        .and_then(|n| n.as_str())
                        .map_or_else(|| format!("material {k}"), str::to_owned)
                })
                .collect()
        }),
        textures: looks.map_or(0, |a| a.textures.len()),
        images: looks.map_or_else(Vec::new, |a| {
            a.images.iter().map(|i| (i.mime_type.clone(), i.bytes.len())).collect()
        }),
        uv_sets: mesh.uvs.len(),
        vertex_colors: mesh.colors.is_some(),
        groups: mesh.groups_or_whole().len(),
        animations: model.rig.as_ref().map_or_else(Vec::new, |r| {
            r.animations
                .iter()
                .map(|a| ClipSummary {
                    name: a.name.clone(),
                    seconds: a.duration(),
                    frames: a.times.len(),
                    moving_joints: a.moving_joints(),
                })
                .collect()
        }),
        warnings,
    }
}
