//! Accuracy, convergence and per-stage times of the tracker and both baselines on fresh
//! synthetic sequences (noise and backgrounds; a seed not used for any training set).
//!
//! `cargo run --release -p handpose-experiment --example evaluate -- FOREST [SEQUENCES] [FRAMES] [SEED]`
//!
//! Each sequence is tracked by a fresh tracker per method (so each starts from the mean hand's
//! size), through the same run-and-score loop as the experiments and `cargo xtask eval`.

use handpose_depth::{Dataset, Intrinsics};
use handpose_experiment::{
    RunStats, TrackerSetup, run_method, synthetic_sequence, synthetic_truth,
};
use handpose_forest::Forest;
use handpose_synth::dataset::SynthParams;
use handpose_track::{Method, Status};

#[derive(Default)]
struct Acc {
    joint_err: f64,
    joints: usize,
    frames: usize,
    within40: usize,
    converge: Vec<usize>,
    stats: Vec<RunStats>,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let forest_path = args
        .get(1)
        .ok_or("usage: evaluate FOREST [SEQUENCES] [FRAMES] [SEED]")?;
    let sequences: usize = args.get(2).map_or(Ok(6), |s| s.parse())?;
    let frames: usize = args.get(3).map_or(Ok(60), |s| s.parse())?;
    let seed: u64 = args.get(4).map_or(Ok(90_210), |s| s.parse())?;
    let mut setup = TrackerSetup::new(Forest::load(forest_path)?);
    // Optional overrides for trade-off runs: FIT_POINTS, FIT_ITERS, RECOVER_MM.
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f32>().ok());
    if let Some(v) = env("FIT_POINTS") {
        setup.params.fit.max_points_per_body = v as usize;
    }
    if let Some(v) = env("FIT_ITERS") {
        setup.params.fit.iterations = v as usize;
    }
    if let Some(v) = env("RECOVER_MM") {
        setup.params.recover_residual_mm = v;
    }
    let config = SynthParams::icvl(seed, sequences, frames).check()?;
    let k = Intrinsics::ICVL;
    let mut accs: Vec<Acc> = Method::ALL.iter().map(|_| Acc::default()).collect();
    for s in 0..sequences {
        let made = vec![synthetic_sequence(&config, s)?];
        let truth = synthetic_truth(&made, &k);
        for (acc, &method) in accs.iter_mut().zip(&Method::ALL) {
            let mut inits = Vec::new();
            let mut f = 0;
            let run = run_method(
                &setup,
                method,
                made.iter().map(|seq| seq.iter().map(Ok)),
                &truth,
                Dataset::Icvl,
                &k,
                &mut |_, hand, _| {
                    if hand.status == Status::Initialised {
                        inits.push(f);
                    }
                    f += 1;
                    Ok(())
                },
            )?;
            let e = &run.scored.errors;
            acc.joint_err += e.as_slice().iter().sum::<f64>();
            acc.joints += e.as_slice().len();
            acc.frames += e.frames();
            acc.within40 += e.per_frame_max().iter().filter(|&&x| x <= 40.0).count();
            acc.stats.push(run.stats);
            // Frames to converge after an initialisation: until the mean error first comes
            // within 5 mm of the sequence's median error.
            let errs = e.per_frame_mean();
            let mut sorted = errs.clone();
            sorted.sort_by(f64::total_cmp);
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
    for (method, a) in Method::ALL.iter().zip(&accs) {
        let conv = if a.converge.is_empty() {
            f64::NAN
        } else {
            a.converge.iter().sum::<usize>() as f64 / a.converge.len() as f64
        };
        let timed: usize = a.stats.iter().map(RunStats::frames).sum();
        let ms = |stage: usize| {
            a.stats
                .iter()
                .map(|s| s.ms_per_stage()[stage] * s.frames() as f64)
                .sum::<f64>()
                / timed.max(1) as f64
        };
        let no_hand: usize = a.stats.iter().map(RunStats::no_hand_frames).sum();
        println!(
            "| {} | {:.1} | {:.1} % | {} | {:.1} | {:.2} | {:.2} | {:.2} |",
            method.name(),
            a.joint_err / a.joints.max(1) as f64,
            100.0 * a.within40 as f64 / a.frames.max(1) as f64,
            no_hand,
            conv,
            ms(0),
            ms(1),
            ms(2)
        );
    }
    Ok(())
}
