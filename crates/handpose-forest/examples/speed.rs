//! Quick speed figures in thread CPU time (robust on a busy machine): inference on 2000 pixels
//! and training throughput, one thread. `cargo run --release -p handpose-forest --example speed`.

#[path = "../benches/stick_hand.rs"]
mod stick_hand;

use handpose_forest::{Forest, ForestParams, TrainingSet};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::time::Instant;

/// This thread's CPU time in ns (Linux schedstat).
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let train: Vec<_> = (0..150).map(|_| stick_hand::stick_hand(&mut rng)).collect();
        let params = ForestParams {
            trees: 3,
            max_depth: 20,
            candidate_offsets: 100,
            thresholds: 32,
            pixels_per_image: 2000,
            min_samples_split: 2,
            ..ForestParams::paper()
        }
        .check()
        .unwrap();
        let set = TrainingSet::from_images(&params, &train).unwrap();
        let (c0, t0) = (cpu_ns(), Instant::now());
        let (forest, stats) = Forest::train_set(&set, &|_| {}).unwrap();
        let (c1, t1) = (cpu_ns(), t0.elapsed());
        println!(
            "train (3 trees depth 20, 100 offsets x 32 thresholds, {} samples/tree): {:.0} M evals/s of CPU ({:.2} s CPU, {:.2} s wall), {} nodes",
            stats.samples[0],
            stats.feature_evaluations as f64 / ((c1 - c0) as f64 * 1e-9) / 1e6,
            (c1 - c0) as f64 * 1e-9,
            t1.as_secs_f64(),
            forest.num_nodes()
        );
        let p2 = ForestParams {
            trees: 1,
            max_depth: 8,
            candidate_offsets: 400,
            thresholds: 50,
            pixels_per_image: 500,
            ..ForestParams::paper()
        }
        .check()
        .unwrap();
        let set2 = TrainingSet::from_images(&p2, &train[..100]).unwrap();
        let (c0, t0) = (cpu_ns(), Instant::now());
        let (_, stats) = Forest::train_set(&set2, &|_| {}).unwrap();
        let (c1, t1) = (cpu_ns(), t0.elapsed());
        println!(
            "train (1 tree depth 8, 400 offsets x 50 thresholds, {} samples): {:.0} M evals/s of CPU ({:.2} s CPU, {:.2} s wall)",
            stats.samples[0],
            stats.feature_evaluations as f64 / ((c1 - c0) as f64 * 1e-9) / 1e6,
            (c1 - c0) as f64 * 1e-9,
            t1.as_secs_f64()
        );

        let test = stick_hand::stick_hand(&mut rng);
        let pixels = stick_hand::hand_pixels(&test, 2000);
        let mut out = vec![0.0f32; pixels.len() * forest.num_classes()];
        let n = 500;
        let (c0, t0) = (cpu_ns(), Instant::now());
        for _ in 0..n {
            forest.predict_pixels(&test.depth, &pixels, &mut out);
        }
        let (c1, t1) = (cpu_ns(), t0.elapsed());
        println!(
            "predict_pixels 2000 px: {:.3} ms CPU, {:.3} ms wall per call",
            (c1 - c0) as f64 * 1e-6 / n as f64,
            t1.as_secs_f64() * 1e3 / n as f64
        );
    });
}
