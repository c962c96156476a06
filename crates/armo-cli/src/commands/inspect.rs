use std::path::PathBuf;

use anyhow::Result;
use armo_core::summary::summarize;

/// Print what a model file holds: mesh size and parts, skeleton shape, skin statistics,
/// materials, textures, UV sets and animations, and anything suspicious.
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
    println!("uv sets:          {}{}", s.uv_sets, if s.vertex_colors { " (and vertex colours)" } else { "" });
    println!("primitives:       {}", s.groups);
    if s.materials.is_empty() {
        println!("materials:        none");
    } else {
        println!("materials:        {} ({})", s.materials.len(), s.materials.join(", "));
    }
    if s.textures > 0 || !s.images.is_empty() {
        let images: Vec<String> = s
            .images
            .iter()
            .map(|(mime, bytes)| format!("{mime} {:.1} KiB", *bytes as f64 / 1024.0))
            .collect();
        println!("textures:         {} using {} images ({})", s.textures, s.images.len(), images.join(", "));
    }
    if !s.animations.is_empty() {
        println!("animations:       {}", s.animations.len());
        for clip in &s.animations {
            println!(
                "  {:<24} {:>7.2} s  {:>5} frames  {:>3} joints moving",
                clip.name, clip.seconds, clip.frames, clip.moving_joints
            );
        }
    }
    for w in &s.warnings {
        println!("warning:          {w}");
    }
    Ok(())
}
