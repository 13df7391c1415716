//! The run-and-score loop: one method's tracker over test sequences, each frame tracked and
//! timed, the predictions scored against the ground truth on the benchmark's terms. The
//! synthetic experiments, `cargo xtask eval` and the `evaluate` example all run through
//! [`run_method`], so they count and score the same way.

use crate::fit_figures::{
    SEEN_MIN_PIXELS, SeenSplit, icvl_joint_bones, joints_seen, quantile, seen_split,
};
use crate::perturb::{Convergence, PerturbSpec, perturb_sequence};
use crate::{Confusion, Error, MaskRecall, Result};
use handpose_depth::{Dataset, DepthFrame, Intrinsics, JointFrame, LabelImage, LabelledFrame};
use handpose_eval::{FrameRange, JointFormat, JointSequence, Scored, score_sequences};
use handpose_forest::{ContextChain, Forest};
use handpose_model::{Bone, HandModel};
use handpose_synth::dataset::SynthFrame;
use handpose_track::{Method, Status, TrackedHand, Tracker, TrackerParams};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A frame to track: its depth and, where the source has them, its per-pixel labels.
pub trait TestFrame {
    /// The depth frame.
    fn depth(&self) -> &DepthFrame;
    /// The per-pixel bone labels, if known.
    fn labels(&self) -> Option<&LabelImage>;
}

impl TestFrame for SynthFrame {
    fn depth(&self) -> &DepthFrame {
        &self.depth
    }
    fn labels(&self) -> Option<&LabelImage> {
        Some(&self.labels)
    }
}

impl TestFrame for LabelledFrame {
    fn depth(&self) -> &DepthFrame {
        &self.frame
    }
    fn labels(&self) -> Option<&LabelImage> {
        self.labels.as_ref()
    }
}

impl<T: TestFrame> TestFrame for &T {
    fn depth(&self) -> &DepthFrame {
        (*self).depth()
    }
    fn labels(&self) -> Option<&LabelImage> {
        (*self).labels()
    }
}

/// What every run is made from besides the method: the forest, the model and the tracker's
/// settings (the method in them is replaced by each run's).
#[derive(Clone)]
pub struct TrackerSetup {
    /// The forest.
    pub forest: Arc<Forest>,
    /// The hand model the tracker starts from.
    pub model: HandModel,
    /// The tracker's settings.
    pub params: TrackerParams,
    /// Label the voxels from each frame's own label image instead of the forest (a perfect
    /// forest): measures the fit alone.
    pub oracle: bool,
    /// Also measure frames to converge from perturbed starts ([`crate::perturb`]).
    pub perturb: Option<PerturbSpec>,
    /// Auto-context stages that relabel the forest's voxels in turn (none: the forest's
    /// labels).
    pub context: Option<Arc<ContextChain>>,
}

impl TrackerSetup {
    /// The mean hand and the default settings with `forest`.
    pub fn new(forest: impl Into<Arc<Forest>>) -> TrackerSetup {
        TrackerSetup {
            forest: forest.into(),
            model: HandModel::mean(),
            params: TrackerParams::default(),
            oracle: false,
            perturb: None,
            context: None,
        }
    }

    /// A fresh tracker running `method`.
    pub fn tracker(&self, method: Method) -> Result<Tracker> {
        let params = self.params.clone().with_method(method).check()?;
        let mut tracker = Tracker::new(self.forest.clone(), self.model.clone(), params)?;
        tracker.set_context(self.context.clone());
        Ok(tracker)
    }
}

/// Tracks one frame the way `method` asks. Methods that need more than the depth (given
/// labels, say) take it from the frame here.
pub(crate) fn track_frame<F: TestFrame>(
    tracker: &mut Tracker,
    oracle: bool,
    frame: &F,
) -> Result<TrackedHand> {
    if oracle {
        let labels = frame.labels().ok_or(Error::NoLabels)?;
        return Ok(tracker.track_labelled(frame.depth(), labels)?);
    }
    Ok(tracker.track(frame.depth())?)
}

/// Per-frame accounting of a tracker run: time in `track` alone, time per stage, frames without
/// a hand, (re-)initialisations, and the fit's time and steps on each frame it ran. Shared by
/// [`run_method`], `cargo xtask bench` and the examples.
#[derive(Clone, Debug, Default)]
pub struct RunStats {
    frames: usize,
    tracking: Duration,
    stage: [Duration; 3],
    no_hand: usize,
    initialisations: usize,
    /// Initialisations after the sequence's first frame with a hand (see
    /// [`reinitialisations`](Self::reinitialisations)).
    reinitialisations: usize,
    /// Whether a frame of the current sequence has had a hand.
    had_hand: bool,
    /// The fit's time (ms) on each frame with a hand.
    fit_ms: Vec<f64>,
    steps: usize,
}

impl RunStats {
    /// Counts one frame whose `track` call took `elapsed` and returned `hand`.
    pub fn add(&mut self, elapsed: Duration, hand: &TrackedHand) {
        self.frames += 1;
        self.tracking += elapsed;
        self.stage[0] += hand.timings.segmentation;
        self.stage[1] += hand.timings.forest;
        self.stage[2] += hand.timings.fit;
        self.count_status(hand.status);
        // A frame without a hand runs no fit: its zero would pull the figures down.
        if hand.status != Status::NoHand {
            self.fit_ms.push(hand.timings.fit.as_secs_f64() * 1e3);
            self.steps += hand.steps;
        }
    }

    /// Starts a new sequence (the tracker was reset): its first initialisation is not a
    /// re-initialisation.
    pub fn start_sequence(&mut self) {
        self.had_hand = false;
    }

    fn count_status(&mut self, status: Status) {
        match status {
            Status::NoHand => self.no_hand += 1,
            Status::Initialised | Status::Recovered => {
                self.initialisations += 1;
                if self.had_hand {
                    self.reinitialisations += 1;
                }
            }
            Status::Tracked => {}
        }
        if status != Status::NoHand {
            self.had_hand = true;
        }
    }

    /// Frames counted.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Frames per second of `track` alone.
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.tracking.as_secs_f64().max(1e-9)
    }

    /// Mean milliseconds per frame in `track`.
    pub fn ms_per_frame(&self) -> f64 {
        self.tracking.as_secs_f64() * 1e3 / self.frames.max(1) as f64
    }

    /// Mean milliseconds per frame of segmentation + voxels, forest, and fit.
    pub fn ms_per_stage(&self) -> [f64; 3] {
        let n = self.frames.max(1) as f64;
        self.stage.map(|d| d.as_secs_f64() * 1e3 / n)
    }

    /// Frames in which the tracker found no hand.
    pub fn no_hand_frames(&self) -> usize {
        self.no_hand
    }

    /// Frames (re-)initialised from the forest.
    pub fn initialisations(&self) -> usize {
        self.initialisations
    }

    /// (Re-)initialisations per 100 frames.
    pub fn inits_per_100(&self) -> f64 {
        100.0 * self.initialisations as f64 / self.frames.max(1) as f64
    }

    /// Frames initialised again after an earlier frame of the same sequence had a hand: the
    /// track given up for a fresh start (a recovery that won, or a new start after the hand
    /// was lost). A sequence's first initialisation is not one; sequences are told apart by
    /// [`start_sequence`](Self::start_sequence).
    pub fn reinitialisations(&self) -> usize {
        self.reinitialisations
    }

    /// Re-initialisations per 100 frames.
    pub fn reinits_per_100(&self) -> f64 {
        100.0 * self.reinitialisations as f64 / self.frames.max(1) as f64
    }

    /// The fit's time (ms) at quantile `q` (0.5 the median) over the frames with a hand;
    /// `None` without one.
    pub fn fit_ms_quantile(&self, q: f64) -> Option<f64> {
        quantile(&self.fit_ms, q)
    }

    /// Mean fit steps (simulation steps, or the refinement's Gauss–Newton steps) per frame
    /// with a hand; `None` without one.
    pub fn steps_mean(&self) -> Option<f64> {
        let n = self.fit_ms.len();
        (n > 0).then(|| self.steps as f64 / n as f64)
    }
}

/// One method's run over test sequences: its named predictions, their score and what the
/// tracker did.
#[derive(Clone, Debug)]
pub struct MethodRun {
    /// The estimator.
    pub method: Method,
    /// The joints per frame as `(u, v, d)`, named as the ground truth names its frames.
    pub predictions: Vec<JointFrame>,
    /// The benchmark's figures (summary, per-joint errors), named after the method.
    pub scored: Scored,
    /// Per-frame accounting (times, no-hand frames, initialisations).
    pub stats: RunStats,
    /// The hand scale the tracker settled on.
    pub final_scale: f32,
    /// The digits' length factors found at the end (thumb first; see
    /// [`Tracker::digit_lengths`](handpose_track::Tracker::digit_lengths)).
    pub final_digit_lengths: [f32; 5],
    /// The errors split by whether the joint's bone is seen, over the frames with a label
    /// image; `None` when none has one.
    pub split: Option<SeenSplit>,
    /// Frames to converge from perturbed starts, when the setup asks for them.
    pub convergence: Option<Convergence>,
    /// The tracker's per-voxel labels against the frames' label images (the bones and a
    /// "not hand" class); `None` for oracle runs and when no frame has a label image.
    pub voxel_labels: Option<Confusion>,
    /// How much of each frame's labelled hand the segmentation kept; `None` when no frame
    /// has a label image.
    pub mask_recall: Option<MaskRecall>,
}

/// Runs a fresh tracker with `method` over each sequence in turn (reset between sequences, so
/// each starts from the forest), calling `each` after every frame, then scores all the frames
/// together against `truth` (one entry per frame, in order) on `dataset`'s terms.
pub fn run_method<F, S>(
    setup: &TrackerSetup,
    method: Method,
    sequences: impl IntoIterator<Item = S>,
    truth: &JointSequence,
    dataset: Dataset,
    intrinsics: &Intrinsics,
    each: &mut dyn FnMut(&F, &TrackedHand, &Tracker) -> Result<()>,
) -> Result<MethodRun>
where
    F: TestFrame,
    S: IntoIterator<Item = Result<F>>,
{
    let mut tracker = setup.tracker(method)?;
    let mut predictions = Vec::with_capacity(truth.len());
    let mut stats = RunStats::default();
    let bones = icvl_joint_bones(tracker.model());
    let mut seen = Vec::with_capacity(truth.len());
    let mut convergence = setup.perturb.map(|_| Convergence::default());
    // The perturbed starts replay each sequence, so with them its frames are kept.
    let mut kept = Vec::new();
    let mut voxel_labels = Confusion::new(Bone::COUNT + 1);
    let mut mask_recall = MaskRecall::default();
    for (s, sequence) in sequences.into_iter().enumerate() {
        tracker.reset();
        stats.start_sequence();
        let first = predictions.len();
        for frame in sequence {
            let frame = frame?;
            let t = Instant::now();
            let hand = track_frame(&mut tracker, setup.oracle, &frame)?;
            stats.add(t.elapsed(), &hand);
            let name = truth.names.get(predictions.len()).cloned().flatten();
            predictions.push(JointFrame {
                name,
                joints: hand.joints_uvd.to_vec(),
            });
            seen.push(
                frame
                    .labels()
                    .map(|l| joints_seen(l, &bones, SEEN_MIN_PIXELS)),
            );
            if let Some(truth) = frame.labels() {
                let mask = (hand.status != Status::NoHand)
                    .then(|| tracker.last_masked())
                    .flatten();
                mask_recall.add(predictions.len() - 1, truth, frame.depth(), mask);
            }
            if !setup.oracle
                && hand.status != Status::NoHand
                && let Some(truth) = frame.labels()
            {
                voxel_labels.add_voxels(
                    tracker.last_points(),
                    tracker.last_labels(),
                    truth,
                    &frame.depth().intrinsics,
                );
            }
            each(&frame, &hand, &tracker)?;
            if convergence.is_some() {
                kept.push(frame);
            }
        }
        if let (Some(spec), Some(c)) = (&setup.perturb, &mut convergence) {
            let truth_frames =
                truth
                    .xyz
                    .get(first..first + kept.len())
                    .ok_or(Error::TruthFrames {
                        truth: truth.len(),
                        frames: first + kept.len(),
                    })?;
            perturb_sequence(setup, method, spec, s, &kept, truth_frames, intrinsics, c)?;
            kept.clear();
        }
    }
    let pred = JointSequence::from_frames(
        method.name(),
        predictions.clone(),
        intrinsics,
        JointFormat::Uvd,
    );
    let scored = score_sequences(dataset, truth, &pred, FrameRange::ALL, method.name())?;
    let split = seen_split(&scored.errors, &seen);
    Ok(MethodRun {
        method,
        predictions,
        scored,
        stats,
        final_scale: tracker.scale(),
        final_digit_lengths: tracker.digit_lengths(),
        split,
        convergence,
        voxel_labels: (voxel_labels.pixels() > 0).then_some(voxel_labels),
        mask_recall: (mask_recall.frames() > 0).then_some(mask_recall),
    })
}

/// The frames `range` of a labelled sequence, read one at a time as the run asks for them.
pub fn labelled_frames<'a>(
    load: impl Fn(usize) -> handpose_depth::Result<LabelledFrame> + 'a,
    range: std::ops::Range<usize>,
) -> impl Iterator<Item = Result<LabelledFrame>> + 'a {
    range.map(move |i| load(i).map_err(|source| Error::Frame { frame: i, source }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sequence's first initialisation is not a re-initialisation, a recovery and a new
    /// start after a lost hand are, and a new sequence starts the count afresh.
    #[test]
    fn only_initialisations_after_a_hand_count_as_re_initialisations() {
        let mut st = RunStats::default();
        use Status::*;
        for s in [
            NoHand,
            Initialised,
            Tracked,
            Recovered,
            Tracked,
            NoHand,
            Initialised,
        ] {
            st.count_status(s);
        }
        assert_eq!((st.initialisations(), st.reinitialisations()), (3, 2));
        st.start_sequence();
        st.count_status(Initialised);
        st.count_status(Tracked);
        assert_eq!((st.initialisations(), st.reinitialisations()), (4, 2));
        assert_eq!(st.no_hand_frames(), 2);
    }
}
