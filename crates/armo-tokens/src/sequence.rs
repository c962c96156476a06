use armo_core::{Skeleton, Vec3};
use thiserror::Error;

use crate::{Quantizer, TOKENS_PER_JOINT, Vocab};

/// The order joints are written in; every order puts parents before children.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Ordering {
    /// Depth-first from the root; siblings by ascending quantised (y, x, z), so the order
    /// depends only on the geometry, not on the file's joint numbering.
    #[default]
    DepthFirst,
    /// Breadth-first from the root, siblings as above.
    BreadthFirst,
    /// Among joints whose parent is already written, the lowest quantised (y, x, z) first.
    Spatial,
}

/// Joint indices in `ordering`, for a single-rooted valid skeleton in model space.
pub fn joint_order(skeleton: &Skeleton, ordering: Ordering, q: Quantizer) -> Vec<usize> {
    let key = |j: usize| {
        let p = skeleton.positions[j];
        (q.encode(p.y), q.encode(p.x), q.encode(p.z), j)
    };
    let mut children = skeleton.children();
    for list in &mut children {
        list.sort_by_key(|&c| key(c));
    }
    let mut roots = skeleton.roots();
    roots.sort_by_key(|&r| key(r));
    let mut order = Vec::with_capacity(skeleton.len());
    match ordering {
        Ordering::DepthFirst => {
            let mut stack: Vec<usize> = roots.into_iter().rev().collect();
            while let Some(j) = stack.pop() {
                order.push(j);
                stack.extend(children[j].iter().rev());
            }
        }
        Ordering::BreadthFirst => {
            let mut queue: std::collections::VecDeque<usize> = roots.into();
            while let Some(j) = queue.pop_front() {
                order.push(j);
                queue.extend(&children[j]);
            }
        }
        Ordering::Spatial => {
            let mut ready: std::collections::BTreeSet<_> = roots.iter().map(|&r| key(r)).collect();
            while let Some(k) = ready.pop_first() {
                order.push(k.3);
                ready.extend(children[k.3].iter().map(|&c| key(c)));
            }
        }
    }
    order
}

/// `skeleton` with the joints that share a quantised cell merged into the first of them in
/// depth-first order, their children re-pointed to it. The token language cannot tell such
/// joints apart (the detokeniser drops a repeated joint), and docs/protocol §2 merges joints this close
/// before any metric; real rigs have them (twist bones, several bones from one point).
pub fn merge_shared_cells(skeleton: &Skeleton, q: Quantizer) -> Skeleton {
    let cell = |j: usize| skeleton.positions[j].to_array().map(|x| q.encode(x));
    let mut first_of: std::collections::HashMap<[u32; 3], usize> = Default::default();
    // Old joint → index of the joint it became; parents come first in the order.
    let mut kept = vec![usize::MAX; skeleton.len()];
    let mut merged = Skeleton::default();
    for j in joint_order(skeleton, Ordering::DepthFirst, q) {
        if let Some(&k) = first_of.get(&cell(j)) {
            kept[j] = k;
            continue;
        }
        kept[j] = merged.len();
        first_of.insert(cell(j), kept[j]);
        merged.names.push(skeleton.names[j].clone());
        merged.positions.push(skeleton.positions[j]);
        merged.parents.push(skeleton.parents[j].map(|p| kept[p]));
    }
    merged
}

/// Coordinate tokens `[P1,J1,…,Pk,Jk]` of a single-rooted skeleton in model space (call
/// [`Skeleton::with_single_root`] first for a forest; extra roots would be written as their own
/// parents), after [`merge_shared_cells`]. No BOS/EOS: the model adds them.
pub fn tokenize(skeleton: &Skeleton, ordering: Ordering, q: Quantizer) -> Vec<u32> {
    let skeleton = &merge_shared_cells(skeleton, q);
    let mut tokens = Vec::with_capacity(skeleton.len() * TOKENS_PER_JOINT);
    for j in joint_order(skeleton, ordering, q) {
        let parent = skeleton.parents[j].map_or(skeleton.positions[j], |p| skeleton.positions[p]);
        for p in [parent, skeleton.positions[j]] {
            tokens.extend(p.to_array().map(|x| q.encode(x)));
        }
    }
    tokens
}

/// What to do with a malformed sequence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Strictness {
    /// Fix what can be fixed and say so in [`Detokenized::repairs`].
    #[default]
    Repair,
    /// Reject any sequence that needs a repair.
    Reject,
}

#[derive(Debug, Error, PartialEq)]
pub enum DetokenizeError {
    #[error("the sequence holds no complete joint")]
    Empty,
    #[error("token {token} at position {position} is not a coordinate")]
    NotCoordinate { position: usize, token: u32 },
    #[error("needs repair: {0}")]
    NeedsRepair(String),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Detokenized {
    pub skeleton: Skeleton,
    /// One line per repair made (empty for a well-formed sequence).
    pub repairs: Vec<String>,
}

/// Turns tokens back into a skeleton, as the paper says: each parent triple is snapped to its
/// nearest joint. A leading BOS is skipped, decoding stops at EOS, PAD is ignored.
///
/// Because parents come before children, joint `i`'s parent is searched among joints `0..i`;
/// that makes cycles impossible. Repairs: a trailing partial joint is dropped; a first joint
/// whose parent triple is not itself is still the root; a parent triple that matches no earlier
/// joint exactly (more than one bin away) is snapped to the nearest earlier one; a joint
/// repeating an earlier joint's position is dropped (its children snap to the earlier one).
pub fn detokenize(
    tokens: &[u32],
    vocab: Vocab,
    q: Quantizer,
    strictness: Strictness,
) -> Result<Detokenized, DetokenizeError> {
    let mut repairs = Vec::new();
    let mut coords = Vec::new();
    for (position, &token) in tokens.iter().enumerate() {
        if token == vocab.eos() {
            break;
        }
        if token == vocab.pad() || (position == 0 && token == vocab.bos()) {
            continue;
        }
        if !vocab.is_coordinate(token) {
            return Err(DetokenizeError::NotCoordinate { position, token });
        }
        coords.push(q.decode(token));
    }
    if coords.len() % TOKENS_PER_JOINT != 0 {
        repairs
            .push(format!("dropped {} tokens of an incomplete last joint", coords.len() % TOKENS_PER_JOINT));
    }
    let pairs: Vec<(Vec3, Vec3)> = coords
        .chunks_exact(TOKENS_PER_JOINT)
        .map(|c| (Vec3::new(c[0], c[1], c[2]), Vec3::new(c[3], c[4], c[5])))
        .collect();
    if pairs.is_empty() {
        return Err(DetokenizeError::Empty);
    }
    let exact = 2.0 * q.half_bin() * 3f32.sqrt() + 1e-6;
    let mut skeleton = Skeleton::default();
    for (i, &(parent, joint)) in pairs.iter().enumerate() {
        if i == 0 {
            if parent.distance(joint) > exact {
                repairs.push("the first joint's parent is not itself; it is the root anyway".into());
            }
            skeleton.positions.push(joint);
            skeleton.parents.push(None);
            skeleton.names.push("joint0".into());
            continue;
        }
        if skeleton.positions.iter().any(|p| p.distance(joint) < 1e-6) {
            repairs.push(format!("joint {i} repeats an earlier joint's position; dropped"));
            continue;
        }
        let (nearest, distance) = skeleton
            .positions
            .iter()
            .enumerate()
            .map(|(k, p)| (k, p.distance(parent)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("the root exists");
        if distance > exact {
            repairs
                .push(format!("joint {i}'s parent matches no earlier joint ({distance:.4} away); snapped"));
        }
        skeleton.names.push(format!("joint{}", skeleton.len()));
        skeleton.positions.push(joint);
        skeleton.parents.push(Some(nearest));
    }
    if strictness == Strictness::Reject && !repairs.is_empty() {
        return Err(DetokenizeError::NeedsRepair(repairs.join("; ")));
    }
    Ok(Detokenized { skeleton, repairs })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skeleton(points: &[[f32; 3]], parents: &[Option<usize>]) -> Skeleton {
        Skeleton {
            names: (0..points.len()).map(|i| format!("j{i}")).collect(),
            positions: points.iter().map(|p| Vec3::from_array(*p)).collect(),
            parents: parents.to_vec(),
        }
    }

    #[test]
    fn hand_written_sequence() {
        // Root at origin, child up, grandchild right of the child.
        let s = skeleton(&[[0.0, 0.0, 0.0], [0.0, 0.5, 0.0], [0.5, 0.5, 0.0]], &[None, Some(0), Some(1)]);
        let t = tokenize(&s, Ordering::DepthFirst, Quantizer::default());
        assert_eq!(
            t,
            vec![128, 128, 128, 128, 128, 128, 128, 128, 128, 128, 192, 128, 128, 192, 128, 192, 192, 128]
        );
        let back = detokenize(&t, Vocab::default(), Quantizer::default(), Strictness::Reject).unwrap();
        assert_eq!(back.skeleton.parents, vec![None, Some(0), Some(1)]);
    }

    #[test]
    fn orderings_put_parents_first() {
        // Root 0 with children 1 (high) and 2 (low); 3 below 1.
        let s = skeleton(
            &[[0.0, 0.0, 0.0], [0.0, 0.8, 0.0], [0.0, -0.8, 0.0], [0.1, 0.5, 0.0]],
            &[None, Some(0), Some(0), Some(1)],
        );
        let q = Quantizer::default();
        assert_eq!(joint_order(&s, Ordering::DepthFirst, q), vec![0, 2, 1, 3]);
        assert_eq!(joint_order(&s, Ordering::BreadthFirst, q), vec![0, 2, 1, 3]);
        assert_eq!(joint_order(&s, Ordering::Spatial, q), vec![0, 2, 1, 3]);
        let s2 = skeleton(
            &[[0.0, 0.0, 0.0], [0.0, 0.8, 0.0], [0.0, 0.9, 0.0], [0.1, 0.5, 0.0]],
            &[None, Some(0), Some(0), Some(1)],
        );
        assert_eq!(joint_order(&s2, Ordering::DepthFirst, q), vec![0, 1, 3, 2]);
        assert_eq!(joint_order(&s2, Ordering::BreadthFirst, q), vec![0, 1, 2, 3]);
        assert_eq!(joint_order(&s2, Ordering::Spatial, q), vec![0, 1, 3, 2]);
    }

    #[test]
    fn malformed_sequences_are_repaired_or_rejected() {
        let v = Vocab::default();
        let q = Quantizer::default();
        assert_eq!(detokenize(&[], v, q, Strictness::Repair), Err(DetokenizeError::Empty));
        assert_eq!(detokenize(&[v.bos(), v.eos()], v, q, Strictness::Repair), Err(DetokenizeError::Empty));
        assert!(matches!(
            detokenize(&[1, 2, v.bos()], v, q, Strictness::Repair),
            Err(DetokenizeError::NotCoordinate { .. })
        ));
        // Root, then a joint whose parent triple is far from every earlier joint, then junk.
        let t = [128, 128, 128, 128, 128, 128, 10, 10, 10, 200, 200, 200, 5, 5];
        let fixed = detokenize(&t, v, q, Strictness::Repair).unwrap();
        assert_eq!(fixed.skeleton.parents, vec![None, Some(0)]);
        assert_eq!(fixed.repairs.len(), 2, "{:?}", fixed.repairs);
        assert!(matches!(detokenize(&t, v, q, Strictness::Reject), Err(DetokenizeError::NeedsRepair(_))));
        // A parent pointing at a later joint cannot form a cycle: it snaps to an earlier one.
        let t = [128, 128, 128, 128, 128, 128, 200, 200, 200, 100, 100, 100, 100, 100, 100, 200, 200, 200];
        let fixed = detokenize(&t, v, q, Strictness::Repair).unwrap();
        fixed.skeleton.validate().unwrap();
        assert_eq!(fixed.skeleton.parents, vec![None, Some(0), Some(1)]);
    }
}
