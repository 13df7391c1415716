//! The auto-context stage on the `ci` experiment: trained on the `ci` forest's output on
//! frames the forest never saw, it labels the held-out test sequences' voxels better than the
//! forest alone.

use handpose_experiment::context_stage::train_synthetic_context;
use handpose_experiment::{Confusion, ExperimentSpec, TrackerSetup, synthetic_sequences};
use handpose_forest::{ContextChain, ContextParams};
use handpose_model::Bone;
use handpose_track::{Method, Status};
use std::sync::Arc;

fn voxel_labels(setup: &TrackerSetup, spec: &ExperimentSpec) -> Confusion {
    let mut c = Confusion::new(Bone::COUNT + 1);
    for seq in synthetic_sequences(&spec.test_config().unwrap()).unwrap() {
        let mut tracker = setup.tracker(Method::ForestOnly).unwrap();
        for f in &seq {
            let hand = tracker.track(&f.depth).unwrap();
            if hand.status != Status::NoHand {
                c.add_voxels(
                    tracker.last_points(),
                    tracker.last_labels(),
                    &f.labels,
                    &f.depth.intrinsics,
                );
            }
        }
    }
    c
}

/// Measured 2026-12-25 with `cargo test --release -p handpose-experiment --test
/// context_stage -- --nocapture` (deterministic): voxels right 40.9 -> 49.2 %, mean over
/// bones 24.0 -> 29.1 %, digit bones 20.3 -> 24.6 % over 674 129 voxels. Bounds: the stage's
/// figures 2 points below what it measured, and a gain of at least 2 points over the forest.
#[test]
fn the_stage_labels_held_out_voxels_better_than_the_forest_alone() {
    let spec = ExperimentSpec::ci();
    let mut setup = TrackerSetup::new(spec.train_forest().unwrap());
    // The stage's frames: the forest's kind of data, another seed.
    let mut synth = spec.train_config().unwrap().params().clone();
    synth.seed = spec.train_seed + 1000;
    synth.sequences = 16;
    synth.frames = 20;
    let params = ContextParams::default().check().unwrap();
    let stage =
        train_synthetic_context(&setup, &synth.check().unwrap(), &params, &mut |_, _| {}).unwrap();
    let before = voxel_labels(&setup, &spec);
    setup.context = Some(Arc::new(ContextChain::one(stage)));
    let after = voxel_labels(&setup, &spec);
    let bones = |c: &Confusion| c.mean_recall(0..Bone::COUNT).unwrap();
    let digits = |c: &Confusion| {
        c.mean_recall(Bone::ThumbMetacarpal.index()..Bone::COUNT)
            .unwrap()
    };
    eprintln!(
        "voxels right {:.3} -> {:.3}, mean over bones {:.3} -> {:.3}, digit bones {:.3} -> {:.3} ({} voxels)",
        before.overall(),
        after.overall(),
        bones(&before),
        bones(&after),
        digits(&before),
        digits(&after),
        after.pixels()
    );
    assert_eq!(before.pixels(), after.pixels(), "the same voxels");
    assert!(bones(&after) >= 0.271, "mean over bones");
    assert!(digits(&after) >= 0.226, "digit bones");
    assert!(bones(&after) >= bones(&before) + 0.02, "gain over bones");
    assert!(
        digits(&after) >= digits(&before) + 0.02,
        "gain over digit bones"
    );
}
