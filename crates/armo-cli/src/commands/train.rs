use std::path::PathBuf;

use anyhow::Result;
use armo_core::LabelledModel;
use armo_nn::ORDERING;
use armo_train::dataset::{RealSplit, load_real};
use armo_train::rig::{AnyRigRun, DirectTask, HeldOutShape};
use armo_train::{
    Progress, RigTask, RigTrainingSet, RunConfig, RunPlan, ShapeSet, TrainJob, TrainSummary, TrainingSet,
    ValidationSet, held_out_real,
};
use indicatif::ProgressBar;

/// Train armo's networks.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    model: Model,
}

#[derive(clap::Subcommand)]
enum Model {
    Arae(ArAeArgs),
    Rig(RigArgs),
}

/// Train the skeleton auto-encoder (ArAE, paper §4.2) on generated skeletons and real rigs.
///
/// Batches mix skeletons streamed from the generator (all 8 categories in equal shares) with
/// real rigged models (categories in equal shares), posed at random by the online pose
/// augmentation. Every --validate-every steps (config) held-out skeletons — generated ones and
/// the real models' 20:1 test split — are encoded and decoded greedily and scored by CD-J2J.
///
/// The run folder holds config.json, log.csv, validation.csv, loss.png (blue: loss; red/green:
/// generated/real CD-J2J %), checkpoint/ (weights, optimizer, step) and, at the end,
/// model.safetensors. Stop any time: --resume continues bit-identically from the checkpoint.
/// To fine-tune, set train.init_from in the config to a run folder: its weights, a fresh optimizer.
///
/// Examples:
///   armo train arae --config configs/arae-small.json --data ../shared/data/rigged --out runs/arae
///   armo train arae --config configs/arae-small.json --data ../shared/data/rigged --out runs/arae --resume
///   armo train arae --config configs/arae-finetune.json --data ../shared/data/rigged --out runs/arae-ft
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
struct ArAeArgs {
    #[command(flatten)]
    run: RunArgs,
}

/// What every `armo train` command takes.
#[derive(clap::Args)]
struct RunArgs {
    /// Run config (JSON; see configs/: arae-*.json for the ArAE, rig-*.json for the rigger).
    #[arg(long)]
    config: PathBuf,
    /// Real rigged models: a folder with manifest.csv (its split column, or a 20:1 split per
    /// category when it has none), or a Parquet shard / folder of shards from `armo synth
    /// --format parquet` (all used for training). Without it, generated data only.
    #[arg(long)]
    data: Option<PathBuf>,
    /// Run folder (created; must not hold a run unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from its checkpoint.
    #[arg(long)]
    resume: bool,
    /// Stop (with a checkpoint) after this step, to split a long run across sessions.
    #[arg(long)]
    stop_after: Option<u64>,
}

pub fn run(args: Args) -> Result<()> {
    match args.model {
        Model::Arae(a) => train_arae(a),
        Model::Rig(a) => train_rig(a),
    }
}

fn train_arae(ArAeArgs { run: args }: ArAeArgs) -> Result<()> {
    let run = RunConfig::load(&args.config)?;
    let (train, test) = real_models(args.data.as_deref())?;
    let real_validation = held_out_real(&test, 0, run.data.pose_max_degrees, run.model.max_joints);
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, train);
    eprintln!("real models drawn by category: {}", data.real_models().summary());
    let validation = vec![
        ValidationSet {
            name: "generated".into(),
            skeletons: data.generated_validation(run.train.validation_skeletons),
        },
        ValidationSet {
            name: "real".into(),
            skeletons: real_validation.into_iter().take(run.train.validation_skeletons).collect(),
        },
    ];
    let progress = Bar(ProgressBar::new(0));
    let job = TrainJob {
        run: &run,
        data: &data,
        validation: &validation,
        out: &args.out,
        resume: args.resume,
        stop_after: args.stop_after,
    };
    let summary = armo_train::train(&job, &progress)?;
    progress.0.finish_and_clear();
    report(&args.out, &summary, run.train.steps, "tokens");
    Ok(())
}

/// Train the learned rigger (paper §4.2, Fig. 3b): a point encoder and a latent denoiser that
/// predict, from 1,024 surface points of a mesh, the latent a frozen ArAE decodes into its skeleton.
/// A config whose model section has no diffusion (configs/rig-direct-*.json) trains the direct
/// variant instead (the paper's "only GPT"): the point encoder's tokens go straight into the
/// ArAE's decoder, which is fine-tuned with it by next-token cross-entropy.
///
/// Each example is a mesh and its skeleton — generated (all 8 categories, the config's mix of
/// smooth and low-poly styles) or real (categories in equal shares) — posed at random with the
/// mesh deformed by its own weights, mirrored at random, in model space. The ArAE (config "arae",
/// a run folder) stays frozen; it and the latent statistics are copied into the run folder, which
/// is then a model folder for `armo rig --model`. Every --validate-every steps (config) held-out
/// meshes — generated ones and the real models' 20:1 test split, at rest — are rigged (DDIM, greedy
/// decoding) and their skeletons scored by CD-J2J.
///
/// Stop any time: --resume continues bit-identically from the checkpoint.
///
/// Examples:
///   armo train rig --config configs/rig-small.json --data ../shared/data/rigged --out runs/rig
///   armo train rig --config configs/rig-small.json --data ../shared/data/rigged --out runs/rig --resume
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
struct RigArgs {
    #[command(flatten)]
    run: RunArgs,
}

fn train_rig(RigArgs { run: args }: RigArgs) -> Result<()> {
    let run = AnyRigRun::load(&args.config)?;
    let (arae_path, data_config, sampling, train_config) = match &run {
        AnyRigRun::Diffusion(r) => (&r.arae, &r.data, r.model.sampling(), &r.train),
        AnyRigRun::Direct(r) => (&r.arae, &r.data, r.model.sampling(), &r.train),
    };
    let (train, test) = real_models(args.data.as_deref())?;
    let arae = RunConfig::load(&armo_train::RunDir::new(std::path::Path::new(arae_path)).config())?;
    let data = RigTrainingSet::new(data_config.clone(), sampling, arae.model.quantizer(), train);
    eprintln!("real models drawn by category: {}", data.real_models().summary());
    let count = train_config.validation_skeletons;
    let real: Vec<HeldOutShape> = test
        .iter()
        .enumerate()
        .filter_map(|(i, m)| HeldOutShape::new(format!("{} rest", m.id), &m.model, sampling, i as u64))
        .filter(|s| s.skeleton.skeleton.len() <= data_config.max_joints)
        .take(count)
        .collect();
    let validation = vec![
        ShapeSet { name: "generated".into(), shapes: data.generated_validation(count) },
        ShapeSet { name: "real".into(), shapes: real },
    ];
    let progress = Bar(ProgressBar::new(0));
    let plan = RunPlan { out: &args.out, resume: args.resume, stop_after: args.stop_after };
    let (summary, unit) = match &run {
        AnyRigRun::Diffusion(r) => {
            (armo_train::train_task(&RigTask::new(r, &data, &validation)?, plan, &progress)?, "examples")
        }
        AnyRigRun::Direct(r) => {
            (armo_train::train_task(&DirectTask::new(r, &data, &validation)?, plan, &progress)?, "tokens")
        }
    };
    progress.0.finish_and_clear();
    report(&args.out, &summary, train_config.steps, unit);
    Ok(())
}

/// The real models of `--data` as (train, held out), reporting what was skipped.
fn real_models(data: Option<&std::path::Path>) -> Result<(Vec<LabelledModel>, Vec<LabelledModel>)> {
    let RealSplit { train, test, skipped } = match data {
        Some(dir) => load_real(dir)?,
        None => RealSplit::default(),
    };
    for s in &skipped {
        eprintln!("skipped {s}");
    }
    eprintln!("real models: {} train, {} held out", train.len(), test.len());
    Ok((train, test))
}

fn report(out: &std::path::Path, summary: &TrainSummary, steps: u64, unit: &str) {
    if summary.last_loss.is_nan() {
        eprintln!("{}: the run had already reached step {}; nothing to do", out.display(), summary.step);
    } else {
        eprintln!(
            "step {} of {steps}: loss {:.4}, {:.0} s of training, {} {unit}",
            summary.step, summary.last_loss, summary.seconds, summary.tokens
        );
    }
}

struct Bar(ProgressBar);

impl Progress for Bar {
    fn start(&self, first: u64, last: u64) {
        self.0.set_length(last);
        self.0.set_position(first);
        self.0.set_style(
            indicatif::ProgressStyle::with_template(
                "training [{bar:30}] {pos}/{len} loss {msg} {elapsed_precise} ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
    }
    fn step(&self, step: u64, loss: f64) {
        self.0.set_position(step);
        self.0.set_message(format!("{loss:.4}"));
    }
    fn message(&self, text: &str) {
        // `println` prints nothing while the bar is hidden (stderr not a terminal, as in a log
        // file), where what a run says about its start matters most.
        self.0.suspend(|| eprintln!("{text}"));
    }
}
