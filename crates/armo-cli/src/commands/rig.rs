use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use armo_pipeline::{rig, skeleton_method, skinning_method};
use rayon::prelude::*;

/// Rig meshes: put a skeleton inside and compute skin weights, ready to animate.
///
/// INPUT is a mesh file (.obj .glb .gltf .fbx .ply .stl; an existing rig in it is ignored) or a
/// folder of them. The result opens in Blender, Godot, Unity and three.js.
///
/// The skeleton comes from the learned rigger and the model shipped inside armo (1,024 surface
/// points → a point encoder → autoregressive decoding under the token grammar, paper §4.2; the
/// shipped model is the direct variant, and --model takes a latent-diffusion one too); 32
/// skeletons (--candidates) are decoded and the one that fits the mesh best and agrees most with
/// the others is kept (with --geometric-candidate, the geometric baseline's skeleton where it
/// fits better than what the samples agree on), any joint of it standing in empty space (more
/// than two voxels of a 64-voxel grid off the mesh) moved onto the mesh; --orientations also
/// reads the mesh tilted and decodes the orientation that scores best. --method geometric uses
/// the geometric baseline alone. The same input and --seed always give the same rig.
///
/// Examples:
///   armo rig dino.obj -o dino_rigged.glb
///   armo rig meshes/ -o rigged/            (every mesh in the folder)
///   armo rig dino.obj --candidates 8 -o dino_quick.glb     (best of 8: faster, a little worse)
///   armo rig dino.obj --candidates 1 -o dino_fast.glb      (greedy only: fastest)
///   armo rig dino.obj --max-joints 12 -o dino_simple.glb
///   armo rig dino.obj --orientations 5 -o dino_o5.glb  (also read tilted: for a tilted or posed mesh)
///   armo rig dino.obj --method geometric --skinning nearest-bone -o dino_rigid.glb
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A mesh file, or a folder of mesh files.
    input: PathBuf,
    /// Output file (.glb or RigNet .txt), or folder for a folder input. Default: INPUT's name
    /// with `_rigged.glb`, beside it.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// How the skeleton is found. learned: the trained rigger; geometric: voxels and a geodesic
    /// level-set graph (no learning).
    #[arg(long, default_value = armo_pipeline::skeleton_methods()[0], value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skeleton_methods()))]
    method: String,
    /// How skin weights are computed. auto: separate parts that one bone explains follow it
    /// rigidly (as game models are skinned), the rest get bone heat; bone-heat: what Blender's
    /// automatic weights and Pinocchio do, with no part left unweighted; gvb: Geodesic Voxel
    /// Binding (the paper's, Maya's); inverse-distance and nearest-bone are simple baselines.
    #[arg(long, default_value = armo_pipeline::skinning_methods()[0], value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skinning_methods()))]
    skinning: String,
    #[command(flatten)]
    learned: super::LearnedArgs,
    #[command(flatten)]
    skinning_options: super::SkinningArgs,
}

pub fn run(args: Args) -> Result<()> {
    let skeleton = skeleton_method(&args.method, &args.learned.options())?;
    let skinning = skinning_method(&args.skinning, &args.skinning_options.options())?;
    // Rigs `input` into `output` (already checked not to replace an input); returns the joints.
    let rig_file = |input: &Path, output: &Path| -> Result<usize> {
        let start = std::time::Instant::now();
        let mesh = armo_io::read_model(input)?.mesh;
        let read = start.elapsed();
        let (model, timing) = rig(&mesh, skeleton.as_ref(), skinning.as_ref())
            .with_context(|| format!("{}: rigging failed", input.display()))?;
        let before_write = std::time::Instant::now();
        armo_io::write_model(&model, output)?;
        tracing::info!(
            "{}: read {:.0} ms, skeleton {:.0} ms, skinning {:.0} ms, write {:.0} ms",
            input.display(),
            read.as_secs_f64() * 1e3,
            timing.skeleton.as_secs_f64() * 1e3,
            timing.skinning.as_secs_f64() * 1e3,
            before_write.elapsed().as_secs_f64() * 1e3
        );
        Ok(model.skeleton().map_or(0, |s| s.len()))
    };
    if !args.input.is_dir() {
        let output = args.output.unwrap_or_else(|| {
            let stem = args.input.file_stem().unwrap_or_default().to_string_lossy();
            args.input.with_file_name(format!("{stem}_rigged.glb"))
        });
        super::check_output(&output, &[&args.input])?;
        let joints = rig_file(&args.input, &output)?;
        eprintln!("wrote {} ({joints} joints)", output.display());
        return Ok(());
    }
    let Some(out_dir) = args.output else { bail!("rigging a folder needs -o OUTPUT_FOLDER") };
    std::fs::create_dir_all(&out_dir).with_context(|| format!("{}: cannot create", out_dir.display()))?;
    let mut inputs: Vec<PathBuf> = std::fs::read_dir(&args.input)
        .with_context(|| format!("{}: cannot list", args.input.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && armo_io::is_mesh_file(p))
        .collect();
    inputs.sort();
    if inputs.is_empty() {
        bail!("{}: no mesh files", args.input.display());
    }
    // Every output is planned before any is written: two inputs with one stem (a.obj, a.ply)
    // would race for one file, and an output may be another input (-o the input folder).
    let outputs: Vec<PathBuf> = inputs
        .iter()
        .map(|input| out_dir.join(format!("{}.glb", input.file_stem().unwrap_or_default().to_string_lossy())))
        .collect();
    let all: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    for (k, output) in outputs.iter().enumerate() {
        if let Some(other) = outputs[..k].iter().position(|o| o == output) {
            bail!(
                "{} and {} would both be written to {}; rename one",
                inputs[other].display(),
                inputs[k].display(),
                output.display()
            );
        }
        super::check_output(output, &all)?;
    }
    let bar = super::progress(inputs.len(), "rigging");
    let failures: Vec<String> = inputs
        .par_iter()
        .zip(&outputs)
        .filter_map(|(input, output)| {
            let output = output.as_path();
            // One bad file is reported with the others, never the end of the batch.
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| rig_file(input, output)))
                .unwrap_or_else(|_| {
                    Err(anyhow!("{}: armo failed on this file (a bug; please report it)", input.display()))
                });
            bar.inc(1);
            result.err().map(|e| super::error_text(&e))
        })
        .collect();
    bar.finish_and_clear();
    eprintln!(
        "rigged {} of {} meshes into {}",
        inputs.len() - failures.len(),
        inputs.len(),
        out_dir.display()
    );
    for f in &failures {
        eprintln!("failed: {f}");
    }
    if !failures.is_empty() {
        bail!("{} meshes failed", failures.len());
    }
    Ok(())
}
