use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use armo_render::{RenderOptions, View, contact_sheet, render};

/// Render a model (mesh semi-transparent, bones orange, joints black, root red) to PNG.
///
/// Several files make a contact sheet: a panel per file with every view and the file's name. Examples:
///   armo render dino_rigged.glb -o dino.png --views front,side,top
///   armo render dino_rigged.glb -o weights.png --weights joint3
///   armo render a.glb b.glb c.glb -o sheet.png --columns 3 --views three-quarter --size 256
#[derive(clap::Args)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Model file(s), any supported format.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Output PNG.
    #[arg(short, long)]
    output: PathBuf,
    /// Comma-separated views: front, side, top, three-quarter.
    #[arg(long, default_value = "front,side")]
    views: String,
    /// Colour the mesh by this joint's weights (name or index); single file only.
    #[arg(long)]
    weights: Option<String>,
    /// Pixels per view.
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Panels per row of a contact sheet.
    #[arg(long, default_value_t = 4)]
    columns: usize,
}

pub fn run(args: Args) -> Result<()> {
    let views: Vec<View> = args
        .views
        .split(',')
        .map(|v| {
            View::parse(v.trim())
                .ok_or_else(|| anyhow!("unknown view {v:?}; use front, side, top or three-quarter"))
        })
        .collect::<Result<_>>()?;
    if !(16..=4096).contains(&args.size) {
        bail!("--size must be between 16 and 4096");
    }
    let pixmap = if args.files.len() == 1 {
        let model = armo_io::read_model(&args.files[0])?;
        let weights_of = match &args.weights {
            None => None,
            Some(name) => {
                let s =
                    model.skeleton().ok_or_else(|| anyhow!("{}: no skeleton", args.files[0].display()))?;
                let index = s
                    .names
                    .iter()
                    .position(|n| n == name)
                    .or_else(|| name.parse().ok().filter(|&i| i < s.len()));
                Some(index.ok_or_else(|| anyhow!("{}: no joint {name:?}", args.files[0].display()))?)
            }
        };
        render(&model, &RenderOptions { views, size: args.size, weights_of, ..Default::default() })
    } else {
        let models = args.files.iter().map(|f| armo_io::read_model(f)).collect::<Result<Vec<_>, _>>()?;
        let names: Vec<String> = args
            .files
            .iter()
            .map(|f| f.file_stem().map_or_else(|| f.display().to_string(), |s| s.to_string_lossy().into()))
            .collect();
        contact_sheet(&models, &names, args.columns, &views, args.size)
    };
    let png = pixmap.encode_png().context("PNG encoding failed")?;
    armo_io::write_atomic(&args.output, |w| w.write_all(&png))?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}
