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
        if accuracy < min_accuracy {
            failures.push(format!("{}: accuracy {accuracy:.3}", method.name()));
        }
        if error > max_error {
            failures.push(format!("{}: joint error {error:.1} mm", method.name()));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
