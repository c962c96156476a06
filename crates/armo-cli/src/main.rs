//! The `armo` command line. Each subcommand is a thin layer over the armo libraries: parse
//! arguments, call the library, print.

mod commands;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// armo: automatic rigging for any 3D mesh.
///
/// Give armo a mesh (a character, an animal, a plant, a lamp) and it returns a skeleton and skin
/// weights that animate in Blender, Godot, Unity and three.js.
#[derive(Parser)]
#[command(name = "armo", version, propagate_version = true)]
struct Cli {
    /// Print more (-v: progress details, -vv: debug).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Refuse input meshes with more vertices than this (all parts and instances together).
    #[arg(long, global = true, default_value_t = armo_io::Limits::DEFAULT.max_vertices, value_name = "N")]
    max_vertices: usize,
    /// Refuse input meshes with more triangles than this.
    #[arg(long, global = true, default_value_t = armo_io::Limits::DEFAULT.max_triangles, value_name = "N")]
    max_triangles: usize,
    /// Refuse to read any file (a model or a buffer it names) larger than this many MiB.
    #[arg(long, global = true, default_value_t = armo_io::Limits::DEFAULT.max_file_bytes >> 20, value_name = "MIB")]
    max_file_mb: u64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Rig(commands::rig::Args),
    Skin(commands::skin::Args),
    Eval(commands::eval::Args),
    Compare(commands::compare::Args),
    Synth(commands::synth::Args),
    Render(commands::render::Args),
    View(commands::view::Args),
    Inspect(commands::inspect::Args),
    Convert(commands::convert::Args),
    Transfer(commands::transfer::Args),
    Dataset(commands::dataset::Args),
    Animate(commands::animate::Args),
    Bench(commands::bench::Args),
    Train(commands::train::Args),
}

/// glibc hands freed blocks above its mmap threshold straight back to the kernel; training frees
/// and reallocates tensors of megabytes every step, and that churn cost a quarter of the wall
/// time in system calls (measured, 30 training steps: 96.7 s wall, 26.1 s system; with this,
/// 75.9 s and 11.6 s). Keep freed memory for reuse instead.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_allocator() {
    // SAFETY: mallopt only sets allocator parameters; it runs before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20);
        libc::mallopt(libc::M_TOP_PAD, 64 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_allocator() {}

fn main() -> ExitCode {
    tune_allocator();
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            // tiny-skia logs a warning per degenerate shape it skips; that is not the user's news.
            tracing_subscriber::EnvFilter::try_from_env("ARMO_LOG")
                .unwrap_or_else(|_| format!("{level},tiny_skia=error").into()),
        )
        .with_writer(std::io::stderr)
        .without_time()
        .init();
    armo_io::Limits {
        max_file_bytes: cli.max_file_mb.saturating_mul(1 << 20),
        max_vertices: cli.max_vertices,
        max_triangles: cli.max_triangles,
    }
    .install();
    let result = match cli.command {
        Command::Rig(args) => commands::rig::run(args),
        Command::Skin(args) => commands::skin::run(args),
        Command::Eval(args) => commands::eval::run(args),
        Command::Compare(args) => commands::compare::run(args),
        Command::Synth(args) => commands::synth::run(args),
        Command::Render(args) => commands::render::run(args),
        Command::View(args) => commands::view::run(args),
        Command::Inspect(args) => commands::inspect::run(args),
        Command::Convert(args) => commands::convert::run(args),
        Command::Transfer(args) => commands::transfer::run(args),
        Command::Dataset(args) => commands::dataset::run(args),
        Command::Animate(args) => commands::animate::run(args),
        Command::Bench(args) => commands::bench::run(args),
        Command::Train(args) => commands::train::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", commands::error_text(&e));
            ExitCode::FAILURE
        }
    }
}
