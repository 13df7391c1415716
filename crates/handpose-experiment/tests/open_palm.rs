//! Issue 12's real open-palm check on the SR305 sequence `sr305_ondris/20210326-230536` (8
//! frames of a right hand held open, fingers stretched and apart), with the `ci` forest the
//! regression test trains (`ExperimentSpec::ci()`, deterministic).
//!
//! The goal is ≥ 90 % of the fitted digits' visible surface inside the hand mask and every
//! digit's summed flexion < 40° in ≥ 7 of the 8 frames (`open_palm::GOAL_*`); the fits do not
//! reach it yet. The bounds below hold the figures measured when the check was written, so
//! that a fit that gets worse fails here and one that gets better shows in the printout:
//! raise them in the commit that improves the fit, with the new figures.

use handpose_experiment::open_palm::{
    DEFAULT_SPACING_MM, GOAL_FLEXION_DEG, OpenPalmReport, SR305_OPEN_PALM, run_open_palm,
    sr305_open_palm,
};
use handpose_experiment::{ExperimentSpec, TrackerSetup};
use handpose_track::Method;

/// Per method: the least share of visible digit surface inside the mask, the most mean summed
/// flexion (degrees), the fewest frames with every digit below 40°. Measured 2026-12-15 with
/// `cargo test --release -p handpose-experiment --test open_palm -- --nocapture`:
/// refined 92.3 % inside, mean flexion 20.2°, 1 of 8 frames straight (with the nearest-bone
/// correspondences and the size search; before them 77.4 %, 116.3°, 0 of 8); combined 58.1 %,
/// 85.3°, 0 of 8. Bounds: 4 points below the fractions, 12 % above the flexions, or 5° where
/// that is more (the run is deterministic: a change is a change of the tracker).
/// Re-measured 2026-12-18: refined 83.1 %, 29.4°, 2 of 8, after every labelled point weighs
/// the same in the refined fit (its label's probability before: 92.0 %, 9.0°, 2 of 8; the
/// choice is made on 20 held-out synthetic sequences, 5.48 against 6.65 mm, and on this
/// sequence with the demo's forest it goes the other way, 90.5 against 75.5 % inside);
/// combined 80.6 %, 6.7°, 4 of 8 (the rigid-body loop of 2026-12-15, not re-measured then).
/// Re-measured 2026-12-18 (session 6) after each digit tries its own flexions at every fresh
/// start (`RefineParams::digit_starts`): refined 89.8 %, 3.1°, 6 of 8; combined unchanged.
/// Re-measured 2026-12-23 (session 10) after a fresh start tried while tracking gives each
/// starting shape 10 steps (`RefineParams::recover_trial_iterations`): refined 89.3 %, 4.9°,
/// 7 of 8 (the goal's count; 15 steps gave 6 of 8, so the bound stays 6); combined unchanged.
/// Re-measured 2026-12-24 (session 15) once the tracker labels these 640 × 480 frames (fx 476)
/// with the forest's offsets rescaled from its 320 × 240 training frames' focal lengths (fx
/// 241; `Forest::for_focal`): refined 92.3 %, 6.6°, 5 of 8; combined 81.9 %, 0.0°, 7 of 8. The
/// small `ci` forest's labels change with it; with the demo's forest the refined fit goes from
/// 92.2 % and 7 of 8 to 96.5 % and 8 of 8 (`cargo xtask open-palm`), and on 600 synthetic
/// 640 × 480 frames from 41.0 to 5.5 mm (docs/results.md, session 15).
const BOUNDS: [(Method, f64, f32, usize); 2] = [
    (Method::Refined, 0.88, 11.6, 4),
    (Method::Combined, 0.77, 5.0, 6),
];

/// The mean of every digit's summed flexion over the frames with a hand (degrees).
fn mean_flexion(r: &OpenPalmReport) -> f32 {
    let all: Vec<f32> = r
        .frames
        .iter()
        .filter_map(|f| f.fingers)
        .flat_map(|g| g.map(|g| g.flexion_deg))
        .collect();
    all.iter().sum::<f32>() / all.len().max(1) as f32
}

#[test]
fn the_open_palm_is_fitted_no_worse_than_measured() {
    handpose_experiment::testdata::require_data!(SR305_OPEN_PALM);
    let frames = sr305_open_palm(&handpose_experiment::testdata::default_data_dir()).unwrap();
    assert_eq!(frames.len(), 8);
    let spec = ExperimentSpec::ci();
    let forest = spec.train_forest().unwrap();
    let setup = TrackerSetup::new(forest);
    let mut failures = Vec::new();
    for (method, min_inside, max_flexion, min_straight) in BOUNDS {
        let r = run_open_palm(&setup, method, &frames, DEFAULT_SPACING_MM).unwrap();
        for f in &r.frames {
            eprintln!(
                "{} {:>4} {:?}: inside {:?}, flexion {:?}",
                method.name(),
                f.name,
                f.status,
                f.inside_fraction(),
                f.fingers.map(|g| g.map(|g| g.flexion_deg.round()))
            );
        }
        let inside = r.inside_fraction().unwrap_or(0.0);
        let straight = r.straight_frames(GOAL_FLEXION_DEG);
        let flexion = mean_flexion(&r);
        eprintln!(
            "{}: {:.1} % inside (bound {:.0} %, goal 90 %), {straight} of 8 frames straight \
             (bound {min_straight}, goal 7), mean flexion {flexion:.1} deg (bound {max_flexion}); \
             goal {}",
            method.name(),
            100.0 * inside,
            100.0 * min_inside,
            if r.meets_goal() { "met" } else { "not met" }
        );
        if inside < min_inside {
            failures.push(format!(
                "{}: {inside:.3} inside < {min_inside}",
                method.name()
            ));
        }
        if straight < min_straight {
            failures.push(format!("{}: {straight} straight frames", method.name()));
        }
        if flexion > max_flexion {
            failures.push(format!("{}: mean flexion {flexion:.1} deg", method.name()));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
