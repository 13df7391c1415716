//! Accuracy, convergence and per-stage times of the tracker and both baselines on fresh
//! synthetic sequences (noise and backgrounds; a seed not used for any training set).
//!
//! `cargo run --release -p handpose-track --example evaluate -- FOREST [SEQUENCES] [FRAMES] [SEED]`

use handpose_depth::Intrinsics;
use handpose_forest::Forest;
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_track::{Method, Status, Tracker, TrackerParams};
use std::sync::Arc;
use std::time::Duration;

#[derive(Default)]
struct Acc {
    joint_err: f64,
    joints: usize,
    frames: usize,
    within40: usize,
    nohand: usize,
    converge: Vec<usize>,
    seg: Duration,
    forest: Duration,
    fit: Duration,
    timed: usize,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let forest_path = args
        .get(1)
        .ok_or("usage: evaluate FOREST [SEQUENCES] [FRAMES] [SEED]")?;
    let sequences: usize = args.get(2).map_or(Ok(6), |s| s.parse())?;
    let frames: usize = args.get(3).map_or(Ok(60), |s| s.parse())?;
    let seed: u64 = args.get(4).map_or(Ok(90_210), |s| s.parse())?;
    let forest = Arc::new(Forest::load(forest_path)?);
    let config = SynthParams::icvl(seed, sequences, frames).check()?;
    let k = Intrinsics::ICVL;
    let runs: [(&str, Method, bool); 4] = [
        ("combined", Method::Combined, false),
        ("forest-only", Method::ForestOnly, false),
        ("model-only", Method::ModelOnly, false),
        ("combined, oracle labels", Method::Combined, true),
    ];
    let mut accs: Vec<Acc> = (0..runs.len()).map(|_| Acc::default()).collect();
    for s in 0..sequences {
        let plan = plan_sequence(&config, s)?;
        let mut maker = FrameMaker::new(&config, &plan.model)?;
        let made: Vec<_> = (0..frames).map(|f| maker.make(&plan, s, f)).collect();
        for (r, &(_, method, oracle)) in runs.iter().enumerate() {
            let mut params = TrackerParams::default().with_method(method);
            // Optional overrides for trade-off runs: FIT_POINTS, FIT_ITERS, RECOVER_MM.
            let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f32>().ok());
            if let Some(v) = env("FIT_POINTS") {
                params.fit.max_points_per_body = v as usize;
            }
            if let Some(v) = env("FIT_ITERS") {
                params.fit.iterations = v as usize;
            }
            if let Some(v) = env("RECOVER_MM") {
                params.recover_residual_mm = v;
            }
            let params = params.check()?;
            let mut t = Tracker::new(forest.clone(), HandModel::mean(), params)?;
            let acc = &mut accs[r];
            let mut errs = Vec::with_capacity(frames);
            let mut inits = Vec::new();
            for (f, sf) in made.iter().enumerate() {
                let out = if oracle {
                    t.track_labelled(&sf.depth, &sf.labels)?
                } else {
                    t.track(&sf.depth)?
                };
                if out.status == Status::NoHand {
                    acc.nohand += 1;
                }
                if matches!(out.status, Status::Initialised) {
                    inits.push(f);
                }
                let e: Vec<f32> = out
                    .joints
                    .iter()
                    .zip(&sf.joints_uvd)
                    .map(|(a, b)| (a - k.uvd_to_xyz(b)).norm())
                    .collect();
                let mean = e.iter().sum::<f32>() / e.len() as f32;
                errs.push(mean);
                acc.joint_err += e.iter().map(|&x| x as f64).sum::<f64>();
                acc.joints += e.len();
                acc.frames += 1;
                if e.iter().all(|&x| x <= 40.0) {
                    acc.within40 += 1;
                }
                if f > 0 {
                    acc.seg += out.timings.segmentation;
                    acc.forest += out.timings.forest;
                    acc.fit += out.timings.fit;
                    acc.timed += 1;
                }
            }
            // Frames to converge after an initialisation: until the mean error first comes
            // within 5 mm of the sequence's median error.
            let mut sorted = errs.clone();
            sorted.sort_by(f32::total_cmp);
            let median = sorted[sorted.len() / 2];
            for &i in &inits {
                if let Some(n) = errs[i..].iter().position(|&e| e <= median + 5.0) {
                    acc.converge.push(n + 1);
                }
            }
        }
        eprintln!("sequence {s} done");
    }
    println!(
        "{} sequences x {} frames (seed {}, noise and backgrounds), mean hand model\n",
        sequences, frames, seed
    );
    println!(
        "| method | mean joint error (mm) | frames worst joint <= 40 mm | no-hand frames | frames to converge after init (mean) | segmentation (ms) | forest (ms) | fit (ms) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for ((name, _, _), a) in runs.iter().zip(&accs) {
        let ms = |d: Duration| d.as_secs_f64() * 1e3 / a.timed.max(1) as f64;
        let conv = if a.converge.is_empty() {
            f64::NAN
        } else {
            a.converge.iter().sum::<usize>() as f64 / a.converge.len() as f64
        };
        println!(
            "| {name} | {:.1} | {:.1} % | {} | {:.1} | {:.2} | {:.2} | {:.2} |",
            a.joint_err / a.joints.max(1) as f64,
            100.0 * a.within40 as f64 / a.frames.max(1) as f64,
            a.nohand,
            conv,
            ms(a.seg),
            ms(a.forest),
            ms(a.fit)
        );
    }
    Ok(())
}
