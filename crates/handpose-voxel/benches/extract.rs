//! The whole stage (segmentation, cut, outliers, voxel grid, mask, contour, masked frame) on
//! 320×240 frames with background, one core.

#[path = "../tests/common/scene.rs"]
mod scene;

use criterion::{Criterion, criterion_group, criterion_main};
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_voxel::{ExtractorParams, HandExtractor};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let frame = scene::icvl_with_wall(7).depth;
    let mut ex = HandExtractor::new(ExtractorParams::qvga().check().unwrap());
    assert!(ex.extract(&frame, None, None).unwrap().is_some());
    c.bench_function("extract 320x240 hand + wall", |b| {
        b.iter(|| {
            let hand = ex.extract(black_box(&frame), None, None).unwrap();
            black_box(hand.map(|h| h.points.len()))
        })
    });
}

/// A `handpose-synth` frame: the team's hand model with the sensor model, sequence 1 of seed
/// 2015 (a wall behind).
fn bench_synth(c: &mut Criterion) {
    let config = SynthParams::icvl(2015, 2, 1).check().unwrap();
    let plan = plan_sequence(&config, 1).unwrap();
    assert_eq!(plan.background_kind, "wall");
    let frame = FrameMaker::new(&config, &plan.model)
        .unwrap()
        .make(&plan, 1, 0)
        .depth;
    let mut ex = HandExtractor::new(ExtractorParams::qvga().check().unwrap());
    assert!(ex.extract(&frame, None, None).unwrap().is_some());
    c.bench_function("extract 320x240 synth hand + wall", |b| {
        b.iter(|| {
            let hand = ex.extract(black_box(&frame), None, None).unwrap();
            black_box(hand.map(|h| h.points.len()))
        })
    });
}

criterion_group!(benches, bench, bench_synth);
criterion_main!(benches);
