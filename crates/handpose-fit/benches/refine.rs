//! The joint-space refinement's per-frame cost: one tracked frame from a start 8 mm and 6°
//! off, on a rendered hand with the renderer's labels (the silhouette built once, as the
//! tracker builds it once a frame), and the surface search it is made of.
//! `cargo bench -p handpose-fit --bench refine`.

use criterion::{Criterion, criterion_group, criterion_main};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_fit::refine::silhouette::Silhouette;
use handpose_fit::refine::surface::{HullPlanes, frames};
use handpose_fit::refine::{Observation, RefineParams, Refiner};
use handpose_model::{Bone, HandModel, HandPose, Joint, JointAngles};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;

/// A half-open hand 40 cm away, turned a little.
fn truth() -> HandPose {
    let mut p = HandPose::facing_camera(Point3::new(10.0, -5.0, 400.0));
    p.root = Translation3::new(0.0, 0.0, 0.0)
        * p.root
        * UnitQuaternion::from_euler_angles(0.25, -0.15, 0.1);
    for (k, j) in Joint::ALL.iter().enumerate() {
        p.set_joint_angles(*j, JointAngles::new(0.12 + 0.02 * k as f32, 0.0, 0.0));
    }
    p
}

/// The rendered frame (non-hand pixels 0) and its labelled points, about one per 10 mm² as
/// the tracker's voxels give.
fn observation(model: &HandModel, pose: &HandPose) -> (DepthFrame, Vec<Point3<f32>>, Vec<u8>) {
    let k = Intrinsics::ICVL;
    let (mut depth, labels) = handpose_synth::render(model, pose, &k, 320, 240).expect("renders");
    for (d, &l) in depth.depth_mut().iter_mut().zip(labels.labels()) {
        if l as usize >= Bone::COUNT {
            *d = 0;
        }
    }
    let (mut points, mut lab) = (Vec::new(), Vec::new());
    for v in (0..240).step_by(2) {
        for u in (0..320).step_by(2) {
            let (l, d) = (
                labels.get(u, v).unwrap_or(255),
                depth.get(u, v).unwrap_or(0),
            );
            if (l as usize) < Bone::COUNT && d > 0 {
                points.push(k.back_project(u as f32, v as f32, d as f32));
                lab.push(l);
            }
        }
    }
    (depth, points, lab)
}

fn bench(c: &mut Criterion) {
    let model = HandModel::mean();
    let truth = truth();
    let (depth, points, labels) = observation(&model, &truth);
    let weights = vec![1.0f32; points.len()];
    eprintln!("{} labelled points", points.len());
    let mut silhouette = Silhouette::new();
    silhouette.update(&depth);
    let obs = Observation {
        points: &points,
        labels: &labels,
        weights: &weights,
        alternatives: &[],
        silhouette: Some(&silhouette),
    };
    let mut start = truth.clone();
    start.root = Translation3::new(6.0, -4.0, 3.0)
        * start.root
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 6f32.to_radians());
    let params = RefineParams::default()
        .check()
        .expect("default settings are valid");
    let mut refiner = Refiner::new(model.clone(), params).expect("the mean model fits");
    c.bench_function("refine_track_frame", |b| {
        b.iter(|| {
            refiner.set_tracked_pose(&start);
            black_box(refiner.track(black_box(&obs)))
        })
    });

    let planes = HullPlanes::new(&model);
    let poses = frames(&model.bone_poses(&start));
    c.bench_function("closest_on_labelled_bone_per_point", |b| {
        b.iter(|| {
            let mut sum = 0.0f32;
            for (x, &l) in points.iter().zip(&labels) {
                let l = l as usize;
                if let Some(m) = planes.closest(l, &poses[l], x, &x.coords) {
                    sum += m.distance;
                }
            }
            black_box(sum / points.len() as f32)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
