//! The tracker: segmentation → voxels → forest labels → rigid-body fit, frame after frame.

use crate::geometry::{ModelGeometry, scaled_model};
use crate::method::Method;
use crate::params::{TrackerParams, ValidTrackerParams};
use crate::tracked_hand::{StageTimings, Status, TrackedHand};
use crate::{Error, Result};
use handpose_depth::{DepthFrame, LabelImage};
use handpose_fit::refine::Refiner;
use handpose_fit::refine::digit_search::DigitSearch;
use handpose_fit::refine::silhouette::Silhouette;
use handpose_fit::refine::size_search::SizeSearch;
use handpose_fit::{
    BODIES, Binding, FitResidual, Fitter, HandSpec, HandWorld, ValidFitParams, WorldParams,
};
use handpose_forest::{ContextChain, ContextScratch, Forest};
use handpose_model::{Bone, HandModel};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint, NeighbourVote, Rejection};
use nalgebra::{Isometry3, Point3};
use std::sync::Arc;
use std::time::{Duration, Instant};

mod perturb;
mod refined;
mod top_two;

use top_two::top_two;

/// Where the voxels' labels come from.
enum Labels<'a> {
    Forest(&'a Forest),
    Oracle(&'a LabelImage),
}

/// The tracker. Owns the forest (if any), the model, the world and every buffer (no allocation
/// per frame once it has seen a frame, except when the hand-size search rebuilds the world).
pub struct Tracker {
    forest: Option<Arc<Forest>>,
    /// The forest rescaled to the focal lengths of the last frames, when they differ from
    /// its training frames' (another camera or resolution): made once per camera.
    rescaled: Option<Arc<Forest>>,
    base_model: HandModel,
    params: TrackerParams,
    fit: ValidFitParams,
    geo: ModelGeometry,
    fitter: Fitter,
    refiner: Refiner,
    extractor: Option<HandExtractor>,
    dist: Vec<f32>,
    /// Smooths the forest's distributions over neighbouring voxels.
    vote: NeighbourVote,
    /// The auto-context stages that relabel the voxels from the labels around them, in turn.
    context: Option<Arc<ContextChain>>,
    context_scratch: ContextScratch,
    points: Vec<Point3<f32>>,
    labels: Vec<u8>,
    weights: Vec<f32>,
    /// Each voxel's runner-up bone (or none), for the refined fit.
    alternatives: Vec<u8>,
    label_centroids: [Option<(Point3<f32>, f32)>; BODIES],
    initialised: bool,
    /// Whether the refined fit's size search has run for this hand.
    sized: bool,
    /// The refined fit's size search while it runs.
    size_search: Option<SizeSearch>,
    /// Whether the refined fit's digits have their lengths (searched, or not to be).
    shaped: bool,
    /// The refined fit's digit search while it runs.
    digit_search: Option<DigitSearch>,
    /// The digits' length factors the search found (thumb first; 1: the model's).
    digit_lengths: [f32; 5],
    /// The refined fit's view of the frame's hand mask, built once a frame.
    silhouette: Silhouette,
    frames_since_init: usize,
    scale: f32,
    scale_step: f32,
    hint: Option<Point3<f32>>,
    masked: Option<DepthFrame>,
    /// The pixels not 0 in `masked` (the hand of the frame it was copied from).
    masked_pixels: Vec<(u16, u16)>,
    last: Option<TrackedHand>,
}

impl Tracker {
    /// A tracker for `model` (at `params.hand_scale`) labelling with `forest`.
    pub fn new(
        forest: impl Into<Arc<Forest>>,
        model: HandModel,
        params: ValidTrackerParams,
    ) -> Result<Tracker> {
        Tracker::build(Some(forest.into()), model, params)
    }

    /// A tracker without a forest, for frames that come with their labels
    /// ([`Tracker::track_labelled`]); [`Tracker::track`] then answers [`Error::NoForest`].
    pub fn without_forest(model: HandModel, params: ValidTrackerParams) -> Result<Tracker> {
        Tracker::build(None, model, params)
    }

    fn build(
        forest: Option<Arc<Forest>>,
        model: HandModel,
        params: ValidTrackerParams,
    ) -> Result<Tracker> {
        let (params, fit, refine) = params.into_parts();
        let scaled = scaled_model(&model, params.hand_scale)?;
        let geo = ModelGeometry::new(scaled);
        let fitter = build_fitter(&geo.model, &params.world, &fit)?;
        let refiner = Refiner::new(geo.model.clone(), refine)?;
        let extractor = match &params.extractor {
            Some(e) => Some(HandExtractor::new(e.check().map_err(|e| Error::Param {
                name: "extractor",
                message: e.to_string(),
            })?)),
            None => None,
        };
        Ok(Tracker {
            forest,
            rescaled: None,
            base_model: model,
            fit,
            scale: params.hand_scale,
            scale_step: 0.08,
            params,
            geo,
            fitter,
            refiner,
            extractor,
            dist: Vec::new(),
            vote: NeighbourVote::new(),
            context: None,
            context_scratch: ContextScratch::default(),
            points: Vec::new(),
            labels: Vec::new(),
            weights: Vec::new(),
            alternatives: Vec::new(),
            label_centroids: [None; BODIES],
            initialised: false,
            sized: false,
            size_search: None,
            shaped: false,
            digit_search: None,
            digit_lengths: [1.0; 5],
            silhouette: Silhouette::new(),
            frames_since_init: 0,
            hint: None,
            masked: None,
            masked_pixels: Vec::new(),
            last: None,
        })
    }

    /// The model at the current scale estimate; with [`Method::Refined`], the refined fit's
    /// (whose digits may have other lengths).
    pub fn model(&self) -> &HandModel {
        if self.params.method == Method::Refined {
            self.active_refiner().model()
        } else {
            &self.geo.model
        }
    }

    /// The current hand-size estimate (model scale): the refined fit's own size on top of
    /// the model's with [`Method::Refined`].
    pub fn scale(&self) -> f32 {
        if self.params.method == Method::Refined {
            self.scale * self.active_refiner().scale()
        } else {
            self.scale
        }
    }

    /// Each digit's length relative to the model's (thumb first), as the refined fit's digit
    /// search found it for this hand (all 1 before it has, or with another method).
    pub fn digit_lengths(&self) -> [f32; 5] {
        self.digit_search
            .as_ref()
            .map_or(self.digit_lengths, DigitSearch::lengths)
    }

    /// Whether this hand's shape is settled: the refined fit's size and digit searches (three
    /// refiners tracking side by side over a new hand's first frames) are over or not asked
    /// for. Always true for the other methods, which search nothing.
    pub fn shape_settled(&self) -> bool {
        if self.params.method != Method::Refined {
            return true;
        }
        // Each search is taken out of the tracker when it ends, which sets its flag.
        let sized = self.sized || !self.params.estimate_scale;
        let shaped = self.shaped || self.params.digit_search_frames == 0;
        sized && shaped
    }

    /// The refined fit's refiner in charge: the size or digit search's leader while it runs.
    fn active_refiner(&self) -> &Refiner {
        if let Some(s) = &self.size_search {
            s.leader()
        } else if let Some(s) = &self.digit_search {
            s.leader()
        } else {
            &self.refiner
        }
    }

    /// The parameters.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// The simulation (for inspection: penetration, poses).
    pub fn fitter_world(&self) -> &HandWorld {
        &self.fitter.world
    }

    /// Constraint points per body in the last frame.
    pub fn fitter_counts(&self) -> [usize; BODIES] {
        *self.fitter.counts()
    }

    /// The forest, if the tracker has one.
    pub fn forest(&self) -> Option<&Forest> {
        self.forest.as_deref()
    }

    /// Gives the tracker auto-context stages (none: the forest's labels): from the next
    /// frame, the forest's distributions of the voxels are replaced by the first stage's, those
    /// by the next stage's, and so on, before any vote.
    pub fn set_context(&mut self, stages: Option<Arc<ContextChain>>) {
        self.context = stages;
    }

    /// The last frame's per-voxel class distributions as the fit was given them (after the
    /// auto-context stage and the vote, if any), the forest's number of classes a voxel;
    /// empty or stale after frames labelled by [`Tracker::track_labelled`].
    pub fn last_distributions(&self) -> &[f32] {
        &self.dist
    }

    /// Labels of the last frame's voxels (bone, or 255 for none), in voxel order.
    pub fn last_labels(&self) -> &[u8] {
        &self.labels
    }

    /// The last frame's voxels (mm), in voxel order.
    pub fn last_points(&self) -> &[Point3<f32>] {
        &self.points
    }

    /// The hand mask of the last frame the segmentation found a hand in: that frame's depth
    /// with every pixel outside the hand 0 (what the fit's silhouette term sees).
    pub fn last_masked(&self) -> Option<&DepthFrame> {
        self.masked.as_ref()
    }

    /// Forgets the track and the hand: the next frame initialises from its labels, and the
    /// refined fit searches the new hand's size again (the combined fit keeps its scale).
    pub fn reset(&mut self) {
        self.sized = false;
        self.size_search = None;
        self.shaped = false;
        self.digit_search = None;
        self.digit_lengths = [1.0; 5];
        if self.refiner.model() != &self.geo.model {
            // The model the refiner was built with: the same joints, so this cannot fail.
            let _ = self.refiner.set_model(self.geo.model.clone());
        }
        self.initialised = false;
        self.frames_since_init = 0;
        self.hint = None;
        self.last = None;
        self.fitter.world.stop();
        self.refiner.reset(1.0);
    }

    /// Tracks one frame, labelling the voxels with the forest ([`Error::NoForest`] without one).
    /// A frame whose focal lengths differ from the forest's training frames' is labelled with
    /// the forest's offsets rescaled to them ([`Forest::for_focal`]).
    pub fn track(&mut self, frame: &DepthFrame) -> Result<TrackedHand> {
        let forest = self.forest_for(frame)?;
        self.track_impl(frame, Labels::Forest(&forest))
    }

    /// The forest for `frame`'s focal lengths: the tracker's own, or its copy rescaled to them,
    /// kept for the frames after (no copy per frame).
    pub(crate) fn forest_for(&mut self, frame: &DepthFrame) -> Result<Arc<Forest>> {
        let forest = self.forest.as_ref().ok_or(Error::NoForest)?;
        let k = frame.intrinsics;
        if let Some(r) = &self.rescaled
            && r.header.focal_px == Some([k.fx, k.fy])
        {
            return Ok(r.clone());
        }
        Ok(match forest.for_focal(k.fx, k.fy) {
            Some(r) => self.rescaled.insert(Arc::new(r)).clone(),
            None => forest.clone(),
        })
    }

    /// Tracks one frame with given per-pixel labels instead of the forest's (an oracle, e.g.
    /// a renderer's label image): measures the fit alone. The label image must match the
    /// frame's size.
    pub fn track_labelled(
        &mut self,
        frame: &DepthFrame,
        labels: &LabelImage,
    ) -> Result<TrackedHand> {
        if labels.width() != frame.width() || labels.height() != frame.height() {
            return Err(Error::Frame(format!(
                "label image {}x{} does not match the {}x{} frame",
                labels.width(),
                labels.height(),
                frame.width(),
                frame.height()
            )));
        }
        self.track_impl(frame, Labels::Oracle(labels))
    }

    fn track_impl(&mut self, frame: &DepthFrame, source: Labels<'_>) -> Result<TrackedHand> {
        let t0 = Instant::now();
        if self.extractor.is_none() {
            let p = ExtractorParams::for_size(frame.width(), frame.height());
            self.extractor = Some(HandExtractor::new(p.check().map_err(|e| Error::Param {
                name: "extractor",
                message: e.to_string(),
            })?));
        }
        let Tracker {
            extractor,
            dist,
            vote,
            context,
            context_scratch,
            points,
            labels,
            weights,
            alternatives,
            hint,
            masked,
            masked_pixels,
            ..
        } = self;
        let extractor = extractor.as_mut().expect("created above");
        let vote_mm = self.params.label_vote_mm;
        let hand = extractor.extract(frame, hint.map(Hint::Previous), None)?;
        let Some(hand) = hand else {
            let rejection = extractor.last_rejection();
            let t_seg = t0.elapsed();
            self.initialised = false;
            self.hint = None;
            return Ok(self.no_hand(rejection, t_seg));
        };
        let t_seg = t0.elapsed();
        *hint = Some(hand.centre);
        points.clear();
        points.extend_from_slice(hand.points);
        labels.clear();
        weights.clear();
        alternatives.clear();
        let t1 = Instant::now();
        match source {
            Labels::Forest(forest) => {
                let c = forest.num_classes();
                dist.resize(hand.pixels.len() * c, 0.0);
                forest.predict_pixels(hand.masked_depth, hand.pixels, dist);
                if let Some(chain) = context {
                    chain.refine(hand.points, dist, context_scratch);
                }
                vote.smooth(hand.points, dist, c, vote_mm);
                for d in dist.chunks_exact(c) {
                    // The runner-up bone, when the forest is nearly as sure of it: the refined
                    // fit lets the geometry choose between the two.
                    let ((best, p), (second, p2)) = top_two(d);
                    let alt = second < BODIES && p2 >= 0.5 * p && p2 > 0.0;
                    alternatives.push(if alt { second as u8 } else { LabelImage::NONE });
                    if best < BODIES && p > 0.0 {
                        labels.push(best as u8);
                        weights.push(p);
                    } else {
                        labels.push(LabelImage::NONE);
                        weights.push(0.0);
                    }
                }
            }
            Labels::Oracle(img) => {
                for &(u, v) in hand.pixels {
                    let l = img.get(u as i32, v as i32).unwrap_or(LabelImage::NONE);
                    let ok = (l as usize) < BODIES;
                    labels.push(if ok { l } else { LabelImage::NONE });
                    weights.push(if ok { 1.0 } else { 0.0 });
                    alternatives.push(LabelImage::NONE);
                }
            }
        }
        let t_forest = t1.elapsed();
        // The masked depth lives in the extractor; the fit error reads it below, so copy it
        // into a buffer of our own (allocated once per frame size).
        // The hand's pixels are the only ones not 0 there, so only the last copy's hand is
        // cleared and this one's copied, not the whole frame.
        match masked {
            Some(m) if m.width() == frame.width() && m.height() == frame.height() => {
                let w = m.width() as usize;
                let (src, dst) = (hand.masked_depth.depth(), m.depth_mut());
                for &(x, y) in masked_pixels.iter() {
                    dst[y as usize * w + x as usize] = 0;
                }
                for &(x, y) in hand.cloud_pixels {
                    let i = y as usize * w + x as usize;
                    dst[i] = src[i];
                }
                m.intrinsics = frame.intrinsics;
            }
            _ => *masked = Some(hand.masked_depth.clone()),
        }
        masked_pixels.clear();
        masked_pixels.extend_from_slice(hand.cloud_pixels);
        let voxels = points.len();
        let labelled = labels.iter().filter(|&&l| (l as usize) < BODIES).count();
        if labelled < self.params.min_voxels {
            self.initialised = false;
            return Ok(self.no_hand(
                Some(Rejection::FewVoxels { voxels: labelled }),
                t_seg + t_forest,
            ));
        }
        let t2 = Instant::now();
        let masked = self.masked.take().expect("filled above");
        let out = self.fit_frame(frame, &masked);
        self.masked = Some(masked);
        let mut out = out?;
        out.voxels = voxels;
        out.timings = StageTimings {
            segmentation: t_seg,
            forest: t_forest,
            fit: t2.elapsed(),
        };
        self.last = Some(out.clone());
        Ok(out)
    }

    fn no_hand(&mut self, rejection: Option<Rejection>, t: Duration) -> TrackedHand {
        let mut out = match &self.last {
            Some(l) => l.clone(),
            None => self.output(&self.geo.rest.clone(), FitResidual::default(), 0, None),
        };
        out.status = Status::NoHand;
        out.rejection = rejection;
        out.voxels = 0;
        out.constraints = 0;
        out.steps = 0;
        out.timings = StageTimings {
            segmentation: t,
            ..StageTimings::default()
        };
        out
    }

    /// Per-bone weighted centroids of the labelled voxels, pushed back along the camera ray by
    /// about a bone radius (the labels see the surface, the model's centroids are inside).
    fn compute_label_centroids(&mut self) {
        self.label_centroids =
            self.geo
                .placement
                .label_centroids(&self.points, &self.labels, &self.weights, 1.0);
    }

    /// The rest model placed by the rigid transform aligning its bone centroids to the labels'.
    fn aligned_rest(&self) -> Option<[Isometry3<f32>; BODIES]> {
        let pose = self.geo.placement.place(&self.label_centroids, 0)?;
        Some(self.geo.model.bone_poses(&pose))
    }

    fn fit_frame(&mut self, frame: &DepthFrame, masked: &DepthFrame) -> Result<TrackedHand> {
        self.compute_label_centroids();
        let method = self.params.method;
        if method == Method::ForestOnly {
            return Ok(self.forest_only(frame));
        }
        if method == Method::Refined {
            return Ok(self.refined(frame, masked));
        }
        let fp = self.fit.get().clone();
        let mut status = Status::Tracked;
        let mut steps = 0;
        if !self.initialised {
            let Some(start) = self.aligned_rest() else {
                return Ok(self.no_hand(None, Duration::ZERO));
            };
            self.fitter.world.set_bone_poses(&start);
            status = Status::Initialised;
            self.initialised = true;
            self.frames_since_init = 0;
        } else if method == Method::Combined {
            // A jump: the palm's labels are far from the model's palm.
            if let Some((c, _)) = self.label_centroids[Bone::Palm.index()]
                && (self.fitter.world.centroid(Bone::Palm.index()) - c).norm() > self.params.jump_mm
                && let Some(start) = self.aligned_rest()
            {
                self.fitter.world.set_bone_poses(&start);
                status = Status::Recovered;
            }
        }
        let binding = match method {
            Method::ModelOnly if status == Status::Tracked => Binding::Nearest,
            _ => Binding::Labelled,
        };
        self.fitter
            .set_points(&self.points, &self.labels, &self.weights, binding);
        let iters = if status == Status::Tracked {
            fp.iterations
        } else {
            fp.init_iterations
        };
        steps += self.fitter.converge(iters, Some(masked), &self.geo.radius);
        let mut err = self.fitter.residual(&self.geo.model, Some(masked));

        // Recovery: a poor fit tries the labels' placement and keeps whichever explains more.
        if method == Method::Combined
            && status == Status::Tracked
            && err.total > self.params.recover_residual_mm
            && let Some(start) = self.aligned_rest()
        {
            let kept = self.fitter.world.bone_poses();
            self.fitter.world.set_bone_poses(&start);
            steps += self
                .fitter
                .converge(fp.init_iterations, Some(masked), &self.geo.radius);
            let e2 = self.fitter.residual(&self.geo.model, Some(masked));
            if e2.total < err.total {
                err = e2;
                status = Status::Recovered;
            } else {
                self.fitter.world.set_bone_poses(&kept);
            }
        }

        if method == Method::Combined && self.params.estimate_scale {
            self.search_scale(masked, &mut err)?;
        }
        self.frames_since_init += 1;
        let poses = self.fitter.world.bone_poses();
        let mut out = self.output(&poses, err, steps, Some(frame));
        out.status = status;
        out.constraints = self.fitter.constraint_count();
        Ok(out)
    }

    /// The online hand-size estimate: on some frames, the model at a slightly smaller and a
    /// slightly larger scale is posed like the current fit, converged on the same constraints,
    /// and kept if its fit error is lower.
    fn search_scale(&mut self, masked: &DepthFrame, err: &mut FitResidual) -> Result<()> {
        let n = self.frames_since_init;
        let calibrating = n < self.params.calibration_frames;
        let due = if calibrating {
            n % 3 == 2
        } else {
            self.params.scale_recheck_frames > 0
                && n.is_multiple_of(self.params.scale_recheck_frames)
        };
        if !due {
            return Ok(());
        }
        let step = if calibrating { self.scale_step } else { 0.02 };
        let pose = self
            .geo
            .model
            .pose_from_bone_poses(&self.fitter.world.bone_poses());
        let (lo, hi) = self.params.scale_range;
        let mut best: Option<(f32, FitResidual, ModelGeometry, Fitter)> = None;
        for s in [self.scale * (1.0 - step), self.scale * (1.0 + step)] {
            if s < lo || s > hi {
                continue;
            }
            let geo = ModelGeometry::new(scaled_model(&self.base_model, s)?);
            let mut f = build_fitter(&geo.model, &self.params.world, &self.fit)?;
            f.world.set_bone_poses(&geo.model.bone_poses(&pose));
            f.set_points(&self.points, &self.labels, &self.weights, Binding::Labelled);
            f.converge(
                self.fit.get().init_iterations / 2,
                Some(masked),
                &geo.radius,
            );
            let e = f.residual(&geo.model, Some(masked));
            if best.as_ref().is_none_or(|b| e.total < b.1.total) {
                best = Some((s, e, geo, f));
            }
        }
        match best {
            // A margin keeps noise from walking the scale about.
            Some((s, e, geo, f)) if e.total < err.total * 0.98 => {
                self.scale = s;
                self.geo = geo;
                self.fitter = f;
                *err = e;
            }
            _ if calibrating => self.scale_step = (self.scale_step * 0.5).max(0.01),
            _ => {}
        }
        Ok(())
    }

    /// The forest-only estimate: joints interpolated between the bones' label centroids; bones
    /// without labels take the centroid of the rigidly aligned rest model.
    fn forest_only(&mut self, frame: &DepthFrame) -> TrackedHand {
        let placed = self.aligned_rest().unwrap_or(self.geo.rest);
        let model_c = self.geo.model.bone_centroids(&placed);
        let c: [Point3<f32>; BODIES] =
            std::array::from_fn(|b| self.label_centroids[b].map_or(model_c[b], |(p, _)| p));
        let joints: [Point3<f32>; 16] = std::array::from_fn(|j| {
            let (a, b, t) = self.geo.icvl_pairs[j];
            c[a] + (c[b] - c[a]) * t
        });
        let mut out = self.output(&placed, FitResidual::default(), 0, Some(frame));
        out.centroids = c;
        out.joints = joints;
        out.joints_uvd = joints.map(|p| frame.intrinsics.xyz_to_uvd(&p));
        out.status = Status::Tracked;
        out
    }

    fn output(
        &self,
        poses: &[Isometry3<f32>; BODIES],
        residual: FitResidual,
        steps: usize,
        frame: Option<&DepthFrame>,
    ) -> TrackedHand {
        let model = &self.geo.model;
        let joints = model.icvl_joints(poses);
        let joints_uvd = match frame {
            Some(f) => joints.map(|p| f.intrinsics.xyz_to_uvd(&p)),
            None => joints,
        };
        TrackedHand {
            status: Status::Tracked,
            rejection: None,
            bone_poses: *poses,
            pose: model.pose_from_bone_poses(poses),
            centroids: model.bone_centroids(poses),
            joints,
            joints_uvd,
            residual,
            scale: self.scale,
            voxels: 0,
            constraints: 0,
            steps,
            timings: StageTimings::default(),
        }
    }
}

/// A fitter in a fresh world of `model`.
fn build_fitter(model: &HandModel, world: &WorldParams, fit: &ValidFitParams) -> Result<Fitter> {
    let world = HandWorld::new(&HandSpec::from_model(model), world)?;
    Ok(Fitter::new(world, fit.clone()))
}
