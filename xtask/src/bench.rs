//! `cargo xtask bench`: per-stage and whole-pipeline throughput on a fixed synthetic sequence,
//! on one core and on all cores over a batch of frames.

use anyhow::{Context, Result, bail};
use handpose::forest::Forest;
use handpose::model::HandModel;
use handpose::synth::dataset::SynthFrame;
use handpose::track::{Tracker, TrackerParams};
use handpose_experiment::{ExperimentSpec, RunStats, synthetic_sequence};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `bench`.
#[derive(clap::Args)]
pub struct Args {
    /// The forest to run; without it a `ci` forest is trained first (about half a minute).
    #[arg(long)]
    pub forest: Option<PathBuf>,
    /// An auto-context chain (`cargo xtask context`) that relabels the forest's voxels from
    /// the labels around them, stage after stage, before any vote (its time counts in
    /// the forest's stage).
    #[arg(long)]
    pub context: Option<PathBuf>,
    /// Frames of the fixed synthetic sequence.
    #[arg(long, default_value_t = 300)]
    pub frames: usize,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The estimator to time (the pipeline's default, the refined fit, unless given).
    #[arg(long, value_enum, default_value = "refined")]
    pub method: crate::cli::MethodArg,
}

/// Mean per-frame times of one pass.
struct Pass {
    fps: f64,
    stages_ms: [f64; 3],
    total_ms: f64,
    stats: RunStats,
    /// The frames tracked once the hand's shape was settled (no size or digit search): what
    /// a live camera runs at after a new hand's first second or two.
    settled: RunStats,
}

impl Pass {
    /// The fit's time at quantile `q` (0.5 the median), over the frames with a hand.
    fn fit_quantile(&self, q: f64) -> f64 {
        self.stats.fit_ms_quantile(q).unwrap_or(0.0)
    }
}

fn one_pass(tracker: &mut Tracker, frames: &[SynthFrame]) -> Result<Pass> {
    tracker.reset();
    let (mut run, mut settled) = (RunStats::default(), RunStats::default());
    for f in frames {
        let was_settled = tracker.shape_settled();
        let t = Instant::now();
        let hand = tracker.track(&f.depth)?;
        let elapsed = t.elapsed();
        run.add(elapsed, &hand);
        if was_settled {
            settled.add(elapsed, &hand);
        }
    }
    Ok(Pass {
        fps: run.fps(),
        stages_ms: run.ms_per_stage(),
        total_ms: run.ms_per_frame(),
        stats: run,
        settled,
    })
}

/// Runs `bench`.
pub fn run(args: Args) -> Result<()> {
    // The same fixed experiment as the CI regression, with a longer test sequence.
    let mut spec = ExperimentSpec::ci();
    spec.test_frames = args.frames.max(1);
    let forest = match &args.forest {
        Some(p) => Forest::load(p).with_context(|| format!("loading {}", p.display()))?,
        None => {
            eprintln!("training a ci forest for the benchmark (pass --forest to skip)");
            spec.train_forest()?
        }
    };
    let forest = Arc::new(forest);
    let context = crate::context::load_chain(args.context.as_deref())?;
    let frames = synthetic_sequence(&spec.test_config()?, 0)?;
    let (method, oracle) = args.method.estimator();
    if oracle {
        bail!("bench times the tracker on its forest's labels; --method oracle is for eval");
    }
    let params = TrackerParams::default().with_method(method).check()?;
    let model = HandModel::mean();

    // One core: a one-thread pool, a warm-up pass, then the measured pass.
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let one = single.install(|| -> Result<Pass> {
        let mut tracker = Tracker::new(forest.clone(), model.clone(), params.clone())?;
        tracker.set_context(context.clone());
        one_pass(&mut tracker, &frames)?;
        one_pass(&mut tracker, &frames)
    })?;

    // All cores: the frames split into one contiguous chunk per thread, a tracker each.
    let threads = rayon::current_num_threads();
    let chunk = frames.len().div_ceil(threads);
    let started = Instant::now();
    frames
        .par_chunks(chunk.max(1))
        .map(|c| -> Result<()> {
            let mut tracker = Tracker::new(forest.clone(), model.clone(), params.clone())?;
            tracker.set_context(context.clone());
            one_pass(&mut tracker, c).map(|_| ())
        })
        .collect::<Result<Vec<()>>>()?;
    let all_fps = frames.len() as f64 / started.elapsed().as_secs_f64().max(1e-9);

    if args.json {
        let v = serde_json::json!({
            "frames": frames.len(),
            "method": args.method.name(),
            "fit_ms_median": one.fit_quantile(0.5),
            "fit_ms_p95": one.fit_quantile(0.95),
            "fps_single_core": one.fps,
            "fps_all_cores": all_fps,
            "settled_frames": one.settled.frames(),
            "fps_single_core_settled": (one.settled.frames() > 0).then(|| one.settled.fps()),
            "fit_ms_median_settled": one.settled.fit_ms_quantile(0.5),
            "threads": threads,
            "ms_per_stage": {
                "segmentation": one.stages_ms[0],
                "forest": one.stages_ms[1],
                "fit": one.stages_ms[2],
                "total": one.total_ms,
            },
        });
        println!("{v}");
    } else {
        println!(
            "{} frames of a fixed synthetic sequence (320x240, noise and background), {}",
            frames.len(),
            args.method.name()
        );
        println!(
            "one core:  {:.0} fps, {:.3} ms per frame",
            one.fps, one.total_ms
        );
        println!(
            "  segmentation + voxels {:.3} ms, forest {:.3} ms, fit {:.3} ms (median {:.3}, p95 {:.3})",
            one.stages_ms[0],
            one.stages_ms[1],
            one.stages_ms[2],
            one.fit_quantile(0.5),
            one.fit_quantile(0.95)
        );
        if one.settled.frames() > 0 {
            println!(
                "  once the hand's shape is settled ({} of the frames): {:.0} fps, fit median {:.3} ms",
                one.settled.frames(),
                one.settled.fps(),
                one.settled.fit_ms_quantile(0.5).unwrap_or(0.0)
            );
        }
        println!("{threads} threads: {all_fps:.0} fps over the batch");
    }
    Ok(())
}
