use std::path::PathBuf;

use anyhow::{Result, anyhow};
use armo_core::{Model, Rig};
use armo_pipeline::skinning_method;

/// Compute skin weights for a mesh and a given skeleton.
///
/// The skeleton comes from a rigged file (.glb .gltf .fbx) or a RigNet .txt, in the mesh's
/// space. Joints that file weights nothing to (IK and control targets, helper roots) stay in
/// the skeleton but get no weight; --all-joints weights every joint.
///
/// Examples:
///   armo skin --mesh dino.obj --skeleton dino_rig.txt -o dino.glb
///   armo skin --mesh robot.glb --skeleton robot.glb --method bone-heat -o robot_reskinned.glb
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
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
    /// auto (rigid parts where one bone explains a part, bone heat elsewhere), bone-heat, gvb
    /// (Geodesic Voxel Binding), inverse-distance or nearest-bone.
    #[arg(long, default_value = armo_pipeline::skinning_methods()[0], value_parser = clap::builder::PossibleValuesParser::new(armo_pipeline::skinning_methods()))]
    method: String,
    /// Give weight to every joint, also those the skeleton's file weights nothing to.
    #[arg(long)]
    all_joints: bool,
    #[command(flatten)]
    skinning_options: super::SkinningArgs,
}

pub fn run(args: Args) -> Result<()> {
    super::check_output(&args.output, &[&args.mesh, &args.skeleton])?;
    let method = skinning_method(&args.method, &args.skinning_options.options())?;
    let mesh = armo_io::read_model(&args.mesh)?.mesh;
    let source = armo_io::read_model(&args.skeleton)?;
    let rig = source.rig.ok_or_else(|| anyhow!("{}: holds no skeleton", args.skeleton.display()))?;
    let deforming = if args.all_joints { Vec::new() } else { rig.skin.joints_used(rig.skeleton.len()) };
    let skeleton = rig.skeleton;
    let skin = armo_pipeline::skin_deforming(method.as_ref(), &mesh, &skeleton, &deforming)?;
    // The skeleton's clips still fit it: they play on the new skin.
    let model = Model { mesh, rig: Some(Rig { skeleton, skin, animations: rig.animations }) };
    armo_io::write_model(&model, &args.output)?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}
