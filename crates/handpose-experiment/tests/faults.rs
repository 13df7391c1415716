//! The tracker under faults (issue 16, item 3), short: one sequence per fault with the
//! renderer's labels (an oracle, so that the segmentation and the fit are tested, not the
//! forest). The bounds are `cargo xtask faults --method oracle --sequences 10` figures
//! (docs/reliability.md) with a margin; each test prints its own run's figures. One test a
//! fault, so that the harness runs them side by side.

use handpose_experiment::TrackerSetup;
use handpose_experiment::faults::{FaultOutcome, fault_config, run_fault, standard_faults};
use handpose_synth::faults::Fault;
use handpose_track::{Method, Status};
use std::sync::LazyLock;

static SETUP: LazyLock<TrackerSetup> = LazyLock::new(|| {
    // The forest is never asked (oracle labels); the setup needs one all the same.
    let forest = handpose_experiment::tiny_forest().unwrap();
    TrackerSetup {
        oracle: true,
        ..TrackerSetup::new(forest)
    }
});

/// Sequence 0 (seed 30 000, as the doc's tables) with the standard fault that `pick` selects.
fn outcome(pick: fn(&Fault) -> bool) -> FaultOutcome {
    let specs = standard_faults();
    let config = fault_config(30_000, 1, &specs).unwrap();
    let spec = specs.into_iter().find(|s| pick(&s.fault)).unwrap();
    let o = run_fault(&SETUP, Method::Refined, &config, 0, spec).unwrap();
    eprintln!(
        "{}: {} of {} absent frames found, {} of {} frames during it without a hand ({:.1?} mm), back after {:?} frames, {:.2} mm after (twin {:.2})",
        spec.fault.name(),
        o.absent_but_found,
        o.absent,
        o.during_no_hand,
        o.during,
        o.during_error_mm,
        o.frames_to_reacquire,
        o.error_after_mm,
        o.twin_after_mm
    );
    o
}

/// After recovery, as good as the twin that never met the fault (measured on this sequence:
/// from 0.24 mm better to the same; on average over the doc's 10, from 0.92 to 0.01 mm
/// better), with a margin.
fn as_good_as_the_twin(o: &FaultOutcome) {
    assert!(
        o.error_after_mm <= 1.2 * o.twin_after_mm + 1.0,
        "{:.2} mm after, the twin {:.2}",
        o.error_after_mm,
        o.twin_after_mm
    );
}

#[test]
fn no_hand_while_the_hand_is_away_and_back_within_5_frames_of_its_return() {
    let o = outcome(|f| matches!(f, Fault::Leaves { .. }));
    let (Fault::Leaves { frames }, at) = (o.spec.fault, o.spec.at) else {
        unreachable!()
    };
    assert_eq!(o.absent, frames);
    assert_eq!(o.absent_but_found, 0, "{:?}", o.statuses);
    let away = &o.statuses[at..at + frames];
    assert!(away.iter().all(|&s| s == Status::NoHand), "{away:?}");
    // The bound. Measured: 1 (the return frame itself) here; over the doc's 10
    // sequences a median of 1, but one takes 17.
    let back = o.frames_to_reacquire;
    assert!(back.is_some_and(|b| b <= 5), "{back:?}");
    as_good_as_the_twin(&o);
}

#[test]
fn back_within_5_frames_of_a_sudden_turn() {
    let o = outcome(|f| matches!(f, Fault::Turn { .. }));
    // Measured: 1 frame here and in each of the doc's 10 sequences.
    let back = o.frames_to_reacquire;
    assert!(back.is_some_and(|b| b <= 5), "{back:?}");
    as_good_as_the_twin(&o);
}

#[test]
fn back_within_5_frames_of_dropped_frames() {
    let o = outcome(|f| matches!(f, Fault::Dropped { .. }));
    // Measured: 1 frame here, at most 5 over the doc's 10 sequences.
    let back = o.frames_to_reacquire;
    assert!(back.is_some_and(|b| b <= 5), "{back:?}");
    as_good_as_the_twin(&o);
}

#[test]
fn back_within_6_frames_of_the_end_of_depth_holes() {
    let o = outcome(|f| matches!(f, Fault::Holes { .. }));
    // Ten frames with holes over half the hand: the track is poor through them (56 mm mean
    // error over the doc's 10 sequences, "no hand" on 14 of their 100 frames), not held here.
    assert_eq!(o.during, 10);
    // Counted from the first frame without holes; measured: 3 here; over the doc's 10 a median
    // of 1, at most 17.
    let back = o.frames_to_reacquire;
    assert!(back.is_some_and(|b| b <= 6), "{back:?}");
    as_good_as_the_twin(&o);
}

#[test]
fn a_second_hand_nearer_the_camera_is_run_but_not_held_to_a_bound() {
    // The tracker can follow the nearer hand (docs/reliability.md: 3 of the 10 sequences never
    // come back); the run must still finish and report every frame.
    let o = outcome(|f| matches!(f, Fault::NearerHand { .. }));
    assert_eq!(o.statuses.len(), o.spec.frames);
    assert!(o.errors_mm.iter().all(|e| e.is_finite()));
}
