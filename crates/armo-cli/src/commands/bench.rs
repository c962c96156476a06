use std::time::Instant;

use anyhow::Result;
use armo_pipeline::bench::{peak_memory_bytes, star_creature};
use armo_pipeline::skinning_method;

/// Benchmarks (numbers to report, not tests).
///
/// Example: armo bench skin --triangles 50000 --joints 60 --resolution 256
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Generator throughput (samples/s, streamed in memory, nothing written) and the distribution
    /// of joints, triangles and kinds per category.
    Synth {
        #[arg(long, default_value_t = 10_000)]
        count: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Generator style (as `armo synth --style`).
        #[arg(long, default_value = armo_synth::Style::Mix.as_str(), value_parser = clap::builder::PossibleValuesParser::new(armo_synth::Style::ALL.map(armo_synth::Style::as_str)))]
        style: String,
        /// Rig density (as `armo synth --rigs`).
        #[arg(long, default_value = armo_synth::RigDensity::Sparse.as_str(), value_parser = clap::builder::PossibleValuesParser::new(armo_synth::RigDensity::ALL.map(armo_synth::RigDensity::as_str)))]
        rigs: String,
        /// Also print the same statistics for the real models of this folder (manifest.csv).
        #[arg(long)]
        real: Option<std::path::PathBuf>,
    },
    /// ArAE training tokens/s and decode ms/token on a fixed synthetic batch (compare with
    /// `python bench/pytorch_arae.py --config C` on the same machine).
    Model {
        #[arg(long, default_value = "configs/arae-small.json")]
        config: std::path::PathBuf,
        #[arg(long, default_value_t = 16)]
        batch: usize,
        /// Joints per skeleton (6 tokens each).
        #[arg(long, default_value_t = 32)]
        joints: usize,
        /// Timed training steps (after 2 warm-up steps; the median is reported).
        #[arg(long, default_value_t = 5)]
        steps: usize,
        /// Threads, each running the forward and backward pass of its shard of the batch
        /// [default: the config's `train.parallel_shards`].
        #[arg(long)]
        shards: Option<usize>,
        /// Also write the report as JSON.
        #[arg(long)]
        json: Option<std::path::PathBuf>,
    },
    /// End-to-end latency of `armo rig` per stage (surface points, shape encoder, diffusion,
    /// decoding, pick, skinning, GLB write) on a synthetic star-shaped creature, peak memory, and the
    /// denoiser's training throughput.
    Rig {
        #[arg(long, default_value_t = 20_000)]
        triangles: usize,
        #[command(flatten)]
        learned: super::LearnedArgs,
        /// Timed runs (after one warm-up; the median of each stage is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Also time training steps of this rigger config on a fixed batch, and example generation.
        #[arg(long)]
        train_config: Option<std::path::PathBuf>,
    },
    /// Time and peak memory of a skinning method on a synthetic star-shaped creature.
    Skin {
        #[arg(long, default_value_t = 50_000)]
        triangles: usize,
        #[arg(long, default_value_t = 60)]
        joints: usize,
        #[arg(long, default_value_t = 256)]
        resolution: usize,
        #[arg(long, default_value = "gvb")]
        method: String,
        /// Timed repetitions (the best and the median are reported).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
    },
}

pub fn run(args: Args) -> Result<()> {
    match args.what {
        What::Synth { count, seed, style, rigs, real } => synth(count, seed, &style, &rigs, real.as_deref()),
        What::Model { config, batch, joints, steps, shards, json } => {
            let run = armo_train::RunConfig::load(&config)?;
            anyhow::ensure!(
                joints >= 1 && joints <= run.model.max_joints,
                "--joints must be in 1..={}",
                run.model.max_joints
            );
            let shards = shards.unwrap_or(run.train.parallel_shards);
            let r = armo_train::bench::run(&run.model, batch.max(1), joints, steps.max(1), shards);
            println!(
                "ArAE {} ({} parameters), batch {} × {} joints = {} tokens/step in {} shards, {} threads:\n  \
                 training: {:.3} s/step, {:.0} tokens/s\n  decoding: {:.2} ms/token (batch 1, KV cache)",
                config.display(),
                r.parameters,
                r.batch_size,
                r.joints,
                r.tokens_per_step,
                r.shards,
                r.threads,
                r.step_seconds,
                r.train_tokens_per_second,
                r.decode_ms_per_token
            );
            if let Some(path) = json {
                let text = serde_json::to_string_pretty(&r)?;
                armo_io::write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
            }
            Ok(())
        }
        What::Rig { triangles, learned, repeat, train_config } => {
            rig(triangles, &learned, repeat, train_config.as_deref())
        }
        What::Skin { triangles, joints, resolution, method, repeat } => {
            let (mesh, skeleton) = star_creature(triangles, joints, 6);
            let options =
                armo_pipeline::SkinningOptions { resolution: Some(resolution), ..Default::default() };
            let method = skinning_method(&method, &options)?;
            let before = peak_memory_bytes();
            let mut times = Vec::new();
            for _ in 0..repeat.max(1) {
                let start = Instant::now();
                let skin = method.skin(&mesh, &skeleton)?;
                times.push(start.elapsed().as_secs_f64());
                std::hint::black_box(skin);
            }
            times.sort_by(f64::total_cmp);
            let threads = rayon::current_num_threads();
            println!(
                "{} on {} triangles, {} vertices, {} joints, resolution {resolution}, {threads} threads:",
                method.name(),
                mesh.triangles.len(),
                mesh.vertex_count(),
                skeleton.len()
            );
            println!(
                "  time: best {:.3} s, median {:.3} s over {} runs",
                times[0],
                times[times.len() / 2],
                times.len()
            );
            if let (Some(b), Some(after)) = (before, peak_memory_bytes()) {
                println!(
                    "  peak memory: {:.0} MiB (process, before the runs {:.0} MiB)",
                    after as f64 / 1048576.0,
                    b as f64 / 1048576.0
                );
            }
            Ok(())
        }
    }
}

fn rig(
    triangles: usize,
    learned: &super::LearnedArgs,
    repeat: usize,
    train_config: Option<&std::path::Path>,
) -> Result<()> {
    let options = learned.options();
    let method = armo_pipeline::learned_method(&options)?;
    let skinning = skinning_method(armo_pipeline::skinning_methods()[0], &Default::default())?;
    let (mesh, _) = star_creature(triangles, 30, 6);
    let out = std::env::temp_dir().join(format!("armo-bench-{}.glb", std::process::id()));
    let stages = [
        "points",
        "shape encoder",
        "diffusion",
        "decoding",
        "geometric",
        "pick",
        "skinning",
        "write GLB",
        "total",
    ];
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); stages.len()];
    let mut joints = 0;
    for run in 0..repeat.max(1) + 1 {
        let start = Instant::now();
        let (skeleton, t) = method.skeleton_timed(&mesh)?;
        let skinned = Instant::now();
        let skin = skinning.skin(&mesh, &skeleton)?;
        let skin_time = skinned.elapsed();
        joints = skeleton.len();
        let model = armo_core::Model { mesh: mesh.clone(), rig: Some(armo_core::Rig::new(skeleton, skin)) };
        let written = Instant::now();
        armo_io::write_model(&model, &out)?;
        let row = [
            t.points,
            t.network.shape,
            t.network.diffusion,
            t.network.decoding,
            t.geometric,
            t.pick,
            skin_time,
            written.elapsed(),
            start.elapsed(),
        ];
        if run > 0 {
            for (column, d) in times.iter_mut().zip(row) {
                column.push(d.as_secs_f64() * 1e3);
            }
        }
    }
    println!(
        "armo rig ({} rigger, {} candidate(s){}, {} orientation(s), {} point cloud(s), {} DDIM steps, {} skinning) on {} triangles, {} vertices \
         → {joints} joints, {} threads, median of {} runs:",
        method.rigger().variant(),
        options.candidates,
        if options.geometric_bias.is_some() { " + the geometric one" } else { "" },
        options.orientations,
        options.clouds,
        options.steps,
        skinning.name(),
        mesh.triangles.len(),
        mesh.vertex_count(),
        rayon::current_num_threads(),
        repeat.max(1)
    );
    for (stage, column) in stages.iter().zip(&mut times) {
        column.sort_by(f64::total_cmp);
        println!("  {stage:>14}: {:8.1} ms", column[column.len() / 2]);
    }
    let _ = std::fs::remove_file(&out);
    if let Some(peak) = peak_memory_bytes() {
        println!("  peak memory: {:.0} MiB (process)", peak as f64 / 1048576.0);
    }
    if let Some(path) = train_config {
        let run = armo_train::rig::RigRunConfig::load(path)?;
        let r = armo_train::bench::denoiser(&run, 3);
        println!(
            "denoiser training ({}, {} parameters, batch {}, {} shards): {:.3} s/step, {:.1} examples/s; \
             example generation (meshing, posing, points): {:.1} examples/s",
            path.display(),
            r.parameters,
            r.batch_size,
            run.train.parallel_shards,
            r.step_seconds,
            r.batch_size as f64 / r.step_seconds,
            r.examples_per_second
        );
    }
    Ok(())
}

fn synth(count: usize, seed: u64, style: &str, rigs: &str, real: Option<&std::path::Path>) -> Result<()> {
    use armo_synth::{Category, RigDensity, SampleStream, Style, SynthConfig};
    use rayon::prelude::*;

    let style = Style::parse(style).ok_or_else(|| anyhow::anyhow!("unknown style {style:?}"))?;
    let rigs = RigDensity::parse(rigs).ok_or_else(|| anyhow::anyhow!("unknown rig density {rigs:?}"))?;
    let config = SynthConfig { style, rigs, ..SynthConfig::default() };
    let start = Instant::now();
    // Seeds are split over the threads; each stream is class-balanced on its own.
    let threads = rayon::current_num_threads().max(1);
    let per_thread = count.div_ceil(threads);
    let stats: Vec<ShapeStats> = (0..threads)
        .into_par_iter()
        .flat_map_iter(|t| {
            SampleStream::new(Category::ALL.to_vec(), seed + (t * per_thread) as u64, config.clone())
                .take(per_thread.min(count.saturating_sub(t * per_thread)))
                .map(|s| ShapeStats::of(s.category.as_str(), s.kind, &s.model))
        })
        .collect();
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "{} {} samples in {seconds:.1} s: {:.1} samples/s on {threads} threads",
        stats.len(),
        style.as_str(),
        stats.len() as f64 / seconds
    );
    print_shape_table(&stats, true);
    if let Some(dir) = real {
        let manifest = armo_io::manifest::Manifest::read(dir)?;
        let real: Vec<ShapeStats> = manifest
            .entries
            .par_iter()
            .filter_map(|e| {
                armo_io::read_model(&manifest.path_of(e)).ok().map(|m| ShapeStats::of(&e.category, "", &m))
            })
            .collect();
        println!("\nreal models in {} ({}):", dir.display(), real.len());
        print_shape_table(&real, false);
    }
    Ok(())
}

/// What `armo bench synth` compares between generated and real models.
struct ShapeStats {
    category: String,
    kind: &'static str,
    joints: usize,
    triangles: usize,
    /// Connected parts after welding coincident vertices.
    parts: usize,
    /// Share of vertices bound to one joint alone.
    rigid: f64,
    max_influences: usize,
    /// Joints that influence no vertex.
    helpers: usize,
}

impl ShapeStats {
    fn of(category: &str, kind: &'static str, model: &armo_core::Model) -> Self {
        let summary = armo_core::summary::summarize(model);
        let rigid = model.rig.as_ref().map_or(0.0, |r| {
            let one = r.skin.influences.iter().filter(|l| l.len() == 1).count();
            one as f64 / r.skin.influences.len().max(1) as f64
        });
        Self {
            category: category.to_string(),
            kind,
            joints: summary.joints,
            triangles: summary.triangles,
            parts: summary.components,
            rigid,
            max_influences: summary.max_influences,
            helpers: summary.non_influencing_joints,
        }
    }
}

/// Per category and overall: min / median / max of joints and triangles, median parts, mean
/// rigid share, largest influence count, models with helper joints (and the kinds, if `kinds`).
fn print_shape_table(stats: &[ShapeStats], kinds: bool) {
    use std::collections::BTreeMap;
    println!(
        "\n| category | models | joints min / median / max | triangles min / median / max | parts median | rigid vertices | max influences | with helper joints |{}\n|---|---|---|---|---|---|---|---|{}",
        if kinds { " kinds |" } else { "" },
        if kinds { "---|" } else { "" }
    );
    let mut categories: Vec<String> = stats.iter().map(|s| s.category.clone()).collect();
    categories.sort();
    categories.dedup();
    let mut rows: Vec<(String, Vec<&ShapeStats>)> =
        categories.iter().map(|c| (c.clone(), stats.iter().filter(|s| &s.category == c).collect())).collect();
    rows.push(("all".into(), stats.iter().collect()));
    for (name, items) in rows {
        if items.is_empty() {
            continue;
        }
        let quantiles = |mut v: Vec<usize>| {
            v.sort_unstable();
            (v[0], v[v.len() / 2], v[v.len() - 1])
        };
        let (j0, j1, j2) = quantiles(items.iter().map(|s| s.joints).collect());
        let (t0, t1, t2) = quantiles(items.iter().map(|s| s.triangles).collect());
        let (_, parts, _) = quantiles(items.iter().map(|s| s.parts).collect());
        let rigid = 100.0 * items.iter().map(|s| s.rigid).sum::<f64>() / items.len() as f64;
        let influences = items.iter().map(|s| s.max_influences).max().unwrap_or(0);
        let helpers = items.iter().filter(|s| s.helpers > 0).count();
        let mut kind_counts: BTreeMap<&str, usize> = BTreeMap::new();
        for s in &items {
            *kind_counts.entry(s.kind).or_default() += 1;
        }
        let list: Vec<String> = kind_counts.iter().map(|(k, n)| format!("{k} {n}")).collect();
        let kinds_cell = match (kinds, name == "all") {
            (false, _) => String::new(),
            (true, true) => format!(" {} kinds |", list.len()),
            (true, false) => format!(" {} |", list.join(", ")),
        };
        println!(
            "| {name} | {} | {j0} / {j1} / {j2} | {t0} / {t1} / {t2} | {parts} | {rigid:.0}% | {influences} | {helpers} |{kinds_cell}",
            items.len()
        );
    }
}
