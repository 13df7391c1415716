//! `cargo xtask <command>`: the project's command line. Each command lives in its own module.

use clap::{Parser, Subcommand};

mod bench;
mod cli;
mod context;
mod demo;
mod eval;
mod faults;
mod forest_join;
mod forests;
mod fuzz;
mod inspect;
mod label;
mod longrun;
mod nnlabel;
mod nyu_frame;
mod open_palm;
mod rerun_logger;
mod score;
mod shard;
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
    /// Per-stage and whole-pipeline throughput on a fixed synthetic sequence.
    Bench(bench::Args),
    /// Train the auto-context stage that relabels a forest's voxels from the labels around them.
    Context(context::Args),
    /// The whole method in a few minutes: data, forest, tracking, report.
    Demo(demo::Args),
    /// Label annotated real depth by the nearest bone (the paper's labelling), for training.
    Nnlabel(nnlabel::Args),
    /// List the cached forests (what each was trained on); train, print or prune them.
    Forests(forests::Args),
    /// Join forests of single trees (`train --tree I`) into one forest.
    ForestJoin(forest_join::Args),
    /// Fuzz the parsers under AFL++: seeds, build, run, stats, cmin (docs/reliability.md).
    Fuzz(fuzz::Args),
    /// Print a frame's size, valid pixels, depth range and intrinsics.
    Inspect(inspect::Args),
    /// Issue 14's real NYU check: the forest's labels of the fit's voxels, the joints' error.
    NyuFrame(nyu_frame::Args),
    /// Issue 12's real open-palm check: fitted digits inside the hand mask, and straight.
    OpenPalm(open_palm::Args),
    /// Track a camera or a recording: JSON lines, overlays, recording; Ctrl-C stops cleanly.
    Track(track::Args),
    /// Train a forest on synthetic datasets; report held-out per-pixel accuracy.
    Train(train::Args),
    /// Draw the forest's labels of a depth frame as a colour PNG.
    Label(label::Args),
    /// Score benchmark prediction files against ground truth; optionally plot the figures.
    Score(score::Args),
    /// Run the tracker over a labelled sequence, score it, and write a report.
    Eval(eval::Args),
    /// The tracker under faults: frames to re-acquire and the error after recovery.
    Faults(faults::Args),
    /// The tracker on a long looped sequence with its resident memory sampled.
    Longrun(longrun::Args),
    /// Write a synthetic labelled dataset in the ICVL layout.
    Synth(synth::Args),
    /// Write the training frames as Parquet shards with a manifest (`train --manifest`).
    Shard(shard::Args),
    /// Write a contact sheet of rendered depth and label images.
    Sheet(sheet::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bench(a) => bench::run(a),
        Command::Context(a) => context::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Forests(a) => forests::run(a),
        Command::ForestJoin(a) => forest_join::run(a),
        Command::Fuzz(a) => fuzz::run(a),
        Command::Inspect(a) => inspect::run(a),
        Command::Nnlabel(a) => nnlabel::run(a),
        Command::NyuFrame(a) => nyu_frame::run(a),
        Command::OpenPalm(a) => open_palm::run(a),
        Command::Track(a) => track::run(a),
        Command::Train(a) => train::run(a),
        Command::Label(a) => label::run(a),
        Command::Score(a) => score::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Faults(a) => faults::run(a),
        Command::Longrun(a) => longrun::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Sheet(a) => sheet::run(a),
        Command::Shard(a) => shard::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
