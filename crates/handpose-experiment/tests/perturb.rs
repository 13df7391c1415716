//! The perturbed-start figures through the run-and-score loop, on a short rendered sequence
//! with the renderer's labels (an oracle: the fit alone, so a tiny forest suffices).

use handpose_depth::Dataset;
use handpose_experiment::{
    PerturbSpec, TrackerSetup, run_method, synthetic_sequence, synthetic_truth,
};
use handpose_synth::dataset::SynthParams;
use handpose_track::Method;

#[test]
fn perturbed_starts_are_replayed_exactly_and_counted() {
    // The forest is never asked (oracle labels); the setup needs one all the same.
    let forest = handpose_experiment::tiny_forest().unwrap();
    let config = SynthParams::icvl(4242, 1, 36).check().unwrap();
    let sequences = vec![synthetic_sequence(&config, 0).unwrap()];
    let k = config.params().intrinsics;
    let truth = synthetic_truth(&sequences, &k);
    let spec = PerturbSpec {
        first: 5,
        every: 15,
        frames: 6,
        ..PerturbSpec::default()
    };
    let run = |spec: PerturbSpec, one_step: bool| {
        let mut setup = TrackerSetup {
            oracle: true,
            perturb: Some(spec),
            ..TrackerSetup::new(forest.clone())
        };
        if one_step {
            setup.params.refine.iterations = 1;
            setup.params.refine.recover_rms_mm = 1e4;
            setup.params.refine.recover_energy_ratio = f32::MAX;
        }
        run_method(
            &setup,
            Method::Refined,
            sequences.iter().map(|s| s.iter().map(Ok)),
            &truth,
            Dataset::Icvl,
            &k,
            &mut |_, _, _| Ok(()),
        )
        .unwrap()
    };

    let moved = run(spec, false);
    let c = moved.convergence.as_ref().expect("asked for");
    let starts: Vec<usize> = c.starts.iter().map(|s| s.start).collect();
    assert_eq!(
        starts,
        [5, 20],
        "every 15th from 5, with 6 frames after each"
    );
    for s in &c.starts {
        eprintln!(
            "start {}: {:?} frames, errors {:.1?} against {:.1?}",
            s.start, s.frames_to_converge, s.errors_mm, s.reference_mm
        );
        // The replay of the frames up to the start is the reference's own track: a fresh
        // tracker on the same frames is deterministic, so the comparison is fair.
        assert_eq!(s.replay_diff_mm, 0.0, "start {}", s.start);
        assert_eq!(s.errors_mm.len(), 6);
    }
    assert_eq!(c.skipped, 0);

    // Nothing moved: every start is back on the first frame (it only loses its momentum).
    let still = run(
        PerturbSpec {
            translation_mm: 0.0,
            rotation_deg: 0.0,
            ..spec
        },
        false,
    );
    let c0 = still.convergence.as_ref().unwrap();
    assert_eq!(c0.max(), Some(1), "{:?}", c0.starts);
    assert_eq!(c0.within(3), Some(1.0));

    // One step a frame and no recovery: the move must show, and take frames to undo.
    let slow = run(spec, true);
    let c1 = slow.convergence.as_ref().unwrap();
    for s in &c1.starts {
        eprintln!(
            "one step, start {}: {:?} frames, errors {:.1?} against {:.1?}",
            s.start, s.frames_to_converge, s.errors_mm, s.reference_mm
        );
    }
    assert!(c1.max() > Some(1), "{:?}", c1.starts);

    // Synthetic frames all have label images: the split covers every joint of every frame.
    let split = moved.split.expect("label images");
    assert_eq!(split.frames, 36);
    assert_eq!(split.joints_seen + split.joints_hidden, 36 * 16);
    let mean = moved.scored.summary.mean_error_mm;
    let n = 36.0 * 16.0;
    let recombined = (split.mean_seen_mm.unwrap_or(0.0) * split.joints_seen as f64
        + split.mean_hidden_mm.unwrap_or(0.0) * split.joints_hidden as f64)
        / n;
    assert!((recombined - mean).abs() < 1e-6, "{recombined} vs {mean}");
    // The fit ran on every frame and the refined fit reports its steps.
    assert!(moved.stats.steps_mean().is_some_and(|s| s >= 1.0));
    assert!(moved.stats.fit_ms_quantile(0.95) >= moved.stats.fit_ms_quantile(0.5));
}
