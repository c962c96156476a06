use std::path::PathBuf;

use anyhow::Result;
use armo_nn::ORDERING;
use armo_train::dataset::{RealSplit, load_real};
use armo_train::{Progress, RunConfig, TrainJob, TrainingSet, ValidationSet, held_out_real};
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
    /// Run config (JSON: model, data and train sections; see configs/).
    #[arg(long)]
    config: PathBuf,
    /// Real rigged models: a folder with manifest.csv (its split column, or a 20:1 split per
    /// category when it has none), or a Parquet shard / folder of shards from `armo synth
    /// --format parquet` (all used for training). Without it, generated skeletons only.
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
    }
}

fn train_arae(args: ArAeArgs) -> Result<()> {
    let run = RunConfig::load(&args.config)?;
    let RealSplit { train, test, skipped } = match &args.data {
        Some(dir) => load_real(dir)?,
        None => RealSplit::default(),
    };
    for s in &skipped {
        eprintln!("skipped {s}");
    }
    eprintln!("real models: {} train, {} held out", train.len(), test.len());
    let real_validation = held_out_real(&test, 0, run.data.pose_max_degrees, run.model.max_joints);
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, train);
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
    if summary.last_loss.is_nan() {
        eprintln!("{}: the run had already reached step {}; nothing to do", args.out.display(), summary.step);
    } else {
        eprintln!(
            "step {} of {}: loss {:.4}, {:.0} s of training, {} tokens",
            summary.step, run.train.steps, summary.last_loss, summary.seconds, summary.tokens
        );
    }
    Ok(())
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
        self.0.println(text);
    }
}
