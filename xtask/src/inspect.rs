//! `cargo xtask inspect PATH`: what is in a depth or label file.

use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// The file to inspect.
    pub path: PathBuf,
}

/// Runs `inspect`.
pub fn run(args: Args) -> Result<()> {
    anyhow::bail!(
        "inspect {}: readers are being written (issue 2)",
        args.path.display()
    )
}
