//! `phasemp`: the command line of PhaseMP for Blender.

mod commands;
mod input;
mod progress;

use clap::{Parser, Subcommand};

/// PhaseMP for Blender: learned human motion for repairing and completing animation.
#[derive(Parser)]
#[command(name = "phasemp", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Retarget a BVH file onto another skeleton (by bone map) and/or resample it.
    Convert(commands::convert::Args),
    /// Show a BVH file's skeleton, frame rate, length and detected bone-map preset.
    Info(commands::info::Args),
    /// Run a benchmark protocol of BENCHMARKS.md on a split.
    Eval(commands::eval::Args),
    /// Speed benchmarks (BVH parsing, split loading).
    Bench(commands::bench::Args),
}

fn main() {
    // Behave like other Unix tools when the reader of stdout goes away
    // (`phasemp info clip.bvh | head`): end quietly instead of panicking.
    #[cfg(unix)]
    // SAFETY: restoring the default action of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Convert(a) => commands::convert::run(a),
        Command::Info(a) => commands::info::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Bench(a) => commands::bench::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
