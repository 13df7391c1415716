//! CI regression on mean joint error and the 40 mm threshold (issue 7): trains the `ci` forest on a
//! fixed synthetic set, tracks a fixed held-out synthetic sequence (noise and background on) with
//! each method, and fails if the figures fall behind `fixtures/regression.toml`.

use handpose::depth::Dataset;
use handpose::track::Method;
use handpose_experiment::{
    ExperimentSpec, TrackerSetup, run_method, synthetic_sequences, synthetic_truth,
};

#[derive(serde::Deserialize)]
struct Bounds {
    max_mean_error_mm: f64,
    min_frames_within_40mm: f64,
    min_frames_mean_within_40mm: f64,
}

#[derive(serde::Deserialize)]
struct Fixture {
    combined: Bounds,
    forest_only: Bounds,
    model_only: Bounds,
    refined: Bounds,
    /// The refined fit on the renderer's own labels (a perfect forest): the fit alone.
    oracle: Bounds,
}

#[test]
fn tracker_meets_the_recorded_synthetic_figures() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/regression.toml"
    );
    let text = std::fs::read_to_string(path).expect("fixtures/regression.toml");
    let fixture: Fixture = toml::from_str(&text).expect("fixtures/regression.toml parses");

    let spec = ExperimentSpec::ci();
    let forest = spec.train_forest().unwrap();
    let test = spec.test_config().unwrap();
    let sequences = synthetic_sequences(&test).unwrap();
    let setup = TrackerSetup::new(forest);
    let k = test.params().intrinsics;
    let truth = synthetic_truth(&sequences, &k);
    let mut means = Vec::new();
    for (name, method, oracle, bounds) in [
        ("combined", Method::Combined, false, &fixture.combined),
        (
            "forest-only",
            Method::ForestOnly,
            false,
            &fixture.forest_only,
        ),
        ("model-only", Method::ModelOnly, false, &fixture.model_only),
        ("refined", Method::Refined, false, &fixture.refined),
        ("oracle", Method::Refined, true, &fixture.oracle),
    ] {
        let setup = TrackerSetup {
            oracle,
            ..setup.clone()
        };
        let run = run_method(
            &setup,
            method,
            sequences.iter().map(|s| s.iter().map(Ok)),
            &truth,
            Dataset::Icvl,
            &k,
            &mut |_, _, _| Ok(()),
        )
        .unwrap();
        let s = &run.scored.summary;
        eprintln!(
            "{name}: mean {:.2} mm, {:.1} % of frames within 40 mm (worst joint), {:.1} % (mean), \
             {} no-hand, {} inits ({} re-inits), scale {:.3}",
            s.mean_error_mm,
            100.0 * s.frames_within_40mm,
            100.0 * s.frames_mean_within_40mm,
            run.stats.no_hand_frames(),
            run.stats.initialisations(),
            run.stats.reinitialisations(),
            run.final_scale
        );
        assert!(
            s.mean_error_mm <= bounds.max_mean_error_mm,
            "{name}: mean joint error {:.2} mm is above the recorded {:.2} mm",
            s.mean_error_mm,
            bounds.max_mean_error_mm
        );
        assert!(
            s.frames_within_40mm >= bounds.min_frames_within_40mm,
            "{name}: {:.3} of frames within 40 mm is below the recorded {:.3}",
            s.frames_within_40mm,
            bounds.min_frames_within_40mm
        );
        assert!(
            s.frames_mean_within_40mm >= bounds.min_frames_mean_within_40mm,
            "{name}: {:.3} of frames with mean error within 40 mm is below the recorded {:.3}",
            s.frames_mean_within_40mm,
            bounds.min_frames_mean_within_40mm
        );
        means.push(s.mean_error_mm);
    }
    // The paper's claim, on our terms: the combined method beats both of its halves.
    assert!(
        means[0] < means[1] && means[0] < means[2],
        "combined {:.2} mm must beat forest-only {:.2} mm and model-only {:.2} mm",
        means[0],
        means[1],
        means[2]
    );
}
