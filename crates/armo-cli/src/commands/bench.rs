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
        }
    }
    Ok(())
}
