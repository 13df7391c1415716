//! The tracker under faults ([`handpose_synth::faults`]): each faulty sequence is tracked by a
//! fresh tracker, its twin by another, and the faulty track's error after the fault is set
//! against the twin's on the same frames.

use crate::Result;
use crate::fit_figures::{CONVERGED_RATIO, CONVERGED_SLACK_MM};
use crate::perturb::frame_error;
use crate::run::{TrackerSetup, track_frame};
use crate::spec::icvl_like_poses;
use handpose_synth::dataset::SynthParams;
use handpose_synth::dataset::ValidSynthParams;
use handpose_synth::faults::Fault;
use handpose_synth::faults::{FaultSpec, FaultySequence};
use handpose_track::{Method, Status, TrackerParams};

/// What one faulty sequence did to the tracker.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultOutcome {
    /// The fault.
    pub spec: FaultSpec,
    /// Frames without the hand in view.
    pub absent: usize,
    /// Of those, frames the tracker reported a hand in (should be 0).
    pub absent_but_found: usize,
    /// Frames of a lasting fault with the hand in view (the holes' frames): before
    /// [`FaultSpec::recovery_start`], from the fault's first frame.
    pub during: usize,
    /// Of those, frames the tracker reported no hand in.
    pub during_no_hand: usize,
    /// Their mean error (mm); `None` without such frames.
    pub during_error_mm: Option<f64>,
    /// Frames from [`FaultSpec::recovery_start`] to the first with a hand found and a mean
    /// error within `CONVERGED_RATIO` × the twin's + `CONVERGED_SLACK_MM` (1: that very
    /// frame); `None` if no frame of the sequence is.
    pub frames_to_reacquire: Option<usize>,
    /// Mean error (mm) over the frames from re-acquisition (from
    /// [`FaultSpec::recovery_start`] if none) to the end ...
    pub error_after_mm: f64,
    /// ... and the twin's over the same frames.
    pub twin_after_mm: f64,
    /// Every faulty frame's mean joint error (mm) and status.
    pub errors_mm: Vec<f64>,
    /// The statuses.
    pub statuses: Vec<Status>,
}

fn xyz(
    uvd: &[nalgebra::Point3<f32>],
    k: &handpose_depth::Intrinsics,
) -> Vec<nalgebra::Point3<f32>> {
    uvd.iter().map(|p| k.uvd_to_xyz(p)).collect()
}

/// The first faulty frame of [`standard_faults`]: the faults meet a settled tracker, after the
/// refined fit's searches of a new hand (its size, two rounds of 20 frames, then its digits'
/// lengths, two rounds of 10; [`searches_frames`]) and ten frames more.
pub const FAULT_AT: usize = 70;
/// Frames of each faulty sequence of [`standard_faults`]: 30 after the fault.
pub const FAULT_FRAMES: usize = 100;

/// Frames the refined fit of `params` spends searching a new hand's size and digit lengths
/// before it tracks with one model.
pub fn searches_frames(params: &TrackerParams) -> usize {
    let size_rounds = if params.size_fine_step > 0.0 { 2 } else { 1 };
    let size = if params.estimate_scale {
        size_rounds * params.size_search_frames
    } else {
        0
    };
    size + params.digit_search_frames * params.digit_steps.len()
}

/// The faults issue 16 names, each at [`FAULT_AT`] in a sequence of [`FAULT_FRAMES`]: the hand
/// out of view for 10 frames (a third of a second); a second hand 150 mm nearer and 120 mm to
/// the side; a 90° turn about the optical axis; 15 frames (half a second) dropped; holes over
/// half the hand for 10 frames.
pub fn standard_faults() -> Vec<FaultSpec> {
    [
        Fault::Leaves { frames: 10 },
        Fault::NearerHand {
            nearer_mm: 150.0,
            side_mm: 120.0,
        },
        Fault::Turn { degrees: 90.0 },
        Fault::Dropped { frames: 15 },
        Fault::Holes {
            frames: 10,
            fraction: 0.5,
        },
    ]
    .into_iter()
    .map(|fault| FaultSpec {
        fault,
        at: FAULT_AT,
        frames: FAULT_FRAMES,
    })
    .collect()
}

/// The synthetic sequences the faults are put into: ICVL-like poses, noise and background on
/// (as the CI regression's test sequences), long enough for every fault of `specs`.
pub fn fault_config(seed: u64, sequences: usize, specs: &[FaultSpec]) -> Result<ValidSynthParams> {
    let frames = specs
        .iter()
        .map(FaultSpec::source_frames)
        .max()
        .unwrap_or(1);
    let mut p = SynthParams::icvl(seed, sequences, frames);
    p.pose = icvl_like_poses();
    Ok(p.check()?)
}

/// Tracks sequence `index` of `config` with `spec`'s fault, and its twin.
pub fn run_fault(
    setup: &TrackerSetup,
    method: Method,
    config: &ValidSynthParams,
    index: usize,
    spec: FaultSpec,
) -> Result<FaultOutcome> {
    let k = config.params().intrinsics;
    let mut seq = FaultySequence::new(config, index, spec)?;
    let mut twin_errors = Vec::with_capacity(seq.twin_frames());
    let mut tracker = setup.tracker(method)?;
    for i in 0..seq.twin_frames() {
        let f = seq.twin(i);
        let hand = track_frame(&mut tracker, setup.oracle, &f)?;
        twin_errors.push(frame_error(&hand, &xyz(&f.joints_uvd, &k), &k));
    }
    let mut tracker = setup.tracker(method)?;
    let (mut errors, mut statuses, mut reference) = (Vec::new(), Vec::new(), Vec::new());
    let (mut absent, mut absent_but_found) = (0, 0);
    let mut hidden = Vec::with_capacity(spec.frames);
    for i in 0..spec.frames {
        let f = seq.frame(i);
        let hand = track_frame(&mut tracker, setup.oracle, &f.frame)?;
        hidden.push(!f.hand_in_view);
        if !f.hand_in_view {
            absent += 1;
            absent_but_found += usize::from(hand.status != Status::NoHand);
        }
        errors.push(frame_error(&hand, &xyz(&f.frame.joints_uvd, &k), &k));
        statuses.push(hand.status);
        reference.push(twin_errors[seq.source(i)]);
    }
    let start = spec.recovery_start();
    let during: Vec<usize> = (spec.at..start).filter(|&i| !hidden[i]).collect();
    let back = (start..spec.frames).find(|&i| {
        statuses[i] != Status::NoHand
            && errors[i] <= CONVERGED_RATIO * reference[i] + CONVERGED_SLACK_MM
    });
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let from = back.unwrap_or(start);
    Ok(FaultOutcome {
        spec,
        absent,
        absent_but_found,
        during: during.len(),
        during_no_hand: during
            .iter()
            .filter(|&&i| statuses[i] == Status::NoHand)
            .count(),
        during_error_mm: (!during.is_empty())
            .then(|| during.iter().map(|&i| errors[i]).sum::<f64>() / during.len() as f64),
        frames_to_reacquire: back.map(|b| b - start + 1),
        error_after_mm: mean(&errors[from..]),
        twin_after_mm: mean(&reference[from..]),
        errors_mm: errors,
        statuses,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_faults_meet_a_tracker_done_searching() {
        let searching = searches_frames(&TrackerParams::default());
        assert!(FAULT_AT >= searching + 10, "{FAULT_AT} < {searching} + 10");
    }

    #[test]
    fn searches_count_each_round() {
        let mut p = TrackerParams {
            size_search_frames: 20,
            size_fine_step: 0.04,
            digit_search_frames: 10,
            digit_steps: vec![0.06, 0.03],
            ..TrackerParams::default()
        };
        assert_eq!(searches_frames(&p), 2 * 20 + 2 * 10);
        p.size_fine_step = 0.0;
        assert_eq!(searches_frames(&p), 20 + 2 * 10);
        p.estimate_scale = false;
        assert_eq!(searches_frames(&p), 2 * 10);
    }
}
