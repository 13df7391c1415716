//! `cargo xtask <command>`: the project's command line. Each command lives in its own module.

use clap::{Parser, Subcommand};

mod inspect;
mod label;
mod score;
mod sheet;
mod synth;
mod track;
mod train;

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
    /// Track a camera or a recording: JSON lines, overlays, recording; Ctrl-C stops cleanly.
    Track(track::Args),
    /// Train a forest on synthetic datasets; report held-out per-pixel accuracy.
    Train(train::Args),
    /// Draw the forest's labels of a depth frame as a colour PNG.
    Label(label::Args),
    /// Score benchmark prediction files against ground truth; optionally plot the figures.
    Score(score::Args),
    /// Write a synthetic labelled dataset in the ICVL layout.
    Synth(synth::Args),
    /// Write a contact sheet of rendered depth and label images.
    Sheet(sheet::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(a) => inspect::run(a),
        Command::Track(a) => track::run(a),
        Command::Train(a) => train::run(a),
        Command::Label(a) => label::run(a),
        Command::Score(a) => score::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Sheet(a) => sheet::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
