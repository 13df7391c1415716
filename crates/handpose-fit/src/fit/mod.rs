//! Point-to-surface constraints (the paper's Eq. 4) and the per-frame convergence loop.
//!
//! Each labelled voxel is bound to its labelled body (or, when another body's surface lies
//! clearly nearer, to that one: [`FitParams::reassign_margin_mm`]) as a point-to-plane residual:
//! the closest surface point, or where the camera ray enters the body when the body lies in front
//! of the voxel, and the surface normal there. Per body and step, the damped least-squares rigid
//! motion of those residuals is the target of an implicit spring that rapier solves together with
//! the joints, their limits and the contacts ([`crate::world::Pull`]): the data constraints live
//! inside the solver with a bounded force, as in the reference tracker, so a stiff pull is stable
//! on light finger bones and the residual shrinks by a large fraction every step. A body's pull
//! grows with its label weight (not its mass); the forearm's is scaled down and its cut end
//! ignored.

mod bind;
mod sums;

use crate::world::{BODIES, HandWorld};
use crate::{Error, Result};
use handpose_depth::{DepthFrame, Intrinsics};
use nalgebra::{Isometry3, Point3};

/// Settings of the constraints and of the convergence loop, unchecked; [`FitParams::check`]
/// validates them.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParams {
    /// Label weight of the pull keeping a body without labels behind the surface, per
    /// `unseen_weight` (a nominal count of points).
    pub nominal_points: f32,
    /// Huber threshold of a point's residual, mm: beyond it the point pulls with a constant force,
    /// so that mislabelled voxels cannot overpower the joints.
    pub point_cap_mm: f32,
    /// At most this many constraint points per body and frame (evenly subsampled).
    pub max_points_per_body: usize,
    /// Simulation steps per frame at most.
    pub iterations: usize,
    /// Simulation steps per frame at least.
    pub min_iterations: usize,
    /// Steps on the frame the model was (re)initialised on.
    pub init_iterations: usize,
    /// The frame has converged when no body centroid moved more than this in one step, mm.
    pub settle_mm: f32,
    /// Weight (relative to `nominal_points` labels) of the pull keeping a body without labels
    /// behind the observed surface and inside the silhouette; 0 turns it off.
    pub unseen_weight: f32,
    /// Fraction of its flexion range towards which an unseen finger bone's joint relaxes.
    pub unseen_curl: f32,
    /// Stiffness of that relaxation (rapier motor, 1/s²); 0 turns it off.
    pub unseen_curl_stiffness: f32,
    /// Stiffness of a body's pull per unit of label weight, kg/s² (force per mm of its
    /// centroid's offset from the target; the turn's stiffness scales with the points' levers).
    pub stiffness: f32,
    /// Damping of the pull as a fraction of critical for the body alone (the bodies' own
    /// velocity damping, [`crate::WorldParams`], acts besides).
    pub damping_ratio: f32,
    /// Levenberg–Marquardt damping of each body's target motion, times the diagonal of its
    /// normal equations: directions the data hardly constrains stay put.
    pub lm_damping: f32,
    /// Largest shift of a body's target from its pose per step, mm.
    pub max_shift_mm: f32,
    /// Largest turn of a body's target from its pose per step, rad.
    pub max_turn: f32,
    /// The pull's largest force: the stiffness times this stretch, mm (its largest torque: the
    /// angular stiffness times this / 20 mm, rad). The joints win beyond it.
    pub motor_cap_mm: f32,
    /// Weight of a forearm point relative to a hand point: the segmentation cuts the forearm
    /// wherever its sphere ends, and its mass would otherwise not matter.
    pub forearm_weight: f32,
    /// A point behind its body binds along the face normal at the camera ray's entry (the normal
    /// part of the depth gap) rather than along the ray (the whole gap).
    pub normal_binding: bool,
    /// A point binds to another body than its label's when that body's surface is nearer by
    /// more than this margin divided by `1 − p` (`p` the label's probability, so a sure label
    /// keeps its point), mm; 0 binds by the labels alone (the paper).
    pub reassign_margin_mm: f32,
}

impl Default for FitParams {
    fn default() -> Self {
        FitParams {
            nominal_points: 8.0,
            point_cap_mm: 20.0,
            max_points_per_body: 24,
            iterations: 8,
            min_iterations: 2,
            init_iterations: 30,
            settle_mm: 0.05,
            unseen_weight: 0.5,
            unseen_curl: 0.4,
            unseen_curl_stiffness: 100.0,
            stiffness: 10.0,
            damping_ratio: 0.0,
            lm_damping: 0.3,
            max_shift_mm: 20.0,
            max_turn: 0.35,
            motor_cap_mm: 20.0,
            forearm_weight: 1.0,
            normal_binding: true,
            reassign_margin_mm: 3.0,
        }
    }
}

impl FitParams {
    /// Validates every parameter; the error names the first that is out of range.
    pub fn check(self) -> Result<ValidFitParams> {
        let bad = |name: &'static str, message: String| Err(Error::Param { name, message });
        let pos = |x: f32| x.is_finite() && x > 0.0;
        for (name, x) in [
            ("nominal_points", self.nominal_points),
            ("point_cap_mm", self.point_cap_mm),
            ("settle_mm", self.settle_mm),
            ("stiffness", self.stiffness),
            ("max_shift_mm", self.max_shift_mm),
            ("max_turn", self.max_turn),
            ("motor_cap_mm", self.motor_cap_mm),
        ] {
            if !pos(x) {
                return bad(name, format!("{x} is not a positive number"));
            }
        }
        for (name, x) in [
            ("damping_ratio", self.damping_ratio),
            ("lm_damping", self.lm_damping),
            ("forearm_weight", self.forearm_weight),
            ("reassign_margin_mm", self.reassign_margin_mm),
            ("unseen_weight", self.unseen_weight),
            ("unseen_curl_stiffness", self.unseen_curl_stiffness),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return bad(name, format!("{x} is not a number >= 0"));
            }
        }
        if self.iterations == 0
            || self.min_iterations > self.iterations
            || self.init_iterations == 0
        {
            return bad(
                "iterations",
                format!(
                    "need 1 <= min_iterations ({}) <= iterations ({}) and init_iterations ({}) >= 1",
                    self.min_iterations, self.iterations, self.init_iterations
                ),
            );
        }
        if self.max_points_per_body == 0 {
            return bad("max_points_per_body", "must be at least 1".into());
        }
        Ok(ValidFitParams(self))
    }
}

/// Checked [`FitParams`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidFitParams(FitParams);

impl ValidFitParams {
    /// The parameters.
    pub fn get(&self) -> &FitParams {
        &self.0
    }
}

/// How voxels find their body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Binding {
    /// To the body the label names (the paper).
    Labelled,
    /// To whichever body is nearest (Melax's model-only tracker).
    Nearest,
}

/// The fit's residual: how far the model is from explaining the cloud (mm). Not an error
/// against the ground truth, which the fit never sees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitResidual {
    /// Mean point-to-surface distance of the constraint points.
    pub mean_distance: f32,
    /// Mean over bones of the largest distance of the bone's points (the 90th percentile, so
    /// that one stray label does not decide it).
    pub bone_worst: f32,
    /// Mean over the bone centroids and fingertips of how far each floats in free space: in
    /// front of the observed surface, or off the hand's silhouette (counted as `OFF_SILHOUETTE_MM`).
    pub free_space: f32,
    /// `bone_worst + free_space`: what recovery and the size search minimise.
    pub total: f32,
}

/// Penalty of a model point that projects off the hand's silhouette, mm.
pub const OFF_SILHOUETTE_MM: f32 = 20.0;

/// The model in its world plus every per-frame buffer: no allocation per frame.
pub struct Fitter {
    /// The simulation.
    pub world: HandWorld,
    params: FitParams,
    // Constraint points of this frame (selected, subsampled) with their bodies and weights.
    pts: Vec<Point3<f32>>,
    body: Vec<u8>,
    weight: Vec<f32>,
    dist: Vec<f32>,
    // Per-body scratch.
    counts: [usize; BODIES],
    scratch: Vec<f32>,
    assigned: Vec<u8>,
    prev: [Point3<f32>; BODIES],
}

impl Fitter {
    /// A fitter around a built world.
    pub fn new(world: HandWorld, params: ValidFitParams) -> Fitter {
        Fitter {
            world,
            params: params.0,
            pts: Vec::with_capacity(BODIES * 64),
            body: Vec::with_capacity(BODIES * 64),
            weight: Vec::with_capacity(BODIES * 64),
            dist: Vec::with_capacity(BODIES * 64),
            counts: [0; BODIES],
            scratch: Vec::with_capacity(256),
            assigned: Vec::with_capacity(1024),
            prev: [Point3::origin(); BODIES],
        }
    }

    /// The parameters.
    pub fn params(&self) -> &FitParams {
        &self.params
    }

    /// Number of constraint points in use this frame.
    pub fn constraint_count(&self) -> usize {
        self.pts.len()
    }

    /// Constraint points per body this frame.
    pub fn counts(&self) -> &[usize; BODIES] {
        &self.counts
    }

    /// Sets this frame's constraints from labelled points. `labels[i]` is a bone (0..17) or
    /// anything else to skip the point; `weights[i]` is its confidence in `[0, 1]`. With
    /// [`Binding::Nearest`] the labels are ignored and each point goes to its nearest body
    /// at the current pose. Bodies with more points than `max_points_per_body` keep an even
    /// subsample (every k-th in input order), which is deterministic.
    pub fn set_points(
        &mut self,
        points: &[Point3<f32>],
        labels: &[u8],
        weights: &[f32],
        binding: Binding,
    ) {
        self.pts.clear();
        self.body.clear();
        self.weight.clear();
        let n = points.len().min(labels.len()).min(weights.len());
        let mut total = [0usize; BODIES];
        let assign = |fitter: &Fitter, i: usize| -> Option<usize> {
            match binding {
                Binding::Labelled => {
                    let l = labels[i] as usize;
                    (l < BODIES && weights[i] > 0.0).then_some(l)
                }
                Binding::Nearest => Some(fitter.nearest_body(&points[i])),
            }
        };
        // Two passes: count per body, then keep every k-th so the subsample spans the body.
        let mut assigned = std::mem::take(&mut self.assigned);
        assigned.clear();
        for i in 0..n {
            let b = assign(self, i).map_or(u8::MAX, |b| b as u8);
            assigned.push(b);
            if (b as usize) < BODIES {
                total[b as usize] += 1;
            }
        }
        let cap = self.params.max_points_per_body.max(1);
        let mut seen = [0usize; BODIES];
        self.counts = [0; BODIES];
        for (i, &b) in assigned.iter().enumerate() {
            if b as usize >= BODIES {
                continue;
            }
            let b = b as usize;
            let k = seen[b];
            seen[b] += 1;
            // Keep point k when it crosses a multiple of total/cap.
            let keep = total[b] <= cap || (k * cap) / total[b] != ((k + 1) * cap) / total[b];
            if keep {
                self.pts.push(points[i]);
                self.body.push(b as u8);
                self.weight.push(match binding {
                    Binding::Labelled => weights[i].clamp(0.0, 1.0),
                    Binding::Nearest => 1.0,
                });
                self.counts[b] += 1;
            }
        }
        self.assigned = assigned;
    }

    /// The body whose surface is nearest `q` (bounding spheres prune the projections).
    pub fn nearest_body(&self, q: &Point3<f32>) -> usize {
        let mut best = (0usize, f32::MAX);
        let mut lower = [(0usize, 0.0f32); BODIES];
        for (b, l) in lower.iter_mut().enumerate() {
            let (c, r) = self.world.bounding_sphere(b);
            let cw = self.world.bone_pose(b) * c;
            *l = (b, ((q - cw).norm() - r).max(0.0));
        }
        lower.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        for &(b, lb) in &lower {
            if lb >= best.1 {
                break;
            }
            let (s, inside) = self.world.project(b, q);
            let d = if inside { 0.0 } else { (q - s).norm() };
            if d < best.1 {
                best = (b, d);
            }
        }
        best.0
    }

    /// Runs the convergence loop on the current constraints: at most `iterations` steps (at
    /// least `min_iterations`), stopping once the pose stops moving. Returns the steps taken.
    /// `masked` (the hand's depth, non-hand = 0) keeps unseen bodies behind the surface and
    /// inside the silhouette, `radius[b]` behind it.
    pub fn converge(
        &mut self,
        iterations: usize,
        masked: Option<&DepthFrame>,
        radius: &[f32; BODIES],
    ) -> usize {
        for b in 0..BODIES {
            self.prev[b] = self.world.centroid(b);
        }
        // Finger bones without data relax towards a light curl (joint motors), the others
        // are free.
        for b in 2..BODIES {
            let prior = (self.params.unseen_curl_stiffness > 0.0 && self.counts[b] < 3)
                .then_some(self.params.unseen_curl);
            self.world
                .set_flex_prior(b, prior, self.params.unseen_curl_stiffness);
        }
        let mut steps = 0;
        for it in 0..iterations {
            self.apply_pull(masked, radius);
            self.world.step();
            steps += 1;
            let mut moved = 0.0f32;
            for b in 0..BODIES {
                let c = self.world.centroid(b);
                moved = moved.max((c - self.prev[b]).norm());
                self.prev[b] = c;
            }
            if it + 1 >= self.params.min_iterations && moved < self.params.settle_mm {
                break;
            }
        }
        self.world.clear_forces();
        for b in 0..BODIES {
            self.world.set_pull(b, None);
        }
        steps
    }

    /// The residual of the current pose against the current constraints (recomputing each
    /// point's distance) and, when given, the masked depth frame (non-hand = 0).
    pub fn residual(
        &mut self,
        model: &handpose_model::HandModel,
        masked: Option<&DepthFrame>,
    ) -> FitResidual {
        let poses = self.world.bone_poses();
        let com: [Point3<f32>; BODIES] = std::array::from_fn(|b| self.world.centroid(b));
        self.dist.clear();
        for i in 0..self.pts.len() {
            let d = self
                .bind_reassigned(i, &poses, &com)
                .map_or(0.0, |(_, _, _, r)| r.abs());
            self.dist.push(d);
        }
        let n = self.dist.len();
        let mean_distance = if n > 0 {
            self.dist.iter().sum::<f32>() / n as f32
        } else {
            0.0
        };
        // Per-bone 90th percentile of the distances.
        let mut worst_sum = 0.0;
        let mut bones = 0;
        for b in 0..BODIES {
            self.scratch.clear();
            for i in 0..n {
                if self.body[i] as usize == b {
                    self.scratch.push(self.dist[i]);
                }
            }
            if self.scratch.len() < 3 {
                continue;
            }
            self.scratch.sort_by(f32::total_cmp);
            let k = ((self.scratch.len() as f32 * 0.9) as usize).min(self.scratch.len() - 1);
            worst_sum += self.scratch[k];
            bones += 1;
        }
        let bone_worst = if bones > 0 {
            worst_sum / bones as f32
        } else {
            0.0
        };
        let free_space = masked.map_or(0.0, |f| free_space_penalty(model, &poses, f));
        FitResidual {
            mean_distance,
            bone_worst,
            free_space,
            total: bone_worst + free_space,
        }
    }
}

/// Mean over bone centroids and fingertips of how far each lies in front of the observed
/// surface, or [`OFF_SILHOUETTE_MM`] where it projects off the hand.
pub fn free_space_penalty(
    model: &handpose_model::HandModel,
    poses: &[Isometry3<f32>; BODIES],
    masked: &DepthFrame,
) -> f32 {
    let k: Intrinsics = masked.intrinsics;
    let mut sum = 0.0;
    let mut n = 0;
    let mut probe = |q: Point3<f32>, margin: f32| {
        n += 1;
        if q.z <= 1.0 {
            sum += OFF_SILHOUETTE_MM;
            return;
        }
        let uv = k.project(&q);
        match masked.get(uv.x.round() as i32, uv.y.round() as i32) {
            Some(d) if d > 0 => {
                let front = d as f32 - q.z - margin;
                if front > 0.0 {
                    sum += front.min(2.0 * OFF_SILHOUETTE_MM);
                }
            }
            _ => sum += OFF_SILHOUETTE_MM,
        }
    };
    for (b, pose) in poses.iter().enumerate() {
        // A centroid sits about a bone radius behind the surface; allow a few mm of noise.
        probe(pose * model.bones[b].centroid, 3.0);
    }
    for f in handpose_model::Finger::ALL {
        probe(model.landmark(handpose_model::Landmark::Tip(f), poses), 3.0);
    }
    sum / n as f32
}
