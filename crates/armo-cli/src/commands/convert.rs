use std::path::PathBuf;

use anyhow::Result;

/// Convert between model formats, keeping mesh, skeleton and skin weights.
///
/// The output format follows OUT's extension: .glb (rigged glTF binary, opens in Blender, Godot,
/// Unity and three.js), .txt (RigNet rig, with the mesh written beside it as .obj) or .obj (mesh
/// only). The output is written to a temporary file and renamed, so a failure never leaves a
/// partial file.
///
/// Example: armo convert monster.fbx monster.glb
#[derive(clap::Args)]
pub struct Args {
    /// Input model (.glb .gltf .fbx .obj .ply .stl or RigNet .txt).
    input: PathBuf,
    /// Output file (.glb, .txt or .obj).
    output: PathBuf,
}

pub fn run(args: Args) -> Result<()> {
    super::check_output(&args.output, &[&args.input])?;
    let imported = armo_io::import(&args.input)?;
    for w in &imported.warnings {
        tracing::warn!("{}: {w}", args.input.display());
    }
    armo_io::write_model(&imported.model, &args.output)?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}
