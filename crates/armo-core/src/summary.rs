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
    pub warnings: Vec<String>,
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
        warnings,
    }
}
