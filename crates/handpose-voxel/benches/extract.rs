//! The whole stage (segmentation, cut, outliers, voxel grid, mask, contour, masked frame) on
//! 320×240 frames with background, one core.

#[path = "../tests/common/scene.rs"]
mod scene;

use criterion::{Criterion, criterion_group, criterion_main};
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

criterion_group!(benches, bench);
criterion_main!(benches);
