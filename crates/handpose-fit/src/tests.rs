//! Tests of the world and the fit on clouds ray-cast from the model itself (an oracle labelling
//! independent of the forest and of the synth crate).

use crate::fit::{Binding, FitParams, Fitter};
use crate::world::{BODIES, HandSpec, HandWorld, WorldParams};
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
    let mut fitter = Fitter::new(world, FitParams::default());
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

mod tracker {
    use crate::{Method, Status, Tracker, TrackerParams};
    use handpose_depth::{DepthFrame, Intrinsics};
    use handpose_forest::Forest;
    use handpose_model::HandModel;
    use handpose_synth::dataset::{FrameMaker, SceneParams, SynthParams, plan_sequence};
    use handpose_synth::sensor::SensorParams;

    /// An empty forest stands in where the labels come from the renderer.
    pub(crate) fn no_forest() -> Forest {
        crate::tracker_without_forest()
    }

    fn clean_params(seed: u64, frames: usize) -> handpose_synth::dataset::ValidSynthParams {
        let mut p = SynthParams::icvl(seed, 1, frames);
        p.scene = SceneParams::empty();
        p.sensor = SensorParams::clean();
        p.check().unwrap()
    }

    fn mean_err(a: &[nalgebra::Point3<f32>; 16], uvd: &[nalgebra::Point3<f32>]) -> f32 {
        let k = Intrinsics::ICVL;
        a.iter()
            .zip(uvd)
            .map(|(p, q)| (p - k.uvd_to_xyz(q)).norm())
            .sum::<f32>()
            / 16.0
    }

    #[test]
    fn tracks_a_clean_synthetic_sequence_with_oracle_labels() {
        let config = clean_params(7, 40);
        let plan = plan_sequence(&config, 0).unwrap();
        let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
        // The tracker gets the mean hand; the sequence's hand differs in size.
        let params = TrackerParams::default().check().unwrap();
        let mut t = Tracker::new(no_forest(), HandModel::mean(), params).unwrap();
        let mut errs = Vec::new();
        for f in 0..config.params().frames {
            let sf = maker.make(&plan, 0, f);
            let out = t.track_labelled(&sf.depth, &sf.labels).unwrap();
            assert_ne!(out.status, Status::NoHand, "frame {f}");
            errs.push(mean_err(&out.joints, &sf.joints_uvd));
        }
        let mean = errs[5..].iter().sum::<f32>() / (errs.len() - 5) as f32;
        eprintln!(
            "errors {errs:.1?} mean after 5: {mean:.2} scale {}",
            t.scale()
        );
        // Measured 16.8 mm with the mean model (the sequence's hand is 0.9× and found as
        // 0.93–0.97×); most of it is fingers the camera does not see. Bound with a margin.
        assert!(mean < 22.0, "{mean}");
    }

    /// Runs `frames` frames of sequence `seed` (clean, no background) with oracle labels and
    /// returns the tracker and the per-frame mean joint errors.
    fn run(
        seed: u64,
        frames: usize,
        params: TrackerParams,
    ) -> (Tracker, Vec<f32>, Vec<[nalgebra::Point3<f32>; 16]>) {
        let config = clean_params(seed, frames);
        let plan = plan_sequence(&config, 0).unwrap();
        let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
        let mut t = Tracker::new(no_forest(), HandModel::mean(), params.check().unwrap()).unwrap();
        let mut errs = Vec::new();
        let mut joints = Vec::new();
        for f in 0..frames {
            let sf = maker.make(&plan, 0, f);
            let out = t.track_labelled(&sf.depth, &sf.labels).unwrap();
            errs.push(mean_err(&out.joints, &sf.joints_uvd));
            joints.push(out.joints);
        }
        (t, errs, joints)
    }

    #[test]
    fn identical_input_gives_identical_output() {
        let (_, e1, j1) = run(3, 12, TrackerParams::default());
        let (_, e2, j2) = run(3, 12, TrackerParams::default());
        assert_eq!(e1, e2);
        assert_eq!(j1, j2);
    }

    #[test]
    fn joint_limits_hold_and_bodies_do_not_interpenetrate() {
        let (t, _, _) = run(5, 20, TrackerParams::default());
        let model = t.model();
        let pose = model.pose_from_bone_poses(&t.fitter_world().bone_poses());
        // Impulse joints are soft under the data springs: the limits hold to about 12° here
        // (measured: a ring PIP at 11° of abduction against a locked axis); 15° is the bound.
        let v = model.limit_violations(&pose, 15f32.to_radians());
        assert!(v.is_empty(), "{v:?}");
        // Contacts between the shrunk collision hulls: measured under 1 mm.
        let pen = t.fitter_world().max_penetration();
        assert!(pen < 2.0, "penetration {pen} mm");
    }

    #[test]
    fn bad_input_gets_a_typed_answer() {
        let bad = TrackerParams {
            hand_scale: -1.0,
            ..TrackerParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(crate::Error::Param {
                name: "hand_scale",
                ..
            })
        ));
        let params = TrackerParams::default().check().unwrap();
        let mut t = Tracker::new(no_forest(), HandModel::mean(), params).unwrap();
        let frame = DepthFrame::empty(320, 240, Intrinsics::ICVL);
        let labels = handpose_depth::LabelImage::filled(10, 10, 0);
        assert!(matches!(
            t.track_labelled(&frame, &labels),
            Err(crate::Error::Frame(_))
        ));
        // A flat wall is not a hand.
        let wall = DepthFrame::new(320, 240, vec![600; 320 * 240], Intrinsics::ICVL).unwrap();
        let out = t.track(&wall).unwrap();
        assert_eq!(out.status, Status::NoHand);
    }

    #[test]
    fn an_empty_frame_is_no_hand_not_an_error() {
        let params = TrackerParams::default().check().unwrap();
        let mut t = Tracker::new(no_forest(), HandModel::mean(), params).unwrap();
        let out = t
            .track(&DepthFrame::empty(320, 240, Intrinsics::ICVL))
            .unwrap();
        assert_eq!(out.status, Status::NoHand);
        assert!(out.rejection.is_some());
        let _ = Method::ALL;
    }
}
