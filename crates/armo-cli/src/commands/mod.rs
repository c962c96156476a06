pub mod bench;
pub mod convert;
pub mod eval;
pub mod inspect;
pub mod render;
pub mod rig;
pub mod skin;
pub mod synth;
pub mod train;
pub mod view;

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar with ETA on stderr (hidden when stderr is not a terminal).
pub fn progress(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed_precise} ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// GVB's options, shared by the commands that skin.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct GvbArgs {
    /// GVB voxel resolution (voxels along the longest side; Maya's default 256).
    #[arg(long)]
    resolution: Option<usize>,
    /// GVB falloff α in [0, 1] (Maya's default 0.2): higher makes weights fall off faster.
    #[arg(long)]
    falloff: Option<f32>,
    /// GVB influences kept per vertex (default 4; glTF engines read 4).
    #[arg(long)]
    max_influences: Option<usize>,
}

impl GvbArgs {
    pub fn options(&self) -> armo_pipeline::SkinningOptions {
        armo_pipeline::SkinningOptions {
            resolution: self.resolution,
            falloff: self.falloff,
            max_influences: self.max_influences,
        }
    }
}
