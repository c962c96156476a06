use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use armo_eval::Table;
use armo_nn::{DecodeOptions, ORDERING, Pick, Search};
use armo_pipeline::{EvalSource, GroundTruth, Poses, evaluate, skeleton_method, skinning_method};
use armo_train::dataset::load_real;
use armo_train::{TrainingSet, ValidationSet, held_out_real, load_run, validate};

/// Measure rigs with the papers' metrics (RigNet's protocol, as in ARMO's Table 1).
///
/// Prints IoU, precision, recall and CD-J2J/J2B/B2B (%, evaluation space: the GT mesh scaled to
/// a longest side of 1) per category and overall, with a failed-model count and the mean joints
/// of prediction and ground truth (recall cannot pass their ratio). Predictions come
/// from a folder (--pred) or from running a method on each GT mesh (--method). --skin adds the
/// skinning figures (L1, influence precision/recall, deformation error).
///
/// --arae RUN instead measures a trained skeleton auto-encoder: held-out skeletons (the GT's test
/// split, plus generated ones) are encoded, decoded with the grammar (greedily, or by beam search
/// with --beam), and scored by CD-J2J against the input.
///
/// Examples:
///   armo eval --gt ../shared/data/rigged --split test --method learned --poses 4
///   armo eval --gt ../shared/data/rigged --split test --method learned --seeds 6
///   armo eval --gt ../shared/data/rigged --method geometric
///   armo eval --gt ../shared/data/rigged --arae checkpoints/arae-long --generated 512 --poses 4
///   armo eval --gt ../shared/data/rigged --arae checkpoints/arae-long --beam 8 --pick reencoding
///   armo eval --gt ../shared/data/rigged --skin-method gvb
///   armo eval --gt dataset/ --pred predictions/ --split test --json results.json
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Ground truth: a folder with manifest.csv (categories from it) or any folder of rigged files.
    /// Required except with --arae (then its test split adds real skeletons).
    #[arg(long, required_unless_present = "arae")]
    gt: Option<PathBuf>,
    /// Folder of predicted rigs, named like the GT files (any supported format) or ID_rig.txt.
    #[arg(long, conflicts_with = "method")]
    pred: Option<PathBuf>,
    /// Run this skeleton method on each GT mesh instead of reading predictions.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skeleton_methods()))]
    method: Option<String>,
    /// Run this skinning method on each GT mesh with its GT skeleton and report docs/protocol §3 figures.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skinning_methods()))]
    skin_method: Option<String>,
    #[command(flatten)]
    skinning_options: super::SkinningArgs,
    #[command(flatten)]
    learned: super::LearnedArgs,
    /// With --pred: also compare the predicted weights (the predictions must keep the GT mesh
    /// and skeleton).
    #[arg(long)]
    skin: bool,
    /// Only models of this split: train or test (a manifest without a split column gets the
    /// 20:1 split per category that training uses).
    #[arg(long)]
    split: Option<String>,
    /// Also write every model's metrics and the summaries as JSON (`armo compare` pairs two such
    /// files model by model).
    #[arg(long)]
    json: Option<PathBuf>,
    /// With --method: also write a review sheet per model, pose and seed into this folder
    /// (`ID.png`, the row's id as the JSON names it, each character but letters, digits, `-`
    /// and `.` made `_`): the GT rig beside the prediction on the mesh the method saw, front and
    /// side, with the joint counts, IoU, precision, recall and CD-J2J.
    #[arg(long)]
    sheets: Option<PathBuf>,
    /// A trained ArAE run folder (config.json and model.safetensors, or checkpoint/): measure
    /// how well it reconstructs held-out skeletons.
    #[arg(long, conflicts_with_all = ["pred", "method", "skin_method", "skin", "sheets"])]
    arae: Option<PathBuf>,
    /// With --arae: generated held-out skeletons (seeds no training run draws) [default: 256].
    #[arg(long)]
    generated: Option<usize>,
    /// Random poses of each GT model, besides its rest pose: with --method, the GT mesh is
    /// deformed by its own weights and the method runs on the posed mesh; with --arae, held-out
    /// real skeletons are posed. Joint rotations up to --pose-degrees (--arae: the run's
    /// data.pose_max_degrees), as in training.
    #[arg(long, default_value_t = 0)]
    poses: usize,
    /// With --poses and --method: the largest rotation per joint, degrees.
    #[arg(long, default_value_t = 25.0)]
    pose_degrees: f32,
    /// With --poses and --method: leave the root unturned, so each posed model keeps its rest
    /// orientation and only its parts move (the other joints turn as in the full pose): what
    /// a pose costs through the tilt of the whole model against through its articulation.
    #[arg(long, requires = "poses")]
    pose_still_root: bool,
    /// With --method: run it with this many seeds (--seed, --seed + 1, …) and report means over
    /// every model and seed, after one overall line per seed. A learned rig depends on its seed
    /// (surface points, sampled candidates): on the 13 real test models one seed's overall IoU
    /// varies by several points, so compare methods over several. A method without a seed (the
    /// geometric one) gives the same figures each time.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=64))]
    seeds: u64,
    /// With --arae: beam search keeping this many sequences [default: 1, greedy].
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=64))]
    beam: Option<u16>,
    /// With --arae and --beam: which finished sequence is the answer — the most likely, or the
    /// one whose re-encoding is nearest the latent [default: reencoding].
    #[arg(long, value_enum)]
    pick: Option<PickArg>,
}

/// `--arae`'s generated held-out skeletons unless `--generated` says.
const GENERATED_SKELETONS: usize = 256;

#[derive(Clone, Copy, clap::ValueEnum)]
enum PickArg {
    Likelihood,
    Reencoding,
}

pub fn run(args: Args) -> Result<()> {
    if args.seeds > 1 && args.method.is_none() {
        bail!("--seeds needs --method: predictions, skinning on the GT skeleton and --arae have no seed");
    }
    // Checked here, not by clap's `requires`: clap drops a requirement on an argument that
    // conflicts with one given (--arae with --method), so these would be ignored silently.
    if args.arae.is_none() && (args.generated.is_some() || args.beam.is_some() || args.pick.is_some()) {
        bail!("--generated, --beam and --pick need --arae: they choose how an ArAE is measured");
    }
    if args.pick.is_some() && args.beam.unwrap_or(1) == 1 {
        bail!("--pick needs --beam 2 or more: it chooses among the beams' finished sequences");
    }
    if let Some(run) = &args.arae {
        return eval_arae(&args, run);
    }
    let Some(gt) = &args.gt else { bail!("--gt is required") };
    let gt = GroundTruth::open(gt, args.split.as_deref())?;
    let skinning = args
        .skin_method
        .as_deref()
        .map(|m| skinning_method(m, &args.skinning_options.options()))
        .transpose()?;
    match (&args.pred, &args.method, &skinning) {
        (None, None, None) => bail!("say what to evaluate: --pred DIR, --method NAME or --skin-method NAME"),
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            bail!("--pred cannot be combined with --method or --skin-method")
        }
        (Some(_), None, None) if args.poses > 0 => {
            bail!("--poses needs --method or --skin-method (predictions are of the rest pose)")
        }
        (_, None, _) if args.sheets.is_some() => {
            bail!("--sheets needs --method: it shows a method's predictions")
        }
        _ => {}
    }
    if let Some(dir) = &args.sheets {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the sheets folder", dir.display()))?;
    }
    let options = args.learned.options();
    let first = options.seed;
    let seeds: Vec<u64> =
        (0..args.seeds).map(|k| first.checked_add(k)).collect::<Option<_>>().ok_or_else(|| {
            anyhow::anyhow!("--seed {first} with --seeds {} passes the largest seed", args.seeds)
        })?;
    let method_with = |seed: u64| {
        let options = armo_pipeline::SkeletonOptions { seed, ..options.clone() };
        args.method.as_deref().map(|m| skeleton_method(m, &options)).transpose()
    };
    // The first seed's method is built, and the options checked, before any work starts; the
    // others differ only in their seed and are built in turn, so one model is loaded at a time.
    let mut skeleton = method_with(first)?;
    let runs = gt.manifest.entries.len() * (args.poses + 1) * seeds.len();
    let bar = super::progress(runs, "evaluating");
    let start = Instant::now();
    let poses = Poses { count: args.poses, degrees: args.pose_degrees, still_root: args.pose_still_root };
    let mut table = Table::default();
    for (k, &seed) in seeds.iter().enumerate() {
        if k > 0 {
            skeleton = method_with(seed)?;
        }
        let source = match (&args.pred, &skeleton) {
            (Some(dir), _) => EvalSource::Predictions(dir.clone()),
            (None, s) => EvalSource::Methods { skeleton: s.as_deref(), skinning: skinning.as_deref() },
        };
        let sheet = args.sheets.as_deref().map(|dir| {
            let (bar, several_seeds) = (&bar, seeds.len() > 1);
            move |row: &armo_eval::Row, gt: &armo_core::Model, predicted: &armo_core::Skeleton| {
                let id = if several_seeds { armo_eval::seeded_id(&row.id, seed) } else { row.id.clone() };
                if let Err(e) = write_sheet(dir, &id, row, gt, predicted) {
                    bar.suspend(|| eprintln!("{id}: no review sheet: {e:#}"));
                }
            }
        });
        let on_prediction = sheet.as_ref().map(|s| s as armo_pipeline::OnPrediction);
        let mut seed_table = evaluate(&gt, &source, poses, args.skin, &|| bar.inc(1), on_prediction);
        if seeds.len() > 1 {
            bar.suspend(|| println!("seed {seed}: {}", overall_line(&seed_table)));
            for row in &mut seed_table.rows {
                row.id = armo_eval::seeded_id(&row.id, seed);
            }
        }
        table.rows.append(&mut seed_table.rows);
    }
    bar.finish_and_clear();
    if args.seeds > 1 {
        println!("\nMeans over {} seeds, every model and seed a row:\n", args.seeds);
    }
    let seconds = start.elapsed().as_secs_f64();
    if table.rows.iter().any(|r| r.skeleton.is_some()) {
        println!("Skeleton (docs/protocol §2, %):\n\n{}", table.skeleton_markdown());
    }
    if table.rows.iter().any(|r| r.skin.is_some()) {
        println!("Skinning (docs/protocol §3):\n\n{}", table.skin_markdown());
    }
    let failed: Vec<_> = table.rows.iter().filter(|r| r.error.is_some()).collect();
    for r in &failed {
        eprintln!("failed: {}: {}", r.id, r.error.as_deref().unwrap_or(""));
    }
    eprintln!("{} models in {seconds:.1} s ({} failed)", table.rows.len(), failed.len());
    if let Some(path) = &args.json {
        let json = serde_json::json!({
            "rows": table.rows, "summaries": table.summaries(), "seeds": seeds, "seconds": seconds
        });
        let text = serde_json::to_string_pretty(&json)?;
        armo_io::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    }
    Ok(())
}

/// The review sheet of one prediction: `dir/ID.png` (see `--sheets` for the name).
fn write_sheet(
    dir: &Path,
    id: &str,
    row: &armo_eval::Row,
    gt: &armo_core::Model,
    predicted: &armo_core::Skeleton,
) -> Result<()> {
    use armo_core::{Model, Rig, Skin};
    let name: String =
        id.chars().map(|c| if c.is_alphanumeric() || c == '-' || c == '.' { c } else { '_' }).collect();
    let gt_joints = gt.skeleton().map_or(0, |s| s.len());
    let pred = Model {
        mesh: gt.mesh.clone(),
        rig: Some(Rig::new(predicted.clone(), Skin::unweighted(gt.mesh.vertex_count()))),
    };
    let scores = row.skeleton.map_or_else(String::new, |m| {
        format!(
            ": IoU {:.0} P {:.0} R {:.0} J2J {:.1}",
            100.0 * m.iou,
            100.0 * m.precision,
            100.0 * m.recall,
            100.0 * m.cd_j2j
        )
    });
    let captions =
        [format!("{id}: GT, {gt_joints} joints"), format!("predicted, {} joints{scores}", predicted.len())];
    let views = [armo_render::View::Front, armo_render::View::Side];
    let pixmap = armo_render::contact_sheet(&[gt.clone(), pred], &captions, 2, &views, 256);
    let png = pixmap.encode_png().context("PNG encoding failed")?;
    armo_io::write_atomic(&dir.join(format!("{name}.png")), |w| w.write_all(&png))?;
    Ok(())
}

/// One seed's overall skeleton figures (%), as the table's columns name them.
fn overall_line(table: &Table) -> String {
    let overall = table.summaries().pop().and_then(|s| s.skeleton.map(|m| (s, m)));
    match overall {
        Some((s, m)) => format!(
            "IoU {:.2}, Prec. {:.2}, Rec. {:.2}, CD-J2J {:.2}, CD-J2B {:.2}, CD-B2B {:.2}, joints {:.1} ({} failed)",
            100.0 * m.iou,
            100.0 * m.precision,
            100.0 * m.recall,
            100.0 * m.cd_j2j,
            100.0 * m.cd_j2b,
            100.0 * m.cd_b2b,
            m.joints,
            s.failed
        ),
        None => "no skeleton figures".into(),
    }
}

/// Reconstruction of held-out skeletons by a trained ArAE (see `--arae`).
fn eval_arae(args: &Args, run_dir: &Path) -> Result<()> {
    let (run, model, weights) = load_run(run_dir)?;
    let test = match &args.gt {
        Some(gt) => load_real(gt)?.test,
        None => Vec::new(),
    };
    let real = held_out_real(&test, args.poses, run.data.pose_max_degrees, run.model.max_joints);
    let data = TrainingSet::new(run.data.clone(), run.model.quantizer(), ORDERING, Vec::new());
    let sets = [
        ValidationSet {
            name: "generated".into(),
            skeletons: data.generated_validation(args.generated.unwrap_or(GENERATED_SKELETONS)),
        },
        ValidationSet { name: format!("real ({} test models)", test.len()), skeletons: real },
    ];
    let greedy = DecodeOptions::greedy(run.model.max_joints);
    let (options, decoding) = match (args.beam.unwrap_or(1), args.pick.unwrap_or(PickArg::Reencoding)) {
        (1, _) => (greedy, "greedy".to_string()),
        (width, pick) => {
            let (pick, name) = match pick {
                PickArg::Likelihood => (Pick::Likelihood, "most likely"),
                PickArg::Reencoding => (Pick::Reencoding, "nearest re-encoding"),
            };
            let search = Search::Beam { width: width.into(), pick };
            (DecodeOptions { search, ..greedy }, format!("beam search ({width}, {name} kept)"))
        }
    };
    let start = Instant::now();
    let scores = validate(&model, &run.model, &sets, &options);
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "ArAE {} ({}), {decoding} constrained decoding, CD-J2J % in evaluation space:\n",
        run_dir.display(),
        weights.display()
    );
    println!(
        "| set | skeletons | CD-J2J mean | median | exact | joint count error |\n|---|---|---|---|---|---|"
    );
    for s in &scores {
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.1}% | {:.2} |",
            s.set,
            s.skeletons,
            s.cd_j2j,
            s.cd_j2j_median,
            100.0 * s.exact,
            s.joint_count_error
        );
    }
    eprintln!("decoded in {seconds:.1} s");
    if let Some(path) = &args.json {
        let json = serde_json::json!({ "weights": weights, "decoding": decoding, "scores": scores, "seconds": seconds });
        let text = serde_json::to_string_pretty(&json)?;
        armo_io::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    }
    Ok(())
}
