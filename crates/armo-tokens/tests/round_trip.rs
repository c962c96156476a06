//! Property tests: tokenise → detokenise keeps every joint within half a bin and the tree intact.

use armo_core::{Skeleton, Vec3};
use armo_tokens::{Ordering, Quantizer, Strictness, Vocab, detokenize, joint_order, tokenize};
use proptest::prelude::*;

/// A tree on `positions`: joint j > 0 hangs from an earlier joint picked by `parents[j]`.
fn tree(positions: Vec<Vec3>, parents: &[prop::sample::Index]) -> Skeleton {
    Skeleton {
        names: (0..positions.len()).map(|i| format!("j{i}")).collect(),
        parents: parents.iter().enumerate().map(|(j, ix)| (j > 0).then(|| ix.index(j))).collect(),
        positions,
    }
}

/// The bin cells the joints of `s` fall in.
fn occupied_cells(s: &Skeleton, q: Quantizer) -> std::collections::HashSet<[u32; 3]> {
    s.positions.iter().map(|p| p.to_array().map(|x| q.encode(x))).collect()
}

fn arb_skeleton() -> impl Strategy<Value = Skeleton> {
    (2usize..60).prop_flat_map(|n| {
        (
            prop::collection::vec(prop::array::uniform3(-1.0f32..1.0), n),
            prop::collection::vec(any::<prop::sample::Index>(), n),
        )
            .prop_map(|(points, parents)| tree(points.into_iter().map(Vec3::from_array).collect(), &parents))
            // Two joints in one bin cell cannot be told apart by any tokenisation.
            .prop_filter("distinct bins", |s| occupied_cells(s, Quantizer::default()).len() == s.len())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn round_trip_within_half_a_bin(s in arb_skeleton(), which in 0..3usize) {
        let ordering = [Ordering::DepthFirst, Ordering::BreadthFirst, Ordering::Spatial][which];
        let q = Quantizer::default();
        let tokens = tokenize(&s, ordering, q);
        prop_assert_eq!(tokens.len(), 6 * s.len());
        let back = detokenize(&tokens, Vocab::default(), q, Strictness::Reject).unwrap();
        let order = joint_order(&s, ordering, q);
        prop_assert_eq!(back.skeleton.len(), s.len());
        let mut new_of = vec![0; s.len()];
        for (k, &j) in order.iter().enumerate() {
            new_of[j] = k;
        }
        for (k, &j) in order.iter().enumerate() {
            let err = (back.skeleton.positions[k] - s.positions[j]).abs().max_element();
            prop_assert!(err <= q.half_bin() + 1e-6, "joint moved {}", err);
            prop_assert_eq!(back.skeleton.parents[k], s.parents[j].map(|p| new_of[p]));
        }
    }
}

/// Skeletons whose joints often share a bin cell: points on a coarse grid.
fn crowded_skeleton() -> impl Strategy<Value = Skeleton> {
    (2usize..40).prop_flat_map(|n| {
        (
            prop::collection::vec(prop::array::uniform3(-3i32..3), n),
            prop::collection::vec(any::<prop::sample::Index>(), n),
        )
            .prop_map(|(cells, parents)| {
                let positions = cells.iter().map(|c| Vec3::from_array(c.map(|x| x as f32 * 0.3 + 0.001)));
                tree(positions.collect(), &parents)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Joints sharing a cell become one joint: the sequence needs no repair, holds one joint per
    /// occupied cell, and every original joint is within half a bin of a decoded one.
    #[test]
    fn shared_cells_merge_into_one_joint(s in crowded_skeleton(), which in 0..3usize) {
        let ordering = [Ordering::DepthFirst, Ordering::BreadthFirst, Ordering::Spatial][which];
        let q = Quantizer::default();
        let cells = occupied_cells(&s, q);
        let tokens = tokenize(&s, ordering, q);
        let back = detokenize(&tokens, Vocab::default(), q, Strictness::Reject).unwrap();
        prop_assert_eq!(back.skeleton.len(), cells.len());
        back.skeleton.validate().unwrap();
        for p in &s.positions {
            let nearest = back.skeleton.positions.iter().map(|b| (*b - *p).abs().max_element()).fold(f32::MAX, f32::min);
            prop_assert!(nearest <= q.half_bin() + 1e-6);
        }
    }
}
