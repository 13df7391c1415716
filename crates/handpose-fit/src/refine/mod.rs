//! A joint-space refinement of the pose: articulated ICP solved by Levenberg–Marquardt.
//!
//! Beyond the paper, after htrack (Tagliasacchi et al. 2015) and Sridhar et al. 2015: the
//! pose is its ~29 free parameters (the palm's six, the wrist, the thumb, four per finger;
//! locked axes stay locked), the energy is
//!
//! - **data → model**: every labelled point against its bone's hull, point-to-plane, Huber
//!   robust (the forearm down-weighted, its cut end ignored; the forest's probability as a
//!   weight is an option, measured worse);
//! - **model → data**: samples on each bone kept inside the hand's silhouette and behind the
//!   observed surface ([`silhouette`]);
//! - **self-collision** (optional, off by default): neighbouring digits' bones kept out of
//!   each other ([`collision`]);
//! - **priors**: the previous frame's angles (hard for occluded bones), DIP–PIP coupling
//!   ([`priors`]); joint limits by clamping every step;
//!
//! and each frame runs a few Gauss–Newton steps with analytic Jacobians of the forward
//! kinematics ([`jacobian`]) from the previous frame's pose. Forward kinematics of the
//! parameters is the output, so the joints never pull apart.

pub mod bone_sums;
pub mod collision;
pub mod correspondence;
pub mod digit_search;
mod digit_trials;
pub mod dofs;
pub mod jacobian;
pub mod label_motion;
pub mod normal_equations;
mod params;
pub mod placement;
pub mod priors;
pub mod silhouette;
pub mod size_search;
pub mod surface;

use crate::{Error, Result};
use bone_sums::BoneSums;
use digit_trials::{TrialPoint, Trials};
use dofs::{DofLayout, MAX_DOFS, PoseParams};
use handpose_model::{Bone, Finger, HandModel, HandPose};
use jacobian::Kinematics;
use label_motion::label_motion;
use nalgebra::{Isometry3, Point3, Vector3};
use normal_equations::NormalEquations;
pub use params::{RefineParams, ValidRefineParams};
use placement::{Placement, ProbabilityWeight};
use silhouette::{SampleTerm, Silhouette};
use surface::{BoneSpheres, HullPlanes, Match};

/// One frame's observation: the labelled voxels and, for the model-to-data terms, the hand's
/// silhouette.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    /// Voxel centroids, camera frame (mm).
    pub points: &'a [Point3<f32>],
    /// Each point's bone (0..=16); anything else is ignored.
    pub labels: &'a [u8],
    /// Each point's confidence in its label (the forest's probability; 1 for given labels).
    pub weights: &'a [f32],
    /// Each point's runner-up bone (anything above 16 for none), or empty: the point is
    /// matched to whichever of its two bones is nearer, so that the geometry decides between
    /// neighbouring fingers the forest confuses.
    pub alternatives: &'a [u8],
    /// The hand's silhouette and masked depth, built once a frame
    /// ([`Silhouette::update`]) and shared by every solve on it (recoveries, the size
    /// search's candidates), if any.
    pub silhouette: Option<&'a Silhouette>,
}

/// What one frame's refinement did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefineReport {
    /// Gauss–Newton steps taken.
    pub steps: usize,
    /// The energy at the last linearisation.
    pub energy: f64,
    /// Root-mean-square point-to-surface distance of the labelled points (mm).
    pub data_rms_mm: f32,
    /// The energy of the data and model-to-data terms alone (no priors): what a fresh start
    /// and a tracked pose are compared on.
    pub fit_energy: f64,
    /// Labelled points in the data term of the last linearisation (each bone's subsample).
    pub points: usize,
    /// Whether the pose was found afresh (a first frame, or a recovery that won).
    pub initialised: bool,
    /// The share of `fit_energy` of each digit's bones (thumb first): what the digits'
    /// lengths are compared on ([`digit_search`]).
    pub digit_energy: [f64; Finger::ALL.len()],
}

/// A point's correspondence from the last search: its bone, and its foot and the normal
/// there in the bone's frame.
#[derive(Clone, Copy, Debug)]
struct Held {
    bone: u8,
    foot: Point3<f32>,
    normal: Vector3<f32>,
}

impl Held {
    /// No correspondence (the point was on an ignored face).
    const NONE: Held = Held {
        bone: u8::MAX,
        foot: Point3::new(0.0, 0.0, 0.0),
        normal: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// A linearisation kept: a step that makes things worse goes back to the pose it started
/// from, and that pose's normal equations are these, so they need not be built again.
#[derive(Clone, Debug)]
struct Kept {
    ne: NormalEquations,
    fit_energy: f64,
    bone_energy: [f64; Bone::COUNT],
    rms: f32,
    /// Whether its correspondences were searched at its pose: only then is it what
    /// linearising there again would give (held ones come from an earlier pose).
    searched: bool,
    /// The correspondences it was built with.
    held: Vec<Held>,
}

/// The refinement's state: the model, the current pose and the buffers of one frame.
#[derive(Clone, Debug)]
pub struct Refiner {
    model: HandModel,
    params: RefineParams,
    layout: DofLayout,
    planes: HullPlanes,
    /// The digit bones' capsules and the pairs of them that may collide.
    capsules: [Option<collision::Capsule>; Bone::COUNT],
    pairs: Vec<(usize, usize)>,
    samples: Vec<Vec<Point3<f32>>>,
    kin: Kinematics,
    ne: NormalEquations,
    /// The linearisation at the best pose of the current solve's steps.
    kept: Kept,
    placement: Placement,
    /// Each bone's labels' centroid and weight, for the initialisation's centroid term.
    targets: [Option<(Point3<f32>, f32)>; Bone::COUNT],
    /// The last frame's `targets`, for the shift of the labels between frames.
    last_targets: [Option<(Point3<f32>, f32)>; Bone::COUNT],
    /// Weight of the centroid term in the current step, and the distance it starts at.
    centroid_w: f32,
    centroid_slack: f32,
    /// Whether the current solve is an initialisation.
    initialising: bool,
    current: PoseParams,
    previous: Option<PoseParams>,
    /// The frame before `previous`, for the momentum.
    before: Option<PoseParams>,
    counts: [usize; Bone::COUNT],
    /// Each point's correspondence at the last search.
    held: Vec<Held>,
    /// Each matched point's distance from its bone at the last linearisation (mm), kept only
    /// when `recover_keep` needs them.
    residuals: Vec<f32>,
    /// Whether a poor tracked frame tries a fresh initialisation.
    recovering: bool,
    /// The data term's sums per bone.
    sums: BoneSums,
    /// The data terms' share of the energy at the last linearisation.
    fit_energy: f64,
    /// Each bone's share of `fit_energy`, doubled (`Σ w·e²`).
    bone_energy: [f64; Bone::COUNT],
    /// Running mean of the tracked frames' data RMS (mm), `None` until one is tracked.
    typical_rms: Option<f32>,
    /// Running mean of the well tracked frames' fit energy per labelled point, `None` until
    /// one is tracked.
    typical_fit: Option<f64>,
    /// Labelled points in the data term of the last linearisation.
    points: usize,
    /// Frames still to pass before a frame poor by its energy alone tries its recovery again,
    /// after one whose tries all lost.
    energy_wait: usize,
    /// Whether the last frame was tracked (not initialised) and fitted well: only then are
    /// its angles what `recover_replace` places afresh.
    fitted: bool,
    /// The energy of the pose the digits' trials start from, term by term.
    trials: Trials,
}

impl Refiner {
    /// A refiner for `model`, its pose the flat hand facing the camera 40 cm away.
    pub fn new(model: HandModel, params: ValidRefineParams) -> Result<Refiner> {
        let layout = DofLayout::new(&model);
        if layout.len() > MAX_DOFS {
            return Err(Error::Param {
                name: "model",
                message: format!("{} free parameters, at most {MAX_DOFS}", layout.len()),
            });
        }
        let pose = HandPose::facing_camera(Point3::new(0.0, 0.0, 400.0));
        Ok(Refiner {
            planes: HullPlanes::new(&model),
            capsules: collision::capsules(&model),
            pairs: collision::pairs(),
            samples: silhouette::bone_samples(&model),
            kin: Kinematics::new(&layout),
            ne: NormalEquations::new(layout.len()),
            kept: Kept {
                ne: NormalEquations::new(layout.len()),
                fit_energy: 0.0,
                bone_energy: [0.0; Bone::COUNT],
                rms: 0.0,
                searched: false,
                held: Vec::new(),
            },
            placement: Placement::new(&model),
            targets: [None; Bone::COUNT],
            last_targets: [None; Bone::COUNT],
            centroid_w: 0.0,
            centroid_slack: 0.0,
            initialising: false,
            current: PoseParams::from_pose(&model, &pose, 1.0),
            previous: None,
            before: None,
            counts: [0; Bone::COUNT],
            held: Vec::new(),
            residuals: Vec::new(),
            recovering: true,
            sums: BoneSums::default(),
            fit_energy: 0.0,
            bone_energy: [0.0; Bone::COUNT],
            typical_rms: None,
            typical_fit: None,
            points: 0,
            energy_wait: 0,
            fitted: false,
            trials: Trials::default(),
            model,
            params: params.0,
            layout,
        })
    }

    /// The model.
    pub fn model(&self) -> &HandModel {
        &self.model
    }

    /// Replaces the model by one of the same joints and limits (other digit lengths, say),
    /// keeping the pose and the track; the correspondences are searched afresh.
    pub fn set_model(&mut self, model: HandModel) -> Result<()> {
        if DofLayout::new(&model) != self.layout {
            return Err(Error::Param {
                name: "model",
                message: "the new model's free joint axes differ from the old one's".into(),
            });
        }
        self.planes = HullPlanes::new(&model);
        self.capsules = collision::capsules(&model);
        self.samples = silhouette::bone_samples(&model);
        self.placement = Placement::new(&model);
        self.held.clear();
        self.model = model;
        Ok(())
    }

    /// The settings.
    pub fn params(&self) -> &RefineParams {
        &self.params
    }

    /// The hand's scale relative to the model.
    pub fn scale(&self) -> f32 {
        self.current.scale()
    }

    /// Sets the hand's scale (clamped into the range); with `estimate_scale` off it stays.
    pub fn set_scale(&mut self, scale: f32) {
        let (lo, hi) = self.params.scale_range;
        self.current.log_scale = scale.clamp(lo, hi).ln();
        self.previous = None;
        self.before = None;
    }

    /// The current pose of the model at [`Refiner::scale`], camera frame.
    pub fn pose(&self) -> HandPose {
        let mut pose = self.current.to_pose();
        pose.root.translation.vector *= self.current.scale();
        pose
    }

    /// The current bone poses of the model at [`Refiner::scale`] (forward kinematics of the
    /// pose), camera frame: the poses of `model().scaled(s, s)`.
    pub fn bone_poses(&self) -> [Isometry3<f32>; Bone::COUNT] {
        let s = self.current.scale();
        self.model.bone_poses(&self.current.to_pose()).map(|mut p| {
            p.translation.vector *= s;
            p
        })
    }

    /// The benchmark's joints of the current pose, camera frame (mm).
    pub fn joints(&self, dataset: handpose_depth::Dataset) -> Vec<Point3<f32>> {
        let s = self.current.scale();
        let unit = self.model.bone_poses(&self.current.to_pose());
        self.model
            .benchmark_joints(&unit, dataset)
            .into_iter()
            .map(|p| p * s)
            .collect()
    }

    /// ICVL's 16 joints of the current pose, camera frame (mm): [`Refiner::joints`] without
    /// its allocation, for the per-frame path.
    pub fn icvl_joints(&self) -> [Point3<f32>; 16] {
        let s = self.current.scale();
        let unit = self.model.bone_poses(&self.current.to_pose());
        self.model.icvl_joints(&unit).map(|p| p * s)
    }

    /// Starts from `pose` (of the model at the current scale, clamped into the limits) and
    /// forgets the previous frame.
    pub fn set_pose(&mut self, pose: &HandPose) {
        self.current = PoseParams::from_pose(&self.model, pose, self.current.scale());
        self.previous = None;
        self.before = None;
    }

    /// Replaces the tracked pose by `pose` (of the model at the current scale, clamped into
    /// the limits) as though the last frame had ended there: the next [`Refiner::track`]
    /// refines from it, without momentum, where after [`Refiner::set_pose`] it would
    /// initialise afresh. For measuring how the tracking recovers from a wrong start; whether
    /// the last frame fitted well (which `recover_replace` asks) is kept.
    pub fn set_tracked_pose(&mut self, pose: &HandPose) {
        self.set_pose(pose);
        self.previous = Some(self.current.clone());
    }

    /// Changes the hand's scale (clamped into the range) keeping the pose and the track: the
    /// next frame tracks on at the new size, the palm's centre where it was in the camera's
    /// space. (The pose lives in the space shrunk by the scale: a new scale alone would move
    /// the hand along its ray by the scale's change, 16 mm at 400 mm for 4 %.)
    pub fn rescale(&mut self, scale: f32) {
        let (lo, hi) = self.params.scale_range;
        let log = scale.clamp(lo, hi).ln();
        let centre = self.model.bones[Bone::Palm.index()].centroid;
        for p in [
            Some(&mut self.current),
            self.previous.as_mut(),
            self.before.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            let at = p.root * centre;
            let kept = at.coords * (p.log_scale - log).exp();
            p.root.translation.vector += kept - at.coords;
            p.log_scale = log;
        }
    }

    /// Whether a poorly fitted frame also tries a fresh initialisation (the default; the
    /// size search lets only its leader do so, the others would spend most of their time
    /// recovering from being the wrong size).
    pub fn set_recovering(&mut self, on: bool) {
        self.recovering = on;
    }

    /// Forgets the hand: the next frame is initialised afresh, and the scale (a new hand
    /// may be another size) returns to `scale`.
    pub fn reset(&mut self, scale: f32) {
        self.set_scale(scale);
        self.typical_rms = None;
        self.typical_fit = None;
        self.energy_wait = 0;
        self.fitted = false;
    }

    /// Finds the hand from nothing: each starting shape (flat, half closed, fist) is placed
    /// rigidly on the labels' centroids and refined with the centroid term fading out; the
    /// one with the lowest energy is kept, and then (with `digit_starts`) each digit may
    /// swap its flexion for a better one. `None` when no bone has labels.
    pub fn initialise(&mut self, obs: &Observation<'_>) -> Option<RefineReport> {
        self.start(obs, self.params.init_trial_iterations)
    }

    /// [`Refiner::initialise`] with each starting shape taking `trial` steps.
    fn start(&mut self, obs: &Observation<'_>, trial: usize) -> Option<RefineReport> {
        self.fitted = false;
        self.targets = self.placement.label_centroids(
            obs.points,
            obs.labels,
            obs.weights,
            self.params.probability_power,
        );
        let mut best: Option<(RefineReport, PoseParams)> = None;
        let scale = self.current.scale();
        let shrunk = self.targets.map(|t| t.map(|(c, w)| (c / scale, w)));
        let total = self.params.init_iterations;
        let trial = trial.min(total);
        for t in 0..self.placement.templates() {
            let start = self.placement.place(&shrunk, t)?;
            self.current = PoseParams::from_pose(&self.model, &start, 1.0);
            self.current.log_scale = scale.ln();
            self.previous = None;
            self.before = None;
            let report = self.solve(obs, trial, Some((0, trial)));
            if best.as_ref().is_none_or(|(r, _)| report.energy < r.energy) {
                best = Some((report, self.current.clone()));
            }
        }
        self.last_targets = self.targets;
        let (mut report, params) = best?;
        self.current = params;
        if trial < total {
            // Only the best start goes on, the centroid term fading from where its trial left it.
            self.previous = None;
            report = self.solve(obs, total - trial, Some((trial, total)));
        }
        if self.params.digit_starts && self.try_digits(obs) {
            // The digits that changed take their steps from where they now are.
            self.previous = None;
            report = self.solve(obs, self.params.iterations, None);
        }
        self.previous = Some(self.current.clone());
        self.before = None;
        report.initialised = true;
        Some(report)
    }

    /// Tracks: refines the previous frame's pose, carried on by the momentum, on `obs` (at
    /// most `iterations` steps). A poor fit (by its data RMS, or its energy per point against
    /// the typical: `recover_energy_ratio`) takes `recover_extra_iterations` more; (with
    /// `recover_replace`, after a well fitted frame) tries the last frame's angles with the
    /// palm placed afresh; (with `recover_digits`) tries the digits' flexions; then also
    /// tries [`Refiner::initialise`] and keeps the better. A good fit in which a digit's
    /// flexion jumped by more than `flexion_jump_deg` tries the digits' flexions. The result
    /// becomes the next frame's temporal prior.
    pub fn track(&mut self, obs: &Observation<'_>) -> RefineReport {
        let Some(prev) = self.previous.clone() else {
            return self.initialise(obs).unwrap_or_default();
        };
        if let Some(before) = &self.before {
            self.current = prev.extrapolated(before, self.params.momentum, &self.model);
        }
        self.targets = self.placement.label_centroids(
            obs.points,
            obs.labels,
            obs.weights,
            self.params.probability_power,
        );
        if self.params.follow_labels
            && let Some(m) = label_motion(
                &self.targets,
                &self.last_targets,
                self.params.follow_turn.as_ref(),
            )
        {
            let shifted = self.current.carried(&m.without_turn());
            match &self.params.follow_turn {
                Some(turn) if m.rotation.angle() > 0.0 => {
                    // The labels' turn comes from centroids that a forest's mislabelled
                    // points bias, so it is taken only where the frame's data say it starts
                    // nearer: both starts' energies on a sparser subsample of the points.
                    let sparse = turn.check_points_per_bone;
                    self.current = self.current.carried(&m);
                    let turned_energy = self.start_energy(obs, Some(&prev), sparse);
                    let turned = std::mem::replace(&mut self.current, shifted);
                    let shifted_energy = self.start_energy(obs, Some(&prev), sparse);
                    if turned_energy < shifted_energy {
                        self.current = turned;
                    }
                }
                _ => self.current = shifted,
            }
        }
        self.last_targets = self.targets;
        let mut report = self.solve(obs, self.params.iterations, None);
        // The RMS of the points the track explains best: a frame only a few of whose points
        // are far (one finger's labels gone wrong) is poor, and its own steps and the digits'
        // flexions are tried, but it does not try replacing the whole track.
        let core_rms = self.kept_rms(report.data_rms_mm);
        let typical = self.typical_rms.unwrap_or(report.data_rms_mm);
        let limit = self.poor_limit(typical);
        // Per labelled point, so that a hand nearer the camera (more points, more energy)
        // does not look poor.
        let per_point = |r: &RefineReport| r.fit_energy / r.points.max(1) as f64;
        let typical_fit = self.typical_fit.unwrap_or(per_point(&report));
        let fit_limit = self.params.recover_energy_ratio as f64 * typical_fit;
        let poor_rms = report.data_rms_mm > limit;
        let poor_energy = per_point(&report) > fit_limit;
        // A track stuck in a wrong pose stays poor by its energy frame after frame, and its
        // tries, once they lost, mostly lose again: it tries again every few frames.
        let energy_only = poor_energy && !poor_rms;
        let retry = !energy_only || self.energy_wait == 0;
        self.energy_wait = self.energy_wait.saturating_sub(1);
        let poor = poor_rms || (poor_energy && retry);
        let untried = report.energy;
        let extra = self.params.recover_extra_iterations;
        if poor && self.recovering && extra > 0 {
            // A hand that moved or turned far leaves a frame's steps short of it; more steps
            // often reach it, and a fresh start then replaces the track less often.
            report = self.try_better(&prev, report, |r| Some(r.solve(obs, extra, None)));
        }
        let fitted_before = std::mem::take(&mut self.fitted);
        // The track's fit before its palm was placed afresh, if it was: the fresh start
        // must beat that track by `recover_gain`, and the placed one, itself a jump, only
        // by being better.
        let mut unplaced_fit = None;
        if poor && self.recovering && self.params.recover_replace && fitted_before {
            let before = report;
            // A palm that slipped off the hand (a fast move, a frame of bad labels) leaves
            // the fingers' angles right but no step from where it lies reaches the hand: the
            // last frame's articulation is placed afresh on the labels' centroids instead.
            // Itself a jump, it must win by as much as a fresh start must.
            let steps = self.params.iterations + extra;
            let gain = self.params.recover_gain as f64;
            report = self.try_better_by(&prev, report, gain, |r| {
                let scale = prev.scale();
                let shrunk = r.targets.map(|t| t.map(|(c, w)| (c / scale, w)));
                let placed = r
                    .placement
                    .place_shape(&r.model, &shrunk, &prev.to_pose())?;
                r.current = prev.clone();
                r.current.root = placed.root;
                Some(r.solve(obs, steps, None))
            });
            if report.energy < before.energy {
                unplaced_fit = Some(before.fit_energy);
            }
        }
        if poor && self.recovering && self.params.recover_digits {
            // A digit fitted curled where the camera sees it straight (or the reverse) is out
            // of any step's reach; the fresh start below tries the digits' flexions too, and
            // would otherwise win for that one digit alone, a jump of the whole track.
            // A frame poor by its energy alone is usually a track stuck in a wrong pose,
            // which tries again on every frame it stays there: its digits' flexions are
            // ranked on the sparser sample, as a flexion jump's are.
            let per_bone = if poor_rms {
                self.params.points_per_bone
            } else {
                self.params.flexion_jump_points_per_bone
            };
            report = self.try_digits_on_track(obs, &prev, report, per_bone);
        }
        if !poor
            && self.params.digit_starts
            && let Some(jump) = self.params.flexion_jump_deg
            && self.flexion_jumped(&prev, jump.to_radians())
        {
            // The trial only ranks flexions, on a sparser sample; the steps after it use all.
            let sparse = self.params.flexion_jump_points_per_bone;
            report = self.try_digits_on_track(obs, &prev, report, sparse);
        }
        if energy_only && retry {
            self.energy_wait = if report.energy < untried {
                0
            } else {
                self.params.recover_energy_every.saturating_sub(1)
            };
        }
        let tracked = (report, self.current.clone());
        // A frame poor by its energy alone does not make its energy typical, else a track
        // that slid into a wrong pose would stop trying after a frame or two.
        if report.data_rms_mm <= limit && per_point(&report) <= fit_limit {
            self.typical_rms = Some(0.9 * typical + 0.1 * report.data_rms_mm);
            self.typical_fit = Some(0.9 * typical_fit + 0.1 * per_point(&report));
        }
        if poor && self.recovering && core_rms > limit {
            let kept_before = Some(prev.clone());
            let gain = self.params.recover_gain as f64;
            let bar = match unplaced_fit {
                Some(unplaced) => (gain * unplaced).min(tracked.0.fit_energy),
                None => gain * tracked.0.fit_energy,
            };
            if let Some(fresh) = self.start(obs, self.params.recover_trial_iterations)
                && fresh.fit_energy < bar
            {
                return fresh;
            }
            self.current = tracked.1.clone();
            self.previous = Some(tracked.1);
            self.before = kept_before;
            self.fitted = tracked.0.data_rms_mm <= limit;
            return tracked.0;
        }
        self.before = Some(prev);
        self.fitted = report.data_rms_mm <= limit;
        report
    }

    /// The data RMS (mm) above which a tracked frame whose recent typical RMS is `typical`
    /// counts as poorly fitted: `recover_ratio` times the typical, but never below
    /// `recover_rms_mm` nor above `recover_rms_max_mm`. The typical follows the frames under
    /// the limit, so without the cap a track that started wrong (on the arm, or flipped)
    /// makes its own poor fit typical and never tries anything else.
    fn poor_limit(&self, typical: f32) -> f32 {
        let p = &self.params;
        p.recover_rms_mm
            .max((p.recover_ratio * typical).min(p.recover_rms_max_mm))
    }

    /// The RMS distance of the `recover_keep` share of the last linearisation's points that
    /// lie nearest their bones (`all`, the RMS of every point, when all are kept): what says
    /// whether a poor tracked frame tries a fresh start.
    fn kept_rms(&mut self, all: f32) -> f32 {
        let keep = self.params.recover_keep;
        let n = self.residuals.len();
        let k = ((n as f32 * keep).ceil() as usize).min(n);
        if keep >= 1.0 || k == 0 || k == n {
            return all;
        }
        self.residuals.select_nth_unstable_by(k - 1, f32::total_cmp);
        let sq: f64 = self.residuals[..k].iter().map(|&e| (e * e) as f64).sum();
        (sq / k as f64).sqrt() as f32
    }

    /// Whether a digit's summed flexion differs from `prev`'s by more than `jump` (radians).
    fn flexion_jumped(&self, prev: &PoseParams, jump: f32) -> bool {
        let flexion = |p: &PoseParams, f: Finger| {
            f.joints()
                .iter()
                .map(|j| p.angles[j.index()][0])
                .sum::<f32>()
        };
        Finger::ALL
            .into_iter()
            .any(|f| (flexion(&self.current, f) - flexion(prev, f)).abs() > jump)
    }

    /// The digits' flexions tried on the tracked pose (ranked on `per_bone` points a bone),
    /// then a frame's steps from the flexions chosen, kept if better (see
    /// [`Refiner::try_better`]).
    fn try_digits_on_track(
        &mut self,
        obs: &Observation<'_>,
        prev: &PoseParams,
        report: RefineReport,
        per_bone: usize,
    ) -> RefineReport {
        let steps = self.params.iterations;
        self.try_better(prev, report, |r| {
            r.try_digits_sampled(obs, per_bone)
                .then(|| r.solve(obs, steps, None))
        })
    }

    /// Runs `attempt` from the current pose, the previous frame's pose `prev` as its temporal
    /// prior, and keeps what it reached if that has a lower energy than `report` (the
    /// current pose's); else goes back. Returns the report of the pose kept.
    fn try_better(
        &mut self,
        prev: &PoseParams,
        report: RefineReport,
        attempt: impl FnOnce(&mut Refiner) -> Option<RefineReport>,
    ) -> RefineReport {
        self.try_better_by(prev, report, 1.0, attempt)
    }

    /// [`Refiner::try_better`] keeping what `attempt` reached only if its energy is below
    /// `gain` times `report`'s.
    fn try_better_by(
        &mut self,
        prev: &PoseParams,
        report: RefineReport,
        gain: f64,
        attempt: impl FnOnce(&mut Refiner) -> Option<RefineReport>,
    ) -> RefineReport {
        let start = self.current.clone();
        self.previous = Some(prev.clone());
        match attempt(self) {
            Some(tried) if tried.energy < gain * report.energy => tried,
            _ => {
                self.current = start;
                self.previous = Some(self.current.clone());
                report
            }
        }
    }

    /// Each digit in turn tries four flexions in place of its own (every joint of the
    /// digit at its extension limit, straight, half and nine tenths closed), the rest of the
    /// pose held, and keeps whichever explains the frame best (the data and model-to-data
    /// energy, correspondences searched afresh): a finger that settled curled where the
    /// camera sees it straight (or the reverse) lies outside any local step's reach, and
    /// the whole-hand starting shapes cannot choose for every finger apart. Returns whether
    /// any digit changed.
    fn try_digits(&mut self, obs: &Observation<'_>) -> bool {
        let per_bone = self.params.points_per_bone;
        self.try_digits_sampled(obs, per_bone)
    }

    /// [`Refiner::try_digits`] comparing the flexions on at most `per_bone` points a bone.
    /// Each trial is measured on what its digit changes ([`digit_trials`]).
    fn try_digits_sampled(&mut self, obs: &Observation<'_>, per_bone: usize) -> bool {
        let use_silhouette = obs.silhouette.is_some_and(Silhouette::is_ready);
        self.centroid_w = 0.0;
        let record = |r: &mut Refiner| {
            r.linearise_sampled(obs, use_silhouette, None, true, per_bone, Purpose::Record);
        };
        record(self);
        let mut best = self.fit_energy;
        let mut changed = false;
        for finger in Finger::ALL {
            let kept = self.current.angles;
            let mut won = None;
            // Fractions of each joint's flexion limit; -1 stands for its extension limit.
            for curl in [-1.0f32, 0.0, 0.5, 0.9] {
                for j in finger.joints() {
                    let l = &self.model.joints[j.index()].limits;
                    self.current.angles[j.index()][0] = if curl < 0.0 {
                        l.min[0]
                    } else {
                        (curl * l.max[0]).clamp(l.min[0], l.max[0])
                    };
                }
                let (energy, _) = self.trial_energy(obs, use_silhouette);
                if energy < best {
                    best = energy;
                    won = Some(self.current.angles);
                }
                self.current.angles = kept;
            }
            if let Some(a) = won {
                self.current.angles = a;
                changed = true;
                // The next digit's trials differ from this pose.
                record(self);
            }
        }
        changed
    }

    /// The energy of the current pose on `obs`, without moving it (with the previous frame's
    /// prior, if any): for comparing poses.
    pub fn evaluate(&mut self, obs: &Observation<'_>) -> RefineReport {
        self.solve(obs, 0, None)
    }

    /// The energy of the current pose on `obs` with correspondences searched afresh, as a
    /// tracked frame's first step sees it, on at most `per_bone` points a bone: for choosing
    /// between starting poses.
    fn start_energy(
        &mut self,
        obs: &Observation<'_>,
        previous: Option<&PoseParams>,
        per_bone: usize,
    ) -> f64 {
        self.count_labels(obs);
        self.initialising = false;
        (self.centroid_w, self.centroid_slack) = (
            self.params.centroid_tracking_weight,
            self.params.centroid_slack_mm,
        );
        let use_silhouette = obs.silhouette.is_some_and(Silhouette::is_ready);
        self.linearise_sampled(
            obs,
            use_silhouette,
            previous,
            true,
            per_bone,
            Purpose::Energy,
        )
        .0
    }

    /// Each bone's label count on `obs`, which sets how its points are subsampled.
    fn count_labels(&mut self, obs: &Observation<'_>) {
        self.counts = [0; Bone::COUNT];
        for &l in obs.labels {
            if (l as usize) < Bone::COUNT {
                self.counts[l as usize] += 1;
            }
        }
    }

    /// At most `steps` LM steps on `obs`. An initialisation passes `fade`: the steps it has
    /// done and its steps in all, over which its centroid term fades; tracking passes `None`.
    fn solve(
        &mut self,
        obs: &Observation<'_>,
        steps: usize,
        fade: Option<(usize, usize)>,
    ) -> RefineReport {
        self.initialising = fade.is_some();
        let use_silhouette = obs.silhouette.is_some_and(Silhouette::is_ready);
        let previous = self.previous.clone();
        self.count_labels(obs);
        let every = self.params.reassign_every;
        let mut lambda = self.params.damping as f64;
        let mut best: Option<(f64, PoseParams)> = None;
        let mut report = RefineReport::default();
        // An initialisation's centroid weight changes from step to step, so its kept
        // linearisation is not what the same pose gives at a later step.
        let reuse = fade.is_none();
        self.kept.searched = false;
        for step in 0..steps {
            (self.centroid_w, self.centroid_slack) = if let Some((done, total)) = fade {
                let f = 1.0 - (done + step) as f32 / total as f32;
                (self.params.centroid_weight * f * f, 0.0)
            } else {
                (
                    self.params.centroid_tracking_weight,
                    self.params.centroid_slack_mm,
                )
            };
            let search = step % every == 0;
            let (energy, rms) = self.linearise(obs, use_silhouette, previous.as_ref(), search);
            report.energy = energy;
            report.data_rms_mm = rms;
            match &best {
                // The last step made things worse: go back, with the normal equations of
                // where it started, and damp harder.
                Some((e, p)) if energy > *e => {
                    self.current = p.clone();
                    lambda *= 8.0;
                    if lambda > 1e4 {
                        break;
                    }
                    if self.kept.searched {
                        report.energy = *e;
                        report.data_rms_mm = self.restore_kept(search);
                    } else {
                        let (energy, rms) =
                            self.linearise(obs, use_silhouette, previous.as_ref(), true);
                        report.energy = energy;
                        report.data_rms_mm = rms;
                        if reuse {
                            self.keep(rms);
                        }
                    }
                }
                _ => {
                    best = Some((energy, self.current.clone()));
                    lambda = (lambda * 0.5).max(1e-6);
                    self.kept.searched = false;
                    if reuse && search {
                        // Before the joint limits pin any parameter of the system below.
                        self.keep(rms);
                    }
                }
            }
            if self.ne.solve(lambda, 1e-2).is_none() {
                break;
            }
            // A step that would push parameters through their limits is taken again with
            // those parameters held, so that the others do not count on them moving.
            let mut pinned = false;
            for (i, d) in self.layout.joint_dofs().iter().enumerate() {
                let k = self.layout.dofs_offset() + i;
                let limits = &self.model.joints[d.joint].limits;
                let a = self.current.angles[d.joint][d.axis];
                let step = self.ne.step()[k];
                if (a >= limits.max[d.axis] - 1e-4 && step > 0.0)
                    || (a <= limits.min[d.axis] + 1e-4 && step < 0.0)
                {
                    self.ne.fix(k);
                    pinned = true;
                }
            }
            let delta = if pinned {
                match self.ne.solve(lambda, 1e-2) {
                    Some(d) => d,
                    None => break,
                }
            } else {
                self.ne.step()
            };
            let largest = delta
                .iter()
                .enumerate()
                .map(|(k, d)| if k < 3 { d.abs() } else { d.abs() * 1e3 })
                .fold(0.0f64, f64::max);
            self.current
                .apply(&self.layout, delta, &self.model, self.params.scale_range);
            report.steps = step + 1;
            if largest < self.params.settle as f64 {
                break;
            }
        }
        // The final step is only kept if it did not make things worse. The energies are only
        // compared (here, then by the caller): no step is solved from them.
        self.centroid_w = 0.0;
        let per_bone = self.params.points_per_bone;
        let previous = previous.as_ref();
        let evaluate = |r: &mut Refiner| {
            r.linearise_sampled(
                obs,
                use_silhouette,
                previous,
                false,
                per_bone,
                Purpose::Energy,
            )
        };
        (report.energy, report.data_rms_mm) = evaluate(self);
        if let Some((e, p)) = best
            && report.energy > e
        {
            self.current = p;
            (report.energy, report.data_rms_mm) = evaluate(self);
        }
        report.fit_energy = self.fit_energy;
        report.points = self.points;
        for (d, finger) in report.digit_energy.iter_mut().zip(Finger::ALL) {
            *d = 0.5
                * finger
                    .bones()
                    .iter()
                    .map(|b| self.bone_energy[b.index()])
                    .sum::<f64>();
        }
        self.previous = Some(self.current.clone());
        report
    }

    /// Keeps the linearisation just made, its correspondences searched at its pose and its
    /// data term's RMS `rms`, for undoing a step from there.
    fn keep(&mut self, rms: f32) {
        self.kept.ne.copy_from(&self.ne);
        self.kept.fit_energy = self.fit_energy;
        self.kept.bone_energy = self.bone_energy;
        self.kept.rms = rms;
        self.kept.held.clone_from(&self.held);
        self.kept.searched = true;
    }

    /// Goes back to the kept linearisation (the pose must be set back to its pose); `searched`:
    /// whether the correspondences were searched since it was kept. Returns its RMS.
    fn restore_kept(&mut self, searched: bool) -> f32 {
        if searched {
            self.held.clone_from(&self.kept.held);
        }
        self.ne.copy_from(&self.kept.ne);
        self.fit_energy = self.kept.fit_energy;
        self.bone_energy = self.kept.bone_energy;
        self.kept.rms
    }

    /// Searches point `i` (at `x`, shrunk space, labelled `label`) against the bones at the
    /// current frames, and holds what it finds for the steps that do not search.
    fn search_point(
        &mut self,
        obs: &Observation<'_>,
        spheres: &BoneSpheres,
        i: usize,
        x: &Point3<f32>,
        label: usize,
        margin: Option<f32>,
    ) -> Option<(usize, Match)> {
        let alt = obs
            .alternatives
            .get(i)
            .map(|&a| a as usize)
            .filter(|&a| a < Bone::COUNT);
        let last = Some(self.held[i].bone as usize).filter(|&c| c < Bone::COUNT);
        let found = correspondence::correspond(
            &self.planes,
            &self.kin.frames,
            spheres,
            x,
            label,
            alt,
            margin,
            last,
        );
        self.held[i] = match &found {
            Some((c, m)) => Held {
                bone: *c as u8,
                foot: m.local_foot,
                normal: m.local_normal,
            },
            None => Held::NONE,
        };
        found
    }

    /// Forward kinematics, correspondences and every residual at the current parameters into
    /// the normal equations; returns the energy and the data term's RMS distance.
    fn linearise(
        &mut self,
        obs: &Observation<'_>,
        use_silhouette: bool,
        previous: Option<&PoseParams>,
        search: bool,
    ) -> (f64, f32) {
        let per_bone = self.params.points_per_bone;
        self.linearise_sampled(
            obs,
            use_silhouette,
            previous,
            search,
            per_bone,
            Purpose::Step,
        )
    }

    /// [`Refiner::linearise`] on at most `per_bone` labelled points a bone. For a `purpose` of
    /// [`Purpose::Energy`], only the energy and the RMS are summed (the same figures to the
    /// last bit), and the normal equations are not to be solved.
    #[allow(clippy::too_many_arguments)]
    fn linearise_sampled(
        &mut self,
        obs: &Observation<'_>,
        use_silhouette: bool,
        previous: Option<&PoseParams>,
        mut search: bool,
        per_bone: usize,
        purpose: Purpose,
    ) -> (f64, f32) {
        // A copy (no heap in it), so that the correspondences' cache can be written below.
        let p = &self.params.clone();
        self.kin.update(&self.model, &self.layout, &self.current);
        self.residuals.clear();
        let energy_only = purpose != Purpose::Step;
        if purpose == Purpose::Record {
            self.trials.start(&self.kin.frames);
        }
        self.ne.clear_for(energy_only);
        self.sums.clear();
        self.bone_energy = [0.0; Bone::COUNT];
        let mut row = [0.0f64; MAX_DOFS];
        let weighting = ProbabilityWeight::new(p.probability_power);
        let (mut sq, mut n) = (0.0f64, 0usize);
        let stride: [usize; Bone::COUNT] =
            std::array::from_fn(|b| self.counts[b].div_ceil(per_bone).max(1));
        // Points of each bone still to skip before the next one taken: every `stride`th is,
        // the first included (a countdown, not a division a point).
        let mut skip = [0usize; Bone::COUNT];
        // Everything happens in the space shrunk by the scale (see `PoseParams`).
        let scale = self.current.scale();
        let shrink = 1.0 / scale;
        let spheres = self.planes.spheres(&self.kin.frames);
        if self.held.len() != obs.points.len() {
            self.held.clear();
            self.held.resize(obs.points.len(), Held::NONE);
            search = true;
        }
        for (i, ((x, &l), &w)) in obs
            .points
            .iter()
            .zip(obs.labels)
            .zip(obs.weights)
            .enumerate()
        {
            let b = l as usize;
            if b >= Bone::COUNT || w <= 0.0 {
                continue;
            }
            if skip[b] > 0 {
                skip[b] -= 1;
                continue;
            }
            skip[b] = stride[b] - 1;
            let w = weighting.of(w);
            let x = x * shrink;
            // The search for the nearest bone and its nearest surface point runs at the
            // steps `search` says; in between each point keeps its bone, foot and normal,
            // moved with the bone (ICP's correspondences, held while the pose moves a
            // little), which costs a transform instead of a search.
            let found = if search {
                self.search_point(obs, &spheres, i, &x, b, p.reassign_mm)
            } else {
                let h = &self.held[i];
                let c = h.bone as usize;
                (c < Bone::COUNT)
                    .then(|| (c, Match::held(&self.kin.frames[c], h.foot, h.normal, &x)))
            };
            let label = b;
            let Some((b, m)) = found else {
                continue;
            };
            let e = -m.distance;
            if p.recover_keep < 1.0 {
                self.residuals.push(e.abs() * scale);
            }
            sq += (e * e) as f64;
            n += 1;
            let weight = data_weight(p, e, w, b);
            self.bone_energy[b] += weight * (e * e) as f64;
            if purpose == Purpose::Record {
                self.trials.points.push(TrialPoint {
                    index: i as u32,
                    label: label as u8,
                    bone: b as u8,
                    reach: m.distance.abs(),
                    term: energy_term(e as f64, weight),
                });
            }
            if energy_only {
                self.sums.add_energy(e as f64, weight);
            } else {
                // e = n·(foot − x/s): the shrunk point moves by −x/s per unit of log scale.
                let rate = m.normal.dot(&x.coords);
                self.sums.add(b, &m.foot, &m.normal, rate, e as f64, weight);
            }
        }
        self.sums.flush(&self.kin, &self.layout, &mut self.ne);
        if let Some(silhouette) = obs.silhouette.filter(|_| use_silhouette) {
            for (b, samples) in self.samples.iter().enumerate() {
                let moving = self.layout.moving(b);
                let first = self.trials.sample_terms.len();
                for s in samples {
                    let q = self.kin.poses[b] * s;
                    let residuals = sample_residuals(silhouette, &q, scale, shrink, p);
                    for k in 0..residuals.n {
                        let (e, w) = (residuals.e[k], residuals.w[k]);
                        self.bone_energy[b] += w * (e * e) as f64;
                        let r = &mut row[..moving.len()];
                        if !energy_only {
                            let (dir, offset) = (residuals.dir[k], residuals.offset[k]);
                            self.kin.row(&self.layout, b, &q, &dir, offset, r);
                        }
                        self.ne.add(moving, r, e as f64, w);
                        if purpose == Purpose::Record {
                            self.trials.sample_terms.push(energy_term(e as f64, w));
                        }
                    }
                }
                if purpose == Purpose::Record {
                    self.trials.sample_ranges[b] = (first, self.trials.sample_terms.len());
                }
            }
        }
        self.fit_energy = self.ne.energy();
        if self.centroid_w > 0.0 {
            for (b, t) in self.targets.iter().enumerate() {
                let Some((target, _)) = t else { continue };
                if b == Bone::Forearm.index() {
                    continue;
                }
                let c = self.kin.poses[b] * self.model.bones[b].centroid;
                let target = target * shrink;
                let off = c - target;
                let dist = off.norm();
                if dist <= self.centroid_slack || dist < 1e-6 {
                    continue;
                }
                // One residual along the offset: its length beyond the slack.
                let n = off / dist;
                let moving = self.layout.moving(b);
                let r = &mut row[..moving.len()];
                if !energy_only {
                    self.kin
                        .row(&self.layout, b, &c, &n, n.dot(&target.coords), r);
                }
                let e = dist - self.centroid_slack;
                self.ne.add(moving, r, e as f64, self.centroid_w as f64);
            }
        }
        if p.collision_weight > 0.0 {
            collision::add_collisions(
                &mut self.ne,
                &self.kin,
                &self.layout,
                &self.capsules,
                &self.pairs,
                p.collision_weight,
            );
        }
        priors::add_priors(
            &mut self.ne,
            &self.layout,
            &self.current,
            previous,
            &self.counts,
            &p.priors,
        );
        let k = self.layout.scale_index();
        // The scale moves only while tracking: from a rough start it would trade off against
        // the distance to the camera before the pose is anywhere near.
        if p.estimate_scale && !self.initialising {
            let sd = p.scale_prior_sd as f64;
            self.ne
                .add_one(k, 1.0, self.current.log_scale as f64 / sd, 1.0);
            if let Some(prev) = previous {
                let e = (self.current.log_scale - prev.log_scale) as f64;
                self.ne
                    .add_one(k, 1.0, e, (p.scale_temporal * p.scale_temporal) as f64);
            }
        } else {
            self.ne.fix(k);
        }
        self.points = n;
        let rms = if n > 0 {
            (sq / n as f64).sqrt() as f32 * scale
        } else {
            0.0
        };
        (self.ne.energy(), rms)
    }
}

/// What a linearisation is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Purpose {
    /// A step: the normal equations are summed and solved.
    Step,
    /// Comparing poses: only the energy and the RMS are wanted.
    Energy,
    /// [`Purpose::Energy`], every term's share kept for the digits' trials
    /// ([`digit_trials`]).
    Record,
}

/// A data point's weight in the energy: its probability's weight `w`, down by the Huber
/// loss beyond `huber_mm` of its residual `e`, and the forearm's.
fn data_weight(p: &RefineParams, e: f32, w: f32, bone: usize) -> f64 {
    let huber = p.huber_mm;
    let robust = if e.abs() <= huber {
        1.0
    } else {
        huber / e.abs()
    };
    let bone_w = if bone == Bone::Forearm.index() {
        p.forearm_weight
    } else {
        1.0
    };
    (w * robust * bone_w) as f64
}

/// A residual's share of the energy, `w·e²/2`, in the normal equations' own order of
/// operations: shares summed again in their order give the same energy to the bit.
fn energy_term(e: f64, w: f64) -> f64 {
    0.5 * w * e * e
}

/// A bone sample's model-to-data residuals: none (inside the silhouette and behind the
/// surface), one (in front of the surface: back along z) or two (outside the silhouette:
/// one an image axis). Each with its weight, and the direction and offset of its Jacobian's
/// row (see [`Kinematics::row`]).
struct SampleResiduals {
    n: usize,
    e: [f32; 2],
    w: [f64; 2],
    dir: [Vector3<f32>; 2],
    offset: [f32; 2],
}

/// The residuals of a sample at `q` (shrunk space) of a hand at `scale` (`shrink` its
/// inverse).
fn sample_residuals(
    silhouette: &Silhouette,
    q: &Point3<f32>,
    scale: f32,
    shrink: f32,
    p: &RefineParams,
) -> SampleResiduals {
    let mut r = SampleResiduals {
        n: 0,
        e: [0.0; 2],
        w: [0.0; 2],
        dir: [Vector3::zeros(); 2],
        offset: [0.0; 2],
    };
    // Pixels do not change with the scale about the camera; depths do.
    match silhouette.term(&(q * scale)) {
        SampleTerm::Fine => {}
        SampleTerm::InFront(dz) => {
            let e = dz * shrink;
            r.n = 1;
            r.e[0] = e;
            r.w[0] = p.free_space_weight as f64;
            r.dir[0] = Vector3::z();
            r.offset[0] = q.z - e;
        }
        SampleTerm::Outside(dir) => {
            r.n = 2;
            let sh = p.silhouette_huber_mm;
            for (k, (axis, g)) in [
                (q.x - dir.x * q.z, Vector3::new(1.0, 0.0, -dir.x)),
                (q.y - dir.y * q.z, Vector3::new(0.0, 1.0, -dir.y)),
            ]
            .into_iter()
            .enumerate()
            {
                let robust = if axis.abs() <= sh {
                    1.0
                } else {
                    sh / axis.abs()
                };
                r.e[k] = axis;
                r.w[k] = (p.silhouette_weight * robust) as f64;
                r.dir[k] = g;
            }
        }
    }
    r
}

/// A fixed sequence of numbers in [0, 1) (a linear congruential generator): tests that draw
/// points "at random" draw the same ones on every run.
#[cfg(test)]
fn fixed_uniform() -> impl FnMut() -> f32 {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[cfg(test)]
mod tests;
