//! `track --rerun` / `--rerun-save FILE.rrd`: the Rerun logger (`crates/handpose-rerun`, a
//! workspace of its own because Rerun's SDK is about 340 crates) built on first use and run as a
//! child process, fed one snapshot per tracked frame on its standard input.

use anyhow::{Context, Result, bail};
use handpose::depth::DepthFrame;
use handpose::track::snapshot::Snapshot;
use handpose::track::{TrackedHand, Tracker};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::time::Instant;

/// Where the logger sends the view.
pub enum Target {
    /// A viewer on Rerun's default port, started from `rerun` on the PATH if none runs.
    Viewer,
    /// An `.rrd` file.
    Save(PathBuf),
}

/// The running logger.
pub struct RerunLogger {
    child: Child,
    input: Option<BufWriter<ChildStdin>>,
}

/// The logger crate's folder.
fn crate_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/handpose-rerun")
}

/// Builds the logger's binary if it is not built or out of date (cargo decides); the first
/// build takes minutes, so it says so.
fn build() -> Result<PathBuf> {
    let dir = crate_dir();
    let binary = dir.join("target/release/handpose-rerun");
    if !binary.exists() {
        eprintln!(
            "building the Rerun logger ({}, about 340 crates): several minutes, once",
            dir.display()
        );
    }
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let started = Instant::now();
    let status = Command::new(cargo)
        .args(["build", "--release", "--quiet", "--bin", "handpose-rerun"])
        .arg("--manifest-path")
        .arg(dir.join("Cargo.toml"))
        .status()
        .context("running cargo to build the Rerun logger")?;
    if !status.success() {
        bail!(
            "building the Rerun logger in {} failed ({status})",
            dir.display()
        );
    }
    if started.elapsed().as_secs() >= 10 {
        eprintln!(
            "built the Rerun logger in {:.0} s",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(binary)
}

impl RerunLogger {
    /// Builds (if need be) and starts the logger for `target`.
    pub fn start(target: &Target) -> Result<RerunLogger> {
        let binary = build()?;
        let mut cmd = Command::new(&binary);
        if let Target::Save(path) = target {
            cmd.arg("--save").arg(path);
        }
        let mut child = cmd
            .stdin(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {}", binary.display()))?;
        let input = child.stdin.take().map(BufWriter::new);
        Ok(RerunLogger { child, input })
    }

    /// Sends one tracked frame.
    pub fn send(
        &mut self,
        frame: &DepthFrame,
        hand: &TrackedHand,
        tracker: &Tracker,
    ) -> Result<()> {
        let Some(input) = self.input.as_mut() else {
            bail!("the Rerun logger's input is closed");
        };
        let sent = Snapshot::new(frame, hand, tracker)
            .write_to(input)
            .and_then(|()| input.flush());
        if let Err(e) = sent {
            // The logger ended (its own message is on stderr); say how, not only "broken pipe".
            self.input = None;
            let status = self.child.wait()?;
            bail!(
                "the Rerun logger ended ({status}) while frame {} was sent to it: {e}",
                frame.index
            );
        }
        Ok(())
    }

    /// Closes the logger's input and waits for it to write out what it got.
    pub fn finish(mut self) -> Result<()> {
        if let Some(mut input) = self.input.take() {
            // A logger that already ended reports it through its status below.
            let _ = input.flush();
        }
        let status = self.child.wait().context("waiting for the Rerun logger")?;
        if !status.success() {
            bail!("the Rerun logger failed ({status})");
        }
        Ok(())
    }
}
