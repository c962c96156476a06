use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use armo_core::{Mesh, Model, Rig, lbs};
use armo_io::SequenceOptions;
use armo_render::{View, film_strip};

/// Render frames of a rigged model's animation side by side to PNG (a preview of a clip).
///
/// Frames are evenly spaced over the clip; with --source, the source sequence's frames at the
/// same times are drawn in a row above (as `armo transfer` consumed it). One framing per row,
/// so a model that travels moves across its panels.
///
/// Examples:
///   armo animate fox_walk.glb -o walk.png --frames 8
///   armo animate bear_run.glb --clip transfer --source bear_run.anime -o strip.png
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// An animated rigged file (.glb .gltf .fbx).
    input: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
    /// Which clip (by name); default the last (the one `armo transfer` added).
    #[arg(long)]
    clip: Option<String>,
    /// How many frames to draw.
    #[arg(long, default_value_t = 6)]
    frames: usize,
    /// Also draw this source sequence (.anime, .obj folder, animated file) in a row above.
    #[arg(long)]
    source: Option<PathBuf>,
    /// Frames per second of a source that stores none.
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    /// front, side, top or three-quarter.
    #[arg(long, default_value = "three-quarter")]
    view: String,
    /// Pixels per panel.
    #[arg(long, default_value_t = 256)]
    size: u32,
}

pub fn run(args: Args) -> Result<()> {
    let view = View::parse(&args.view)
        .ok_or_else(|| anyhow!("unknown view {:?}; use front, side, top or three-quarter", args.view))?;
    if !(16..=1024).contains(&args.size) || !(1..=32).contains(&args.frames) {
        bail!("--size must be 16 to 1024 and --frames 1 to 32");
    }
    // A PNG name also keeps a slip such as `-o model.glb` from replacing a model.
    if !args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        bail!("{}: the output must be a .png file", args.output.display());
    }
    let model = armo_io::read_model(&args.input)?;
    let rig = model.rig.as_ref().ok_or_else(|| anyhow!("{}: holds no rig", args.input.display()))?;
    let clip = match &args.clip {
        None => rig.animations.last().ok_or_else(|| anyhow!("{}: has no animation", args.input.display()))?,
        Some(name) => rig.animation(name).map_err(|e| anyhow!("{}: {e}", args.input.display()))?,
    };
    if clip.poses.is_empty() {
        bail!("{}: animation {:?} has no frames", args.input.display(), clip.name);
    }
    let picks = evenly_spaced(clip.poses.len(), args.frames);
    let posed: Vec<Model> = picks
        .iter()
        .map(|&f| {
            let pose = &clip.poses[f];
            let mesh =
                Mesh::new(lbs::deform(&model.mesh.positions, &rig.skin, pose), model.mesh.triangles.clone());
            let skeleton = lbs::posed_skeleton(&rig.skeleton, pose);
            Model { mesh, rig: Some(Rig::new(skeleton, rig.skin.clone())) }
        })
        .collect();
    let mut rows = vec![posed];
    if let Some(path) = &args.source {
        let source = armo_io::read_sequence(path, &SequenceOptions { fps: args.fps, clip: None })?;
        let start = clip.times[0];
        let row = picks
            .iter()
            .map(|&f| {
                // The source frame nearest the clip frame's time.
                let t = clip.times[f] - start;
                let after = source.times.partition_point(|&u| u < t).min(source.len() - 1);
                let s = if after > 0 && t - source.times[after - 1] < source.times[after] - t {
                    after - 1
                } else {
                    after
                };
                Model::unrigged(source.frame_mesh(s))
            })
            .collect();
        rows.insert(0, row);
    }
    let png = film_strip(&rows, view, args.size).encode_png().context("PNG encoding failed")?;
    armo_io::write_atomic(&args.output, |w| w.write_all(&png))?;
    eprintln!("wrote {} ({} frames of {:?})", args.output.display(), picks.len(), clip.name);
    Ok(())
}

/// `count` frame indices spread evenly from the first frame to the last of `len`.
fn evenly_spaced(len: usize, count: usize) -> Vec<usize> {
    let count = count.min(len).max(1);
    if count == 1 {
        return vec![0];
    }
    (0..count).map(|i| i * (len - 1) / (count - 1)).collect()
}
