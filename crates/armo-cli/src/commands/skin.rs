use std::path::PathBuf;

use anyhow::{Result, anyhow};
use armo_core::{Model, Rig};
use armo_pipeline::skinning_method;

/// Compute skin weights for a mesh and a given skeleton.
///
/// The skeleton comes from a rigged file (.glb .gltf .fbx) or a RigNet .txt, in the mesh's
/// space. Example: armo skin --mesh dino.obj --skeleton dino_rig.txt -o dino.glb
#[derive(clap::Args)]
pub struct Args {
    /// The mesh to bind.
    #[arg(long)]
    mesh: PathBuf,
    /// A rigged file or RigNet .txt holding the skeleton.
    #[arg(long)]
    skeleton: PathBuf,
    /// Output (.glb or RigNet .txt).
    #[arg(short, long)]
    output: PathBuf,
    /// gvb (Geodesic Voxel Binding), inverse-distance or nearest-bone.
    #[arg(long, default_value = armo_pipeline::skinning_methods()[0], value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skinning_methods()))]
    method: String,
    #[command(flatten)]
    gvb: super::GvbArgs,
}

pub fn run(args: Args) -> Result<()> {
    super::check_output(&args.output, &[&args.mesh, &args.skeleton])?;
    let method = skinning_method(&args.method, &args.gvb.options())?;
    let mesh = armo_io::read_model(&args.mesh)?.mesh;
    let source = armo_io::read_model(&args.skeleton)?;
    let skeleton =
        source.rig.ok_or_else(|| anyhow!("{}: holds no skeleton", args.skeleton.display()))?.skeleton;
    let skin = method.skin(&mesh, &skeleton)?;
    let model = Model { mesh, rig: Some(Rig { skeleton, skin }) };
    armo_io::write_model(&model, &args.output)?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}
