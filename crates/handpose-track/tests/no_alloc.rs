//! "No allocation per frame in the hot loop": a counting allocator watches the whole
//! `Tracker::track` (segmentation, forest, fit) on frames it tracks, once the tracker is warm
//! (its buffers sized by earlier frames and the refined fit's size search over).

use handpose_depth::DepthFrame;
use handpose_forest::{Forest, ForestParams, TrainingSet};
use handpose_model::HandModel;
use handpose_synth::dataset::{FrameMaker, SceneParams, SynthParams, plan_sequence};
use handpose_testdata::alloc_count::{Counting, watched};
use handpose_track::{Method, Status, Tracker, TrackerParams};

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A rendered sequence (noise on, no background) and a small forest trained on it: the test
/// needs frames the tracker tracks, not a good forest.
fn sequence_and_forest(frames: usize) -> (Vec<DepthFrame>, Forest) {
    let mut p = SynthParams::icvl(31, 1, frames);
    p.scene = SceneParams::empty();
    let config = p.check().unwrap();
    let plan = plan_sequence(&config, 0).unwrap();
    let mut maker = FrameMaker::new(&config, &plan.model).unwrap();
    let rendered: Vec<_> = (0..frames).map(|f| maker.make(&plan, 0, f)).collect();
    let params = ForestParams {
        trees: 1,
        max_depth: 10,
        candidate_offsets: 40,
        thresholds: 8,
        pixels_per_image: 100,
        ..ForestParams::ci()
    }
    .with_seed(3)
    .check()
    .unwrap();
    let mut set = TrainingSet::new(&params);
    for f in rendered.iter().step_by(4) {
        set.push(&f.depth, &f.labels).unwrap();
    }
    let (forest, _) = Forest::train_set(&set, &|_| {}).unwrap();
    (rendered.into_iter().map(|f| f.depth).collect(), forest)
}

/// The refined fit (the default of `Pipeline` and `cargo xtask track`) with its recovery
/// attempts off: a tracked frame whose fit is poor tries a fresh start from the labels, and that
/// start allocates (measured: 9 allocations a frame, the three `Vec::with_capacity` per starting
/// shape in `handpose_fit::refine::placement::Placement::place`, which `Refiner::initialise`
/// runs for `Refiner::track`'s recovery).
///
/// The combined and model-only fits are not held to this: their rigid-body fit allocates
/// thousands of times a frame (measured on this sequence, warm, recovery on: a median of 18 000
/// a frame combined, 4 800 to 34 600 from the 10th to the 90th percentile; 3 700 model-only,
/// 2 500 to 12 000), nearly all inside parry3d 0.31's GJK / EPA (`closest_points` pushes onto
/// fresh `Vec`s) under `HandWorld::project` (`crates/handpose-fit/src/world.rs`,
/// `shapes[i].project_point`), which the point binding (`fit/bind.rs`) calls for every point
/// and body; a few more in rapier's `PhysicsPipeline::step`.
fn hot_loop_params() -> TrackerParams {
    let mut p = TrackerParams::default().with_method(Method::Refined);
    p.refine.recover_rms_mm = 1e4;
    p
}

#[test]
fn warm_tracker_does_not_allocate_on_tracked_frames() {
    let (frames, forest) = sequence_and_forest(100);
    let params = hot_loop_params().check().unwrap();
    let mut tracker = Tracker::new(forest, HandModel::mean(), params).unwrap();
    // Forward through the sequence, then back: the motion stays smooth at the turn, and on the
    // way back every buffer has already grown to each frame's hand (the size search, 40
    // frames, is over by then).
    for f in &frames {
        tracker.track(f).unwrap();
    }
    let mut tracked = 0;
    let mut allocating = Vec::new();
    for f in frames.iter().rev() {
        let (out, n) = watched(|| tracker.track(f).unwrap());
        if out.status == Status::Tracked {
            tracked += 1;
            if n > 0 {
                allocating.push((f.index, n));
            }
        }
    }
    eprintln!("{tracked} of {} frames tracked", frames.len());
    assert!(
        tracked >= 90,
        "only {tracked} of {} frames tracked",
        frames.len()
    );
    assert!(
        allocating.is_empty(),
        "tracked frames that allocated (frame, allocations): {allocating:?}"
    );
}
