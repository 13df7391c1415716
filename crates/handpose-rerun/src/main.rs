//! `handpose-rerun [--save FILE.rrd | --connect URL]`: logs the tracker's snapshots, read from
//! standard input until it closes, to a Rerun viewer (started if none runs) or an `.rrd` file.
//! `cargo xtask track --rerun` runs it; it is not meant to be typed.

use clap::Parser;
use handpose_rerun::{RerunView, SnapshotReader, Target};
use std::path::PathBuf;
use std::process::ExitCode;

/// The command line.
#[derive(Parser)]
#[command(about = "Logs handpose snapshots from standard input to Rerun")]
struct Args {
    /// Write an .rrd file instead of streaming to a viewer.
    #[arg(long, conflicts_with = "connect")]
    save: Option<PathBuf>,
    /// Stream to the viewer at this gRPC URL instead of the local one.
    #[arg(long)]
    connect: Option<String>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    // Ctrl-C reaches the tracker and this process alike; the tracker then stops and closes
    // this input, and only then may this end, with every frame it sent in the file.
    if let Err(e) = ctrlc::set_handler(|| {}) {
        eprintln!("handpose-rerun: installing the Ctrl-C handler: {e}");
        return ExitCode::FAILURE;
    }
    let target = match (args.save, args.connect) {
        (Some(p), _) => Target::Save(p),
        (None, Some(url)) => Target::Connect(url),
        (None, None) => Target::Viewer,
    };
    match run(&target) {
        Ok(frames) => {
            if let Target::Save(p) = &target {
                eprintln!("rerun: {frames} frames in {}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("handpose-rerun: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(target: &Target) -> handpose_rerun::Result<usize> {
    let mut view = RerunView::new(handpose_rerun::open(target)?);
    let mut input = SnapshotReader::new(std::io::stdin().lock());
    // What was logged before a bad snapshot still reaches the file.
    let result = (|| {
        while let Some(s) = input.next_snapshot()? {
            view.log(&s)?;
        }
        Ok(())
    })();
    view.flush()?;
    result.map(|()| view.frames())
}
