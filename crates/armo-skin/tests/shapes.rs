//! Skinning methods on simple shapes, where the right answer is known.

use armo_core::{Mesh, Skeleton, Vec3};
use armo_skin::{GeodesicVoxelBinding, InverseDistance, NearestBone, SkinningMethod};
use armo_testkit::rigged_tube;

fn methods() -> Vec<Box<dyn SkinningMethod>> {
    vec![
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
        // of weight where weights change fastest (at the bend, 128 voxels).
        for r in 0..41 {
            for s in 1..4 {
                let (a, b) = (r * 8 + s, r * 8 + 8 - s);
                for j in 0..3 {
                    let (wa, wb) = (skin.weight(a, j), skin.weight(b, j));
                    assert!(
                        (wa - wb).abs() < 0.05,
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
    let gvb = GeodesicVoxelBinding { resolution: 128, ..Default::default() };
    let skin = gvb.skin(&mesh, &skeleton).unwrap();
    let left_count = left.mesh.vertex_count();
    for v in 0..mesh.vertex_count() {
        let other: f32 = if v < left_count {
            skin.weight(v, 3) + skin.weight(v, 4)
        } else {
            skin.weight(v, 1) + skin.weight(v, 2)
        };
        assert!(other < 1e-3, "vertex {v} takes {other} from the other bar");
    }
    // Straight-line inverse distance does bleed here: the test can tell the two apart.
    let idw = InverseDistance::default().skin(&mesh, &skeleton).unwrap();
    let bleed: f32 = (0..left_count).map(|v| idw.weight(v, 3) + idw.weight(v, 4)).sum();
    assert!(bleed > 1.0);
}
