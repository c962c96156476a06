//! One builder per category. Conventions: y up, the creature faces +z, sizes in model units with
//! the creature about 2 across. Every builder draws proportions, part thicknesses and the rest
//! pose at random, so no two samples share a layout.

use rand::RngExt;
use rand::rngs::StdRng;

use crate::blueprint::kept_ancestor;
use crate::{Blueprint, Category, RigDensity, SynthConfig};

mod animal;
mod bird;
mod character;
mod insect;
mod marine;
mod other;
mod parts;
mod plant;

use animal::{quadruped, reptile, snake};
use bird::bird;
use character::humanoid;
use insect::insect;
use marine::{crab, fish, octopus, ray};
use other::{chain, lamp, robot_arm, tentacle_monster};
use plant::{flower, tree, vine};

/// Builds a blueprint of `category` with the config's rig density; returns what kind of thing
/// it is.
pub(crate) fn build(category: Category, rng: &mut StdRng, config: &SynthConfig) -> (&'static str, Blueprint) {
    let max_joints = config.max_joints;
    let mut b = Blueprint { blend: rng.random_range(0.025..0.05), ..Default::default() };
    let kind = match category {
        Category::ComplexCharacter => humanoid(&mut b, rng, true),
        Category::SimpleCharacter => humanoid(&mut b, rng, false),
        Category::Animal => match rng.random_range(0..10) {
            0..6 => quadruped(&mut b, rng),
            6..8 => reptile(&mut b, rng),
            _ => snake(&mut b, rng),
        },
        Category::Marine => match rng.random_range(0..4) {
            0 => fish(&mut b, rng),
            1 => octopus(&mut b, rng),
            2 => crab(&mut b, rng),
            _ => ray(&mut b, rng),
        },
        Category::Bird => bird(&mut b, rng),
        Category::Insect => insect(&mut b, rng),
        Category::Plant => match rng.random_range(0..3) {
            0 => flower(&mut b, rng),
            1 => vine(&mut b, rng),
            _ => tree(&mut b, rng, max_joints),
        },
        // The real "other" models are half monsters (winged demons, ghosts with hands): sparse,
        // real-like data has humanoid monsters there too; dense data keeps its four kinds.
        Category::Other => match rng.random_range(0..if config.rigs == RigDensity::Sparse { 8 } else { 4 }) {
            0 => robot_arm(&mut b, rng),
            1 => lamp(&mut b, rng),
            2 => chain(&mut b, rng),
            3 => tentacle_monster(&mut b, rng),
            _ => {
                let fingers = rng.random_bool(0.5);
                humanoid(&mut b, rng, fingers);
                "monster"
            }
        },
    };
    match config.rigs {
        RigDensity::Dense => thin_at_random(&mut b, rng),
        RigDensity::Sparse => crate::sparse::thin_like_real(&mut b, category, rng),
    }
    truncate(&mut b, max_joints);
    (kind, b)
}

/// Dense rigs vary as real assets do: some skip minor joints (one bone then spans two segments).
/// Finger joints stay, so complex characters keep their 3-joint fingers.
fn thin_at_random(b: &mut Blueprint, rng: &mut StdRng) {
    let drop = [0.0, 0.0, 0.15, 0.3][rng.random_range(0..4)];
    let keep: Vec<bool> = (0..b.len())
        .map(|j| b.parents[j].is_none() || b.names[j].contains("finger") || !rng.random_bool(drop))
        .collect();
    // Small rigs keep all their joints: a skeleton needs at least one bone.
    if keep.iter().filter(|k| **k).count() >= MIN_JOINTS.max(b.len() / 2) {
        drop_joints(b, &keep);
    }
}

/// Fewest joints a thinned rig may keep.
const MIN_JOINTS: usize = 4;

/// Removes the joints not kept: children and parts move to the nearest kept ancestor.
pub(crate) fn drop_joints(b: &mut Blueprint, keep: &[bool]) {
    let (skeleton, new_index) = b.skeleton().retain(keep);
    for part in &mut b.parts {
        part.owner = new_index[kept_ancestor(&b.parents, keep, part.owner)].expect("kept");
    }
    b.names = skeleton.names;
    b.positions = skeleton.positions;
    b.parents = skeleton.parents;
}

/// Keeps the first `max` joints (builders add parents first) and the parts they own.
fn truncate(b: &mut Blueprint, max: usize) {
    if b.len() <= max {
        return;
    }
    b.names.truncate(max);
    b.positions.truncate(max);
    b.parents.truncate(max);
    b.parts.retain(|p| p.owner < max);
}
