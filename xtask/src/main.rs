//! `cargo xtask <command>`: the project's command line. Each command lives in its own module.

use clap::{Parser, Subcommand};

mod inspect;
mod score;
mod sheet;
mod synth;

#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "handpose: hand pose from depth",
    version
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a frame's size, valid pixels, depth range and intrinsics.
    Inspect(inspect::Args),
    /// Score benchmark prediction files against ground truth; optionally plot the figures.
    Score(score::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(a) => inspect::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Sheet(a) => sheet::run(a),
        Command::Score(a) => score::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
