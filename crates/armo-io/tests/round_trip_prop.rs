//! Random valid rigs survive GLB and RigNet export → import.

use armo_core::{Influence, Mesh, Model, Rig, Skeleton, Skin, Vec3};
use armo_io::{read_model, write_model};
use proptest::prelude::*;

fn arb_model() -> impl Strategy<Value = Model> {
    (3usize..40, 1usize..12).prop_flat_map(|(vertices, joints)| {
        let coord = -50.0f32..50.0;
        (
            prop::collection::vec((coord.clone(), coord.clone(), coord.clone()), vertices),
            prop::collection::vec(coord.clone(), joints * 3),
            prop::collection::vec(any::<prop::sample::Index>(), joints),
            prop::collection::vec(prop::collection::vec((0..joints as u32, 0.01f32..1.0), 0..6), vertices),
            prop::collection::vec(prop::collection::vec(0..vertices as u32, 3), 1..30),
        )
            .prop_map(move |(ps, js, parents, weights, tris)| {
                let mesh = Mesh::new(
                    ps.into_iter().map(|(x, y, z)| Vec3::new(x, y, z)).collect(),
                    tris.into_iter().map(|t| [t[0], t[1], t[2]]).collect(),
                );
                // Parent of joint j is any earlier joint (or none): always a forest.
                let parents = parents
                    .iter()
                    .enumerate()
                    .map(|(j, ix)| if j == 0 { None } else { Some(ix.index(j + 1)).filter(|&p| p < j) })
                    .collect();
                let skeleton = Skeleton {
                    names: (0..joints).map(|j| format!("j {j}")).collect(),
                    positions: js.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect(),
                    parents,
                };
                let influences = weights
                    .into_iter()
                    .map(|list| {
                        let mut merged: Vec<Influence> = Vec::new();
                        for (joint, weight) in list {
                            if !merged.iter().any(|i| i.joint == joint) {
                                merged.push(Influence { joint, weight });
                            }
                        }
                        armo_core::top_k_of(&merged, 8)
                    })
                    .collect();
                Model { mesh, rig: Some(Rig::new(skeleton, Skin { influences })) }
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn glb_round_trip(model in arb_model()) {
        model.validate().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.glb");
        write_model(&model, &path).unwrap();
        let back = read_model(&path).unwrap();
        let (a, b) = (model.rig.as_ref().unwrap(), back.rig.as_ref().unwrap());
        prop_assert_eq!(&a.skeleton.parents, &b.skeleton.parents);
        for (p, q) in a.skeleton.positions.iter().zip(&b.skeleton.positions) {
            prop_assert!(p.distance(*q) < 1e-3);
        }
        for (p, q) in model.mesh.positions.iter().zip(&back.mesh.positions) {
            prop_assert!(p.distance(*q) < 1e-3);
        }
        let top = a.skin.top_k(4);
        for v in 0..model.mesh.vertex_count() {
            if top.influences[v].is_empty() {
                // Unweighted vertices are bound to one joint on export.
                prop_assert_eq!(b.skin.influences[v].len(), 1);
                continue;
            }
            for j in 0..a.skeleton.len() as u32 {
                prop_assert!((top.weight(v, j) - b.skin.weight(v, j)).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn rignet_round_trip(model in arb_model()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m_rig.txt");
        write_model(&model, &path).unwrap();
        let back = read_model(&path).unwrap();
        let (a, b) = (model.rig.as_ref().unwrap(), back.rig.as_ref().unwrap());
        prop_assert_eq!(&a.skeleton.with_single_root().parents, &b.skeleton.parents);
        prop_assert_eq!(&back.mesh.triangles, &model.mesh.triangles);
        for v in 0..model.mesh.vertex_count() {
            for i in &a.skin.influences[v] {
                prop_assert!((b.skin.weight(v, i.joint) - i.weight).abs() < 1e-4);
            }
        }
    }
}
