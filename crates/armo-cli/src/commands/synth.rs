use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use armo_io::manifest::{Manifest, ManifestEntry};
use armo_synth::{
    Category, RigDensity, Style, StyleMix, StyleWeights, SynthConfig, generate, stream_position,
};
use rayon::prelude::*;

/// Generate procedural rigged shapes (mesh, skeleton, exact skin weights) for training and tests.
///
/// Writes DIR/CATEGORY/ID.glb and DIR/manifest.csv (the same columns as the shared models'
/// manifest, so `armo eval --gt DIR` and the dataset tools read it). The same seed always gives
/// the same files. Examples:
///   armo synth --category all --count 80 --seed 1 --out synth/
///   armo synth --category bird --count 10 --out birds/
///   armo synth --style lowpoly --count 16 --out mobs/      (box-built game style)
///   armo synth --style smooth --rigs dense --out organic/  (organic shapes, full rigs)
///   armo synth --mix 0,1,1 --out games/                    (low-poly and faceted, half each)
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// One of complex_character, simple_character, animal, marine, bird, insect, plant, other,
    /// or all (categories take turns).
    #[arg(long, default_value = "all")]
    category: String,
    /// How many models.
    #[arg(long, default_value_t = 16)]
    count: usize,
    /// Where in the generator's class-balanced stream to start: model k is sample seed + k of
    /// the stream (categories take turns, each counting its own seeds), as
    /// `armo_synth::SampleStream` gives them.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// smooth: welded organic surfaces with blended weights; lowpoly: box-built, flat-shaded,
    /// unwelded parts skinned rigidly, as game models are; faceted: the smooth surface
    /// simplified to 200–3,000 flat-shaded triangles; mix: each model one of the three, drawn
    /// per category so that triangle counts look like real rigged models' (complex characters
    /// 60% smooth / 10% low-poly / 30% faceted; plants and other 15/45/40; the rest 10/60/30).
    #[arg(long, default_value = Style::Mix.as_str(), value_parser = clap::builder::PossibleValuesParser::new(Style::ALL.map(Style::as_str)))]
    style: String,
    /// With --style mix, weights SMOOTH,LOWPOLY,FACETED for every category instead of the
    /// per-category default (e.g. 1,1,0: smooth or low-poly, half each).
    #[arg(long, value_name = "S,L,F")]
    mix: Option<String>,
    /// sparse: joint counts drawn around the real rigs' median per category (one joint per leg,
    /// short tails, few fingers; one rig in ten with a helper joint that moves nothing); dense:
    /// the builders' full rigs.
    #[arg(long, default_value = RigDensity::Sparse.as_str(), value_parser = clap::builder::PossibleValuesParser::new(RigDensity::ALL.map(RigDensity::as_str)))]
    rigs: String,
    /// glb: one file per model plus manifest.csv. parquet: shards of up to 1000 models,
    /// DIR/synth-00000.parquet, … (schema in the armo-dataset crate), for training at scale.
    #[arg(long, default_value = "glb", value_parser = ["glb", "parquet"])]
    format: String,
}

const SHARD: usize = 1000;

/// `--mix S,L,F`: three non-negative weights, not all zero.
fn parse_mix(text: &str) -> Result<StyleWeights> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|w| w.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow!("--mix {text:?}: expected three numbers SMOOTH,LOWPOLY,FACETED"))?;
    let [smooth, lowpoly, faceted] = parts[..] else {
        bail!("--mix {text:?}: expected three numbers SMOOTH,LOWPOLY,FACETED");
    };
    let weights = StyleWeights { smooth, lowpoly, faceted };
    if !weights.is_valid() {
        bail!("--mix {text:?}: weights must be finite, non-negative and not all zero");
    }
    Ok(weights)
}

fn write_parquet_shards(args: &Args, categories: &[Category], config: &SynthConfig) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("{}: cannot create", args.out.display()))?;
    let bar = super::progress(args.count, "generating");
    let shards = args.count.div_ceil(SHARD);
    for shard in 0..shards {
        let range = shard * SHARD..((shard + 1) * SHARD).min(args.count);
        let records: Vec<armo_core::LabelledModel> = range
            .into_par_iter()
            .map(|k| {
                let (category, seed) = stream_position(categories, args.seed + k as u64);
                let sample = generate(category, seed, config);
                bar.inc(1);
                sample.labelled()
            })
            .collect();
        let path = args.out.join(format!("synth-{shard:05}.parquet"));
        armo_dataset::write_parquet(&path, &records, 64)?;
    }
    bar.finish_and_clear();
    eprintln!("wrote {} models in {shards} Parquet shards to {}", args.count, args.out.display());
    Ok(())
}

pub fn run(args: Args) -> Result<()> {
    let categories: Vec<Category> = if args.category == "all" {
        Category::ALL.to_vec()
    } else {
        vec![Category::parse(&args.category).ok_or_else(|| anyhow!("unknown category {:?}", args.category))?]
    };
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let style = Style::parse(&args.style).ok_or_else(|| anyhow!("unknown style {:?}", args.style))?;
    let rigs = RigDensity::parse(&args.rigs).ok_or_else(|| anyhow!("unknown rig density {:?}", args.rigs))?;
    let mix = match &args.mix {
        Some(text) => StyleMix::Same(parse_mix(text)?),
        None => StyleMix::PerCategory,
    };
    let config = SynthConfig { style, mix, rigs, ..SynthConfig::default() };
    if args.format == "parquet" {
        return write_parquet_shards(&args, &categories, &config);
    }
    let bar = super::progress(args.count, "generating");
    let rows: Vec<Result<ManifestEntry>> = (0..args.count)
        .into_par_iter()
        .map(|k| {
            let (category, seed) = stream_position(&categories, args.seed + k as u64);
            let sample = generate(category, seed, &config);
            let file = format!("{}/{}.glb", category.as_str(), sample.id);
            let path = args.out.join(&file);
            std::fs::create_dir_all(path.parent().expect("has a folder"))
                .with_context(|| format!("{}: cannot create", path.display()))?;
            armo_io::write_model(&sample.model, &path)?;
            bar.inc(1);
            Ok(ManifestEntry {
                id: sample.id.clone(),
                file,
                category: category.as_str().to_string(),
                vertices: sample.model.mesh.vertex_count(),
                triangles: sample.model.mesh.triangles.len(),
                joints: sample.model.skeleton().map_or(0, |s| s.len()),
                license: "generated".into(),
                notes: format!("armo-synth {} ({})", sample.kind, sample.style.as_str()),
                split: None,
            })
        })
        .collect();
    bar.finish_and_clear();
    let manifest = Manifest { dir: args.out.clone(), entries: rows.into_iter().collect::<Result<_>>()? };
    manifest.write()?;
    eprintln!("wrote {} models and {}", args.count, args.out.join("manifest.csv").display());
    Ok(())
}
