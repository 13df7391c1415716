//! The joint-space refinement on clean clouds rendered from the model (handpose-synth's exact
//! ray caster, its own labels): what it must do when the data are perfect.

use handpose_depth::{Dataset, DepthFrame, Intrinsics};
use handpose_fit::refine::label_motion::TurnLimits;
use handpose_fit::refine::silhouette::Silhouette;
use handpose_fit::refine::{Observation, RefineParams, Refiner};
use handpose_model::{HandModel, HandPose, Joint, JointAngles};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const W: u32 = 320;
const H: u32 = 240;

/// A bent right hand facing the camera, turned a little; `t` moves it along a smooth path.
fn pose_at(t: f32) -> HandPose {
    let mut pose = HandPose::facing_camera(Point3::new(10.0 + 20.0 * t, 40.0, 380.0));
    pose.root = Isometry3::from_parts(
        pose.root.translation,
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3 + 0.2 * t) * pose.root.rotation,
    );
    for (j, deg) in [
        (Joint::IndexMcp, 20.0),
        (Joint::MiddleMcp, 35.0),
        (Joint::RingMcp, 45.0),
        (Joint::PinkyMcp, 50.0),
        (Joint::IndexPip, 25.0),
        (Joint::MiddlePip, 40.0),
        (Joint::RingPip, 55.0),
        (Joint::PinkyPip, 60.0),
        (Joint::ThumbMcp, 20.0),
    ] {
        pose.set_joint_angles(j, JointAngles::degrees(deg * (1.0 + 0.3 * t), 0.0, 0.0));
    }
    pose
}

/// The rendered frame's hand as the refinement takes it: every second pixel's point with its
/// label, and the frame with the background removed.
struct Cloud {
    points: Vec<Point3<f32>>,
    labels: Vec<u8>,
    weights: Vec<f32>,
    masked: DepthFrame,
    silhouette: Silhouette,
}

fn cloud(model: &HandModel, pose: &HandPose) -> Cloud {
    let k = Intrinsics::ICVL;
    let (mut depth, labels) = handpose_synth::render(model, pose, &k, W, H).unwrap();
    let mut c = Cloud {
        points: Vec::new(),
        labels: Vec::new(),
        weights: Vec::new(),
        masked: depth.clone(),
        silhouette: Silhouette::new(),
    };
    for (d, &l) in depth.depth_mut().iter_mut().zip(labels.labels()) {
        if l > 16 {
            *d = 0;
        }
    }
    c.silhouette.update(&depth);
    c.masked = depth;
    for v in (0..H as i32).step_by(2) {
        for u in (0..W as i32).step_by(2) {
            let l = labels.get(u, v).unwrap();
            let d = c.masked.get(u, v).unwrap();
            if l <= 16 && d > 0 {
                c.points.push(k.back_project(u as f32, v as f32, d as f32));
                c.labels.push(l);
                c.weights.push(1.0);
            }
        }
    }
    c
}

fn obs(c: &Cloud) -> Observation<'_> {
    Observation {
        points: &c.points,
        labels: &c.labels,
        weights: &c.weights,
        alternatives: &[],
        silhouette: Some(&c.silhouette),
    }
}

fn mean_joint_error(refiner: &Refiner, model: &HandModel, truth: &HandPose) -> f32 {
    let gt = model.icvl_joints(&model.bone_poses(truth));
    let fit = refiner.joints(Dataset::Icvl);
    gt.iter()
        .zip(&fit)
        .map(|(a, b)| (a - b).norm())
        .sum::<f32>()
        / 16.0
}

/// From a start 30 mm and 20° off the truth, the refinement is within 1.2× its steady error
/// in at most 3 frames (the convergence criterion; the paper claims 3–5 frames). The
/// steady error measured here is under 2 mm (the 1 mm depth quantisation and the 2-pixel
/// sampling); the bound leaves room for it.
#[test]
fn converges_from_a_perturbed_start_within_three_frames() {
    let model = HandModel::mean();
    let mut refiner =
        Refiner::new(model.clone(), RefineParams::default().check().unwrap()).unwrap();
    let truth = pose_at(0.0);
    let c = cloud(&model, &truth);
    let mut start = truth.clone();
    start.root = Isometry3::from_parts(
        Translation3::from(truth.root.translation.vector + Vector3::new(20.0, -15.0, 16.2)),
        UnitQuaternion::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
            20f32.to_radians(),
        ) * truth.root.rotation,
    );
    refiner.set_pose(&start);
    let start_err = mean_joint_error(&refiner, &model, &truth);
    let mut errors = Vec::new();
    for _ in 0..10 {
        refiner.track(&obs(&c));
        errors.push(mean_joint_error(&refiner, &model, &truth));
    }
    let steady = errors[9];
    assert!(start_err > 10.0, "the start is off by {start_err} mm");
    assert!(steady < 2.0, "steady error {steady} mm, errors {errors:?}");
    assert!(
        errors[2] <= 1.2 * steady.max(1.0),
        "after 3 frames {} mm against steady {steady} mm: {errors:?}",
        errors[2]
    );
}

/// Found from nothing (the labels' centroids) on the first frame, then tracked along a moving
/// sequence: every frame's mean joint error stays small.
#[test]
fn initialises_from_the_labels_and_tracks_a_moving_hand() {
    let model = HandModel::mean();
    let mut refiner =
        Refiner::new(model.clone(), RefineParams::default().check().unwrap()).unwrap();
    let first = pose_at(0.0);
    let report = refiner
        .initialise(&obs(&cloud(&model, &first)))
        .expect("labels");
    assert!(report.initialised);
    let e0 = mean_joint_error(&refiner, &model, &first);
    assert!(e0 < 4.0, "initialisation error {e0} mm");
    for i in 1..=10 {
        let truth = pose_at(i as f32 / 10.0);
        refiner.track(&obs(&cloud(&model, &truth)));
        let e = mean_joint_error(&refiner, &model, &truth);
        assert!(e < 4.0, "frame {i}: {e} mm");
    }
}

/// A hand 10 % larger than the model is measured as such when the scale is estimated.
#[test]
fn estimates_the_scale_of_a_larger_hand() {
    let model = HandModel::mean();
    let big = model.scaled(1.1, 1.1).unwrap();
    let truth = pose_at(0.2);
    let c = cloud(&big, &truth);
    let params = RefineParams {
        estimate_scale: true,
        ..RefineParams::default()
    };
    let mut refiner = Refiner::new(model.clone(), params.check().unwrap()).unwrap();
    refiner.initialise(&obs(&c)).expect("labels");
    for _ in 0..20 {
        refiner.track(&obs(&c));
    }
    let s = refiner.scale();
    let fitted = refiner.evaluate(&obs(&c));
    let mut at_truth = refiner.clone();
    at_truth.set_scale(1.1);
    at_truth.set_pose(&truth);
    let truth_report = at_truth.evaluate(&obs(&c));
    assert!(
        (s - 1.1).abs() < 0.03,
        "scale {s}: fitted {fitted:?}, at the truth {truth_report:?}"
    );
}

/// Out-of-range settings are refused with the parameter's name.
#[test]
fn bad_settings_name_the_parameter() {
    for (p, name) in [
        (
            RefineParams {
                huber_mm: 0.0,
                ..RefineParams::default()
            },
            "refine.huber_mm",
        ),
        (
            RefineParams {
                scale_range: (1.2, 1.5),
                ..RefineParams::default()
            },
            "refine.scale_range",
        ),
        (
            RefineParams {
                iterations: 0,
                ..RefineParams::default()
            },
            "refine.iterations",
        ),
        (
            RefineParams {
                follow_turn: Some(TurnLimits {
                    min_bones: 2,
                    min_spread_mm: 10.0,
                    max_angle: 0.8,
                    max_residual_mm: 15.0,
                    check_points_per_bone: 16,
                }),
                ..RefineParams::default()
            },
            "refine.follow_turn",
        ),
        (
            RefineParams {
                follow_turn: Some(TurnLimits {
                    min_bones: 4,
                    min_spread_mm: 10.0,
                    max_angle: f32::NAN,
                    max_residual_mm: 15.0,
                    check_points_per_bone: 16,
                }),
                ..RefineParams::default()
            },
            "refine.follow_turn",
        ),
    ] {
        let e = p.check().unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
}
