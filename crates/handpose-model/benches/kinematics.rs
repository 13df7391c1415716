//! Forward kinematics and landmark costs per frame (the fitter and the renderer call these for
//! every frame and candidate).

use criterion::{Criterion, criterion_group, criterion_main};
use handpose_depth::Dataset;
use handpose_model::{Bone, HandModel, HandPose, Joint, JointAngles};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use std::hint::black_box;

fn pose() -> HandPose {
    let mut p = HandPose::rest(Isometry3::from_parts(
        Translation3::new(10.0, -20.0, 400.0),
        UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1),
    ));
    for (k, j) in Joint::ALL.iter().enumerate() {
        p.set_joint_angles(*j, JointAngles::new(0.05 * k as f32, 0.01, 0.0));
    }
    p
}

fn bench(c: &mut Criterion) {
    let m = HandModel::mean();
    let p = pose();
    let mut poses = [Isometry3::identity(); 17];
    c.bench_function("bone_poses_into", |b| {
        b.iter(|| m.bone_poses_into(black_box(&p), &mut poses))
    });
    m.bone_poses_into(&p, &mut poses);
    let mut joints = Vec::with_capacity(21);
    c.bench_function("benchmark_joints_into_msra", |b| {
        b.iter(|| m.benchmark_joints_into(black_box(&poses), Dataset::Msra, &mut joints))
    });
    c.bench_function("bone_centroids", |b| {
        b.iter(|| m.bone_centroids(black_box(&poses)))
    });
    let mut hull: Vec<Point3<f32>> = Vec::with_capacity(32);
    c.bench_function("world_hulls_all_17", |b| {
        b.iter(|| {
            for bone in Bone::ALL {
                m.world_hull_into(bone, &poses[bone.index()], &mut hull);
                black_box(&hull);
            }
        })
    });
    c.bench_function("pose_from_bone_poses", |b| {
        b.iter(|| m.pose_from_bone_poses(black_box(&poses)))
    });
    c.bench_function("clamp_to_limits", |b| {
        b.iter(|| {
            let mut q = p.clone();
            m.clamp_to_limits(&mut q);
            q
        })
    });
    c.bench_function("mean_model_build", |b| b.iter(HandModel::mean));
}

criterion_group!(benches, bench);
criterion_main!(benches);
