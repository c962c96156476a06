use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use armo_eval::Row;

/// Compare two `armo eval --json` results model by model: is B better than A, or is the gap
/// within what the choice of models and seeds moves?
///
/// Each model's figures are averaged over its rows (seeds and poses, which are not independent
/// draws), then the differences B − A over the models both files measured give a mean, its
/// standard error and how many models B wins on. With 13 test models a gap under two standard
/// errors is not a result.
///
/// Example:
///   armo eval --gt ../shared/data/rigged --split test --method learned --seeds 6 --json a.json
///   armo eval --gt ../shared/data/rigged --split test --method learned --seeds 6 \
///     --model RUN --json b.json
///   armo compare a.json b.json
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The baseline: an `armo eval --json` file.
    a: PathBuf,
    /// The candidate, evaluated on the same models.
    b: PathBuf,
}

fn read(path: &Path) -> Result<Vec<Row>> {
    // armo's reader: a regular file within --max-file-mb, as every input is read.
    let bytes = armo_io::read_bytes(path)?;
    let mut json: serde_json::Value =
        serde_json::from_slice(&bytes).with_context(|| format!("{}: not JSON", path.display()))?;
    let rows = json.get_mut("rows").map(serde_json::Value::take);
    rows.and_then(|rows| serde_json::from_value(rows).ok()).with_context(|| {
        format!(
            "{}: not an `armo eval --json` file with per-model rows (written with --method or --pred)",
            path.display()
        )
    })
}

pub fn run(args: Args) -> Result<()> {
    let (a, b) = (read(&args.a)?, read(&args.b)?);
    let comparison = armo_eval::compare(&a, &b);
    if comparison.models == 0 {
        bail!("{} and {}: no model has skeleton figures in both", args.a.display(), args.b.display());
    }
    println!("A: {}\nB: {}\n", args.a.display(), args.b.display());
    println!(
        "{} models in both (means over each model's rows first, then over models):\n",
        comparison.models
    );
    print!("{}", comparison.markdown());
    let (failed_a, failed_b) = comparison.failed_rows;
    if failed_a + failed_b > 0 {
        eprintln!("failed rows, left out of the means: {failed_a} in A, {failed_b} in B");
    }
    if !comparison.unpaired.is_empty() {
        eprintln!("left out, measured on one side only: {}", comparison.unpaired.join(", "));
    }
    Ok(())
}
