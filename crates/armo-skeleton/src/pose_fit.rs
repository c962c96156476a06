//! Fitting a skeleton's pose to a mesh: each bone, with everything below it, is turned about its
//! parent joint wherever that lays the bones closer along the mesh's medial axis. The learned
//! rigger reads a shape's rest configuration far better than anything near it (docs/RESULTS.md,
//! session 27: a 10° articulation costs it about 10 IoU), so on a posed mesh it tends to leave
//! limbs part way to where they would be at rest; the tree and the bone lengths it reads are
//! mostly right, and turning the limbs into the parts that moved needs no network.

use armo_core::{Quat, Skeleton, Vec3};
use armo_geom::segment::{PointColumns, segment_distance};
use armo_nn::PointCloud;
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// Halvings of the turn a fit tries: from the largest turn down to an eighth of it.
const TURN_STEPS: usize = 4;

/// Sweeps over the bones at each turn size, at most (a sweep that moves nothing ends it early).
const SWEEPS: usize = 2;

/// The least gain in misfit that moves a bone (model-space units): a turn that changes the
/// misfit only in its rounding is no better fit.
const MIN_GAIN: f32 = 1e-5;

/// How much nearer than its nearest unmoved bone a medial point must be to the ball around a
/// trial's moved bones before they are measured for it (model-space units, where the mesh is 2
/// across): far more than the rounding of the distances compared, so a point skipped is one no
/// moved bone comes nearer.
const SKIP_MARGIN: f32 = 1e-4;

/// Points along each bone (from its parent joint, as fractions of its length) that
/// [`medial_misfit`] holds to the medial axis.
const BONE_SAMPLES: [f32; 4] = [0.0, 0.25, 0.5, 0.75];

/// The medial points of a cloud sampled with depths: each point moved half its depth into the
/// mesh (`SurfaceQuery::depth`, signed so that this holds however the mesh is wound), near the
/// middle of the part it lies on. Points whose depth rays hit nothing give none.
pub fn medial_points(cloud: &PointCloud) -> Vec<Vec3> {
    let Some(depths) = &cloud.depths else { return Vec::new() };
    cloud
        .positions
        .iter()
        .zip(&cloud.normals)
        .zip(depths)
        .filter(|(_, depth)| **depth != 0.0)
        .map(|((&p, &n), &depth)| p - n * (depth / 2.0))
        .collect()
}

/// How far a skeleton (model space) lies from a shape's medial axis, both ways; lower is better:
/// the mean distance from each medial point to the nearest bone (every part has a bone) plus the
/// mean distance from points along the bones to the nearest medial point (no bone crosses empty
/// space or runs along a part's side).
pub fn medial_misfit(skeleton: &Skeleton, medial: &[Vec3]) -> f32 {
    if medial.is_empty() {
        return 0.0;
    }
    let bones: Vec<(usize, usize)> = skeleton.bones().collect();
    let misfit = Misfit::new(&skeleton.positions, &bones, medial);
    misfit.total(&[], &skeleton.positions, &misfit.nearest_unmoved(&[]))
}

/// [`medial_misfit`]'s terms, kept by bone while the fit turns bones, so that a trial measures
/// again only the bones it moves: the fit tries six turns of every bone at each of several sizes,
/// and measuring the whole skeleton for each was most of `armo rig`'s time on a 50-joint rig.
/// Sums run in the same order as a whole measure, so a trial's misfit is the same number.
struct Misfit<'a> {
    medial: &'a [Vec3],
    /// The same points by coordinate, for a bone's distance to every one of them.
    columns: PointColumns,
    /// The medial points, for the nearest one to a point along a bone.
    axis: ImmutableKdTree<f32, 3>,
    bones: &'a [(usize, usize)],
    /// Each bone's terms where it is now.
    terms: Vec<BoneTerms>,
}

/// One bone's terms of the misfit.
struct BoneTerms {
    /// Distance from each medial point to the bone.
    to_bone: Vec<f32>,
    /// Distance from each of the bone's [`BONE_SAMPLES`] to the nearest medial point.
    to_axis: [f32; BONE_SAMPLES.len()],
}

impl<'a> Misfit<'a> {
    /// Requires medial points.
    fn new(positions: &[Vec3], bones: &'a [(usize, usize)], medial: &'a [Vec3]) -> Self {
        let points: Vec<[f32; 3]> = medial.iter().map(|m| m.to_array()).collect();
        let axis = ImmutableKdTree::new_from_slice(&points)
            .expect("fewer than 2³² medial points (kiddo's only bulk-build error)");
        let columns = PointColumns::new(medial);
        let mut misfit = Misfit { medial, columns, axis, bones, terms: Vec::new() };
        misfit.terms = (0..bones.len()).map(|b| misfit.measure(positions, b)).collect();
        misfit
    }

    /// Bone `b`'s terms with its joints at `positions`.
    fn measure(&self, positions: &[Vec3], b: usize) -> BoneTerms {
        let (a, c) = self.segment(positions, b);
        BoneTerms { to_bone: self.columns.segment_distances(a, c), to_axis: self.to_axis(positions, b) }
    }

    fn segment(&self, positions: &[Vec3], b: usize) -> (Vec3, Vec3) {
        (positions[self.bones[b].0], positions[self.bones[b].1])
    }

    /// Distance from each of bone `b`'s [`BONE_SAMPLES`] to the nearest medial point.
    fn to_axis(&self, positions: &[Vec3], b: usize) -> [f32; BONE_SAMPLES.len()] {
        let (a, c) = self.segment(positions, b);
        BONE_SAMPLES.map(|t| {
            let q = a.lerp(c, t).to_array();
            self.axis.query(&q).nearest_one::<SquaredEuclidean<f32>>().execute().distance.sqrt()
        })
    }

    /// For each medial point, its distance to the nearest bone outside `moved` (sorted bone
    /// indices): what a trial that turns `moved` leaves as it is.
    fn nearest_unmoved(&self, moved: &[usize]) -> Vec<f32> {
        let mut nearest = vec![f32::INFINITY; self.medial.len()];
        for (b, terms) in self.terms.iter().enumerate() {
            if moved.binary_search(&b).is_err() {
                for (n, &d) in nearest.iter_mut().zip(&terms.to_bone) {
                    *n = n.min(d);
                }
            }
        }
        nearest
    }

    /// The misfit with the bones `moved` (sorted) where `positions` puts them and the others
    /// where they are, given `unmoved`, [`Self::nearest_unmoved`] of `moved`. A medial point
    /// farther from the ball around the moved bones than from its nearest unmoved bone keeps
    /// that distance unmeasured (most points, for a turn far down a limb); no moved bone could
    /// be nearer, so the misfit is the number measuring every point gives.
    fn total(&self, moved: &[usize], positions: &[Vec3], unmoved: &[f32]) -> f32 {
        if self.bones.is_empty() {
            return 0.0;
        }
        let segments: Vec<(Vec3, Vec3)> = moved.iter().map(|&b| self.segment(positions, b)).collect();
        let ends: Vec<Vec3> = segments.iter().flat_map(|&(a, c)| [a, c]).collect();
        let ball = ball_around(&ends);
        // A minimum is the same whatever order its terms come in, so the nearest bone can be
        // the nearest unmoved one or a moved one.
        let covered = self
            .medial
            .iter()
            .zip(unmoved)
            .map(|(&m, &d)| match ball {
                Some((centre, radius)) if m.distance(centre) > radius + d + SKIP_MARGIN => d,
                _ => segments.iter().map(|&(a, c)| segment_distance(m, a, c)).fold(d, f32::min),
            })
            .sum::<f32>()
            / self.medial.len() as f32;
        let on_axis = (0..self.bones.len())
            .flat_map(|b| match moved.binary_search(&b) {
                Ok(_) => self.to_axis(positions, b),
                Err(_) => self.terms[b].to_axis,
            })
            .sum::<f32>()
            / (self.bones.len() * BONE_SAMPLES.len()) as f32;
        covered + on_axis
    }

    /// Keeps the terms of the bones `moved` where `positions` puts them.
    fn keep(&mut self, moved: &[usize], positions: &[Vec3]) {
        for &b in moved {
            self.terms[b] = self.measure(positions, b);
        }
    }
}

/// `skeleton` (model space) with its bones turned, greedily, so that it lies closer along
/// `medial` (the shape's [`medial_points`], by [`medial_misfit`]): from the root down, each bone
/// and the subtree below it is turned by ± `max_turn_degrees` about each axis through its parent
/// joint, the best turn kept when it lowers the misfit; then again with half the turn, down to an
/// eighth. A bone to a leaf joint is not turned on its own (its parent's bone turns it with the
/// rest): where a rig's chain ends is the artist's choice (a pivot at the top of a leg, or the
/// leg's tip), and turning a lone leaf only chases whatever part no bone covers (a box-style
/// lion's legs, each one joint at the hip, were turned down into the legs). Joint count, tree and
/// bone lengths are kept. A turn of 0 (or less) returns the skeleton as it is.
pub fn fit_pose(skeleton: &Skeleton, medial: &[Vec3], max_turn_degrees: f32) -> Skeleton {
    if max_turn_degrees <= 0.0 || medial.is_empty() {
        return skeleton.clone();
    }
    let subtrees = subtrees(skeleton);
    let order = skeleton.topological_order();
    let bones: Vec<(usize, usize)> = skeleton.bones().collect();
    // The bones a turn at each joint moves: those to the joints below it, itself included.
    let moved_by: Vec<Vec<usize>> = subtrees
        .iter()
        .map(|below| (0..bones.len()).filter(|&b| below.contains(&bones[b].1)).collect())
        .collect();
    let mut best = skeleton.positions.clone();
    let mut terms = Misfit::new(&best, &bones, medial);
    let mut best_misfit = terms.total(&[], &best, &terms.nearest_unmoved(&[]));
    let mut turn = max_turn_degrees.to_radians();
    for _ in 0..TURN_STEPS {
        let turns: Vec<Quat> = [Vec3::X, Vec3::Y, Vec3::Z]
            .into_iter()
            .flat_map(|axis| [Quat::from_axis_angle(axis, turn), Quat::from_axis_angle(axis, -turn)])
            .collect();
        for _ in 0..SWEEPS {
            let mut moved = false;
            for &child in &order {
                let Some(parent) = skeleton.parents[child] else { continue };
                if subtrees[child].len() < 2 {
                    continue;
                }
                let pivot = best[parent];
                let turned = &moved_by[child];
                let unmoved = terms.nearest_unmoved(turned);
                let (trial_misfit, trial) = turns
                    .iter()
                    .map(|&r| {
                        let mut trial = best.clone();
                        for &j in &subtrees[child] {
                            trial[j] = pivot + r * (best[j] - pivot);
                        }
                        (terms.total(turned, &trial, &unmoved), trial)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .expect("six turns");
                if trial_misfit < best_misfit - MIN_GAIN {
                    terms.keep(turned, &trial);
                    (best_misfit, best) = (trial_misfit, trial);
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
        turn /= 2.0;
    }
    Skeleton { positions: best, ..skeleton.clone() }
}

/// The centre of the box around `points` and the distance from it to the farthest of them: a
/// ball holding every segment between them. None without points.
fn ball_around(points: &[Vec3]) -> Option<(Vec3, f32)> {
    let (lo, hi) = armo_core::bounds_of(points)?;
    let centre = (lo + hi) / 2.0;
    Some((centre, points.iter().map(|p| p.distance(centre)).fold(0.0, f32::max)))
}

/// Each joint with all the joints below it (itself first). Requires a valid skeleton.
fn subtrees(skeleton: &Skeleton) -> Vec<Vec<usize>> {
    let mut subtrees: Vec<Vec<usize>> = (0..skeleton.len()).map(|j| vec![j]).collect();
    for j in 0..skeleton.len() {
        for a in skeleton.ancestors(j) {
            subtrees[a].push(j);
        }
    }
    subtrees
}

#[cfg(test)]
mod tests {
    use super::*;
    use armo_core::{Mesh, Normalization};
    use armo_nn::points::Sampling;

    /// Two boxes as one mesh, in model space, and that space: an upright post and, from its top,
    /// an arm to +X, the shape of a limb raised sideways.
    fn elbow() -> (Mesh, Normalization) {
        let mut mesh = armo_testkit::box_mesh(Vec3::new(-0.1, 0.0, -0.1), Vec3::new(0.1, 1.0, 0.1));
        mesh.append(&armo_testkit::box_mesh(Vec3::new(0.1, 0.85, -0.1), Vec3::new(1.0, 1.0, 0.1)));
        let space = Normalization::model_space(&mesh);
        mesh.positions = space.apply_all(&mesh.positions);
        (mesh, space)
    }

    fn medial(mesh: &Mesh) -> Vec<Vec3> {
        medial_points(&Sampling { points: 1024, depth: true }.cloud(mesh, 3).unwrap())
    }

    /// A chain through `points` (the elbow's own frame), in model space.
    fn chain(space: &Normalization, points: &[Vec3]) -> Skeleton {
        Skeleton {
            names: (0..points.len()).map(|j| format!("j{j}")).collect(),
            positions: points.iter().map(|&p| space.apply(p)).collect(),
            parents: (0..points.len()).map(|j| j.checked_sub(1)).collect(),
        }
    }

    /// The elbow's arm (shoulder → elbow → hand) read 45° below where it is raised, part way to
    /// where it would hang at rest.
    fn arm_read_low(space: &Normalization) -> Skeleton {
        chain(
            space,
            &[Vec3::ZERO, Vec3::new(0.0, 0.92, 0.0), Vec3::new(0.32, 0.6, 0.0), Vec3::new(0.64, 0.28, 0.0)],
        )
    }

    #[test]
    fn medial_points_lie_halfway_through_the_part() {
        let slab = armo_testkit::box_mesh(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.2));
        let points = medial_points(&Sampling { points: 256, depth: true }.cloud(&slab, 1).unwrap());
        assert!(points.len() > 200);
        // Points on the faces give the mid-plane; those on the rims, the middle across the slab.
        for p in &points {
            let middle = (p.z - 0.1).abs() < 1e-3 || p.x.abs() < 1e-3 || p.y.abs() < 1e-3;
            assert!(middle, "{p} is in no middle of the slab");
        }
        assert!(points.iter().filter(|p| (p.z - 0.1).abs() < 1e-3).count() > points.len() / 2);
        assert!(medial_points(&Sampling { points: 256, depth: false }.cloud(&slab, 1).unwrap()).is_empty());
    }

    #[test]
    fn a_limb_read_part_way_down_turns_into_the_part_that_moved() {
        let (mesh, space) = elbow();
        let medial = medial(&mesh);
        let read = arm_read_low(&space);
        let fitted = fit_pose(&read, &medial, 20.0);
        assert!(medial_misfit(&fitted, &medial) < medial_misfit(&read, &medial));
        let hand = space.invert(fitted.positions[3]);
        assert!(hand.x > 0.6 && (hand.y - 0.92).abs() < 0.15, "the hand is in the arm: {hand}");
        // The turn keeps the tree and the bone lengths.
        assert_eq!(fitted.parents, read.parents);
        for (p, c) in read.bones() {
            let before = read.positions[p].distance(read.positions[c]);
            let after = fitted.positions[p].distance(fitted.positions[c]);
            assert!((before - after).abs() < 1e-4, "bone {p}–{c}: {before} → {after}");
        }
        assert_eq!(fitted.positions[0], read.positions[0], "the root does not move");
    }

    #[test]
    fn a_skeleton_on_the_axis_stays_a_lone_leaf_is_not_turned_and_no_turn_changes_nothing() {
        let (mesh, space) = elbow();
        let medial = medial(&mesh);
        let on_axis =
            chain(&space, &[Vec3::new(0.0, 0.1, 0.0), Vec3::new(0.0, 0.92, 0.0), Vec3::new(0.9, 0.92, 0.0)]);
        let fitted = fit_pose(&on_axis, &medial, 20.0);
        for (a, b) in on_axis.positions.iter().zip(&fitted.positions) {
            assert!(space.invert(*a).distance(space.invert(*b)) < 0.1, "{a} moved to {b}");
        }
        // A bone to a leaf hanging beside the post, where the arm is bare: it is not turned.
        let hanging = chain(&space, &[Vec3::new(0.0, 0.92, 0.0), Vec3::new(0.05, 0.3, 0.0)]);
        assert_eq!(fit_pose(&hanging, &medial, 20.0), hanging);
        assert_eq!(fit_pose(&on_axis, &medial, 0.0), on_axis);
    }

    /// [`medial_misfit`] measured point by point over the whole skeleton, as its doc says.
    fn whole_misfit(positions: &[Vec3], bones: &[(usize, usize)], medial: &[Vec3]) -> f32 {
        let segments: Vec<(Vec3, Vec3)> = bones.iter().map(|&(p, c)| (positions[p], positions[c])).collect();
        let nearest =
            |q: Vec3, points: &[Vec3]| points.iter().map(|m| m.distance(q)).fold(f32::INFINITY, f32::min);
        let covered = medial
            .iter()
            .map(|&m| segments.iter().map(|&(a, b)| segment_distance(m, a, b)).fold(f32::INFINITY, f32::min))
            .sum::<f32>()
            / medial.len() as f32;
        let along: Vec<Vec3> =
            segments.iter().flat_map(|&(a, b)| BONE_SAMPLES.map(|t| a.lerp(b, t))).collect();
        covered + along.iter().map(|&q| nearest(q, medial)).sum::<f32>() / along.len() as f32
    }

    #[test]
    fn a_trial_that_turns_some_bones_measures_what_the_whole_skeleton_would() {
        let (mesh, space) = elbow();
        let medial = medial(&mesh);
        let read = arm_read_low(&space);
        let bones: Vec<(usize, usize)> = read.bones().collect();
        let terms = Misfit::new(&read.positions, &bones, &medial);
        let close = |a: f32, b: f32| (a - b).abs() < 1e-5 * b.max(1.0);
        assert!(close(medial_misfit(&read, &medial), whole_misfit(&read.positions, &bones, &medial)));
        // The last two bones (to joints 2 and 3) turned about joint 1, the first left as it is.
        let turn = Quat::from_rotation_z(0.7);
        let mut trial = read.positions.clone();
        for j in [2, 3] {
            trial[j] = read.positions[1] + turn * (read.positions[j] - read.positions[1]);
        }
        let turned = [1, 2];
        let measured = terms.total(&turned, &trial, &terms.nearest_unmoved(&turned));
        assert!(close(measured, whole_misfit(&trial, &bones, &medial)), "{measured}");
        assert!(!close(measured, medial_misfit(&read, &medial)), "the turn changes the misfit");
    }

    #[test]
    fn a_medial_axis_of_one_point_many_times_over_fits() {
        // A sphere's medial points all fall on its centre: the nearest-point index holds one
        // point many times over.
        let centre = vec![Vec3::new(0.1, 0.2, 0.0); 1024];
        let space = Normalization { center: Vec3::ZERO, scale: 1.0 };
        let arm = chain(&space, &[Vec3::ZERO, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)]);
        let fitted = fit_pose(&arm, &centre, 20.0);
        let misfit = medial_misfit(&fitted, &centre);
        assert!(misfit.is_finite() && misfit <= medial_misfit(&arm, &centre));
    }
}
