use std::path::PathBuf;

use anyhow::{Context, Result};

/// Look at a rig in the browser: orbit, click a joint to see its weights, pose joints, play
/// animations.
///
/// Serves a local page on 127.0.0.1 only (three.js is bundled; nothing is fetched from the
/// internet). Stop with Ctrl-C. Example: armo view dino_rigged.glb --port 8765
#[derive(clap::Args)]
pub struct Args {
    /// Model file, any supported format.
    file: PathBuf,
    /// Port on 127.0.0.1 (0 picks a free one).
    #[arg(long, default_value_t = 8765)]
    port: u16,
}

pub fn run(args: Args) -> Result<()> {
    let is_glb = args.file.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let page = if is_glb {
        armo_view::Page::from_glb_file(&args.file)?
    } else {
        let model = armo_io::read_model(&args.file)?;
        let title = args.file.file_name().unwrap_or_default().to_string_lossy().into_owned();
        armo_view::Page::from_model(&model, &title)
            .map_err(|e| anyhow::anyhow!("{}: {e}", args.file.display()))?
    };
    let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    runtime.block_on(async {
        let (addr, server) = armo_view::bind(page, args.port)
            .await
            .with_context(|| format!("cannot listen on 127.0.0.1:{}", args.port))?;
        eprintln!("viewing {} at http://{addr}/ (Ctrl-C to stop)", args.file.display());
        tokio::select! {
            result = server => result.context("server failed"),
            _ = tokio::signal::ctrl_c() => Ok(()),
        }
    })
}
