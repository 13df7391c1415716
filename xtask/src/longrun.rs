//! `cargo xtask longrun`: the tracker on a long run of frames, a synthetic sequence looped, with
//! the process's resident memory sampled (issue 16, item 5): whether memory grows after warm-up.
//!
//! The sequence is rendered once, before the first sample, so that the renderer's memory is in
//! every sample alike; the loop jumps from the last frame back to the first, so every pass also
//! makes the tracker lose the pose and start again (its recovery path, which allocates, runs
//! once a pass at least).

use crate::cli::MethodArg;
use anyhow::{Context, Result, bail};
use handpose::forest::Forest;
use handpose::model::HandModel;
use handpose::track::{Status, Tracker, TrackerParams};
use handpose_experiment::{ExperimentSpec, synthetic_sequence};
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `longrun`.
#[derive(clap::Args)]
pub struct Args {
    /// The forest; without it the `ci` forest is trained first (about half a minute).
    #[arg(long)]
    pub forest: Option<PathBuf>,
    /// Frames to track in all.
    #[arg(long, default_value_t = 100_000)]
    pub frames: usize,
    /// Frames of the synthetic sequence that is looped (the CI regression's first held-out
    /// sequence, made this long).
    #[arg(long, default_value_t = 300)]
    pub loop_frames: usize,
    /// Frames between two memory samples.
    #[arg(long, default_value_t = 5_000)]
    pub sample_every: usize,
    /// Frames counted as warm-up: the growth is measured from the sample at this frame.
    #[arg(long, default_value_t = 10_000)]
    pub warm_up: usize,
    /// The estimator; `oracle` tracks on the frames' own labels.
    #[arg(long, value_enum, default_value = "refined")]
    pub method: MethodArg,
}

/// The process's resident set and its peak, in KiB, from `/proc/self/status` (Linux).
fn resident_kib() -> Result<(u64, u64)> {
    let status = std::fs::read_to_string("/proc/self/status")
        .context("reading /proc/self/status (longrun samples memory the Linux way)")?;
    let field = |name: &str| -> Result<u64> {
        let line = status
            .lines()
            .find(|l| l.starts_with(name))
            .with_context(|| format!("/proc/self/status has no {name} line"))?;
        line[name.len()..]
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .with_context(|| format!("/proc/self/status: {line:?}: expected `{name} <n> kB`"))
    };
    Ok((field("VmRSS:")?, field("VmHWM:")?))
}

fn mib(kib: u64) -> f64 {
    kib as f64 / 1024.0
}

/// The frames after which memory is sampled: the start, a few early ones (the warm-up is
/// where buffers grow), every `every`, the warm-up's end and the last.
fn sample_points(frames: usize, every: usize, warm_up: usize, loop_frames: usize) -> Vec<usize> {
    let mut at: Vec<usize> = [0, 100, loop_frames, 1_000, warm_up, frames]
        .into_iter()
        .chain((every..frames).step_by(every))
        .filter(|&f| f <= frames)
        .collect();
    at.sort_unstable();
    at.dedup();
    at
}

/// Runs `longrun`.
pub fn run(args: Args) -> Result<()> {
    if args.frames == 0 || args.loop_frames == 0 || args.sample_every == 0 {
        bail!("--frames, --loop-frames and --sample-every: expected at least 1 each");
    }
    if args.warm_up >= args.frames {
        bail!(
            "--warm-up {} must be below --frames {}: the growth is measured after it",
            args.warm_up,
            args.frames
        );
    }
    let mut spec = ExperimentSpec::ci();
    spec.test_frames = args.loop_frames;
    let forest = match &args.forest {
        Some(p) => Forest::load(p).with_context(|| format!("loading {}", p.display()))?,
        None => {
            eprintln!("training the ci forest (pass --forest to skip)");
            spec.train_forest()?
        }
    };
    let frames = synthetic_sequence(&spec.test_config()?, 0)?;
    let (method, oracle) = args.method.estimator();
    let params = TrackerParams::default().with_method(method).check()?;
    let mut tracker = Tracker::new(Arc::new(forest), HandModel::mean(), params)?;
    let points = sample_points(
        args.frames,
        args.sample_every,
        args.warm_up,
        args.loop_frames,
    );

    // One thread, as a live tracker runs, and to leave the machine's other core alone.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    println!(
        "{} frames, a {}-frame synthetic sequence looped (320x240, noise and background), {}, one thread",
        args.frames,
        frames.len(),
        args.method.name()
    );
    println!();
    println!(
        "| frames | RSS (MiB) | peak RSS (MiB) | frames without a hand | (re-)initialisations | fps since the last sample |"
    );
    println!("|---|---|---|---|---|---|");
    let (mut no_hand, mut inits) = (0usize, 0usize);
    let mut rss_at = Vec::with_capacity(points.len());
    let mut done = 0;
    let mut since = Instant::now();
    for &next in &points {
        pool.install(|| -> Result<()> {
            for i in done..next {
                let f = &frames[i % frames.len()];
                let hand = if oracle {
                    tracker.track_labelled(&f.depth, &f.labels)?
                } else {
                    tracker.track(&f.depth)?
                };
                match hand.status {
                    Status::NoHand => no_hand += 1,
                    Status::Initialised | Status::Recovered => inits += 1,
                    Status::Tracked => {}
                }
            }
            Ok(())
        })?;
        let fps = (next - done) as f64 / since.elapsed().as_secs_f64().max(1e-9);
        let (rss, peak) = resident_kib()?;
        rss_at.push((next, rss));
        let fps = if next > done {
            format!("{fps:.0}")
        } else {
            "-".into()
        };
        println!(
            "| {next} | {:.2} | {:.2} | {no_hand} | {inits} | {fps} |",
            mib(rss),
            mib(peak)
        );
        std::io::stdout().flush()?;
        done = next;
        since = Instant::now();
    }
    let after: Vec<u64> = rss_at
        .iter()
        .filter(|&&(f, _)| f >= args.warm_up)
        .map(|&(_, r)| r)
        .collect();
    let (first, last) = (after[0], *after.last().expect("the last frame is sampled"));
    let (lo, hi) = (
        after.iter().copied().min().unwrap_or(first),
        after.iter().copied().max().unwrap_or(first),
    );
    let span = (args.frames - args.warm_up) as f64;
    println!();
    println!(
        "after the warm-up (frame {}): RSS {:.2} MiB, at the end {:.2} MiB ({:+.2} MiB, {:+.1} bytes a frame); between {:.2} and {:.2} MiB",
        args.warm_up,
        mib(first),
        mib(last),
        mib(last) - mib(first),
        (last as f64 - first as f64) * 1024.0 / span,
        mib(lo),
        mib(hi)
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_start_end_and_warm_up_in_order() {
        let p = sample_points(100_000, 5_000, 10_000, 300);
        assert_eq!(&p[..5], &[0, 100, 300, 1_000, 5_000]);
        assert!(p.contains(&10_000) && p.last() == Some(&100_000));
        assert!(p.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(sample_points(50, 5_000, 10, 300), vec![0, 10, 50]);
    }

    #[test]
    fn reads_its_own_resident_memory() {
        let (rss, peak) = resident_kib().unwrap();
        assert!(rss > 0 && peak >= rss, "{rss} {peak}");
    }
}
