//! Frames to converge from a perturbed start: at start frames spread through a sequence, the
//! tracker's own state is moved off the hand ([`handpose_track::Tracker::perturb`]) and tracked on, each
//! frame's error set against an unperturbed track of the same frames.
//!
//! The tracker cannot be cloned (the rigid-body world holds rapier's pipeline), so each start
//! replays the sequence from its first frame with a fresh tracker; the unperturbed reference
//! is one more fresh tracker over the whole sequence, so that the two differ only by the
//! perturbation (the run's own tracker keeps its hand-size estimate across sequences).

use crate::fit_figures::{CONVERGED_RATIO, CONVERGED_SLACK_MM, frames_to_converge, quantile};
use crate::run::{TestFrame, TrackerSetup, track_frame};
use crate::{Error, Result};
use handpose_depth::Intrinsics;
use handpose_track::{Method, TrackedHand};
use nalgebra::{Point3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Where and how much to perturb.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerturbSpec {
    /// The first start frame of each sequence (0-based; the track settles before it).
    pub first: usize,
    /// Frames between start frames.
    pub every: usize,
    /// Frames tracked after each perturbation.
    pub frames: usize,
    /// How far the palm is moved (mm), in a random direction.
    pub translation_mm: f32,
    /// How far the hand is turned about its palm (degrees), about a random axis.
    pub rotation_deg: f32,
    /// Seed of the directions and axes (each start draws its own from it).
    pub seed: u64,
}

impl Default for PerturbSpec {
    /// Every 25th frame from frame 10, 30 mm and 20°, 10 frames after each.
    fn default() -> PerturbSpec {
        PerturbSpec {
            first: 10,
            every: 25,
            frames: 10,
            translation_mm: 30.0,
            rotation_deg: 20.0,
            seed: 12,
        }
    }
}

impl PerturbSpec {
    /// The start frames of a sequence of `len` frames: those with all of their `frames`
    /// frames after them inside the sequence.
    pub fn starts(&self, len: usize) -> Vec<usize> {
        let every = self.every.max(1);
        (self.first..)
            .step_by(every)
            .take_while(|k| k + self.frames < len)
            .collect()
    }

    /// The move of start `start` of sequence `sequence`: a direction and an axis drawn
    /// uniformly on the sphere, from a generator seeded by the spec's seed and the start.
    pub fn motion(&self, sequence: usize, start: usize) -> (Vector3<f32>, UnitQuaternion<f32>) {
        let mut rng = Pcg64::seed_from_u64(
            self.seed ^ ((sequence as u64) << 32) ^ (start as u64).wrapping_mul(0x9e37_79b9),
        );
        let mut unit = || {
            let z: f32 = rng.random_range(-1.0..1.0);
            let phi: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let r = (1.0 - z * z).max(0.0).sqrt();
            Unit::new_normalize(Vector3::new(r * phi.cos(), r * phi.sin(), z))
        };
        let t = unit().into_inner() * self.translation_mm;
        let axis = unit();
        (
            t,
            UnitQuaternion::from_axis_angle(&axis, self.rotation_deg.to_radians()),
        )
    }
}

/// One perturbed start.
#[derive(Clone, Debug, PartialEq)]
pub struct StartOutcome {
    /// The sequence (in the run's order) and the frame perturbed after.
    pub sequence: usize,
    /// The frame after which the pose was moved (0-based in its sequence).
    pub start: usize,
    /// Frames until the error came back ([`frames_to_converge`]); `None` if it did not
    /// within the spec's frames.
    pub frames_to_converge: Option<usize>,
    /// The perturbed track's mean error on each frame after the start (mm).
    pub errors_mm: Vec<f64>,
    /// The unperturbed track's on the same frames (mm).
    pub reference_mm: Vec<f64>,
    /// How far the replayed track was from the reference on the start frame, before the move
    /// (mm; 0 when tracking is deterministic, as it should be).
    pub replay_diff_mm: f64,
}

/// Every start of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Convergence {
    /// The spec's frames after each start (what an unconverged start counts as, plus one).
    pub frames: usize,
    /// Each start, in order.
    pub starts: Vec<StartOutcome>,
    /// Starts skipped because the tracker had no track to move there (no hand).
    pub skipped: usize,
}

impl Convergence {
    /// Frames to converge of each start, an unconverged one counting as the spec's frames + 1.
    fn counts(&self) -> Vec<f64> {
        self.starts
            .iter()
            .map(|s| s.frames_to_converge.unwrap_or(self.frames + 1) as f64)
            .collect()
    }

    /// The median frames to converge (unconverged starts count as frames + 1).
    pub fn median(&self) -> Option<f64> {
        quantile(&self.counts(), 0.5)
    }

    /// The most frames to converge (frames + 1 if a start did not).
    pub fn max(&self) -> Option<usize> {
        self.counts().iter().map(|&c| c as usize).max()
    }

    /// The fraction of starts back within `n` frames.
    pub fn within(&self, n: usize) -> Option<f64> {
        let hits = self
            .starts
            .iter()
            .filter(|s| s.frames_to_converge.is_some_and(|f| f <= n))
            .count();
        (!self.starts.is_empty()).then(|| hits as f64 / self.starts.len() as f64)
    }

    /// Starts that did not come back within the spec's frames.
    pub fn not_converged(&self) -> usize {
        self.starts
            .iter()
            .filter(|s| s.frames_to_converge.is_none())
            .count()
    }

    /// The largest replay difference (mm): above 0, the tracker is not deterministic and the
    /// comparison carries that noise.
    pub fn replay_diff_max_mm(&self) -> f64 {
        self.starts
            .iter()
            .map(|s| s.replay_diff_mm)
            .fold(0.0, f64::max)
    }
}

/// Mean distance (mm) of a hand's joints from the truth, as the scoring measures it: the
/// `(u, v, d)` joints back-projected with `intrinsics`.
pub(crate) fn frame_error(
    hand: &TrackedHand,
    truth: &[Point3<f32>],
    intrinsics: &Intrinsics,
) -> f64 {
    let n = truth.len().min(hand.joints_uvd.len()).max(1);
    hand.joints_uvd
        .iter()
        .zip(truth)
        .map(|(p, t)| f64::from((intrinsics.uvd_to_xyz(p) - t).norm()))
        .sum::<f64>()
        / n as f64
}

/// Runs the perturbed starts of one sequence (`frames`, with `truth` one entry per frame) and
/// appends them to `out`.
#[allow(clippy::too_many_arguments)]
pub fn perturb_sequence<F: TestFrame>(
    setup: &TrackerSetup,
    method: Method,
    spec: &PerturbSpec,
    sequence: usize,
    frames: &[F],
    truth: &[Vec<Point3<f32>>],
    intrinsics: &Intrinsics,
    out: &mut Convergence,
) -> Result<()> {
    if truth.len() != frames.len() {
        return Err(Error::TruthFrames {
            truth: truth.len(),
            frames: frames.len(),
        });
    }
    out.frames = spec.frames;
    let starts = spec.starts(frames.len());
    if starts.is_empty() {
        return Ok(());
    }
    let mut reference = Vec::with_capacity(frames.len());
    let mut tracker = setup.tracker(method)?;
    for (f, t) in frames.iter().zip(truth) {
        let hand = track_frame(&mut tracker, setup.oracle, f)?;
        reference.push(frame_error(&hand, t, intrinsics));
    }
    for k in starts {
        let mut tracker = setup.tracker(method)?;
        let mut at_start = 0.0;
        for (f, t) in frames[..=k].iter().zip(truth) {
            at_start = frame_error(&track_frame(&mut tracker, setup.oracle, f)?, t, intrinsics);
        }
        let (shift, turn) = spec.motion(sequence, k);
        if !tracker.perturb(shift, turn) {
            out.skipped += 1;
            continue;
        }
        let after = k + 1..k + 1 + spec.frames;
        let mut errors = Vec::with_capacity(spec.frames);
        for (f, t) in frames[after.clone()].iter().zip(&truth[after.clone()]) {
            errors.push(frame_error(
                &track_frame(&mut tracker, setup.oracle, f)?,
                t,
                intrinsics,
            ));
        }
        let reference_mm = reference[after].to_vec();
        out.starts.push(StartOutcome {
            sequence,
            start: k,
            frames_to_converge: frames_to_converge(
                &errors,
                &reference_mm,
                CONVERGED_RATIO,
                CONVERGED_SLACK_MM,
            ),
            errors_mm: errors,
            reference_mm,
            replay_diff_mm: (at_start - reference[k]).abs(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_leave_room_for_the_frames_after_them() {
        let spec = PerturbSpec::default();
        assert_eq!(spec.starts(150), [10, 35, 60, 85, 110, 135]);
        assert_eq!(spec.starts(145), [10, 35, 60, 85, 110]);
        assert!(spec.starts(20).is_empty());
    }

    #[test]
    fn motions_are_seeded_and_of_the_asked_size() {
        let spec = PerturbSpec::default();
        let (t, r) = spec.motion(1, 35);
        assert!((t.norm() - 30.0).abs() < 1e-3);
        assert!((r.angle().to_degrees() - 20.0).abs() < 1e-3);
        assert_eq!(spec.motion(1, 35), (t, r));
        assert_ne!(spec.motion(1, 60).0, t);
        assert_ne!(spec.motion(2, 35).0, t);
    }

    #[test]
    fn convergence_figures_count_unconverged_starts_as_beyond_the_frames() {
        let start = |f: Option<usize>| StartOutcome {
            sequence: 0,
            start: 10,
            frames_to_converge: f,
            errors_mm: Vec::new(),
            reference_mm: Vec::new(),
            replay_diff_mm: 0.0,
        };
        let c = Convergence {
            frames: 10,
            starts: vec![start(Some(1)), start(Some(2)), start(Some(5)), start(None)],
            skipped: 0,
        };
        assert_eq!(c.max(), Some(11));
        assert_eq!(c.median(), Some(5.0));
        assert_eq!(c.within(3), Some(0.5));
        assert_eq!(c.not_converged(), 1);
        assert_eq!(Convergence::default().within(3), None);
    }
}
