//! The learned rigger as a skeleton method (paper §4.2, Fig. 3b): the mesh in model space → 1,024
//! surface points → shape tokens → a skeleton latent (by DDIM, or straight from the point encoder
//! in the direct variant) → grammar-constrained decoding → detokenised skeleton, back in the mesh's
//! own space. With several candidates, the skeleton that fits the mesh best by a score that needs
//! no ground truth, plus a small cost per joint, is kept ([`fit_score`], [`DEFAULT_JOINT_COST`]);
//! the candidates come from several samplings of the surface ([`Learned::clouds`]), and each
//! joint of the one kept is averaged with the others' matching joints ([`DEFAULT_REFINE_RADIUS`]).
//! On request the geometric baseline's skeleton stands among the candidates too
//! ([`Learned::geometric_bias`]): it is kept where it fits the mesh better than what the
//! network's samples agree on.
//! With several orientations ([`Learned::orientations`]) the mesh is also read tilted, and the view whose
//! candidates score best is the one decoded in full: the network reads a shape best in the
//! orientation it learned. Model folders are read here, with armo-io's reader.

use std::path::Path;
use std::time::{Duration, Instant};

use armo_core::{Mesh, Normalization, Quat, Skeleton, Vec3, nearest_point};
use armo_geom::segment::PointColumns;
use armo_nn::points::Sampling;
use armo_nn::rigger::{ARAE_CONFIG, ARAE_WEIGHTS, CONFIG, LATENT_STATS, WEIGHTS};
use armo_nn::{ModelFiles, NetworkError, NetworkTiming, PointCloud, RigOptions, Rigger};
use armo_tokens::{Strictness, detokenize};

use crate::pose_fit::{fit_pose, medial_points};
use crate::{RigError, SkeletonMethod};

/// Skeletons sampled per mesh by default; the best fit is kept. With the consensus pick more
/// samples help, and one seed's figures vary, so counts are compared over seeds 0–2 on both
/// generated tuning sets (256 models of seed 77777777, 512 of 55555555): with the model shipped on
/// 2026-12-20, 32 candidates beat 16 on every figure of both (IoU 52.68 → 53.84 and 54.74 →
/// 55.05, CD-J2J 4.74 → 4.55 and 4.62 → 4.54, 1,024 points; docs/RESULTS.md). The cost is
/// decoding time: about twice that of 16.
pub const DEFAULT_CANDIDATES: usize = 32;

/// What each joint adds to a candidate's [`fit_score`] when one is picked: the score alone
/// favours more bones (they cover more surface), so without a cost the pick has more joints than
/// the rig. Chosen on 256 generated models of a seed used nowhere else (0, 0.001, 0.002, 0.003:
/// IoU 46.61, 47.95, 48.33, 48.24; CD-J2J 5.75, 5.64, 5.61, 5.66), then reported on the held-out
/// sets (docs/RESULTS.md).
pub const DEFAULT_JOINT_COST: f32 = 0.002;

/// How much a candidate's disagreement with the others (its mean CD-J2J to them, model space)
/// adds to its score when one is picked: the candidate the samples agree on is the one the model
/// is surest of (a minimum-Bayes-risk pick). Chosen on the same 256 generated models as
/// [`DEFAULT_JOINT_COST`] (weights 0, 0.5, 1, 2, 3, 4, 8: IoU 48.33, 50.71, 52.12, 53.14, 52.91,
/// 53.29, 52.82; CD-J2J 5.61, 5.36, 5.16, 5.06, 5.09, 5.05, 5.07).
pub const DEFAULT_CONSENSUS: f32 = 4.0;

/// Radius (model space) within which each joint of the picked skeleton is averaged with the
/// other candidates' joints that match it ([`refined`]; 0: the pick as decoded). A sampled
/// skeleton's joints jitter about where the samples agree a joint sits; averaging them out was
/// better on every figure of both generated tuning sets (seeds 0–2, 32 candidates, 4 clouds; IoU /
/// CD-J2J): off 55.57 / 4.40 and 55.90 / 4.47, 0.05 56.43 / 4.26, 0.1 57.31 / 4.16 and 57.66 / 4.24,
/// 0.2 57.33 / 4.14 and 57.78 / 4.21, 0.3 57.16 / 4.14 (docs/RESULTS.md, session 20).
pub const DEFAULT_REFINE_RADIUS: f32 = 0.2;

/// Added to the pick score of the geometric baseline's skeleton when it stands among the
/// candidates (`armo rig --geometric-candidate`, [`Learned::geometric_bias`]; negative: kept
/// more often). It is measured against the network's samples for the consensus term but does
/// not vote in theirs; it is kept as the baseline placed it (not refined, then pose-fitted and
/// pulled inside like any pick); with several orientations only the chosen view's pick has it.
/// Where the network misreads a shape, posed ones most, its samples disagree, and the
/// baseline's skeleton, which follows the mesh's own medial axis, can fit better. Chosen on the
/// 256 generated tuning models at rest and in one pose (seed 0): without it, 0, -0.1 and -0.2
/// gave IoU 47.73, 48.13, 48.51 and 47.25, recall 57.73, 58.56, 59.65 and 60.09, CD-J2J 5.51,
/// 5.47, 5.42 and 5.60; -0.1 against none is clearly better in IoU, recall and every distance,
/// most in the posed rows.
/// It is not the default: on 512 held-out generated models at rest it is level, and on the
/// real test split it lowers IoU and precision (not clearly) while raising posed recall
/// (docs/RESULTS.md, session 33).
pub const DEFAULT_GEOMETRIC_BIAS: f32 = -0.1;

/// Largest turn (degrees) of [`fit_pose`] by default, applied to the kept skeleton in the
/// mesh's model space before it is pulled inside. Chosen on the 256 generated tuning models at
/// rest and in one pose (seed 0): 20° against off, IoU 45.79 → 47.50, recall 55.04 → 57.29,
/// CD-J2J 5.78 → 5.53, better on every figure, most in the posed rows (IoU 32.11 → 35.08) and
/// no worse at rest (59.47 → 59.92; docs/RESULTS.md, session 29). 10°, 30° and 45° were no
/// better (session 30, [`REFIT_SHARE`]).
pub const DEFAULT_POSE_FIT: f32 = 20.0;

/// The largest turn of the second, finer [`fit_pose`] (as a share of [`Learned::pose_fit`]'s),
/// after the fitted joints are pulled inside: a joint pulled onto the solid turns its bones off
/// the axis, and the finer fit lays them back before the last pull. Chosen on the 256 generated
/// tuning models at rest and in one pose (seed 0): against one fit, IoU 47.36 → 47.73 (+0.38 ±
/// 0.14), recall 57.10 → 57.73 (+0.63 ± 0.17), CD-J2J 5.54 → 5.51, each gap clear; more halvings
/// of one fit instead (down to 0.625°) gave 47.51; a first turn of 10°, 30° or 45° gave
/// 47.54, 47.23 and 46.94 (docs/RESULTS.md, session 30).
const REFIT_SHARE: f32 = 0.25;

/// Point clouds the candidates are shared among by default ([`Learned::clouds`]). One sample of
/// 1,024 surface points decides a lot: one seed's IoU on the real test split ranged from 20.8 to
/// 31.4. Chosen on the two generated tuning sets over seeds 0–2 (32 candidates): 1, 4 and 8
/// clouds gave IoU 53.84, 55.40, 55.61 and CD-J2J 4.55, 4.41, 4.49 on the 256 set; 4 against 1
/// on the 512 set 55.84 against 55.05; 4 beat 1 on every figure of both (docs/RESULTS.md). 8 was
/// no better in the distances, so 4.
pub const DEFAULT_CLOUDS: usize = 4;

/// The most point clouds `armo rig --clouds` takes: one per candidate is the limit that means
/// anything, and past a few the greedy skeletons crowd out the sampled ones.
pub const MAX_CLOUDS: usize = 16;

/// The seed of point cloud `i` of a pick: cloud 0 is `--seed`'s own, so one cloud samples what
/// it always did; the others are mixed (a golden-ratio step) so neighbouring seeds' clouds do
/// not coincide.
fn cloud_seed(seed: u64, i: usize) -> u64 {
    seed ^ 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64)
}

/// A loaded rigger and how it samples.
pub struct Learned {
    rigger: Rigger,
    pub options: RigOptions,
    /// Seed of the surface points (the sampler's seed is in `options`).
    pub point_seed: u64,
    /// Surface points sampled from the mesh: by default the count the model trained with, but
    /// any count works (the point encoder's queries attend over a set). More points read the
    /// surface more steadily: 2,048 instead of the shipped model's 1,024 were better on every
    /// figure of one generated tuning set, and on the other lower in IoU, precision and recall
    /// (equal in the distances) at 32 candidates, so the default stayed (docs/RESULTS.md).
    pub points: usize,
    /// Added to a candidate's fit score per joint ([`DEFAULT_JOINT_COST`]).
    pub joint_cost: f32,
    /// Weight of a candidate's disagreement with the others ([`DEFAULT_CONSENSUS`]).
    pub consensus: f32,
    /// Radius within which the pick's joints are averaged with the other candidates'
    /// ([`DEFAULT_REFINE_RADIUS`]).
    pub refine_radius: f32,
    /// Orientations the mesh is read in ([`view_turns`]; 1: upright only, 0 is read as 1 and
    /// more than [`MAX_ORIENTATIONS`] as that). With more, each view is scored on
    /// [`SCOUT_CANDIDATES`] candidates and the best-scoring one is decoded with all of them: a
    /// tilted mesh is read turned back.
    pub orientations: usize,
    /// Samplings of the surface the candidates are shared among ([`DEFAULT_CLOUDS`]; 0 is read
    /// as 1, more than the candidates as that many): each cloud is encoded on its own and gives
    /// its greedy skeleton and sampled ones, so the pick sees what several readings of the
    /// surface agree on rather than one sample's accidents. Every candidate is scored on all
    /// the clouds' points together.
    pub clouds: usize,
    /// Largest turn (degrees) by which the kept skeleton's bones are turned to fit the mesh's
    /// pose ([`fit_pose`], [`DEFAULT_POSE_FIT`]; 0: off), and a second, finer fit after the
    /// joints are pulled inside ([`REFIT_SHARE`]).
    pub pose_fit: f32,
    /// What the geometric baseline's skeleton, one more candidate, adds to its pick score
    /// ([`DEFAULT_GEOMETRIC_BIAS`]); none (the default): only the network's candidates.
    pub geometric_bias: Option<f32>,
}

impl Learned {
    pub fn new(rigger: Rigger) -> Self {
        let options = RigOptions {
            sampler: armo_nn::SamplerOptions::default(),
            candidates: DEFAULT_CANDIDATES,
            decode: armo_nn::DecodeOptions::greedy(rigger.arae_config.max_joints.min(64)),
            temperature: armo_nn::CANDIDATE_TEMPERATURE,
        };
        Self {
            points: rigger.points,
            rigger,
            options,
            point_seed: 0,
            joint_cost: DEFAULT_JOINT_COST,
            consensus: DEFAULT_CONSENSUS,
            refine_radius: DEFAULT_REFINE_RADIUS,
            orientations: DEFAULT_ORIENTATIONS,
            clouds: DEFAULT_CLOUDS,
            pose_fit: DEFAULT_POSE_FIT,
            geometric_bias: None,
        }
    }

    /// The model of a model folder (an `armo train rig` run): its final weights, else its
    /// checkpoint's. Each file is read as armo reads any input (a regular file, within
    /// `--max-file-mb`) and at most [`MAX_MODEL_FILE`] bytes.
    pub fn load(dir: &Path) -> Result<Self, ModelError> {
        let bytes = |path: &Path| armo_io::read_bytes_at_most(path, MAX_MODEL_FILE);
        let text = |name: &str| -> Result<String, ModelError> {
            let path = dir.join(name);
            String::from_utf8(bytes(&path)?)
                .map_err(|_| NetworkError::Weights(format!("{}: not UTF-8", path.display())).into())
        };
        let weights = [dir.join(WEIGHTS), dir.join("checkpoint").join(WEIGHTS)]
            .into_iter()
            .find(|p| p.is_file())
            .unwrap_or_else(|| dir.join(WEIGHTS));
        let files = ModelFiles {
            config: text(CONFIG)?,
            latent_stats: text(LATENT_STATS)?,
            arae_config: text(ARAE_CONFIG)?,
            arae_weights: bytes(&dir.join(ARAE_WEIGHTS))?,
            weights: bytes(&weights)?,
        };
        Ok(Self::new(Rigger::from_files(files, &dir.display().to_string())?))
    }

    /// The model shipped inside armo (`models/default`).
    pub fn shipped() -> Result<Self, armo_nn::NetworkError> {
        let files = ModelFiles {
            config: include_str!("../../../models/default/config.json").to_string(),
            latent_stats: include_str!("../../../models/default/latent_stats.json").to_string(),
            arae_config: include_str!("../../../models/default/arae.json").to_string(),
            arae_weights: include_bytes!("../../../models/default/arae.safetensors").to_vec(),
            weights: include_bytes!("../../../models/default/model.safetensors").to_vec(),
        };
        Ok(Self::new(Rigger::from_files(files, "the shipped model")?))
    }

    pub fn rigger(&self) -> &Rigger {
        &self.rigger
    }

    /// The best candidate skeleton of `mesh` in the mesh's space, and the time of each stage.
    pub fn skeleton_timed(&self, mesh: &Mesh) -> Result<(Skeleton, LearnedTiming), RigError> {
        if mesh.positions.is_empty() {
            return Err(RigError::EmptyMesh);
        }
        let space = Normalization::model_space(mesh);
        let local = Mesh::new(space.apply_all(&mesh.positions), mesh.triangles.clone());
        let mut timing = LearnedTiming::default();
        let view = match self.orientations {
            0 | 1 => View::upright(&local),
            n => self.best_view(&local, n.min(MAX_ORIENTATIONS), &mut timing)?,
        };
        let (_, best) = self
            .pick(&view, self.options.candidates, self.refine_radius, self.geometric_bias, &mut timing)?
            .ok_or(RigError::Decode)?;
        let placing = Instant::now();
        let mut best = view.skeleton_back(best, &local);
        // Voxelised once: the joints are pulled inside before the refit and after it.
        let solid = Solid::of(&local);
        if self.pose_fit > 0.0 {
            // The medial axis of the mesh as it is (not a turned view's), read once.
            let sampling = Sampling { points: self.points, depth: true };
            let cloud = sampling.cloud(&local, cloud_seed(self.point_seed, 0)).ok_or(RigError::NoSurface)?;
            let medial = medial_points(&cloud);
            best = fit_pose(&best, &medial, self.pose_fit);
            pull_inside(&mut best, &local, &solid);
            best = fit_pose(&best, &medial, self.pose_fit * REFIT_SHARE);
        }
        pull_inside(&mut best, &local, &solid);
        best.positions = best.positions.iter().map(|&p| space.invert(p)).collect();
        timing.pick += placing.elapsed();
        Ok((best, timing))
    }

    /// Of the first `count` of [`view_turns`], the one whose [`SCOUT_CANDIDATES`] candidates
    /// give the best pick score (a turned view's plus [`VIEW_BIAS`]): the network reads a shape
    /// best in the orientation it learned, so a tilted mesh is read turned back.
    fn best_view(&self, local: &Mesh, count: usize, timing: &mut LearnedTiming) -> Result<View, RigError> {
        let scouts = SCOUT_CANDIDATES.min(self.options.candidates);
        let mut best: Option<(f32, View)> = None;
        for turn in view_turns().take(count) {
            let view = View::turned(local, turn);
            let bias = if view.is_turned() { VIEW_BIAS } else { 0.0 };
            // Only the score is used, so the scouts' pick is not refined; the views are
            // compared on the network's readings alone (the baseline's skeleton would score
            // alike in every view and outweigh them).
            if let Some((score, _)) = self.pick(&view, scouts, 0.0, None, timing)?
                && best.as_ref().is_none_or(|(b, _)| score + bias < *b)
            {
                best = Some((score + bias, view));
            }
        }
        Ok(best.map_or_else(|| View::upright(local), |(_, view)| view))
    }

    /// The best of `count` skeletons decoded from `view` (in the view's space), with the
    /// geometric baseline's skeleton among them when `geometric` gives its bias, and its pick
    /// score: fit + joint cost + consensus × disagreement (+ the bias), its distances in the
    /// mesh's model space (a turned view is scaled to its own box), so views compare; none when
    /// no decoded skeleton is valid. A decoded pick is [`refined`] within `refine_radius` (model
    /// space), the baseline's kept as it is.
    fn pick(
        &self,
        view: &View,
        count: usize,
        refine_radius: f32,
        geometric: Option<f32>,
        timing: &mut LearnedTiming,
    ) -> Result<Option<(f32, Skeleton)>, RigError> {
        let start = Instant::now();
        // A cloud with no candidate to give is not sampled.
        let sampling = Sampling { points: self.points, depth: self.rigger.reads_depth() };
        let clouds = (0..armo_nn::rigger::candidates_per_cloud(count, self.clouds).len())
            .map(|i| sampling.cloud(&view.mesh, cloud_seed(self.point_seed, i)))
            .collect::<Option<Vec<_>>>()
            .ok_or(RigError::NoSurface)?;
        timing.points += start.elapsed();
        let (lo, hi) = view.mesh.bounds().ok_or(RigError::EmptyMesh)?;
        let config = &self.rigger.arae_config;
        let options = RigOptions { candidates: count, ..self.options };
        let (tokens, network) = self.rigger.skeleton_tokens(&clouds.iter().collect::<Vec<_>>(), &options);
        timing.network += network;
        let picking = Instant::now();
        let mut candidates: Vec<Skeleton> = tokens
            .iter()
            .filter_map(|t| detokenize(t, config.vocab(), config.quantizer(), Strictness::Repair).ok())
            .map(|d| {
                // Model space is the cube around the mesh's box, so a decoded joint can fall beside
                // a flat mesh, where no joint of a rig belongs: it is moved into the box.
                let mut s = d.skeleton;
                s.positions.iter_mut().for_each(|p| *p = p.clamp(lo, hi));
                s
            })
            .filter(|s| !s.is_empty() && s.validate().is_ok())
            .map(without_zero_length_bones)
            .collect();
        // The network's candidates vote on what they agree on; the baseline's, one more
        // candidate after them, is measured against them but does not vote (with a single
        // decoded candidate nobody votes, and the consensus term is 0 for both). With no valid
        // decode there is nothing to measure it against, and the rig fails as it would without.
        let voters = candidates.len();
        let mut bias = vec![0.0; voters];
        let mut geometric_time = Duration::ZERO;
        if let Some(b) = geometric
            && voters > 0
        {
            let start = Instant::now();
            if let Some(g) = self.geometric_candidate(&view.mesh) {
                candidates.push(g);
                bias.push(b);
            }
            geometric_time = start.elapsed();
            timing.geometric += geometric_time;
        }
        let disagreement = disagreement(&candidates, voters, self.consensus);
        // Scored on all the clouds together: a denser reading of the surface, on which no
        // cloud's candidates are favoured by their own sample's accidents.
        let merged = PointCloud::merged(&clouds);
        let surface = ScoredSurface::new(&merged);
        // Upright, the scale is 1 and the score is what it always was, to the bit.
        let scale = view.space.scale;
        let scores: Vec<f32> = candidates
            .iter()
            .zip(disagreement)
            .zip(bias)
            .map(|((s, d), b)| {
                fit_score(s, &surface) / scale
                    + self.joint_cost * s.len() as f32
                    + self.consensus * d / scale
                    + b
            })
            .collect();
        let best = (0..candidates.len()).min_by(|&a, &b| scores[a].total_cmp(&scores[b])).map(|i| {
            // The baseline's skeleton is kept as it placed it; a sample's joints are averaged
            // with the other samples'.
            let kept = if i < voters {
                refined(&candidates[..voters], i, refine_radius * scale)
            } else {
                candidates[i].clone()
            };
            (scores[i], kept)
        });
        timing.pick += picking.elapsed().saturating_sub(geometric_time);
        Ok(best)
    }

    /// The geometric baseline's skeleton of `mesh` (model space) as a candidate: none where it
    /// finds no volume or its joint count is outside the decoding's bounds (`--min-joints`,
    /// `--max-joints`), which hold for every candidate.
    fn geometric_candidate(&self, mesh: &Mesh) -> Option<Skeleton> {
        let bounds = self.options.decode.min_joints..=self.options.decode.max_joints;
        let defaults = crate::Geometric::default();
        let baseline = crate::Geometric { max_joints: defaults.max_joints.min(*bounds.end()), ..defaults };
        let skeleton = without_zero_length_bones(baseline.skeleton(mesh).ok()?);
        (bounds.contains(&skeleton.len()) && skeleton.validate().is_ok()).then_some(skeleton)
    }
}

/// How far a turned view tilts the mesh ([`view_turns`]), degrees: about the tilt a random pose
/// gives a model through its root (each axis-angle component up to ±25°, `armo eval --poses`).
pub const VIEW_TILT_DEGREES: f32 = 25.0;

/// Candidates each view gets when [`Learned::orientations`] chooses one; the chosen view then gets the
/// full count (5 views: 5 × 8 + 32 decoded instead of 32; `armo bench rig`: 1.5 s against 1.1 s
/// end to end). With 4, the pick scores were too noisy to choose by: on the 256 generated tuning
/// models at rest, IoU 53.22 with one view fell to 49.68 (seed 0; docs/RESULTS.md, session 16).
/// Chosen with one point cloud: with [`DEFAULT_CLOUDS`] the 8 are shared among the clouds too
/// (2 each), a count not retuned; 5 views still beat one in a pose there (session 18).
pub const SCOUT_CANDIDATES: usize = 8;

/// Added to a turned view's score when a view is chosen: most meshes come upright, and a few
/// candidates' scores are noisy (pick scores are 0.5–2 here, mostly the consensus term). On the
/// 256 tuning models (seed 0, 5 views), at rest and in one pose: 8 scouts and bias 0.3 gave IoU
/// 53.13 and 29.38 against one view's 53.22 and 27.45; 4 scouts gave 49.68 / 30.77 without bias
/// and 52.61 / 29.61 with 0.3 (docs/RESULTS.md).
pub const VIEW_BIAS: f32 = 0.3;

/// The orientations [`Learned::orientations`] reads a mesh in: upright first, then tilted by
/// [`VIEW_TILT_DEGREES`] forward, back (about x) and to either side (about z); model space's y is
/// up (docs/protocol §1).
pub fn view_turns() -> impl Iterator<Item = Quat> {
    let a = VIEW_TILT_DEGREES.to_radians();
    [
        Quat::IDENTITY,
        Quat::from_rotation_x(a),
        Quat::from_rotation_x(-a),
        Quat::from_rotation_z(a),
        Quat::from_rotation_z(-a),
    ]
    .into_iter()
}

/// The largest [`Learned::orientations`].
pub const MAX_ORIENTATIONS: usize = 5;

/// [`Learned::orientations`] by default: upright only. More help tilted and posed meshes but not
/// upright ones, which most meshes are, and each adds [`SCOUT_CANDIDATES`] decodes (5: 72
/// skeletons instead of 32).
pub const DEFAULT_ORIENTATIONS: usize = 1;

/// A mesh (model space) as one view reads it: turned by `turn` about the origin, then put back
/// in model space (its box changes as it turns).
struct View {
    turn: Quat,
    space: Normalization,
    mesh: Mesh,
}

impl View {
    /// The mesh as it is (exactly: no turn, no second normalisation).
    fn upright(local: &Mesh) -> Self {
        Self { turn: Quat::IDENTITY, space: Normalization::IDENTITY, mesh: local.clone() }
    }

    fn turned(local: &Mesh, turn: Quat) -> Self {
        if turn == Quat::IDENTITY {
            return Self::upright(local);
        }
        let mut mesh =
            Mesh::new(local.positions.iter().map(|&p| turn * p).collect(), local.triangles.clone());
        let space = Normalization::model_space(&mesh);
        mesh.positions = space.apply_all(&mesh.positions);
        Self { turn, space, mesh }
    }

    fn is_turned(&self) -> bool {
        self.turn != Quat::IDENTITY
    }

    /// A point of this view's space back in the mesh's model space.
    fn back(&self, p: Vec3) -> Vec3 {
        self.turn.inverse() * self.space.invert(p)
    }

    /// A skeleton decoded in this view back in the mesh's (`local`, model space) space: turned
    /// back, moved into the mesh's box (it was in the view's, as every candidate is), a joint
    /// that lands on its parent merged into it. Upright: as it is.
    fn skeleton_back(&self, mut skeleton: Skeleton, local: &Mesh) -> Skeleton {
        let Some((lo, hi)) = local.bounds().filter(|_| self.is_turned()) else { return skeleton };
        skeleton.positions = skeleton.positions.iter().map(|&p| self.back(p).clamp(lo, hi)).collect();
        without_zero_length_bones(skeleton)
    }
}

/// The largest model file [`Learned::load`] reads (armo's are a few MiB).
pub const MAX_MODEL_FILE: u64 = 512 << 20;

/// What can go wrong loading a model folder.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    File(#[from] armo_io::IoError),
    #[error(transparent)]
    Network(#[from] NetworkError),
}

/// Time spent in each stage of the learned rigger.
#[derive(Clone, Copy, Debug, Default)]
pub struct LearnedTiming {
    /// Surface sampling (of every view read).
    pub points: Duration,
    pub network: NetworkTiming,
    /// The geometric baseline's skeleton, one more candidate (`--geometric-candidate`).
    pub geometric: Duration,
    /// Everything after the network but the geometric candidate: the candidates detokenised,
    /// scored and picked (of every view read), and the pick put back in the mesh, its pose
    /// fitted and pulled inside it.
    pub pick: Duration,
}

impl SkeletonMethod for Learned {
    fn name(&self) -> &'static str {
        "learned"
    }

    fn skeleton(&self, mesh: &Mesh) -> Result<Skeleton, RigError> {
        self.skeleton_timed(mesh).map(|(skeleton, _)| skeleton)
    }
}

/// Candidate `pick` with each joint moved to the mean of its own position and those of the
/// other candidates' joints that are its mutual nearest within `radius`: the samples' shared
/// reading of where a joint sits, with one sample's jitter averaged out.
fn refined(candidates: &[Skeleton], pick: usize, radius: f32) -> Skeleton {
    let mut best = candidates[pick].clone();
    if radius <= 0.0 {
        return best;
    }
    let own = &candidates[pick].positions;
    let mut sums: Vec<(Vec3, f32)> = own.iter().map(|&p| (p, 1.0)).collect();
    for (c, other) in candidates.iter().enumerate() {
        if c == pick {
            continue;
        }
        for (j, &p) in own.iter().enumerate() {
            let Some(k) = nearest_point(p, &other.positions) else { continue };
            let q = other.positions[k];
            if q.distance(p) < radius && nearest_point(q, own) == Some(j) {
                sums[j].0 += q;
                sums[j].1 += 1.0;
            }
        }
    }
    best.positions = sums.iter().map(|&(sum, n)| sum / n).collect();
    without_zero_length_bones(best)
}

/// Each candidate's mean CD-J2J (model space) to the first `voters` candidates other than
/// itself; all 0 when `weight` is 0 or fewer than two vote (nothing to compute).
fn disagreement(candidates: &[Skeleton], voters: usize, weight: f32) -> Vec<f32> {
    let n = candidates.len();
    if weight == 0.0 || voters < 2 {
        return vec![0.0; n];
    }
    let mut sum = vec![0.0f32; n];
    for i in 0..n {
        for j in 0..voters.min(i) {
            let d = armo_eval::joint_chamfer(&candidates[i], &candidates[j], &Normalization::IDENTITY) as f32;
            sum[i] += d;
            if i < voters {
                sum[j] += d;
            }
        }
    }
    // A voter is measured against the other voters, the others against every voter.
    (0..n).map(|i| sum[i] / (voters - usize::from(i < voters)) as f32).collect()
}

/// A valid `skeleton` with each joint that sits on its parent (clamped into the mesh's box onto
/// the parent's position; detokenising already drops repeated positions) merged into it, and the
/// joints renumbered: a zero-length bone has no direction.
fn without_zero_length_bones(skeleton: Skeleton) -> Skeleton {
    let keep: Vec<bool> = skeleton
        .parents
        .iter()
        .zip(&skeleton.positions)
        .map(|(parent, &p)| parent.is_none_or(|q| skeleton.positions[q] != p))
        .collect();
    if !keep.contains(&false) {
        return skeleton;
    }
    let (mut merged, _) = skeleton.retain(&keep);
    merged.renumber_joints();
    merged
}

/// Voxels along the longest side of the grid that [`pull_inside`] tests joints against.
const INSIDE_RESOLUTION: usize = 64;

/// How far (in voxels) a joint may stand from the mesh's solid before [`pull_inside`] moves it:
/// tips of limbs sit just beyond the surface in many rigs and stay. Chosen on the two generated
/// tuning sets (margins 0, 2 and 4 against no pull): 2 is the one better than no pull on every
/// figure of both (CD-J2J 4.79 → 4.69 and 4.66 → 4.53; docs/RESULTS.md); 0 has the shortest
/// distances but lowers IoU, precision and recall on the 256 set.
const PULL_MARGIN: f32 = 2.0;

/// A mesh's solid for [`pull_inside`]: voxelised at [`INSIDE_RESOLUTION`], and the open space
/// around it.
struct Solid {
    grid: armo_geom::VoxelGrid,
    open: Vec<bool>,
}

impl Solid {
    fn of(mesh: &Mesh) -> Self {
        let grid = armo_geom::VoxelGrid::solid(mesh, INSIDE_RESOLUTION);
        let open = grid.open_space();
        Solid { grid, open }
    }
}

/// Moves every joint in open space around the mesh's solid ([`Solid::of`] `mesh`;
/// an empty pocket left inside an open mesh is not open space) that is more than [`PULL_MARGIN`]
/// voxels from the nearest solid voxel's centre onto the nearest solid voxel centre that holds no
/// joint yet (that one, unless taken; often a surface voxel), clamped into the mesh's box, or
/// leaves it where no solid voxel is free: no joint of a rig belongs in empty space, yet a decoded
/// one sometimes lands there (the shipped dino example had one in front of its feet).
fn pull_inside(skeleton: &mut Skeleton, mesh: &Mesh, Solid { grid, open }: &Solid) {
    let voxel = |p: Vec3| grid.index(grid.voxel_of(p));
    let strays: Vec<usize> = (0..skeleton.len()).filter(|&j| open[voxel(skeleton.positions[j])]).collect();
    if strays.is_empty() {
        return;
    }
    // A solid voxel on the box's edge can have its centre just outside the box, where no joint
    // belongs (the candidates were moved into it): the new place is clamped back into it.
    let Some((lo, hi)) = mesh.bounds() else { return };
    let solid: Vec<(usize, Vec3)> = (0..grid.cells.len())
        .filter(|&i| grid.is_solid(i))
        .map(|i| (i, grid.center(grid.coords(i))))
        .collect();
    // A pulled joint goes to the nearest solid voxel that holds no joint yet, pulled or not: two
    // strays pulled onto one voxel centre would make a zero-length bone, which has no direction,
    // and one beside another joint would be merged with it by the evaluation protocol.
    let mut taken = vec![false; grid.cells.len()];
    for &p in &skeleton.positions {
        taken[voxel(p)] = true;
    }
    for j in strays {
        let p = skeleton.positions[j];
        if nearest_voxel(&solid, p, |_| true).is_none_or(|(_, c)| c.distance(p) <= PULL_MARGIN * grid.voxel) {
            continue;
        }
        if let Some(&(i, c)) = nearest_voxel(&solid, p, |i| !taken[i]) {
            skeleton.positions[j] = c.clamp(lo, hi);
            taken[i] = true;
        }
    }
}

/// The voxel of `voxels` (index, centre) nearest `p` among those `free` accepts.
fn nearest_voxel(voxels: &[(usize, Vec3)], p: Vec3, free: impl Fn(usize) -> bool) -> Option<&(usize, Vec3)> {
    voxels
        .iter()
        .filter(|(i, _)| free(*i))
        .min_by(|a, b| a.1.distance_squared(p).total_cmp(&b.1.distance_squared(p)))
}

/// How badly a skeleton (model space) fits a shape, without ground truth; lower is better. The
/// mean distance from the surface to the nearest bone (a skeleton that reaches every limb leaves
/// no surface far from a bone), plus how far joints stand outside the surface (a joint is outside
/// where it lies on the outer side of its nearest surface point's normal).
pub fn fit_score(skeleton: &Skeleton, surface: &ScoredSurface) -> f32 {
    let cloud = surface.cloud;
    let n = cloud.len().max(1) as f32;
    let mut nearest_bone = vec![f32::INFINITY; cloud.len()];
    for (a, b) in skeleton.segments() {
        surface.columns.lower_to_segment(a, b, &mut nearest_bone);
    }
    let coverage = nearest_bone.iter().sum::<f32>() / n;
    let outside: f32 = skeleton
        .positions
        .iter()
        .map(|&j| {
            let k = surface.columns.nearest(j).unwrap_or(0);
            (j - cloud.positions[k]).dot(cloud.normals[k]).max(0.0)
        })
        .sum::<f32>()
        / skeleton.len().max(1) as f32;
    coverage + outside
}

/// A surface sampling as [`fit_score`] reads it: the points with their normals, and the points
/// by coordinate (each candidate's bones are measured against all of them).
pub struct ScoredSurface<'a> {
    cloud: &'a PointCloud,
    columns: PointColumns,
}

impl<'a> ScoredSurface<'a> {
    pub fn new(cloud: &'a PointCloud) -> Self {
        Self { cloud, columns: PointColumns::new(&cloud.positions) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(offset: f32) -> Skeleton {
        Skeleton {
            names: vec!["a".into(), "b".into(), "c".into()],
            positions: (0..3).map(|i| Vec3::new(offset, 0.3 * i as f32, 0.0)).collect(),
            parents: vec![None, Some(0), Some(1)],
        }
    }

    /// A tube along +Y with a shorter one beside it at +X, in model space: not symmetric about
    /// its box's centre, so a turned view's box is off centre and scaled.
    fn lopsided() -> Mesh {
        let mut mesh = armo_testkit::rigged_tube(1.0, 11, 2).mesh;
        let mut side = mesh.clone();
        side.positions.iter_mut().for_each(|p| *p = Vec3::new(p.x + 0.5, p.y * 0.4, p.z));
        mesh.append(&side);
        mesh.positions = Normalization::model_space(&mesh).apply_all(&mesh.positions);
        mesh
    }

    /// [`fit_score`] is what its doc says, measured point by point: the mean distance from each
    /// surface point to the nearest bone (a root's own point counts as one) plus the mean over
    /// joints of how far each stands outside its nearest surface point.
    #[test]
    fn the_fit_score_is_the_surfaces_distance_to_the_bones_plus_the_joints_outside() {
        use armo_geom::segment::segment_distance;
        let cloud = PointCloud::sample(&lopsided(), 512, 3).unwrap();
        let surface = ScoredSurface::new(&cloud);
        let by_point = |s: &Skeleton| {
            let bones: Vec<(Vec3, Vec3)> = s
                .parents
                .iter()
                .enumerate()
                .map(|(j, p)| (s.positions[p.unwrap_or(j)], s.positions[j]))
                .collect();
            let nearest_bone =
                |p: Vec3| bones.iter().map(|&(a, b)| segment_distance(p, a, b)).fold(f32::INFINITY, f32::min);
            let covered = cloud.positions.iter().map(|&p| nearest_bone(p)).sum::<f32>() / cloud.len() as f32;
            let outside = s
                .positions
                .iter()
                .map(|&j| {
                    let distance = |k: usize| cloud.positions[k].distance_squared(j);
                    let k = (0..cloud.len()).min_by(|&a, &b| distance(a).total_cmp(&distance(b))).unwrap();
                    (j - cloud.positions[k]).dot(cloud.normals[k]).max(0.0)
                })
                .sum::<f32>()
                / s.len() as f32;
            covered + outside
        };
        let (near, beside) = (chain(0.0), chain(1.5));
        assert_eq!(fit_score(&near, &surface), by_point(&near));
        assert_eq!(fit_score(&beside, &surface), by_point(&beside));
        assert!(fit_score(&near, &surface) < fit_score(&beside, &surface), "a chain off the mesh fits worse");
    }

    #[test]
    fn each_cloud_of_a_pick_gives_its_own_greedy_skeleton_and_a_share_of_the_rest() {
        let learned = Learned::shipped().unwrap();
        let mesh = lopsided();
        let clouds: Vec<PointCloud> =
            (0..3).map(|i| PointCloud::sample(&mesh, 256, cloud_seed(7, i)).unwrap()).collect();
        assert_eq!(clouds[0], PointCloud::sample(&mesh, 256, 7).unwrap(), "cloud 0 is the seed's own");
        assert_ne!(clouds[1], clouds[2]);
        let tokens = |clouds: &[&PointCloud], candidates| {
            let options = RigOptions { candidates, ..learned.options };
            learned.rigger().skeleton_tokens(clouds, &options).0
        };
        let all = tokens(&[&clouds[0], &clouds[1], &clouds[2]], 7);
        assert_eq!(all.len(), 7);
        // Greedy skeletons first, one per cloud, each what that cloud alone decodes to: the
        // batch keeps its rows apart.
        for (i, cloud) in clouds.iter().enumerate() {
            assert_eq!(all[i], tokens(&[cloud], 1)[0], "cloud {i}");
        }
        assert!(all[0] != all[1] || all[1] != all[2], "the clouds read alike, so this checks nothing");
        // Then the sampled ones, cloud by cloud (shares 3, 2, 2): cloud 0's two come first, drawn
        // as a single-cloud pick of 3 draws them.
        let alone = tokens(&[&clouds[0]], 3);
        assert_eq!(alone.len(), 3);
        assert_eq!(alone[0], all[0]);
        assert_eq!(alone[1..], all[3..5]);
    }

    #[test]
    fn a_view_reads_the_mesh_turned_in_model_space_and_maps_back() {
        let local = lopsided();
        let turns: Vec<Quat> = view_turns().collect();
        assert_eq!((turns.len(), turns[0]), (MAX_ORIENTATIONS, Quat::IDENTITY));
        let mut off_centre = false;
        for &turn in &turns[1..] {
            // Each turned view tilts the up axis by the view's angle.
            let tilt = (turn * Vec3::Y).angle_between(Vec3::Y).to_degrees();
            assert!((tilt - VIEW_TILT_DEGREES).abs() < 1e-3, "{tilt}");
            let view = View::turned(&local, turn);
            assert!(view.is_turned());
            let (lo, hi) = view.mesh.bounds().unwrap();
            assert!(((hi - lo).max_element() - 2.0).abs() < 1e-5 && (lo + hi).length() < 1e-5, "model space");
            assert!(view.space.scale != 1.0, "{:?}", view.space);
            off_centre |= view.space.center.length() > 0.01;
            for (v, p) in view.mesh.positions.iter().zip(&local.positions) {
                assert!(view.back(*v).distance(*p) < 1e-5, "{v} maps back to {p}");
            }
        }
        assert!(off_centre, "a tilt to the side moves the lopsided mesh's box");
    }

    #[test]
    fn a_skeleton_from_a_turned_view_comes_back_inside_the_mesh_box() {
        let local = lopsided();
        let (lo, hi) = local.bounds().unwrap();
        let view = View::turned(&local, view_turns().nth(3).unwrap());
        // In the view's space: a joint inside the mesh, one on its parent once moved into the
        // mesh's box (both beyond the box's corner), one at the view's box corner.
        let inside = Vec3::new(0.0, 0.0, 0.0);
        let corner = view.space.apply(view.turn * (hi + Vec3::splat(0.3)));
        let beyond = view.space.apply(view.turn * (hi + Vec3::splat(0.6)));
        let edge = view.mesh.bounds().unwrap().0;
        let skeleton = Skeleton {
            names: (0..4).map(|j| j.to_string()).collect(),
            positions: vec![inside, corner, beyond, edge],
            parents: vec![None, Some(0), Some(1), Some(0)],
        };
        let back = view.skeleton_back(skeleton.clone(), &local);
        assert_eq!(back.len(), 3, "the joint on its parent is merged");
        assert!(back.validate().is_ok());
        assert!((back.positions[0] - view.back(inside)).length() < 1e-6);
        assert!((back.positions[1] - hi).length() < 1e-5, "{}", back.positions[1]);
        for p in &back.positions {
            assert!(p.cmpge(lo).all() && p.cmple(hi).all(), "{p} outside {lo}..{hi}");
        }
        // Upright, a skeleton is left as it is.
        assert_eq!(View::upright(&local).skeleton_back(skeleton.clone(), &local), skeleton);
    }

    #[test]
    fn a_joint_in_empty_space_is_pulled_into_the_mesh_and_the_others_stay() {
        // A tube of radius 0.1 along +Y from 0 to 1.
        let mesh = armo_testkit::rigged_tube(1.0, 11, 2).mesh;
        let inside = Vec3::new(0.0, 0.5, 0.0);
        let on_the_surface = Vec3::new(0.105, 0.3, 0.0);
        // Voxels are 1/64 here: about 1.5 voxels from the nearest solid voxel's centre (within the
        // margin), then about 3 (beyond it).
        let just_beyond = Vec3::new(0.125, 0.4, 0.0);
        let beyond_the_margin = Vec3::new(0.15, 0.6, 0.0);
        let far_outside = Vec3::new(0.6, 0.7, 0.0);
        let mut skeleton = Skeleton {
            names: (0..5).map(|j| j.to_string()).collect(),
            positions: vec![inside, on_the_surface, just_beyond, beyond_the_margin, far_outside],
            parents: vec![None, Some(0), Some(1), Some(2), Some(3)],
        };
        pull_inside(&mut skeleton, &mesh, &Solid::of(&mesh));
        assert_eq!(skeleton.positions[..3], [inside, on_the_surface, just_beyond]);
        for (pulled, y) in [(skeleton.positions[3], 0.6), (skeleton.positions[4], 0.7)] {
            assert!(pulled.x.hypot(pulled.z) < 0.115 && (pulled.y - y).abs() < 0.03, "{pulled}");
        }
    }

    #[test]
    fn joints_pulled_from_one_spot_do_not_meet() {
        let mesh = armo_testkit::rigged_tube(1.0, 11, 2).mesh;
        let outside = Vec3::new(0.6, 0.5, 0.0);
        let mut skeleton = Skeleton {
            names: (0..4).map(|j| j.to_string()).collect(),
            positions: vec![Vec3::new(0.0, 0.2, 0.0), outside, outside + Vec3::new(0.0, 0.001, 0.0), outside],
            parents: vec![None, Some(0), Some(1), Some(2)],
        };
        pull_inside(&mut skeleton, &mesh, &Solid::of(&mesh));
        let p = &skeleton.positions;
        for j in 1..4 {
            assert!(p[j].x.hypot(p[j].z) < 0.115 && (p[j].y - 0.5).abs() < 0.05, "{}", p[j]);
            for k in 0..j {
                assert!(p[j].distance(p[k]) > 0.01, "joints {k} and {j} meet at {}", p[j]);
            }
        }
    }

    #[test]
    fn a_pulled_joint_stays_in_the_mesh_box() {
        // Across the tube's narrow axes the voxel grid is centred on the box with a fraction of
        // a voxel to spare, so the centre of a voxel the skin passes through can lie outside it.
        let mesh = armo_testkit::rigged_tube(1.0, 11, 2).mesh;
        let (lo, hi) = mesh.bounds().unwrap();
        let mid = 0.5 * (lo.y + hi.y);
        let mut skeleton = Skeleton {
            names: vec!["a".into(), "b".into()],
            positions: vec![Vec3::new(0.0, mid, 0.0), Vec3::new(hi.x + 0.5, mid, 0.0)],
            parents: vec![None, Some(0)],
        };
        pull_inside(&mut skeleton, &mesh, &Solid::of(&mesh));
        let p = skeleton.positions[1];
        assert!(p.cmpge(lo).all() && p.cmple(hi).all(), "{p} outside {lo}..{hi}");
        assert!(hi.x - p.x < 0.05, "pulled onto the near side: {p}");
    }

    #[test]
    fn a_joint_on_its_parent_is_merged_into_it() {
        let mut s = chain(0.0);
        s.positions[1] = s.positions[0];
        let merged = without_zero_length_bones(s);
        assert_eq!(merged.names, ["joint0", "joint1"]);
        assert_eq!(merged.positions, [chain(0.0).positions[0], chain(0.0).positions[2]]);
        assert_eq!(merged.parents, [None, Some(0)]);
        assert_eq!(without_zero_length_bones(chain(0.0)), chain(0.0));
    }

    #[test]
    fn the_candidate_between_the_others_disagrees_least() {
        let candidates = [chain(-0.2), chain(0.0), chain(0.25)];
        let d = disagreement(&candidates, 3, 1.0);
        assert!(d[1] < d[0] && d[1] < d[2], "{d:?}");
        // Off, or with nothing to compare with, it costs nothing.
        assert_eq!(disagreement(&candidates, 3, 0.0), vec![0.0; 3]);
        assert_eq!(disagreement(&candidates[..1], 1, 1.0), vec![0.0]);
    }

    /// The geometric baseline's candidate, after the network's, is measured against them but
    /// does not vote: their disagreements are what they are without it.
    #[test]
    fn a_candidate_that_does_not_vote_is_measured_against_the_voters_only() {
        let candidates = [chain(-0.2), chain(0.0), chain(0.25), chain(1.0)];
        let d = disagreement(&candidates, 3, 1.0);
        assert_eq!(d[..3], disagreement(&candidates[..3], 3, 1.0)[..]);
        // Each chain's joints sit `offset` apart from the other's, so CD-J2J is the offset gap.
        let gap =
            |a: f32, b: f32| armo_eval::joint_chamfer(&chain(a), &chain(b), &Normalization::IDENTITY) as f32;
        let expected = (gap(1.0, -0.2) + gap(1.0, 0.0) + gap(1.0, 0.25)) / 3.0;
        assert!((d[3] - expected).abs() < 1e-6, "{} against {expected}", d[3]);
        assert!(d[3] > d[0], "the far one disagrees most");
    }

    /// The baseline's skeleton is a candidate only within the decoding's joint bounds, which
    /// every candidate keeps; its cap is the baseline's own unless the bounds are lower.
    #[test]
    fn the_geometric_candidate_keeps_the_joint_bounds() {
        let mut learned = Learned::shipped().unwrap();
        let mesh = lopsided();
        let own = crate::Geometric::default().skeleton(&mesh).unwrap();
        let candidate = learned.geometric_candidate(&mesh).expect("the tubes have a volume");
        assert_eq!(candidate.positions, own.positions, "within the bounds it is the baseline's skeleton");
        learned.options.decode.min_joints = own.len() + 1;
        assert!(learned.geometric_candidate(&mesh).is_none(), "too few joints");
        // A lower --max-joints is the baseline's cap too.
        learned.options.decode.min_joints = 1;
        learned.options.decode.max_joints = 4;
        let capped = crate::Geometric { max_joints: 4, ..Default::default() }.skeleton(&mesh).unwrap();
        assert!(capped.len() < own.len(), "the cap removes joints here ({} of {})", capped.len(), own.len());
        let expected = (capped.len() <= 4).then_some(capped.positions);
        assert_eq!(learned.geometric_candidate(&mesh).map(|s| s.positions), expected);
    }

    #[test]
    fn a_refined_joint_moves_to_the_mean_of_its_matches_within_the_radius() {
        let mut near = chain(0.1);
        near.positions[2].x = 0.5; // too far from the pick's joint c to count
        let candidates = [chain(0.0), near, chain(0.05)];
        let moved = refined(&candidates, 0, 0.2);
        let expected = [Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.05, 0.3, 0.0), Vec3::new(0.025, 0.6, 0.0)];
        for (got, want) in moved.positions.iter().zip(expected) {
            assert!(got.distance(want) < 1e-6, "{got} against {want}");
        }
        assert_eq!((moved.names, moved.parents), (chain(0.0).names, chain(0.0).parents));
        // Off, the pick is as decoded.
        assert_eq!(refined(&candidates, 0, 0.0), chain(0.0));
    }
}
