use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use armo_dataset::build::{self, Filters};

/// Build and look at training sets of rigged models (the paper's OmniRig pipeline).
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    Build(BuildArgs),
    Merge(MergeArgs),
    Review(ReviewArgs),
    Stats(StatsArgs),
}

/// Turn folders of rigged files (.glb .gltf .fbx, RigNet _rig.txt) into a clean training set.
///
/// Every file is read (in parallel), checked and either kept — normalised to model space
/// (longest side 2, centred; the transform is kept in index.csv), labelled, split 20:1 per
/// category — or dropped with a reason: unreadable, no_skeleton, no_skin, poor_mesh,
/// skin_mismatch, misaligned, unreasonable_skeleton, duplicate, reviewed (named by --reject).
/// OUT gets train-NNNNN.parquet and test-NNNNN.parquet shards (schema: the armo-dataset crate;
/// `armo train --data OUT` and pyarrow/DuckDB read them), index.csv, rejects.csv and report.md.
/// A rerun skips files already done (OUT/.parts/); with --shard i/n a job does every n-th file
/// and writes parts only, and `armo dataset merge OUT` joins all the jobs' parts.
///
/// Examples:
///   armo dataset build --input ../shared/data/rigged gen/ --labels ../shared/data/rigged/manifest.csv gen/manifest.csv --out data/
///   armo dataset build --input models/ --out data/ --shard 3/16     # one job of a Slurm array
///   armo dataset merge data/ && armo dataset stats data/
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
struct BuildArgs {
    /// Folders (searched recursively) or files to read.
    #[arg(long, required = true, num_args = 1..)]
    input: Vec<PathBuf>,
    /// The data set's folder.
    #[arg(long)]
    out: PathBuf,
    /// CSVs with `file` and `category` columns (a manifest.csv is one; `file` relative to the
    /// input folder); files no label names get a guessed category, marked as a guess.
    #[arg(long, num_args = 1..)]
    labels: Vec<PathBuf>,
    /// CSV with a `file` or `id` column: models a person rejected at review, dropped as `reviewed`.
    #[arg(long)]
    reject: Option<PathBuf>,
    /// Do only the i-th of n parts of the files (0-based) and leave the joining to `merge`.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Models per Parquet shard.
    #[arg(long, default_value_t = 256)]
    per_shard: usize,
    #[arg(long, default_value_t = Filters::default().min_triangles)]
    min_triangles: usize,
    #[arg(long, default_value_t = Filters::default().max_triangles)]
    max_triangles: usize,
    /// Largest share of vertices without weight.
    #[arg(long, default_value_t = Filters::default().max_unweighted)]
    max_unweighted: f32,
    /// Farthest a joint may stand outside the mesh's box, as a share of the model's size.
    #[arg(long, default_value_t = Filters::default().max_joint_outside)]
    max_joint_outside: f32,
    /// Fewest joints that move vertices (helpers that move none are not counted).
    #[arg(long, default_value_t = Filters::default().min_joints)]
    min_joints: usize,
    /// Most joints that move vertices.
    #[arg(long, default_value_t = Filters::default().max_joints)]
    max_joints: usize,
    /// Largest share of bones shorter than 0.1% of the model.
    #[arg(long, default_value_t = Filters::default().max_zero_bones)]
    max_zero_bones: f32,
    /// Turn models whose orientation is flagged (an animal standing on its tail, a character
    /// lying down or upside down) upright: the quarter or half turn that clears the flags and
    /// makes the limbs hang down most. index.csv's `up` column names the file's axis that became up.
    #[arg(long)]
    fix_up: bool,
}

/// Join the parts of a data set built by several `armo dataset build --shard i/n` jobs.
#[derive(clap::Args)]
struct MergeArgs {
    /// The data set's folder (the jobs' --out).
    out: PathBuf,
    /// Models per Parquet shard.
    #[arg(long, default_value_t = 256)]
    per_shard: usize,
    /// CSV with a `file` or `id` column: models a person rejected at review, dropped as `reviewed`.
    #[arg(long)]
    reject: Option<PathBuf>,
}

/// Contact sheets of a built data set (each model's mesh, skeleton and id) for a person to check.
///
/// As the paper's authors looked through their data by hand: each model's mesh and skeleton
/// (root red) in two views, its id under it. OUT gets sheet-NNNN.png and sheets.csv (sheet,
/// panel, id, category, split, flags, file), panels numbered row by row from 0. Flagged models
/// are captioned with a leading `!`; models `build --fix-up` turned, with the axis now up.
/// Put the ids to drop in a CSV with an `id` column and rebuild with --reject (or run
/// `armo dataset merge DIR --reject FILE`): they are dropped as `reviewed`.
///
/// Examples:
///   armo dataset review data/                          # every model, 48 a sheet
///   armo dataset review data/ --flagged --out flagged/ # only models that may lie wrong
///   armo dataset review data/ --category plant --views three-quarter
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
struct ReviewArgs {
    /// The data set's folder.
    dir: PathBuf,
    /// Folder for the sheets (default DIR/review).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Models per sheet.
    #[arg(long, default_value_t = 48)]
    per_sheet: usize,
    /// Panels per row.
    #[arg(long, default_value_t = 6)]
    columns: usize,
    /// Pixels per view.
    #[arg(long, default_value_t = 160)]
    size: u32,
    /// Comma-separated views per panel: front, side, top, three-quarter.
    #[arg(long, default_value = "front,side")]
    views: String,
    /// Only models with an orientation flag (index.csv's `flags`), or turned upright by
    /// `build --fix-up` (its `up`), to check the turn.
    #[arg(long)]
    flagged: bool,
    /// Only this category.
    #[arg(long)]
    category: Option<String>,
    /// Only this split (train or test).
    #[arg(long)]
    split: Option<String>,
}

/// Counts per category and split, and joint and triangle histograms, as markdown and charts.
///
/// The markdown goes to stdout and OUT/stats.md, the bar charts to OUT/stats-*.png (OUT: DIR
/// unless --out names another folder, e.g. for a read-only set).
#[derive(clap::Args)]
struct StatsArgs {
    /// The data set's folder.
    dir: PathBuf,
    /// Folder for stats.md and the charts (default DIR).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    match args.command {
        Command::Build(a) => build_set(a),
        Command::Merge(a) => {
            let reviewed = match &a.reject {
                Some(path) => read_rejects(path)?,
                None => HashSet::new(),
            };
            merge(&a.out, a.per_shard, &reviewed, None)
        }
        Command::Review(a) => review(a),
        Command::Stats(a) => stats(&a.dir, a.out.as_deref().unwrap_or(&a.dir)),
    }
}

fn build_set(args: BuildArgs) -> Result<()> {
    let shard = match &args.shard {
        None => None,
        Some(text) => {
            let parsed = text
                .split_once('/')
                .and_then(|(i, n)| Some((i.parse::<usize>().ok()?, n.parse::<usize>().ok()?)));
            match parsed {
                Some((i, n)) if n > 0 && i < n => Some((i, n)),
                _ => bail!("--shard {text:?}: give I/N with 0 ≤ I < N, e.g. 0/4"),
            }
        }
    };
    let filters = Filters {
        min_triangles: args.min_triangles,
        max_triangles: args.max_triangles,
        max_unweighted: args.max_unweighted,
        max_joint_outside: args.max_joint_outside,
        min_joints: args.min_joints,
        max_joints: args.max_joints,
        max_zero_bones: args.max_zero_bones,
        fix_up_axis: args.fix_up,
    };
    let mut labels = HashMap::new();
    for path in &args.labels {
        labels.extend(build::read_labels(path)?);
    }
    let reviewed = match &args.reject {
        Some(path) => read_rejects(path)?,
        None => HashSet::new(),
    };
    let mut found: Vec<(PathBuf, PathBuf)> = Vec::new();
    for input in &args.input {
        let root = if input.is_dir() {
            input.clone()
        } else {
            input.parent().map(Path::to_path_buf).unwrap_or_default()
        };
        found.extend(build::scan(std::slice::from_ref(input))?.into_iter().map(|f| (f, root.clone())));
    }
    let mut files = build::unique_ids(found);
    if let Some((i, n)) = shard {
        files = files.into_iter().enumerate().filter(|(k, _)| k % n == i).map(|(_, f)| f).collect();
    }
    let bar = super::progress(files.len(), "reading");
    let started = std::time::Instant::now();
    let examined = build::examine_all(&files, &args.out, &labels, &filters, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    eprintln!(
        "{} files, {examined} read now ({} done before) in {seconds:.1} s: {:.1} files/s",
        files.len(),
        files.len() - examined,
        examined as f64 / seconds.max(1e-9)
    );
    if shard.is_some() {
        eprintln!(
            "parts written to {}; run `armo dataset merge {}` when every job is done",
            args.out.join(".parts").display(),
            args.out.display()
        );
        return Ok(());
    }
    let ids: HashSet<String> = files.into_iter().map(|(_, id)| id).collect();
    merge(&args.out, args.per_shard, &reviewed, Some(&ids))
}

fn read_rejects(path: &Path) -> Result<HashSet<String>> {
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let headers = reader.headers()?.clone();
    let columns: Vec<usize> =
        headers.iter().enumerate().filter(|(_, h)| *h == "file" || *h == "id").map(|(i, _)| i).collect();
    if columns.is_empty() {
        bail!("{}: needs a `file` or `id` column", path.display());
    }
    let mut out = HashSet::new();
    for row in reader.records() {
        let row = row.with_context(|| format!("{}: bad row", path.display()))?;
        out.extend(columns.iter().filter_map(|&c| row.get(c)).filter(|v| !v.is_empty()).map(str::to_string));
    }
    Ok(out)
}

fn merge(
    out: &Path,
    per_shard: usize,
    reviewed: &HashSet<String>,
    only: Option<&HashSet<String>>,
) -> Result<()> {
    let summary = build::assemble(out, per_shard, reviewed, only)?;
    let dropped: usize = summary.rejected.iter().map(|r| r.1).sum();
    eprintln!("kept {} models, dropped {dropped}:", summary.kept);
    for (reason, n) in &summary.rejected {
        eprintln!("  {reason:<22} {n}");
    }
    eprintln!(
        "wrote {} shards, index.csv, rejects.csv and report.md to {}",
        summary.shards.len(),
        out.display()
    );
    Ok(())
}

/// One row of a data set's index.csv, the columns the commands here read.
struct IndexRow {
    id: String,
    file: String,
    category: String,
    split: String,
    shard: String,
    triangles: usize,
    deforming_joints: usize,
    flags: String,
    /// The file's axis that `--fix-up` turned to +y ("" when not turned; indexes before the
    /// column existed have none).
    up: String,
}

fn read_index(dir: &Path) -> Result<Vec<IndexRow>> {
    let path = dir.join("index.csv");
    let mut reader = csv::Reader::from_path(&path)
        .with_context(|| format!("{}: no data set here (build one first)", path.display()))?;
    let headers = reader.headers()?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("{}: no column {name}", path.display()))
    };
    let columns = [
        col("id")?,
        col("file")?,
        col("category")?,
        col("split")?,
        col("shard")?,
        col("triangles")?,
        col("deforming_joints")?,
        col("flags")?,
    ];
    let up = headers.iter().position(|h| h == "up");
    let mut rows = Vec::new();
    for (line, row) in reader.records().enumerate() {
        let row = row.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        let [id, file, category, split, shard, triangles, joints, flags] = columns.map(|c| &row[c]);
        let number = |text: &str, what: &str| {
            text.parse::<usize>().with_context(|| {
                format!("{}: row {}: {what} {text:?} is not a count", path.display(), line + 2)
            })
        };
        rows.push(IndexRow {
            id: id.into(),
            file: file.into(),
            category: category.into(),
            split: split.into(),
            shard: shard.into(),
            triangles: number(triangles, "triangles")?,
            deforming_joints: number(joints, "deforming_joints")?,
            flags: flags.into(),
            up: up.map(|c| row[c].to_string()).unwrap_or_default(),
        });
    }
    Ok(rows)
}

fn review(args: ReviewArgs) -> Result<()> {
    let views: Vec<armo_render::View> = args
        .views
        .split(',')
        .map(|v| {
            armo_render::View::parse(v.trim())
                .with_context(|| format!("unknown view {v:?}; use front, side, top or three-quarter"))
        })
        .collect::<Result<_>>()?;
    if !(32..=1024).contains(&args.size)
        || !(1..=1000).contains(&args.per_sheet)
        || !(1..=64).contains(&args.columns)
        || views.len() > 4
    {
        bail!("--size must be 32 to 1024, --per-sheet 1 to 1000, --columns 1 to 64, at most 4 --views");
    }
    let rows: Vec<IndexRow> = read_index(&args.dir)?
        .into_iter()
        .filter(|r| !args.flagged || !r.flags.is_empty() || !r.up.is_empty())
        .filter(|r| args.category.as_ref().is_none_or(|c| *c == r.category))
        .filter(|r| args.split.as_ref().is_none_or(|s| *s == r.split))
        .collect();
    if rows.is_empty() {
        bail!("{}: no model matches (see index.csv)", args.dir.display());
    }
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("review"));
    clear_review_folder(&out)?;
    // Shards are read one at a time in the index's order, so memory holds one shard and the
    // sheets being drawn, however large the set.
    let mut wanted: HashMap<&str, Vec<&IndexRow>> = HashMap::new();
    let mut shard_order: Vec<&str> = Vec::new();
    for row in &rows {
        let list = wanted.entry(row.shard.as_str()).or_default();
        if list.is_empty() {
            shard_order.push(&row.shard);
        }
        list.push(row);
    }
    let bar = super::progress(rows.len(), "drawing");
    let mut listing = csv::Writer::from_writer(Vec::new());
    listing.write_record(["sheet", "panel", "id", "category", "split", "flags", "file"])?;
    let mut pending: Vec<(&IndexRow, armo_core::Model)> = Vec::new();
    let mut sheets = 0usize;
    let mut flush = |pending: &mut Vec<(&IndexRow, armo_core::Model)>, all: bool| -> Result<()> {
        let full = if all { pending.len() } else { pending.len() / args.per_sheet * args.per_sheet };
        // Each sheet's rows and models, the models moved, not copied.
        let mut batch = pending.drain(..full);
        let mut chunks: Vec<(Vec<&IndexRow>, Vec<armo_core::Model>)> = Vec::new();
        loop {
            let chunk: (Vec<_>, Vec<_>) = batch.by_ref().take(args.per_sheet).unzip();
            if chunk.0.is_empty() {
                break;
            }
            chunks.push(chunk);
        }
        drop(batch);
        use rayon::prelude::*;
        let pictures = chunks
            .par_iter()
            .map(|(rows, models)| {
                let captions: Vec<String> = rows
                    .iter()
                    .map(|r| match (r.flags.is_empty(), r.up.is_empty()) {
                        (false, _) => format!("!{}", r.id),
                        (true, false) => format!("{} ({} up)", r.id, r.up),
                        (true, true) => r.id.clone(),
                    })
                    .collect();
                let sheet = armo_render::contact_sheet(models, &captions, args.columns, &views, args.size);
                bar.inc(rows.len() as u64);
                sheet.encode_png().context("PNG encoding failed")
            })
            .collect::<Result<Vec<_>>>()?;
        for ((rows, _), png) in chunks.iter().zip(pictures) {
            sheets += 1;
            let name = format!("sheet-{sheets:04}.png");
            armo_io::write_atomic(&out.join(&name), |w| w.write_all(&png))?;
            for (panel, r) in rows.iter().enumerate() {
                let panel = panel.to_string();
                listing.write_record([&name, &panel, &r.id, &r.category, &r.split, &r.flags, &r.file])?;
            }
        }
        Ok(())
    };
    for shard in shard_order {
        let path = args.dir.join(shard);
        let mut by_id: HashMap<String, armo_core::Model> =
            armo_dataset::read_parquet(&path)?.into_iter().map(|r| (r.id, r.model)).collect();
        for row in &wanted[shard] {
            let model = by_id.remove(row.id.as_str()).with_context(|| {
                format!("{}: index.csv lists {} here, the shard lacks it", path.display(), row.id)
            })?;
            pending.push((row, model));
        }
        flush(&mut pending, false)?;
    }
    flush(&mut pending, true)?;
    bar.finish_and_clear();
    let listing = listing.into_inner().context("CSV writing failed")?;
    armo_io::write_atomic(&out.join("sheets.csv"), |w| w.write_all(&listing))?;
    eprintln!(
        "{} models on {sheets} sheets in {} (sheets.csv says which panel is which; list ids to drop in a CSV \
         with an `id` column and pass it to `armo dataset merge {} --reject FILE`)",
        rows.len(),
        out.display(),
        args.dir.display()
    );
    Ok(())
}

/// Makes `out` ready for new sheets: created when missing; an earlier review's sheets removed
/// (so none is left that the new sheets.csv does not list); any other folder with files in it
/// refused, so no file of the user's is overwritten.
fn clear_review_folder(out: &Path) -> Result<()> {
    let is_sheet = |name: &str| {
        name.strip_prefix("sheet-")
            .and_then(|n| n.strip_suffix(".png"))
            .is_some_and(|n| n.len() >= 4 && n.bytes().all(|b| b.is_ascii_digit()))
    };
    if out.is_dir() {
        let names: Vec<String> = std::fs::read_dir(out)
            .with_context(|| format!("{}: cannot list the folder", out.display()))?
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect();
        if !names.is_empty() && !names.iter().any(|n| n == "sheets.csv") {
            bail!(
                "{}: not empty and not an earlier review (no sheets.csv); choose another --out",
                out.display()
            );
        }
        for name in names.iter().filter(|n| is_sheet(n)) {
            std::fs::remove_file(out.join(name))
                .with_context(|| format!("{}: cannot remove {name}", out.display()))?;
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create the folder", out.display()))
}

fn stats(dir: &Path, out: &Path) -> Result<()> {
    let rows = read_index(dir)?;
    let mut counts: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
    let joint_buckets = [(2, 4), (5, 8), (9, 16), (17, 32), (33, 64), (65, 100), (101, usize::MAX)];
    let triangle_buckets =
        [(0, 100), (101, 1_000), (1_001, 10_000), (10_001, 100_000), (100_001, usize::MAX)];
    let (mut by_joints, mut by_triangles) =
        (vec![0usize; joint_buckets.len()], vec![0usize; triangle_buckets.len()]);
    let bucket = |v: usize, b: &[(usize, usize)]| b.iter().position(|&(lo, hi)| v >= lo && v <= hi);
    for row in &rows {
        let c = counts.entry(row.category.clone()).or_default();
        if row.split == "test" {
            c.1 += 1
        } else {
            c.0 += 1
        }
        if let Some(k) = bucket(row.deforming_joints, &joint_buckets) {
            by_joints[k] += 1;
        }
        if let Some(k) = bucket(row.triangles, &triangle_buckets) {
            by_triangles[k] += 1;
        }
    }
    let range = |(lo, hi): (usize, usize)| {
        if hi == usize::MAX { format!(">{}", lo - 1) } else { format!("{lo}-{hi}") }
    };
    use std::fmt::Write;
    let mut md = String::from("| category | train | test |\n|---|---|---|\n");
    let (mut train, mut test) = (0, 0);
    for (c, (a, b)) in &counts {
        writeln!(md, "| {c} | {a} | {b} |")?;
        (train, test) = (train + a, test + b);
    }
    writeln!(md, "| all | {train} | {test} |\n\n| joints moving vertices | models |\n|---|---|")?;
    for (b, n) in joint_buckets.iter().zip(&by_joints) {
        writeln!(md, "| {} | {n} |", range(*b))?;
    }
    writeln!(md, "\n| triangles | models |\n|---|---|")?;
    for (b, n) in triangle_buckets.iter().zip(&by_triangles) {
        writeln!(md, "| {} | {n} |", range(*b))?;
    }
    print!("{md}");
    let charts = [
        (
            "stats-categories.png",
            "models per category (train + test)",
            counts.iter().map(|(c, (a, b))| (c.clone(), (a + b) as f64)).collect::<Vec<_>>(),
        ),
        (
            "stats-joints.png",
            "models by joints that move vertices",
            joint_buckets.iter().zip(&by_joints).map(|(b, n)| (range(*b), *n as f64)).collect(),
        ),
        (
            "stats-triangles.png",
            "models by triangles",
            triangle_buckets.iter().zip(&by_triangles).map(|(b, n)| (range(*b), *n as f64)).collect(),
        ),
    ];
    let mut files: Vec<(PathBuf, armo_io::Fill<'_>)> =
        vec![(out.join("stats.md"), Box::new(move |w| w.write_all(md.as_bytes())))];
    for (name, title, bars) in charts {
        // Wide enough that every label fits whole (`complex_character`, `simple_character`).
        let longest = bars.iter().map(|b| b.0.chars().count()).max().unwrap_or(0) as u32;
        let width = (bars.len() as u32 * (longest + 1) * armo_render::text::GLYPH + 12).clamp(640, 4096);
        let png = armo_render::plot::bar_chart(title, &bars, width, 280)
            .encode_png()
            .context("PNG encoding failed")?;
        files.push((out.join(name), Box::new(move |w| w.write_all(&png))));
    }
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create the folder", out.display()))?;
    // All four files or none: a set's stats never mix two builds.
    armo_io::write_atomic_all(files)?;
    eprintln!(
        "wrote stats.md and stats-categories.png, stats-joints.png, stats-triangles.png to {}",
        out.display()
    );
    Ok(())
}
