//! Sparse rigs like the real ones (issue #14): real game rigs have a median of 11 joints where
//! the builders make 26 (one joint per leg, short tails, no fingers on most characters). A rig is
//! thinned to a joint count drawn around the real median of its category by dropping, one at a
//! time, the joint that moves the least volume (its parts pass to the nearest kept ancestor, so
//! what it moved now moves with that one), mirrored pairs together, so rigs stay symmetric (and
//! a pair's importance is drawn once, shared).
//! Branching joints stay until their branches are gone. Now and then a helper joint that
//! moves nothing is added (a floor-level master root, or an IK target under the root).

use armo_core::Vec3;
use rand::RngExt;
use rand::rngs::StdRng;
use rand_distr::{Distribution, LogNormal};

use crate::blueprint::kept_ancestor;
use crate::categories::drop_joints;
use crate::{Blueprint, Category};

/// Median joint count of the shared real rigged models per category (docs/RESULTS.md,
/// "Procedural generator"); the targets are drawn log-normally around these.
fn real_median_joints(category: Category) -> f32 {
    match category {
        Category::ComplexCharacter => 43.0,
        Category::SimpleCharacter => 8.0,
        Category::Animal => 8.0,
        Category::Marine => 6.0,
        Category::Bird => 10.0,
        Category::Insect => 27.0,
        Category::Plant => 13.0,
        Category::Other => 21.0,
    }
}

/// Spread of the target count (log scale): real categories span about 2 to 60 joints.
const TARGET_SIGMA: f32 = 0.6;

/// How much more a chain's first joint weighs than the joints after it.
const CHAIN_START_WEIGHT: f32 = 20.0;

/// Fewest joints a sparse rig keeps, and fewest that move vertices: one bone.
const MIN_JOINTS: usize = 2;

/// Share of sparse rigs that keep their end joints (leaves that own no part).
const END_JOINT_PROBABILITY: f64 = 0.15;

/// Share of sparse rigs given a helper joint.
const HELPER_PROBABILITY: f64 = 0.1;

pub(crate) fn thin_like_real(b: &mut Blueprint, category: Category, rng: &mut StdRng) {
    let median = real_median_joints(category);
    let target = LogNormal::new(median.ln(), TARGET_SIGMA).expect("finite parameters").sample(rng);
    let target = (target.round() as usize).max(MIN_JOINTS);
    // Each joint's importance is scaled by a random factor drawn once, so samples differ in
    // which minor joints survive (a tail here, ears there).
    let mut taste: Vec<f32> = (0..b.len()).map(|_| rng.random_range(0.5..2.0)).collect();
    let mirror = mirror_pairs(b);
    for j in 0..b.len() {
        if let Some(m) = mirror[j].filter(|&m| m > j) {
            taste[m] = taste[j];
        }
    }
    let mut keep = vec![true; b.len()];
    // Most exporters write no end joints (leaves that move nothing); a few do.
    if !rng.random_bool(END_JOINT_PROBABILITY) {
        let owners: Vec<bool> = (0..b.len()).map(|j| b.parts.iter().any(|p| p.owner == j)).collect();
        for j in 0..b.len() {
            let leaf = !b.parents.contains(&Some(j));
            if leaf
                && !owners[j]
                && b.parents[j].is_some()
                && keep.iter().filter(|k| **k).count() > MIN_JOINTS
            {
                keep[j] = false;
            }
        }
    }
    while keep.iter().filter(|k| **k).count() > target {
        let Some(drop) = cheapest(b, &keep, &taste) else { break };
        let partner = mirror[drop].filter(|&p| keep[p]);
        let mut after = keep.clone();
        after[drop] = false;
        if let Some(p) = partner {
            after[p] = false;
        }
        // A joint that owns no part (a snake's root) moves nothing, so the count that must stay
        // is of joints that move vertices (never more than the joints kept).
        if moving_joints(b, &after) < MIN_JOINTS {
            break;
        }
        keep = after;
    }
    drop_joints(b, &keep);
    if rng.random_bool(HELPER_PROBABILITY) {
        add_helper(b, rng);
    }
}

/// How many kept joints would move vertices: those that own a part or inherit one from a
/// dropped joint below them.
fn moving_joints(b: &Blueprint, keep: &[bool]) -> usize {
    let mut moves = vec![false; b.len()];
    for part in &b.parts {
        moves[kept_ancestor(&b.parents, keep, part.owner)] = true;
    }
    moves.iter().filter(|m| **m).count()
}

/// The kept, non-root joint with at most one kept child that moves the least volume (its own
/// parts and those of dropped joints below it), weighted by `taste` and by whether it starts
/// a chain.
fn cheapest(b: &Blueprint, keep: &[bool], taste: &[f32]) -> Option<usize> {
    let n = b.len();
    let kept_at = |j: usize| kept_ancestor(&b.parents, keep, j);
    let mut volume = vec![0.0f32; n];
    for part in &b.parts {
        volume[kept_at(part.owner)] += part.shape.volume();
    }
    let mut kept_children = vec![0usize; n];
    for j in (0..n).filter(|&j| keep[j]) {
        if let Some(p) = b.parents[j] {
            kept_children[kept_at(p)] += 1;
        }
    }
    // A chain's first joint (a leg's hip, a tail's base) is what a sparse real rig keeps of the
    // chain, so the rest of the chain goes first.
    let cost = |j: usize| {
        let first = b.parents[j].is_some_and(|p| kept_children[kept_at(p)] >= 2 || b.parents[p].is_none());
        volume[j] * taste[j] * if first { CHAIN_START_WEIGHT } else { 1.0 }
    };
    (0..n)
        .filter(|&j| keep[j] && b.parents[j].is_some() && kept_children[j] <= 1)
        .min_by(|&i, &j| cost(i).total_cmp(&cost(j)))
}

/// For each joint, its mirror image in the builder's tree, if any: builders place a mirrored pair
/// of chains (legs, arms, ears, wings) at mirrored offsets from the same parent, so two chains
/// starting at the same branching joint whose first joints mirror each other across that
/// joint's x plane are partners, joint by joint along the chain.
fn mirror_pairs(b: &Blueprint) -> Vec<Option<usize>> {
    let n = b.len();
    let children = b.skeleton().children();
    let mut pairs = vec![None; n];
    for q in 0..n {
        let centre = b.positions[q];
        for (i, &s) in children[q].iter().enumerate() {
            let p = b.positions[s];
            let image = Vec3::new(2.0 * centre.x - p.x, p.y, p.z);
            let tolerance = 0.05 * p.distance(centre).max(1e-3);
            if (p.x - centre.x).abs() < tolerance {
                continue;
            }
            let Some(&t) = children[q][i + 1..].iter().find(|&&t| b.positions[t].distance(image) < tolerance)
            else {
                continue;
            };
            // Walk both chains while each continues with one child.
            let (mut a, mut c) = (s, t);
            loop {
                pairs[a] = Some(c);
                pairs[c] = Some(a);
                match (&children[a][..], &children[c][..]) {
                    ([x], [y]) => (a, c) = (*x, *y),
                    _ => break,
                }
            }
        }
    }
    pairs
}

/// A joint that owns no part, so no vertex is weighted to it: a master root on the floor below
/// the old root, or an IK target at an extremity, parented to the root.
fn add_helper(b: &mut Blueprint, rng: &mut StdRng) {
    let Some(root) = b.parents.iter().position(Option::is_none) else { return };
    if rng.random_bool(0.5) {
        let floor = b.parts.iter().map(|p| p.shape.bounds().0.y).fold(f32::INFINITY, f32::min);
        let at = b.positions[root];
        let master = Vec3::new(at.x, if floor.is_finite() { floor } else { at.y }, at.z);
        // Prepend it, so that parents still come first.
        b.names.insert(0, "master".into());
        b.positions.insert(0, master);
        b.parents.insert(0, None);
        for parent in b.parents.iter_mut().skip(1) {
            *parent = Some(parent.map_or(0, |p| p + 1));
        }
        for part in &mut b.parts {
            part.owner += 1;
        }
    } else {
        let leaves: Vec<usize> =
            (0..b.len()).filter(|&j| !b.parents.contains(&Some(j)) && j != root).collect();
        if leaves.is_empty() {
            return;
        }
        let at = b.positions[leaves[rng.random_range(0..leaves.len())]];
        b.joint("ik_target", at, Some(root));
    }
}
