//! The run-and-score loop: one method's tracker over test sequences, each frame tracked and
//! timed, the predictions scored against the ground truth on the benchmark's terms. The
//! synthetic experiments, `cargo xtask eval` and the `evaluate` example all run through
//! [`run_method`], so they count and score the same way.

use crate::{Error, Result};
use handpose_depth::{Dataset, DepthFrame, Intrinsics, JointFrame, LabelImage, LabelledFrame};
use handpose_eval::{FrameRange, JointFormat, JointSequence, Scored, score_sequences};
use handpose_forest::Forest;
use handpose_model::HandModel;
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
}

impl TrackerSetup {
    /// The mean hand and the default settings with `forest`.
    pub fn new(forest: impl Into<Arc<Forest>>) -> TrackerSetup {
        TrackerSetup {
            forest: forest.into(),
            model: HandModel::mean(),
            params: TrackerParams::default(),
            oracle: false,
        }
    }

    /// A fresh tracker running `method`.
    pub fn tracker(&self, method: Method) -> Result<Tracker> {
        let params = self.params.clone().with_method(method).check()?;
        Ok(Tracker::new(
            self.forest.clone(),
            self.model.clone(),
            params,
        )?)
    }
}

/// Tracks one frame the way `method` asks. Methods that need more than the depth (given
/// labels, say) take it from the frame here.
fn track_frame<F: TestFrame>(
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
/// a hand, and (re-)initialisations. Shared by [`run_method`], `cargo xtask bench` and the examples.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunStats {
    frames: usize,
    tracking: Duration,
    stage: [Duration; 3],
    no_hand: usize,
    initialisations: usize,
}

impl RunStats {
    /// Counts one frame whose `track` call took `elapsed` and returned `hand`.
    pub fn add(&mut self, elapsed: Duration, hand: &TrackedHand) {
        self.frames += 1;
        self.tracking += elapsed;
        self.stage[0] += hand.timings.segmentation;
        self.stage[1] += hand.timings.forest;
        self.stage[2] += hand.timings.fit;
        match hand.status {
            Status::NoHand => self.no_hand += 1,
            Status::Initialised | Status::Recovered => self.initialisations += 1,
            Status::Tracked => {}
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
    for sequence in sequences {
        tracker.reset();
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
            each(&frame, &hand, &tracker)?;
        }
    }
    let pred = JointSequence::from_frames(
        method.name(),
        predictions.clone(),
        intrinsics,
        JointFormat::Uvd,
    );
    let scored = score_sequences(dataset, truth, &pred, FrameRange::ALL, method.name())?;
    Ok(MethodRun {
        method,
        predictions,
        scored,
        stats,
        final_scale: tracker.scale(),
    })
}

/// The frames `range` of a labelled sequence, read one at a time as the run asks for them.
pub fn labelled_frames<'a>(
    load: impl Fn(usize) -> handpose_depth::Result<LabelledFrame> + 'a,
    range: std::ops::Range<usize>,
) -> impl Iterator<Item = Result<LabelledFrame>> + 'a {
    range.map(move |i| load(i).map_err(|source| Error::Frame { frame: i, source }))
}
