pub mod bench;
pub mod convert;
pub mod eval;
pub mod inspect;
pub mod render;
pub mod rig;
pub mod skin;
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
