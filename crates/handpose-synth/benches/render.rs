//! Frames per second of the renderer at 320×240 (ICVL's size), one core.
//!
//! `render_clean`: 17 hulls of a sampled pose, no background; `render_wall`: the same in front
//! of a wall (every pixel has depth); `render_sensor`: with the default sensor model applied
//! (noise, quantisation, edge dropout, holes); `frame_maker`: a whole dataset frame (render,
//! sensor, copy out, ICVL joints).

use criterion::{Criterion, criterion_group, criterion_main};
use handpose_depth::Intrinsics;
use handpose_model::HandModel;
use handpose_synth::Plane;
use handpose_synth::dataset::{FrameMaker, SynthParams, plan_sequence};
use handpose_synth::hand::HandRenderer;
use handpose_synth::sampler::{PoseParams, PoseSampler};
use handpose_synth::sensor::{Sensor, SensorParams};
use nalgebra::{Isometry3, Point3, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::hint::black_box;

fn poses(model: &HandModel, n: usize) -> Vec<[Isometry3<f32>; 17]> {
    let s = PoseSampler::for_camera(
        PoseParams::default().check().unwrap(),
        &Intrinsics::ICVL,
        320,
        240,
    );
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    (0..n)
        .map(|_| model.bone_poses(&s.sample_pose(model, &mut rng)))
        .collect()
}

fn bench(c: &mut Criterion) {
    let model = HandModel::mean();
    let ps = poses(&model, 64);
    let mut r = HandRenderer::new(&model, Intrinsics::ICVL, 320, 240).unwrap();
    let wall = Plane::through(&Point3::new(0.0, 0.0, 700.0), &Vector3::new(0.1, 0.2, -1.0));
    let mut i = 0;
    c.bench_function("render_clean_320x240", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            r.render_bone_poses(black_box(&ps[i]), None, 2000.0);
            black_box(r.renderer().labels()[0]);
        })
    });
    c.bench_function("render_wall_320x240", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            r.render_bone_poses(black_box(&ps[i]), Some(&wall), 2000.0);
            black_box(r.renderer().labels()[0]);
        })
    });
    let mut sensor = Sensor::new(SensorParams::default().check().unwrap());
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    c.bench_function("render_wall_sensor_320x240", |b| {
        b.iter(|| {
            i = (i + 1) % ps.len();
            r.render_bone_poses(black_box(&ps[i]), Some(&wall), 2000.0);
            let (d, l, w) = r.renderer_mut().buffers_mut();
            sensor.apply(d, l, w, 240.0, &mut rng);
            black_box(r.renderer().labels()[0]);
        })
    });
    let cfg = SynthParams::icvl(3, 1, 64).check().unwrap();
    let plan = plan_sequence(&cfg, 0).unwrap();
    let mut maker = FrameMaker::new(&cfg, &plan.model).unwrap();
    c.bench_function("frame_maker_320x240", |b| {
        b.iter(|| {
            i = (i + 1) % 64;
            black_box(maker.make(&plan, 0, i));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
