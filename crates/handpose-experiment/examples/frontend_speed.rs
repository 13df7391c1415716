//! The stages before the fit (segmentation + voxels, the forest's labels) on `cargo xtask
//! bench`'s fixed sequence, timed in thread CPU time (robust on a shared machine), and a
//! digest of the tracker's outputs to check that a change to those stages keeps them.
//!
//! `cargo run --release -p handpose-experiment --example frontend_speed -- FOREST [REPEATS]`
//!
//! 1. One tracker pass (refined fit) over the 300 frames: a digest of every frame's voxels,
//!    labels, masked depth and joints, and the hints the fit gave the next frame.
//! 2. The extractor and the forest alone, `REPEATS` times over the frames with those hints:
//!    CPU ms per frame for each.

use handpose_experiment::{ExperimentSpec, synthetic_sequence};
use handpose_forest::Forest;
use handpose_model::HandModel;
use handpose_track::{Tracker, TrackerParams};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::Arc;

/// This thread's CPU time in ns (Linux schedstat).
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let forest_path = args
        .next()
        .ok_or("usage: frontend_speed FOREST [REPEATS]")?;
    let repeats: usize = args.next().map_or(Ok(5), |a| a.parse())?;
    let mut spec = ExperimentSpec::ci();
    spec.test_frames = 300;
    let frames = synthetic_sequence(&spec.test_config()?, 0)?;
    let forest = Arc::new(Forest::load(&forest_path)?);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        // 1. The whole tracker, for the digest and the hints.
        let params = TrackerParams::default()
            .with_method(handpose_track::Method::Refined)
            .check()?;
        let mut tracker = Tracker::new(forest.clone(), HandModel::mean(), params)?;
        let mut h = DefaultHasher::new();
        let mut hints: Vec<Option<Hint>> = Vec::with_capacity(frames.len());
        let mut hint = None;
        for f in &frames {
            hints.push(hint);
            let out = tracker.track(&f.depth)?;
            tracker.last_labels().hash(&mut h);
            for p in tracker.last_points() {
                p.coords.iter().for_each(|v| v.to_bits().hash(&mut h));
            }
            if let Some(m) = tracker.last_masked() {
                m.depth().hash(&mut h);
            }
            for j in &out.joints {
                j.coords.iter().for_each(|v| v.to_bits().hash(&mut h));
            }
            // The tracker's next hint is the fitted palm centre; the closest public stand-in
            // is the palm bone's centroid, which is what the refined tracker passes.
            hint = match out.status {
                handpose_track::Status::NoHand => None,
                _ => Some(Hint::Previous(out.centroids[handpose_model::Bone::Palm.index()])),
            };
        }
        println!("digest {:016x}", h.finish());

        // 2. The stages alone: a pass of the extractor, then a pass of the extractor and the
        // forest; whole passes are timed, as the schedstat clock only moves at ticks.
        let mut ex = HandExtractor::new(ExtractorParams::for_size(320, 240).check()?);
        let c = forest.num_classes();
        let mut dist = Vec::new();
        let (mut seg_ns, mut both_ns, mut voxels) = (0u64, 0u64, 0usize);
        for _ in 0..repeats {
            let t0 = cpu_ns();
            for (f, hint) in frames.iter().zip(&hints) {
                let hand = ex.extract(&f.depth, *hint, None)?;
                std::hint::black_box(hand.map(|h| h.pixels.len()));
            }
            let t1 = cpu_ns();
            for (f, hint) in frames.iter().zip(&hints) {
                if let Some(hand) = ex.extract(&f.depth, *hint, None)? {
                    voxels += hand.pixels.len();
                    dist.resize(hand.pixels.len() * c, 0.0);
                    forest.predict_pixels(hand.masked_depth, hand.pixels, &mut dist);
                    std::hint::black_box(&dist);
                }
            }
            seg_ns += t1 - t0;
            both_ns += cpu_ns() - t1;
        }
        let n = (repeats * frames.len()) as f64;
        println!(
            "{} frames x {repeats}: segmentation {:.3} ms, forest {:.3} ms a frame ({:.0} voxels, {} trees, {} nodes)",
            frames.len(),
            seg_ns as f64 * 1e-6 / n,
            both_ns.saturating_sub(seg_ns) as f64 * 1e-6 / n,
            voxels as f64 / n,
            forest.trees.len(),
            forest.num_nodes()
        );
        Ok(())
    })
    .map_err(|e| e as Box<dyn std::error::Error>)
}
