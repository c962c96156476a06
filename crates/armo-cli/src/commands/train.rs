use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use armo_io::manifest::Manifest;
use armo_model::data::{RealModel, TrainingData, held_out_real};
use armo_model::train::{ORDERING, Progress};
use armo_model::{RunConfig, ValidationSet};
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
    if run.data.max_joints > run.model.max_joints {
        bail!("{}: data.max_joints exceeds model.max_joints", args.config.display());
    }
    let (train, test) = match &args.data {
        Some(dir) => load_real(dir)?,
        None => (Vec::new(), Vec::new()),
    };
    eprintln!("real models: {} train, {} held out", train.len(), test.len());
    let real_validation = held_out_real(&test, 0, run.data.pose_max_degrees, run.model.max_joints);
    let data = TrainingData::new(run.data.clone(), run.model.quantizer(), ORDERING, train);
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
    let summary =
        armo_model::train(&run, &data, &validation, &args.out, args.resume, args.stop_after, &progress)?;
    progress.0.finish_and_clear();
    eprintln!(
        "step {} of {}: loss {:.4}, {:.0} s of training, {} tokens",
        summary.step, run.train.steps, summary.last_loss, summary.seconds, summary.tokens
    );
    Ok(())
}

/// Real rigged models split into (train, test).
pub(crate) fn load_real(dir: &Path) -> Result<(Vec<RealModel>, Vec<RealModel>)> {
    if let Some(shards) = parquet_shards(dir)? {
        let mut train = Vec::new();
        for shard in shards {
            for r in armo_data::read_parquet(&shard)? {
                if r.model.rig.is_some() {
                    train.push(RealModel { id: r.id, category: r.category, model: r.model });
                }
            }
        }
        return Ok((train, Vec::new()));
    }
    let mut manifest =
        Manifest::read(dir).with_context(|| format!("{}: --data needs a manifest.csv", dir.display()))?;
    manifest.assign_missing_splits();
    let (mut train, mut test) = (Vec::new(), Vec::new());
    for entry in &manifest.entries {
        let path = manifest.path_of(entry);
        let model = armo_io::read_model(&path).with_context(|| format!("{}", path.display()))?;
        if model.rig.is_none() {
            eprintln!("skipped {}: no skeleton", path.display());
            continue;
        }
        let real = RealModel { id: entry.id.clone(), category: entry.category.clone(), model };
        if entry.split.as_deref() == Some("test") { test.push(real) } else { train.push(real) }
    }
    Ok((train, test))
}

/// The Parquet shards at `path` (a file, or a folder holding `*.parquet` and no manifest).
fn parquet_shards(path: &Path) -> Result<Option<Vec<PathBuf>>> {
    let is_parquet = |p: &Path| p.extension().is_some_and(|e| e == "parquet");
    if path.is_file() && is_parquet(path) {
        return Ok(Some(vec![path.to_path_buf()]));
    }
    if !path.is_dir() || path.join("manifest.csv").is_file() {
        return Ok(None);
    }
    let mut shards: Vec<PathBuf> = std::fs::read_dir(path)
        .with_context(|| format!("{}: cannot list", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_parquet(p))
        .collect();
    shards.sort();
    Ok((!shards.is_empty()).then_some(shards))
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
