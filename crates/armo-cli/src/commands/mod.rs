pub mod animate;
pub mod bench;
pub mod compare;
pub mod convert;
pub mod dataset;
pub mod eval;
pub mod inspect;
pub mod render;
pub mod rig;
pub mod skin;
pub mod synth;
pub mod train;
pub mod transfer;
pub mod view;

use std::path::Path;

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressStyle};

/// The error and its causes on one line, leaving out a cause whose text the line already holds
/// (many errors repeat their source in their own message).
pub fn error_text(error: &anyhow::Error) -> String {
    let mut text = error.to_string();
    for cause in error.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}

/// Refuses an `output` whose writing would replace one of `inputs` (or a file an input reads,
/// such as a RigNet rig's mesh), and says when writing it also replaces a file beside it that
/// the user did not name.
pub fn check_output(output: &Path, inputs: &[&Path]) -> Result<()> {
    let read: Vec<std::path::PathBuf> = inputs.iter().flat_map(|input| armo_io::input_paths(input)).collect();
    for written in armo_io::output_paths(output)? {
        let Ok(real) = written.canonicalize() else { continue };
        if let Some(input) = read.iter().find(|i| i.canonicalize().ok().as_ref() == Some(&real)) {
            bail!(
                "{}: writing it would replace the input {}; choose another output",
                output.display(),
                input.display()
            );
        }
        if written != output {
            tracing::warn!("{}: also replaces {} (written beside it)", output.display(), written.display());
        }
    }
    Ok(())
}

/// A progress bar with ETA on stderr (hidden when stderr is not a terminal).
pub fn progress(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed_precise} ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// The skinning methods' options, shared by the commands that skin.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SkinningArgs {
    /// auto: which separate parts follow one bone rigidly. auto: a part whose nearest-bone
    /// area is mostly (--rigid-share) one joint's; on: every part, to its main joint; off: none
    /// (smooth weights everywhere).
    #[arg(long, value_parser = ["auto", "on", "off"])]
    rigid_parts: Option<String>,
    /// auto: the share of a part's area its main joint must hold to bind it rigidly (default 0.5).
    #[arg(long)]
    rigid_share: Option<f32>,
    /// auto: the method for the parts that are not rigid (default bone-heat).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skinning_methods().into_iter().filter(|m| *m != "auto")))]
    smooth: Option<String>,
    /// Bone heat's constant c of heat = c / distance² (default 3; Pinocchio's is 1): larger
    /// keeps weights closer to their own bone.
    #[arg(long)]
    heat: Option<f32>,
    /// GVB voxel resolution (voxels along the longest side; default 128, Maya's 256).
    #[arg(long)]
    resolution: Option<usize>,
    /// GVB falloff α in [0, 1] (Maya's default 0.2): higher makes weights fall off faster.
    #[arg(long)]
    falloff: Option<f32>,
    /// Influences kept per vertex by GVB and bone heat (default 4; glTF engines read 4).
    #[arg(long)]
    max_influences: Option<usize>,
}

/// Options of the learned rigger (`--method learned`).
#[derive(clap::Args, Clone, Debug)]
pub struct LearnedArgs {
    /// Model folder of the learned rigger (an `armo train rig` run). Default: the model shipped
    /// inside armo.
    #[arg(long)]
    model: Option<std::path::PathBuf>,
    /// Seed of the surface points, the diffusion noise and the sampled candidates: the same seed
    /// gives the same rig.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Surface points read from the mesh, 64 to 16,384 (default: the count the model trained
    /// with, 1,024 for the shipped one; more read the shape more steadily and cost some time).
    #[arg(long)]
    points: Option<usize>,
    /// Skeletons decoded per mesh (the first greedily, the others sampled); the one that fits
    /// the mesh best (surface covered by bones, no joint outside) and agrees most with the others
    /// is kept. 1 is fastest; at most 64.
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_CANDIDATES)]
    candidates: usize,
    /// Orientations the mesh is read in, 1 to 5: upright (1, the default, reads only that), then
    /// tilted 25° forward, back, left and right. With more than 1, each orientation is scored on
    /// 8 candidates and the best-scoring one is decoded with --candidates, so a tilted or posed
    /// mesh is read turned back; each extra orientation adds 8 decodes.
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_ORIENTATIONS)]
    orientations: usize,
    /// Point clouds (samplings of the surface) the candidates are shared among, 1 to 16: each
    /// cloud is read on its own and gives a greedy skeleton and sampled ones, all scored on every
    /// cloud's points, so the pick keeps what several readings agree on rather than one sample's
    /// accidents. The same number of skeletons is decoded, though other readings can give longer
    /// ones.
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_CLOUDS)]
    clouds: usize,
    /// What each joint adds to a candidate's fit score (model-space units; 0: the best cover
    /// wins, which favours extra joints; higher: fewer joints).
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_JOINT_COST)]
    joint_cost: f32,
    /// Weight of a candidate's disagreement with the other candidates (its mean joint distance
    /// to them) in the pick: the skeleton the samples agree on wins more often (0: fit alone).
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_CONSENSUS)]
    consensus: f32,
    /// Radius (model space, where the mesh's longest side is 2) within which the picked
    /// skeleton's joints are averaged with the other candidates' matching joints (0: off).
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_REFINE_RADIUS)]
    refine: f32,
    /// Largest turn, in degrees (0 to 45; 0: off), by which the kept skeleton's bones are turned
    /// about their parent joints to lie along the mesh's medial axis, from the root down and then
    /// in halving turns: a posed mesh is often read with its limbs part way to where they would
    /// be at rest; after the joints are pulled inside, a second fit from a quarter of the turn
    /// lays the bones back along the axis. Bone lengths and the tree are kept.
    #[arg(long, default_value_t = armo_skeleton::learned::DEFAULT_POSE_FIT)]
    pose_fit: f32,
    /// Also put the geometric baseline's skeleton among the candidates, BIAS added to its pick
    /// score (-1 to 1, lower: kept more often; without a value -0.1). It is kept where it fits
    /// the mesh better than what the network's samples agree on, most often on posed meshes.
    /// Off by default: better on the generated tuning set, level on held-out generated shapes,
    /// lower in IoU and precision on the real test split (docs/RESULTS.md). With --orientations
    /// it joins only the chosen view's pick.
    #[arg(long, value_name = "BIAS", num_args = 0..=1, require_equals = true, default_missing_value = "-0.1")]
    geometric_candidate: Option<f32>,
    /// Sampling temperature of the candidates after the first, greedy one (direct models such
    /// as the shipped one; above 0, at most 2): higher gives more varied candidates.
    #[arg(long, default_value_t = armo_nn::CANDIDATE_TEMPERATURE)]
    temperature: f32,
    /// DDIM denoising steps (more: slower, sometimes finer).
    #[arg(long, default_value_t = armo_nn::SamplerOptions::default().steps)]
    steps: usize,
    /// Classifier-free guidance scale (1 = none; above 1 follows the mesh more strongly).
    #[arg(long, default_value_t = armo_nn::SamplerOptions::default().guidance)]
    guidance: f32,
    /// Fewest joints the skeleton may have.
    #[arg(long, default_value_t = 1)]
    min_joints: usize,
    /// Most joints the skeleton may have (default and limit: the model's cap, 64 for the
    /// shipped one).
    #[arg(long)]
    max_joints: Option<usize>,
}

impl LearnedArgs {
    pub fn options(&self) -> armo_pipeline::SkeletonOptions {
        armo_pipeline::SkeletonOptions {
            model: self.model.clone(),
            seed: self.seed,
            points: self.points,
            candidates: self.candidates,
            orientations: self.orientations,
            clouds: self.clouds,
            joint_cost: self.joint_cost,
            consensus: self.consensus,
            refine: self.refine,
            pose_fit: self.pose_fit,
            geometric_bias: self.geometric_candidate,
            temperature: self.temperature,
            steps: self.steps,
            guidance: self.guidance,
            min_joints: self.min_joints,
            max_joints: self.max_joints,
        }
    }
}

impl SkinningArgs {
    pub fn options(&self) -> armo_pipeline::SkinningOptions {
        armo_pipeline::SkinningOptions {
            resolution: self.resolution,
            falloff: self.falloff,
            max_influences: self.max_influences,
            heat: self.heat,
            rigid_parts: self.rigid_parts.as_deref().map(|m| m.parse().expect("clap checked the value")),
            rigid_share: self.rigid_share,
            smooth: self.smooth.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    #[derive(Parser)]
    struct Learned {
        input: std::path::PathBuf,
        #[command(flatten)]
        args: super::LearnedArgs,
    }

    /// `--geometric-candidate` alone means the library's bias, which clap's attribute repeats as
    /// text, and leaves the next word to the input; off without the flag.
    #[test]
    fn the_geometric_candidate_flag_alone_gives_the_default_bias() {
        let parse = |argv: &[&str]| Learned::parse_from(argv);
        let bias = |argv: &[&str]| parse(argv).args.options().geometric_bias;
        assert_eq!(bias(&["armo", "a.obj"]), None);
        let alone = parse(&["armo", "--geometric-candidate", "a.obj"]);
        assert_eq!(alone.args.options().geometric_bias, Some(armo_skeleton::learned::DEFAULT_GEOMETRIC_BIAS));
        assert_eq!(alone.input, std::path::Path::new("a.obj"));
        assert_eq!(bias(&["armo", "--geometric-candidate=-0.3", "a.obj"]), Some(-0.3));
    }
}
