//! Issue 14's real NYU check (`nyu_frame`) on NYU test frame 1, with the `ci` forest the
//! regression test trains (`ExperimentSpec::ci()`, deterministic, ICVL-like synthetic data).
//!
//! The aims are ≥ 50 % of the fit's voxels labelled as the frame's nearest-bone labelling and
//! ≤ 25 mm mean error over NYU's 14 joints. The bounds below hold the figures measured when
//! the check was written, so that a change that makes them worse fails here.

use handpose_experiment::nyu_frame::{NYU_FRAME, NyuFrame, run_nyu_frame};
use handpose_experiment::{ExperimentSpec, TrackerSetup};
use handpose_track::Method;

#[test]
fn the_halved_frame_is_labelled_where_its_joints_are() {
    let data = handpose_experiment::testdata::default_data_dir();
    handpose_experiment::testdata::require_data!(NYU_FRAME);
    let f = NyuFrame::load(&data).unwrap();
    assert_eq!((f.depth.width(), f.depth.height()), (320, 240));
    assert_eq!((f.labels.width(), f.labels.height()), (320, 240));
    let hand: Vec<usize> = (0..f.labels.labels().len())
        .filter(|&i| f.labels.labels()[i] < 17)
        .collect();
    // Every labelled pixel has depth, at the hand's distance (the frame's hand is 0.7-0.9 m).
    for &i in &hand {
        assert!((600..1000).contains(&f.depth.depth()[i]), "{i}");
    }
    assert!(hand.len() > 1000, "{} hand pixels", hand.len());
    // Each joint projects within 3 pixels of a labelled pixel.
    for j in &f.joints {
        let uv = f.depth.intrinsics.project(j);
        let near = hand.iter().any(|&i| {
            let (x, y) = ((i % 320) as f32, (i / 320) as f32);
            (x - uv.x).abs() <= 3.0 && (y - uv.y).abs() <= 3.0
        });
        assert!(near, "joint {j:?} at {uv:?} is not on the labelled hand");
    }
}

/// Per method: the least share of voxels right, the most mean joint error (mm). Measured
/// 2026-12-24 (session 19) with `cargo test --release -p handpose-experiment --test nyu_frame
/// -- --nocapture`: 12.6 % of 1744 voxels right for both (the same forest and segmentation),
/// refined 12.1 mm, combined 18.8 mm. Bounds: 5 points below, 3 mm above (the run is
/// deterministic: a change is a change of the forest, the segmentation or the fit). The
/// voxels are far from the 50 % aim: forests trained on synthetic frames label this real one
/// mostly "palm" (docs/forest.md, "Sensor models").
const BOUNDS: [(Method, f64, f32); 2] = [
    (Method::Refined, 0.076, 15.1),
    (Method::Combined, 0.076, 21.8),
];

#[test]
fn the_real_nyu_frame_is_labelled_and_fitted_no_worse_than_measured() {
    let data = handpose_experiment::testdata::default_data_dir();
    handpose_experiment::testdata::require_data!(NYU_FRAME);
    let frame = NyuFrame::load(&data).unwrap();
    let forest = ExperimentSpec::ci().train_forest().unwrap();
    let setup = TrackerSetup::new(forest);
    let mut failures = Vec::new();
    for (method, min_accuracy, max_error) in BOUNDS {
        let r = run_nyu_frame(&setup, method, &frame, 10).unwrap();
        let accuracy = r.voxels.overall();
        let error = r.mean_joint_error_mm().unwrap_or(f32::INFINITY);
        eprintln!(
            "{}: {:.1} % of {} voxels right (bound {:.0} %, goal 50 %), mean joint error {error:.1} \
             mm (bound {max_error}, goal 25)",
            method.name(),
            100.0 * accuracy,
            r.voxels.pixels(),
            100.0 * min_accuracy
        );
        if method == Method::Refined {
            twin_lines_up(&setup, &frame, &r);
        }
        if accuracy < min_accuracy {
            failures.push(format!("{}: accuracy {accuracy:.3}", method.name()));
        }
        if error > max_error {
            failures.push(format!("{}: joint error {error:.1} mm", method.name()));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The synthetic twin of the refined fit: the real frame's size and camera, the fitted hand
/// rendered where it was fitted (its joints within 30 mm of the real ones, as the fit's are),
/// labelled wherever it has depth, and tracked as closely as a rendered frame is: measured
/// 2026-12-24 with the `ci` forest, 17.3 % of its voxels right and 1.7 mm mean joint error
/// against its own joints (5.6 mm before the Kinect model's fattening spread over pixels with
/// nothing behind them; bound 9 mm, which holds both).
fn twin_lines_up(
    setup: &TrackerSetup,
    frame: &NyuFrame,
    r: &handpose_experiment::nyu_frame::NyuFrameReport,
) {
    let (model, poses) = r.fitted_hand.as_ref().expect("the fit found the hand");
    let twin = frame.synthetic_twin(model, poses, 1).unwrap();
    assert_eq!((twin.depth.width(), twin.depth.height()), (320, 240));
    assert_eq!(twin.depth.intrinsics, frame.depth.intrinsics);
    let hand = twin.labels.labels().iter().filter(|&&l| l < 17).count();
    assert!(hand > 500, "{hand} labelled twin pixels");
    for (&z, &l) in twin.depth.depth().iter().zip(twin.labels.labels()) {
        assert_eq!(z == 0, l == handpose_synth::NO_DEPTH);
    }
    for (a, b) in twin.joints.iter().zip(&frame.joints) {
        assert!((a - b).norm() < 60.0, "{a:?} against {b:?}");
    }
    let t = run_nyu_frame(setup, Method::Refined, &twin, 10).unwrap();
    let e = t.mean_joint_error_mm().unwrap();
    eprintln!(
        "synthetic twin: {:.1} % of voxels right, mean joint error {e:.1} mm",
        100.0 * t.voxels.overall()
    );
    assert!(e < 9.0, "the twin is tracked to {e:.1} mm");
}
