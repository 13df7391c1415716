//! Tests of the world and the fit on clouds ray-cast from the model itself (an oracle labelling
//! independent of the forest and of the synth crate).

use crate::fit::{Binding, FitParams, Fitter};
use crate::world::{BODIES, HandSpec, HandWorld, WorldParams};
use crate::{BodyJoint, Error};
use handpose_depth::Intrinsics;
use handpose_model::{HandModel, HandPose, Joint, JointAngles};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// The visible surface of the hand at `poses`: one point per `stride` pixels of a 320×240
/// ICVL camera, labelled with the body it lies on.
pub(crate) fn oracle_cloud(
    spec: &HandSpec,
    poses: &[Isometry3<f32>; BODIES],
    stride: usize,
) -> (Vec<Point3<f32>>, Vec<u8>) {
    let mut truth = HandWorld::new(spec, &WorldParams::default()).unwrap();
    truth.set_bone_poses(poses);
    let k = Intrinsics::ICVL;
    let mut pts = Vec::new();
    let mut labels = Vec::new();
    for v in (0..240).step_by(stride) {
        for u in (0..320).step_by(stride) {
            let d = k.back_project(u as f32, v as f32, 1.0).coords.normalize();
            let mut best: Option<(f32, usize)> = None;
            for b in 0..BODIES {
                if let Some(t) = truth.camera_ray(b, &d, 2000.0)
                    && best.is_none_or(|(bt, _)| t < bt)
                {
                    best = Some((t, b));
                }
            }
            if let Some((t, b)) = best {
                pts.push(Point3::from(d * t));
                labels.push(b as u8);
            }
        }
    }
    (pts, labels)
}

/// A test pose: the right hand facing the camera 380 mm away, fingers somewhat bent.
pub(crate) fn test_pose(bend: f32) -> HandPose {
    let mut pose = HandPose::facing_camera(Point3::new(10.0, 60.0, 380.0));
    pose.root = Isometry3::from_parts(
        pose.root.translation,
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3) * pose.root.rotation,
    );
    for j in [
        Joint::IndexMcp,
        Joint::MiddleMcp,
        Joint::RingMcp,
        Joint::PinkyMcp,
    ] {
        pose.set_joint_angles(j, JointAngles::degrees(35.0 * bend, 0.0, 0.0));
    }
    for j in [
        Joint::IndexPip,
        Joint::MiddlePip,
        Joint::RingPip,
        Joint::PinkyPip,
    ] {
        pose.set_joint_angles(j, JointAngles::degrees(40.0 * bend, 0.0, 0.0));
    }
    pose
}

pub(crate) fn mean_joint_error(
    model: &HandModel,
    a: &[Isometry3<f32>; 17],
    b: &[Isometry3<f32>; 17],
) -> f32 {
    let ja = model.icvl_joints(a);
    let jb = model.icvl_joints(b);
    ja.iter().zip(&jb).map(|(x, y)| (x - y).norm()).sum::<f32>() / 16.0
}

fn perturbed(pose: &HandPose, shift: Vector3<f32>, angle: f32) -> HandPose {
    let mut p = HandPose::rest(pose.root);
    p.root = Isometry3::from_parts(
        Translation3::from(pose.root.translation.vector + shift),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle) * pose.root.rotation,
    );
    p
}

#[test]
fn world_builds_from_the_mean_model_and_holds_its_rest_pose() {
    let model = HandModel::mean();
    let spec = HandSpec::from_model(&model);
    let mut w = HandWorld::new(&spec, &WorldParams::default()).unwrap();
    let poses = model.bone_poses(&test_pose(0.5));
    w.set_bone_poses(&poses);
    for _ in 0..30 {
        w.step();
    }
    // With no data and no gravity the joints keep the pose: nothing should drift more than a
    // fraction of a millimetre in half a second.
    let after = w.bone_poses();
    let err = mean_joint_error(&model, &poses, &after);
    assert!(err < 0.5, "drifted {err} mm");
}

#[test]
fn converges_from_a_perturbed_start_on_an_oracle_cloud() {
    let model = HandModel::mean();
    let spec = HandSpec::from_model(&model);
    let truth_pose = test_pose(1.0);
    let truth = model.bone_poses(&truth_pose);
    let (pts, labels) = oracle_cloud(&spec, &truth, 2);
    let weights = vec![1.0; pts.len()];
    let world = HandWorld::new(&spec, &WorldParams::default()).unwrap();
    let mut fitter = Fitter::new(world, FitParams::default().check().unwrap());
    let start = model.bone_poses(&perturbed(&truth_pose, Vector3::new(12.0, -10.0, 8.0), 0.2));
    fitter.world.set_bone_poses(&start);
    let e0 = mean_joint_error(&model, &start, &truth);
    let mut errs = vec![];
    for _ in 0..10 {
        fitter.set_points(&pts, &labels, &weights, Binding::Labelled);
        fitter.converge(8, None, &[5.0; 17]);
        errs.push(mean_joint_error(&model, &fitter.world.bone_poses(), &truth));
    }
    eprintln!("start {e0:.1} mm, per frame {errs:.1?}");
    assert!(*errs.last().unwrap() < 6.0, "{errs:?}");
}

#[test]
fn bad_params_and_bad_worlds_get_typed_errors() {
    let bad = FitParams {
        stiffness: 0.0,
        ..FitParams::default()
    };
    assert!(matches!(
        bad.check(),
        Err(Error::Param {
            name: "stiffness",
            ..
        })
    ));
    let model = HandModel::mean();
    let build = |spec: &HandSpec| HandWorld::new(spec, &WorldParams::default());
    let mut flat = HandSpec::from_model(&model);
    flat.bodies[3].hull.truncate(2);
    assert!(matches!(
        build(&flat),
        Err(Error::Model(handpose_model::Error::DegenerateHull {
            bone: 3,
            ..
        }))
    ));
    let mut stray = HandSpec::from_model(&model);
    stray.joints.push(BodyJoint {
        child: 40,
        ..stray.joints[0].clone()
    });
    assert!(matches!(
        build(&stray),
        Err(Error::Model(handpose_model::Error::MissingBone {
            bone: 40,
            ..
        }))
    ));
}
