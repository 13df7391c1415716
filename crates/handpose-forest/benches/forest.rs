//! Inference on a frame's hand pixels and training throughput, on one core.

mod stick_hand;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use handpose_forest::{Forest, ForestParams, TrainingSet};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::hint::black_box;

fn one_core<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(f)
}

/// 3 trees grown to depth 20 on stick hands; 2000 hand pixels of a held-out frame.
fn inference(c: &mut Criterion) {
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
    .expect("params");
    let forest = Forest::train(&params, &train).expect("train");
    let depths: Vec<usize> = forest.trees.iter().map(|t| t.depth()).collect();
    eprintln!(
        "inference forest: {} nodes, depths {depths:?}",
        forest.num_nodes()
    );
    let test = stick_hand::stick_hand(&mut rng);
    let pixels = stick_hand::hand_pixels(&test, 2000);
    let mut out = vec![0.0f32; pixels.len() * forest.num_classes()];
    let mut g = c.benchmark_group("inference");
    g.throughput(Throughput::Elements(pixels.len() as u64));
    g.bench_function("predict_pixels 2000 px, 3 trees depth 20, one core", |b| {
        b.iter(|| forest.predict_pixels(black_box(&test.depth), black_box(&pixels), &mut out))
    });
    g.bench_function("label_frame, one core", |b| {
        b.iter(|| forest.label_frame(black_box(&test.depth)))
    });
    g.finish();
}

/// Feature evaluations per second while training one tree on one core.
fn training(c: &mut Criterion) {
    let mut rng = Pcg64Mcg::seed_from_u64(8);
    let frames: Vec<_> = (0..100).map(|_| stick_hand::stick_hand(&mut rng)).collect();
    let params = ForestParams {
        trees: 1,
        max_depth: 8,
        candidate_offsets: 400,
        thresholds: 50,
        pixels_per_image: 500,
        ..ForestParams::paper()
    }
    .check()
    .expect("params");
    let set = TrainingSet::from_images(&params, &frames).expect("set");
    let evals = one_core(|| {
        Forest::train_set(&set, &|_| {})
            .expect("train")
            .1
            .feature_evaluations
    });
    let mut g = c.benchmark_group("training");
    g.sample_size(10);
    g.throughput(Throughput::Elements(evals));
    g.bench_function(
        "one tree depth 8, 400 offsets x 50 thresholds, 50k samples, one core",
        |b| b.iter(|| one_core(|| Forest::train_set(black_box(&set), &|_| {}).expect("train"))),
    );
    g.finish();
}

criterion_group!(benches, inference, training);
criterion_main!(benches);
