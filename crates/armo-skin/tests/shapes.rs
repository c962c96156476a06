//! Skinning methods on simple shapes, where the right answer is known.

use armo_core::{Mesh, Skeleton, Vec3};
use armo_skin::{
    BoneHeat, GeodesicVoxelBinding, InverseDistance, NearestBone, PartAware, RigidParts, SkinningMethod,
    nearest_joint, nearest_joints, owned_segments,
};
use armo_testkit::rigged_tube;

fn methods() -> Vec<Box<dyn SkinningMethod>> {
    vec![
        Box::new(PartAware::default()),
        Box::new(BoneHeat::default()),
        Box::new(GeodesicVoxelBinding { resolution: 128, ..Default::default() }),
        Box::new(InverseDistance::default()),
        Box::new(NearestBone),
    ]
}

/// A tube bent 90° at its middle: up along y to (0,1,0), then along +x, with joints at the
/// base, the bend and the tip.
fn bent_tube() -> (Mesh, Skeleton) {
    let straight = rigged_tube(2.0, 41, 3);
    let mut mesh = straight.mesh.clone();
    for p in &mut mesh.positions {
        if p.y > 1.0 {
            // Past the bend the axis runs along +x and the cross-section turns with it.
            *p = Vec3::new(p.y - 1.0, 1.0 - p.x, p.z);
        }
    }
    let skeleton = Skeleton {
        names: vec!["base".into(), "bend".into(), "tip".into()],
        positions: vec![Vec3::ZERO, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
        parents: vec![None, Some(0), Some(1)],
    };
    (mesh, skeleton)
}

#[test]
fn weights_are_monotone_along_the_axis_and_symmetric() {
    let (mesh, skeleton) = bent_tube();
    for method in methods() {
        let skin = method.skin(&mesh, &skeleton).unwrap();
        skin.validate(mesh.vertex_count(), 3).unwrap();
        assert_eq!(skin.unweighted_count(), 0, "{}", method.name());
        // Along the first segment (rings at y in [0,1)), the base joint's weight never rises.
        let ring = |r: usize| (r * 8..r * 8 + 8).collect::<Vec<_>>();
        let mean_w = |r: usize, j: u32| ring(r).iter().map(|&v| skin.weight(v, j)).sum::<f32>() / 8.0;
        for r in 1..20 {
            assert!(mean_w(r, 0) <= mean_w(r - 1, 0) + 1e-4, "{}: ring {r}", method.name());
        }
        assert!(mean_w(0, 0) > 0.6, "{}: base ring follows the base joint", method.name());
        // Mirror symmetry in z: vertex s and its mirror (8 - s) % 8 in each ring. Voxels put the
        // bone axis on one side of a cell boundary, so GVB is symmetric to about a voxel: 0.05
        // of weight where weights change fastest (at the bend, 128 voxels). The tube's quads are
        // split along one diagonal, which the mirror flips, so bone heat's cotangent weights
        // differ slightly between mirror vertices, and an influence near the 0.05 prune
        // threshold can be kept on one side and dropped on the other: 0.06.
        let tolerance = if ["auto", "bone-heat"].contains(&method.name()) { 0.06 } else { 0.05 };
        for r in 0..41 {
            for s in 1..4 {
                let (a, b) = (r * 8 + s, r * 8 + 8 - s);
                for j in 0..3 {
                    let (wa, wb) = (skin.weight(a, j), skin.weight(b, j));
                    assert!(
                        (wa - wb).abs() < tolerance,
                        "{}: ring {r} side {s} joint {j}: {wa} vs {wb}",
                        method.name()
                    );
                }
            }
        }
    }
}

/// Two parallel bars 0.2 apart (several voxels), each with its own two-joint chain: a
/// geodesic method must not bleed weight from one bar's bones onto the other.
#[test]
fn separate_parts_do_not_bleed() {
    let mut left = rigged_tube(1.0, 11, 2);
    let mut right = rigged_tube(1.0, 11, 2);
    for p in &mut left.mesh.positions {
        p.x -= 0.2;
    }
    for p in &mut right.mesh.positions {
        p.x += 0.2;
    }
    let mut mesh = left.mesh.clone();
    mesh.append(&right.mesh);
    // Chains: 0→1 in the left bar, 2→3 in the right one, joined by a root above both.
    let skeleton = Skeleton {
        names: ["root", "l0", "l1", "r0", "r1"].map(String::from).to_vec(),
        positions: vec![
            Vec3::new(0.0, 1.5, 0.0),
            Vec3::new(-0.2, 0.0, 0.0),
            Vec3::new(-0.2, 1.0, 0.0),
            Vec3::new(0.2, 0.0, 0.0),
            Vec3::new(0.2, 1.0, 0.0),
        ],
        parents: vec![None, Some(0), Some(1), Some(0), Some(3)],
    };
    let left_count = left.mesh.vertex_count();
    let geodesic: [Box<dyn SkinningMethod>; 3] = [
        Box::new(GeodesicVoxelBinding { resolution: 128, ..Default::default() }),
        Box::new(BoneHeat::default()),
        Box::new(PartAware { rigid_parts: RigidParts::Off, ..Default::default() }),
    ];
    for method in geodesic {
        let skin = method.skin(&mesh, &skeleton).unwrap();
        for v in 0..mesh.vertex_count() {
            let other: f32 = if v < left_count {
                skin.weight(v, 3) + skin.weight(v, 4)
            } else {
                skin.weight(v, 1) + skin.weight(v, 2)
            };
            assert!(other < 1e-3, "{}: vertex {v} takes {other} from the other bar", method.name());
        }
    }
    // Straight-line inverse distance does bleed here: the test can tell the two apart.
    let idw = InverseDistance::default().skin(&mesh, &skeleton).unwrap();
    let bleed: f32 = (0..left_count).map(|v| idw.weight(v, 3) + idw.weight(v, 4)).sum();
    assert!(bleed > 1.0);
}

/// A closed box with flat-shaded, split vertices (4 per face), as game exports have.
fn cuboid(center: Vec3, half: Vec3) -> Mesh {
    let mut mesh = Mesh::default();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
            let (u, v) = (
                Vec3::from_array(std::array::from_fn(|i| (i == (axis + 1) % 3) as u8 as f32)),
                Vec3::from_array(std::array::from_fn(|i| (i == (axis + 2) % 3) as u8 as f32)),
            );
            let base = mesh.positions.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                mesh.positions.push(center + (n + u * a + v * b) * half);
            }
            let quad = if sign > 0.0 { [[0, 1, 2], [0, 2, 3]] } else { [[0, 2, 1], [0, 3, 2]] };
            mesh.triangles.extend(quad.map(|t| t.map(|i| base + i)));
        }
    }
    mesh
}

/// A box-built creature: a torso box along x around the hips → chest bone, and a separate leg
/// box overlapping it, around the leg bone.
fn box_creature() -> (Mesh, usize, Skeleton) {
    let mut mesh = cuboid(Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 0.25, 0.25));
    let torso = mesh.vertex_count();
    mesh.append(&cuboid(Vec3::new(-0.8, 0.5, 0.0), Vec3::new(0.15, 0.5, 0.15)));
    let skeleton = Skeleton {
        names: ["hips", "chest", "leg", "foot"].map(String::from).to_vec(),
        positions: vec![
            Vec3::new(-0.8, 1.0, 0.0),
            Vec3::new(0.8, 1.0, 0.0),
            Vec3::new(-0.8, 0.9, 0.0),
            Vec3::new(-0.8, 0.05, 0.0),
        ],
        parents: vec![None, Some(0), Some(0), Some(2)],
    };
    (mesh, torso, skeleton)
}

#[test]
fn auto_binds_box_parts_rigidly_to_their_bone() {
    let (mesh, torso, skeleton) = box_creature();
    let skin = PartAware::default().skin(&mesh, &skeleton).unwrap();
    skin.validate(mesh.vertex_count(), skeleton.len()).unwrap();
    for (v, list) in skin.influences.iter().enumerate() {
        let expected = if v < torso { 0 } else { 2 };
        assert_eq!(list.len(), 1, "vertex {v}: {list:?}");
        assert_eq!((list[0].joint, list[0].weight), (expected, 1.0), "vertex {v}");
    }
    // With rigid parts off the same boxes bend: the test can tell the two apart.
    let smooth =
        PartAware { rigid_parts: RigidParts::Off, ..Default::default() }.skin(&mesh, &skeleton).unwrap();
    assert!(smooth.influences.iter().any(|l| l.len() > 1));
}

#[test]
fn a_part_that_sees_no_bone_still_gets_weights() {
    // The chain lies inside a closed box; a second box beside it is hidden from every bone by
    // the first box's walls (Blender's bone heat leaves such a part unweighted).
    let mut mesh = cuboid(Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.2, 0.6, 0.2));
    let inner = mesh.vertex_count();
    mesh.append(&cuboid(Vec3::new(0.6, 0.9, 0.0), Vec3::new(0.1, 0.1, 0.1)));
    let skeleton = Skeleton {
        names: ["base", "middle", "top"].map(String::from).to_vec(),
        positions: vec![Vec3::ZERO, Vec3::new(0.0, 0.5, 0.0), Vec3::new(0.0, 1.0, 0.0)],
        parents: vec![None, Some(0), Some(1)],
    };
    for method in [Box::new(BoneHeat::default()) as Box<dyn SkinningMethod>, Box::new(PartAware::default())] {
        let skin = method.skin(&mesh, &skeleton).unwrap();
        skin.validate(mesh.vertex_count(), skeleton.len()).unwrap();
        assert_eq!(skin.unweighted_count(), 0, "{}", method.name());
        assert!(skin.max_influences() <= 4);
        // The hidden box sits beside the upper bone, so that bone's joint drives it.
        for v in inner..mesh.vertex_count() {
            assert!(skin.weight(v, 1) > 0.5, "{}: vertex {v}: {:?}", method.name(), skin.influences[v]);
        }
    }
}

/// The joints nearest many points at once (measured over columns of points, in chunks) are
/// those nearest each point alone, ties to the lowest joint included.
#[test]
fn nearest_joints_of_many_points_are_each_points_nearest_joint() {
    let (mesh, skeleton) = bent_tube();
    let segments = owned_segments(&skeleton);
    // More points than one chunk, and points exactly between two joints' bones.
    let mut points: Vec<Vec3> = (0..9000)
        .map(|i| {
            let f = i as f32;
            Vec3::new((f * 0.013).sin() * 1.4, (f * 0.007).cos() * 1.3 + 0.6, (f * 0.011).sin() * 0.3)
        })
        .collect();
    points.extend(mesh.positions.iter().copied());
    points.push(skeleton.positions[1]);
    let each: Vec<u32> = points.iter().map(|&p| nearest_joint(p, &segments)).collect();
    assert_eq!(nearest_joints(&points, &segments), each);
}
