//! The whole per-frame pipeline (segmentation, voxels, forest, fit) on one core, and the fit
//! alone with oracle labels. Uses the forest at `HANDPOSE_FOREST` (default
//! `/work/data-cache/default.forest`); without one, only the oracle benchmark runs.

use criterion::{Criterion, criterion_group, criterion_main};
use handpose_forest::Forest;
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_track::{Tracker, TrackerParams};
use std::hint::black_box;

fn frames() -> Vec<handpose_synth::dataset::SynthFrame> {
    let config = SynthParams::icvl(4242, 1, 30).check().unwrap();
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    (0..30).map(|f| maker.make(&plan, 0, f)).collect()
}

fn bench(c: &mut Criterion) {
    let frames = frames();
    let path = std::env::var("HANDPOSE_FOREST")
        .unwrap_or_else(|_| "/work/data-cache/default.forest".to_string());
    let forest = Forest::load(&path).ok();
    let params = || {
        TrackerParams {
            // A fixed scale: the size search rebuilds worlds on some frames.
            estimate_scale: false,
            ..TrackerParams::default()
        }
        .check()
        .unwrap()
    };
    if let Some(forest) = forest {
        let mut t = Tracker::new(forest, HandModel::mean(), params()).unwrap();
        let mut i = 0;
        c.bench_function("pipeline/frame (forest + fit)", |b| {
            b.iter(|| {
                let out = t.track(black_box(&frames[i % frames.len()].depth)).unwrap();
                i += 1;
                out.steps
            })
        });
    }
    let mut t = Tracker::without_forest(HandModel::mean(), params()).unwrap();
    let mut i = 0;
    c.bench_function("pipeline/frame (oracle labels + fit)", |b| {
        b.iter(|| {
            let f = &frames[i % frames.len()];
            i += 1;
            t.track_labelled(black_box(&f.depth), &f.labels)
                .unwrap()
                .steps
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}
criterion_main!(benches);
