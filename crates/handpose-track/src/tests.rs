//! Tests of the tracker on clean synthetic sequences with the renderer's labels (an oracle, so
//! that they measure the tracking and not the forest).

use crate::{Method, Status, Tracker, TrackerParams};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SceneParams, SynthParams, plan_sequence};
use handpose_synth::sensor::SensorParams;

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
    let mut t = Tracker::without_forest(HandModel::mean(), params).unwrap();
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
    let mut t = Tracker::without_forest(HandModel::mean(), params.check().unwrap()).unwrap();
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
    // Impulse joints are soft under the data pulls (4 solver iterations); 15° is the bound.
    // Turning pulls on the finger bones broke it (31° of twist on an index PIP): they pull on
    // their centroids only.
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
    for ratio in [0.5, f64::NAN] {
        let bad = TrackerParams {
            size_prune_ratio: ratio,
            ..TrackerParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(crate::Error::Param {
                name: "size_prune_ratio",
                ..
            })
        ));
    }
    let bad_fit = TrackerParams {
        fit: handpose_fit::FitParams {
            iterations: 0,
            ..Default::default()
        },
        ..TrackerParams::default()
    };
    assert!(matches!(
        bad_fit.check(),
        Err(crate::Error::Fit(handpose_fit::Error::Param {
            name: "iterations",
            ..
        }))
    ));
    let params = TrackerParams::default().check().unwrap();
    let mut t = Tracker::without_forest(HandModel::mean(), params).unwrap();
    let frame = DepthFrame::empty(320, 240, Intrinsics::ICVL);
    let labels = handpose_depth::LabelImage::filled(10, 10, 0);
    assert!(matches!(
        t.track_labelled(&frame, &labels),
        Err(crate::Error::Frame(_))
    ));
    // Without a forest only given labels can be tracked.
    assert!(matches!(t.track(&frame), Err(crate::Error::NoForest)));
    // A flat wall is not a hand.
    let wall = DepthFrame::new(320, 240, vec![600; 320 * 240], Intrinsics::ICVL).unwrap();
    let none = handpose_depth::LabelImage::filled(320, 240, handpose_depth::LabelImage::NONE);
    let out = t.track_labelled(&wall, &none).unwrap();
    assert_eq!(out.status, Status::NoHand);
}

#[test]
fn an_empty_frame_is_no_hand_not_an_error() {
    let params = TrackerParams::default().check().unwrap();
    let mut t = Tracker::without_forest(HandModel::mean(), params).unwrap();
    let none = handpose_depth::LabelImage::filled(320, 240, handpose_depth::LabelImage::NONE);
    let out = t
        .track_labelled(&DepthFrame::empty(320, 240, Intrinsics::ICVL), &none)
        .unwrap();
    assert_eq!(out.status, Status::NoHand);
    assert!(out.rejection.is_some());
    let _ = Method::ALL;
}

#[test]
fn perturb_moves_the_track_and_needs_one() {
    use nalgebra::{UnitQuaternion, Vector3};
    let config = clean_params(9, 8);
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let frames: Vec<_> = (0..8).map(|f| maker.make(&plan, 0, f)).collect();
    let shift = Vector3::new(30.0, 0.0, 0.0);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 20f32.to_radians());
    let palm = handpose_model::Bone::Palm.index();
    for method in [Method::Refined, Method::Combined, Method::ForestOnly] {
        let mut params = TrackerParams::default().with_method(method);
        // Refined on clean oracle frames comes back from this move within the next frame
        // (measured: 0.06 mm from the unperturbed track); one step and no recovery show it.
        params.refine.iterations = 1;
        params.refine.recover_rms_mm = 1e4;
        params.refine.recover_energy_ratio = f32::MAX;
        let params = params.check().unwrap();
        let mut kept = Tracker::without_forest(HandModel::mean(), params.clone()).unwrap();
        let mut moved = Tracker::without_forest(HandModel::mean(), params).unwrap();
        assert!(
            !moved.perturb(shift, turn),
            "{method:?}: no track to move yet"
        );
        for f in &frames[..6] {
            kept.track_labelled(&f.depth, &f.labels).unwrap();
            moved.track_labelled(&f.depth, &f.labels).unwrap();
        }
        let before = moved.fitter_world().centroid(palm);
        let done = moved.perturb(shift, turn);
        assert_eq!(done, method != Method::ForestOnly, "{method:?}");
        if method == Method::Combined {
            // The palm turns about its own centroid, so the centroid moves by the shift alone.
            let after = moved.fitter_world().centroid(palm);
            assert!(
                ((after - before) - shift).norm() < 0.1,
                "{:?}",
                after - before
            );
        }
        let a = kept
            .track_labelled(&frames[6].depth, &frames[6].labels)
            .unwrap();
        let b = moved
            .track_labelled(&frames[6].depth, &frames[6].labels)
            .unwrap();
        let d = a
            .joints
            .iter()
            .zip(&b.joints)
            .map(|(p, q)| (p - q).norm())
            .sum::<f32>()
            / 16.0;
        eprintln!(
            "{method:?}: {d:.2} mm from the unperturbed track, {:?}",
            b.status
        );
        if done {
            assert!(
                d > 0.5,
                "{method:?}: the perturbation changed nothing ({d} mm)"
            );
        } else {
            assert_eq!(d, 0.0, "{method:?}");
        }
    }
}

#[test]
fn the_last_mask_is_the_segmented_hand_of_the_last_frame() {
    let config = clean_params(7, 1);
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let params = TrackerParams::default().check().unwrap();
    let mut t = Tracker::without_forest(HandModel::mean(), params).unwrap();
    assert!(t.last_masked().is_none());
    let sf = maker.make(&plan, 0, 0);
    t.track_labelled(&sf.depth, &sf.labels).unwrap();
    let m = t.last_masked().expect("a hand was segmented");
    assert_eq!(
        (m.width(), m.height()),
        (sf.depth.width(), sf.depth.height())
    );
    let kept = m.depth().iter().filter(|&&d| d > 0).count();
    assert!(kept > 500, "{kept} hand pixels");
    // Every kept pixel is the frame's own reading.
    assert!(
        m.depth()
            .iter()
            .zip(sf.depth.depth())
            .all(|(&a, &b)| a == 0 || a == b)
    );
}

/// A hand-made forest of one split (offsets 10 and −4 pixel·metres) trained, it says, at
/// ICVL's focal lengths.
fn one_split_forest() -> handpose_forest::Forest {
    use handpose_forest::{DataDescription, Forest, ForestParams, Header, Node, Offsets, Tree};
    let split = Node {
        offsets: Offsets {
            u: [10.0, -4.0],
            v: [0.0, 2.0],
        },
        threshold: 0,
        next: 1,
    };
    let leaf = |i: u32| Node {
        offsets: Offsets {
            u: [0.0; 2],
            v: [0.0; 2],
        },
        threshold: 0,
        next: (1 << 31) | i,
    };
    Forest {
        header: Header {
            num_classes: 2,
            background: None,
            class_names: Vec::new(),
            params: ForestParams {
                classes: 2,
                ..ForestParams::ci()
            },
            data: DataDescription {
                description: "hand-made".into(),
                frames: 1,
                images: 1,
                samples_per_tree: vec![0],
            },
            background_mm: 10_000,
            focal_px: Some([Intrinsics::ICVL.fx, Intrinsics::ICVL.fy]),
        },
        trees: vec![Tree {
            nodes: vec![split, leaf(0), leaf(1)],
            leaves: vec![1.0, 0.0, 0.0, 1.0],
        }],
    }
}

#[test]
fn frames_of_another_camera_get_the_forest_rescaled_once() {
    use std::sync::Arc;
    let params = TrackerParams::default().check().unwrap();
    let mut t = Tracker::new(one_split_forest(), HandModel::mean(), params).unwrap();
    let k = Intrinsics::ICVL;
    let own = t.forest_for(&DepthFrame::empty(320, 240, k)).unwrap();
    assert!(
        std::ptr::eq(own.as_ref(), t.forest().unwrap()),
        "same camera: the forest itself"
    );
    let vga = k.scaled(2.0);
    let frame = DepthFrame::empty(640, 480, vga);
    let a = t.forest_for(&frame).unwrap();
    let b = t.forest_for(&frame).unwrap();
    assert!(Arc::ptr_eq(&a, &b), "rescaled once, then reused");
    let o = a.trees[0].nodes[0].offsets;
    assert_eq!((o.u, o.v), ([20.0, -8.0], [0.0, 4.0]));
    assert_eq!(a.header.focal_px, Some([vga.fx, vga.fy]));
    // Tracking the frame (no hand in it) goes through the rescaled forest without error.
    assert_eq!(t.track(&frame).unwrap().status, Status::NoHand);
}
