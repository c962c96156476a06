use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use armo_pipeline::{EvalSource, GroundTruth, evaluate, skeleton_method, skinning_method};

/// Measure rigs with the papers' metrics (RigNet's protocol, as in ARMO's Table 1).
///
/// Prints IoU, precision, recall and CD-J2J/J2B/B2B (%, evaluation space: the GT mesh scaled to
/// a longest side of 1) per category and overall, with a failed-model count. Predictions come
/// from a folder (--pred) or from running a method on each GT mesh (--method). --skin adds the
/// skinning figures (L1, influence precision/recall, deformation error).
///
/// Examples:
///   armo eval --gt ../shared/data/rigged --method geometric
///   armo eval --gt ../shared/data/rigged --skin-method gvb
///   armo eval --gt dataset/ --pred predictions/ --split test --json results.json
#[derive(clap::Args)]
pub struct Args {
    /// Ground truth: a folder with manifest.csv (categories from it) or any folder of rigged files.
    #[arg(long)]
    gt: PathBuf,
    /// Folder of predicted rigs, named like the GT files (any supported format) or ID_rig.txt.
    #[arg(long, conflicts_with = "method")]
    pred: Option<PathBuf>,
    /// Run this skeleton method on each GT mesh instead of reading predictions.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::SKELETON_METHODS))]
    method: Option<String>,
    /// Run this skinning method on each GT mesh with its GT skeleton and report SPEC §3 figures.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::SKINNING_METHODS))]
    skin_method: Option<String>,
    #[command(flatten)]
    gvb: super::GvbArgs,
    /// With --pred: also compare the predicted weights (the predictions must keep the GT mesh
    /// and skeleton).
    #[arg(long)]
    skin: bool,
    /// Only models of this split (datasets built by armo have train/test).
    #[arg(long)]
    split: Option<String>,
    /// Also write every model's metrics and the summaries as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let gt = GroundTruth::open(&args.gt, args.split.as_deref())?;
    let skeleton = args.method.as_deref().map(skeleton_method).transpose()?;
    let skinning =
        args.skin_method.as_deref().map(|m| skinning_method(m, &args.gvb.options())).transpose()?;
    let source = match (&args.pred, &skeleton, &skinning) {
        (Some(dir), None, None) => EvalSource::Predictions(dir.clone()),
        (None, None, None) => bail!("say what to evaluate: --pred DIR, --method NAME or --skin-method NAME"),
        (Some(_), _, _) => bail!("--pred cannot be combined with --method or --skin-method"),
        (None, s, k) => EvalSource::Methods { skeleton: s.as_deref(), skinning: k.as_deref() },
    };
    let bar = super::progress(gt.manifest.entries.len(), "evaluating");
    let start = Instant::now();
    let table = evaluate(&gt, &source, args.skin, &|| bar.inc(1));
    bar.finish_and_clear();
    let seconds = start.elapsed().as_secs_f64();
    if table.rows.iter().any(|r| r.skeleton.is_some()) {
        println!("Skeleton (SPEC §2, %):\n\n{}", table.skeleton_markdown());
    }
    if table.rows.iter().any(|r| r.skin.is_some()) {
        println!("Skinning (SPEC §3):\n\n{}", table.skin_markdown());
    }
    let failed: Vec<_> = table.rows.iter().filter(|r| r.error.is_some()).collect();
    for r in &failed {
        eprintln!("failed: {}: {}", r.id, r.error.as_deref().unwrap_or(""));
    }
    eprintln!("{} models in {seconds:.1} s ({} failed)", table.rows.len(), failed.len());
    if let Some(path) = &args.json {
        let json =
            serde_json::json!({ "rows": table.rows, "summaries": table.summaries(), "seconds": seconds });
        let text = serde_json::to_string_pretty(&json)?;
        armo_io::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    }
    Ok(())
}
