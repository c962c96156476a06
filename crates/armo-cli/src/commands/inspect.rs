use std::path::PathBuf;

use anyhow::Result;
use armo_core::summary::summarize;

/// Print what a model file holds: mesh size and parts, skeleton shape, skin statistics, and
/// anything suspicious.
///
/// Example: armo inspect character.glb --json
#[derive(clap::Args)]
pub struct Args {
    /// A .glb, .gltf, .fbx, .obj, .ply, .stl or RigNet .txt file.
    file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let imported = armo_io::import(&args.file)?;
    let mut summary = summarize(&imported.model);
    summary.warnings.splice(0..0, imported.warnings);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
        return Ok(());
    }
    let s = &summary;
    println!("file:             {}", args.file.display());
    println!("vertices:         {}", s.vertices);
    println!("triangles:        {}", s.triangles);
    println!("components:       {}", s.components);
    let [a, b, c] = s.bbox_min;
    let [x, y, z] = s.bbox_max;
    println!("bbox:             [{a:.4}, {b:.4}, {c:.4}] .. [{x:.4}, {y:.4}, {z:.4}]");
    if s.joints == 0 {
        println!("skeleton:         none");
    } else {
        println!("joints:           {}", s.joints);
        println!("roots:            {}", s.roots.join(", "));
        println!("depth:            {}", s.depth);
        println!("max influences:   {}", s.max_influences);
        println!("unweighted verts: {}", s.unweighted_vertices);
        println!("unused joints:    {}", s.non_influencing_joints);
    }
    for w in &s.warnings {
        println!("warning:          {w}");
    }
    Ok(())
}
