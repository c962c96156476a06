use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};
use armo_io::SequenceOptions;
use armo_transfer::{CorrespondenceKind, JointMotion, TransferOptions, transfer};

/// Move a rigged model the way a deforming mesh sequence moves (paper §6), as a new animation.
///
/// The source is a DeformingThings4D .anime file, a folder of per-frame .obj files (same faces in
/// each, played in name order), or an animated .glb/.gltf/.fbx (its clip is baked to per-frame
/// vertices; its own rig is not used). The target is a rigged file, e.g. one `armo rig` wrote.
/// When both are the same mesh (same vertices and faces, in any pose, place or size) vertex i
/// follows vertex i; otherwise each target vertex is matched to the source's surface after
/// aligning the shapes, so give both the same up axis and facing. Each frame, every joint turns
/// to follow the vertices it weights (bones stay attached; --free lets joints shift too).
///
/// Examples:
///   armo transfer --source bear_run.anime --target bear_rigged.glb -o bear_run.glb
///   armo transfer --source frames/ --fps 24 --target fox_rigged.glb -o fox_walk.glb --name walk
///   armo animate bear_run.glb --source bear_run.anime -o strip.png
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The moving mesh: .anime, a folder of .obj frames, or an animated .glb/.gltf/.fbx.
    #[arg(long)]
    source: PathBuf,
    /// The rigged model to animate (.glb .gltf .fbx).
    #[arg(long)]
    target: PathBuf,
    /// Output .glb: the target with the new clip added (its own clips are kept).
    #[arg(short, long)]
    output: PathBuf,
    /// Frames per second of a source that stores none (.anime, .obj folders).
    #[arg(long, default_value_t = 30.0)]
    fps: f32,
    /// Which clip of an animated source file (by name); default the first.
    #[arg(long)]
    clip: Option<String>,
    /// Name of the new clip (replaces a clip of the target with that name).
    #[arg(long, default_value = "transfer")]
    name: String,
    /// Let every joint shift as well as turn: closer to the source, but bones may stretch.
    #[arg(long)]
    free: bool,
    /// Print the result as one JSON object on stdout (frames, correspondence, errors).
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    super::check_output(&args.output, &[&args.source, &args.target])?;
    if armo_io::format_for(&args.output)?.name() != "glTF" {
        bail!("{}: the output must be a .glb (an animation needs glTF)", args.output.display());
    }
    let options = SequenceOptions { fps: args.fps, clip: args.clip.clone() };
    let source = armo_io::read_sequence(&args.source, &options)?;
    let mut target = armo_io::read_model(&args.target)?;
    let options = TransferOptions {
        motion: if args.free { JointMotion::Free } else { JointMotion::Attached },
        clip_name: args.name.clone(),
    };
    let result =
        transfer(&target, &source, &options).map_err(|e| anyhow!("{}: {e}", args.target.display()))?;
    let rig = target.rig.as_mut().expect("transfer checked the rig");
    rig.animations.retain(|a| a.name != args.name);
    rig.animations.push(result.animation);
    armo_io::write_model(&target, &args.output)?;
    let kind = match result.correspondence {
        CorrespondenceKind::Identity => "same mesh",
        CorrespondenceKind::Matched => "matched surfaces",
    };
    let e = &result.error;
    if args.json {
        let report = serde_json::json!({
            "source": args.source, "target": args.target, "output": args.output,
            "frames": source.len(), "seconds": source.times.last().copied().unwrap_or(0.0),
            "correspondence": kind, "free": args.free,
            "mean_error_percent": e.mean, "still_error_percent": e.still,
            "max_frame_error_percent": e.per_frame.iter().copied().fold(0.0f32, f32::max),
        });
        // A closed pipe (`| head`) ends the printing, not the run: the file is written.
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout(), "{report}")
            && e.kind() != std::io::ErrorKind::BrokenPipe
        {
            return Err(e.into());
        }
    }
    eprintln!(
        "wrote {} ({} frames, {kind}): mean vertex error {:.2}% of the model's size (standing still: {:.2}%)",
        args.output.display(),
        source.len(),
        e.mean,
        e.still
    );
    Ok(())
}
