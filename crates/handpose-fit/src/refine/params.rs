//! The refinement's settings and their validation.

use super::label_motion::TurnLimits;
use super::priors::PriorWeights;
use crate::{Error, Result};

/// Settings of the refinement, unchecked; [`RefineParams::check`] validates them.
#[derive(Clone, Debug, PartialEq)]
pub struct RefineParams {
    /// Gauss–Newton steps per tracked frame.
    pub iterations: usize,
    /// Steps of an initialisation.
    pub init_iterations: usize,
    /// Steps each of the initialisation's starting shapes takes before the best of them
    /// alone takes the rest of `init_iterations`.
    pub init_trial_iterations: usize,
    /// The same for a fresh start tried while tracking (a poorly fitted frame), which must
    /// only tell whether another basin is clearly better: most such tries lose to the track.
    pub recover_trial_iterations: usize,
    /// After an initialisation each digit tries a few flexions of its own and keeps the one
    /// that explains the frame best (see [`Refiner::initialise`](super::Refiner::initialise)).
    pub digit_starts: bool,
    /// Residuals beyond this (mm) count linearly, not quadratically (Huber).
    pub huber_mm: f32,
    /// Each labelled point weighs its label's probability (`Observation::weights`) to this
    /// power: 1 the probability, 0 the same for every labelled point.
    pub probability_power: f32,
    /// Weight of a forearm point relative to a hand point: the forearm is cut at a varying
    /// length by the segmentation and is the least reliable body.
    pub forearm_weight: f32,
    /// At most this many points per bone take part (an even subsample of more), so that the
    /// big palm and forearm do not drown the fingers, and a frame's cost is bounded.
    pub points_per_bone: usize,
    /// Weight of the pull of each labelled bone's centroid towards its labels' centroid, at
    /// the start of an initialisation; it fades to nothing over the initialisation's steps.
    /// The point-to-plane terms alone have a narrow basin; the centroids' is wide.
    pub centroid_weight: f32,
    /// The same pull while tracking, only beyond `centroid_slack_mm`: it never biases a fit
    /// that is right (the labels' centroid is that of the visible part only), but it pulls a
    /// bone out of a wrong basin, such as a finger curled where the labels lie straight.
    pub centroid_tracking_weight: f32,
    /// See `centroid_tracking_weight` (mm).
    pub centroid_slack_mm: f32,
    /// Weight of one silhouette sample (relative to one data point).
    pub silhouette_weight: f32,
    /// Silhouette residuals beyond this (mm, in the sample's plane) count linearly (Huber).
    pub silhouette_huber_mm: f32,
    /// Weight of one free-space sample.
    pub free_space_weight: f32,
    /// The prior terms.
    pub priors: PriorWeights,
    /// Levenberg–Marquardt damping relative to the diagonal, at the start of a frame.
    pub damping: f32,
    /// A step whose largest change is below this (mm, or mrad for angles) ends the frame.
    pub settle: f32,
    /// Fraction of the last frame's motion (palm and joint angles) carried into the next
    /// frame's starting pose: the momentum the rigid-body simulation has, as a prediction.
    pub momentum: f32,
    /// A tracked frame whose labelled points lie farther than this from their bones (RMS, mm)
    /// and farther than `recover_ratio` times the recent typical RMS also tries a fresh
    /// initialisation and keeps whichever explains the data better. The typical RMS depends
    /// on the labels (a forest's are noisier than a renderer's), hence the ratio.
    pub recover_rms_mm: f32,
    /// See `recover_rms_mm`.
    pub recover_ratio: f32,
    /// `recover_ratio` times the typical RMS counts up to this (mm) at most, however large
    /// the typical has grown (`f32::MAX`: no cap); `recover_rms_mm` still holds as the floor
    /// (a very large one turns recovery off).
    pub recover_rms_max_mm: f32,
    /// A tracked frame whose fit energy (data and model-to-data terms) per labelled point is
    /// more than this times the recent typical also counts as poor, whatever its data RMS,
    /// and tries the recovery's steps, palm and digits (not a fresh start, which the RMS
    /// alone decides): a track that slid into a wrong pose can still lie near the points
    /// while the silhouette and free space show it (a very large value turns the test off).
    pub recover_energy_ratio: f32,
    /// A frame poor by its energy alone (see `recover_energy_ratio`) whose tries all lost
    /// lets the next ones try only every this many frames (1: every frame).
    pub recover_energy_every: usize,
    /// A poor tracked frame (see `recover_rms_mm`) tries a fresh initialisation only when
    /// this share of its points, those nearest their bones, is poor too (1: every point).
    pub recover_keep: f32,
    /// A poorly fitted tracked frame (see `recover_rms_mm`) first takes this many more steps
    /// from where its steps left it, correspondences searched afresh; the fresh
    /// initialisation is still tried, and must then beat the longer track. 0: none.
    pub recover_extra_iterations: usize,
    /// A poorly fitted tracked frame (see `recover_rms_mm`) also tries the digits' flexions
    /// on its track, as a fresh start does (`digit_starts`), before the fresh start is
    /// tried: the fresh start must then beat a track that had the same trial.
    pub recover_digits: bool,
    /// A poorly fitted tracked frame (see `recover_rms_mm`) after a well fitted one also
    /// tries the last frame's angles with the palm placed afresh on the labels' centroids, as
    /// a fresh start places its shapes. That is a jump too: it replaces the track only with
    /// an energy `recover_gain` times the track's, and a fresh start tried after it must
    /// then beat it (by any margin) as well as the track before it (by `recover_gain`).
    pub recover_replace: bool,
    /// A tracked frame in which a digit's summed flexion changed by more than this (degrees)
    /// from the last frame's also tries the digits' flexions (`digit_starts`' trial) and keeps
    /// the better: a finger that closes or opens that far in a frame has as often been pulled
    /// into the wrong basin by its neighbours' points or the silhouette as followed the hand.
    /// `None`: never.
    pub flexion_jump_deg: Option<f32>,
    /// The points a bone the flexion jump's trial compares the flexions on.
    pub flexion_jump_points_per_bone: usize,
    /// A fresh initialisation replaces the tracked pose only when its energy is below this
    /// fraction of the tracked pose's: a fresh start that is barely better is as likely a
    /// wrong pose that happens to fit the frame's noise, and a switch is a jump in the track.
    pub recover_gain: f32,
    /// Each tracked frame starts with the palm moved by as much as the labels moved since
    /// the last frame (the bones' label centroids, each bone seen in both frames): a
    /// prediction from the data, where momentum would be one from the noisy fits.
    pub follow_labels: bool,
    /// With `follow_labels`, the palm also turns as the labels turned, when they tell it
    /// and the turned start explains the frame better ([`mod@super::label_motion`]); `None`: the
    /// shift alone.
    pub follow_turn: Option<TurnLimits>,
    /// A point lying nearer than this (mm) to another bone's surface than to its labelled
    /// bones' is matched to that bone instead (articulated ICP's nearest-surface
    /// correspondence, the labels breaking ties); `None`: the labels decide.
    pub reassign_mm: Option<f32>,
    /// The correspondences are searched afresh every this many steps (and after a step
    /// is undone); in between each point keeps its bone.
    pub reassign_every: usize,
    /// Weight of the self-collision term between neighbouring digits' bones
    /// ([`super::collision`]); 0: off.
    pub collision_weight: f32,
    /// Estimate the hand's size (a scale of the model) with the pose; otherwise it stays as
    /// set ([`Refiner::set_scale`](super::Refiner::set_scale)).
    pub estimate_scale: bool,
    /// Smallest and largest scale.
    pub scale_range: (f32, f32),
    /// Spread of adult hand sizes about the model's, as a standard deviation of the log
    /// scale (Buchholz et al. 1992: hand length varies by about 7 % across adults).
    pub scale_prior_sd: f32,
    /// Weight holding the scale to the previous frame's (per unit of log scale): a hand does
    /// not change size, so once the data have spoken it moves only slowly.
    pub scale_temporal: f32,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            // Over 20 held-out sequences (seeds 31337, 4242, 777; 3000 frames) with the demo's
            // forest: 8 steps 7.51 mm, 6 steps 7.22 mm, 6 steps stopping at 1 mm 7.49 mm.
            iterations: 6,
            init_iterations: 30,
            // 10 (each start 10 steps, the best 20 more), with recover_gain 0.6, over the 20
            // held-out sequences: 6.68 mm, 85.5 % within 40 mm, fit 5.19 ms a frame on average,
            // against 6.65 mm, 87.5 %, 7.73 ms with every start taking all 30.
            init_trial_iterations: 30,
            // 10: over 40 held-out sequences (seeds 31337, 4242, 777, 999, 2024; 6000 frames)
            // with the demo's forest, 5.98 mm mean joint error, 91.1 % of frames within 40 mm,
            // 1.70 re-initialisations per 100 frames, against 6.08 mm, 90.9 %, 1.82 with 30
            // (15: 6.03 mm, 90.5 %, 1.67); oracle labels 2.35 against 2.37 mm. The bench's
            // fit p95 fell from 25 to 17 ms: a try is 3 × 10 + 20 steps, not 3 × 30.
            recover_trial_iterations: 10,
            // Over the 20 held-out sequences with the demo's forest: 4.79 mm mean joint error,
            // 95.7 % of frames within 40 mm, 2.10 (re)initialisations per 100 frames, against
            // 5.48 mm, 93.7 %, 2.10 without; oracle labels 2.40 mm, 98.4 % against 2.43, 98.0 %.
            // On the SR305 open palm (demo forest) 4 of 8 frames have every digit straight
            // against 2 (a middle and a ring finger were fitted fully curled), 92.0 % of the
            // digits inside the mask against 90.5 %. The same trial on every poorly fitted
            // tracked frame too: 5.38 mm, 93.0 %, 1.37 per 100; oracle 2.41 mm; SR305 the same.
            digit_starts: true,
            // Measured on held-out sequences with the demo's forest (4 x 150 frames): Huber 5 mm
            // 28.3 mm mean joint error, 10 mm 25.9, 20 mm (with 64 points per bone) 20.9: a
            // forest's labels put many points a finger's width off, and a wide Huber lets the
            // many right ones outvote them.
            huber_mm: 20.0,
            // 0: over the 20 held-out sequences with the demo's forest, 5.48 mm mean joint
            // error, 93.7 % of frames within 40 mm, 2.10 inits per 100 frames with every
            // labelled point weighing the same; power 0.5 5.51 mm, 92.2 %, 2.90; power 1 (the
            // probability) 6.65 mm, 87.5 %, 2.77; the probability over its frame's mean 5.97 mm,
            // 91.3 %. The points the forest is least sure of lie at the digits' ends and edges,
            // where the digits' extent is read. On the 8 real SR305 open-palm frames the two
            // forests disagree: demo forest 90.5 / 81.5 / 75.5 % of the digits inside the mask
            // for powers 0 / 0.5 / 1, the `ci` forest 83.1 / 90.7 / 92.0 %.
            probability_power: 0.0,
            forearm_weight: 0.3,
            // 24 points per bone: 23.7 mm, 20 % of frames within 40 mm, 3.3 ms; 64: 20.9 mm,
            // 46.7 %, about 6 ms (the same held-out sequences): accuracy first.
            points_per_bone: 64,
            centroid_weight: 4.0,
            // Off while tracking: with a forest's labels the centroids are biased by the
            // mislabelled points (24.6 against 25.9 mm on the held-out sequences).
            centroid_tracking_weight: 0.0,
            centroid_slack_mm: 10.0,
            // 2: over the 20 held-out sequences 4 gave 6.20 mm, 2 5.48, 1 5.11, 0.5 4.56, 0.25
            // 5.04, 0 5.45 (the figures move by ±0.5 mm with any change); on the real SR305
            // open palm (demo forest) 2 keeps 90.5 % of the digits inside the mask, 1 87.6 %,
            // 0.5 83.4 %, 0 79.6 %: the real frames need it.
            silhouette_weight: 2.0,
            // 20 (as the data term's): 5 and 10 mm gave 5.42 and 5.25 mm held out, 87.9 and
            // 89.7 % inside the mask on the SR305 open palm (20: 5.48 mm, 90.5 %).
            silhouette_huber_mm: 20.0,
            free_space_weight: 2.0,
            priors: PriorWeights {
                temporal: 3.0,
                temporal_hidden: 5.0,
                coupling: 20.0,
                dip_pip_ratio: 0.67,
            },
            damping: 1e-3,
            settle: 0.2,
            // None: carried on from noisy fits, the motion amplified the forest's noise until the
            // track diverged (79 mm against 28 mm on the held-out sequences; 0.2 gave 35 mm).
            momentum: 0.0,
            recover_rms_mm: 3.0,
            recover_ratio: 1.8,
            // Over the three held-out panels with the demo's forest: 4.78 / 5.48 / 4.81 mm,
            // 94.6 / 94.2 / 96.5 % within 40 mm, against 4.92 / 5.48 / 7.12 mm, 94.4 / 94.2 /
            // 94.3 % with no cap; 10 mm: 4.92 / 5.48 / 4.97 mm; 6 mm: 4.75 / 5.75 / 4.78 mm.
            // At 8 mm two sequences change. Seed 2468's sequence 1: its first frames'
            // segmentation finds the arm, and the track then lay flipped along the hand with
            // an RMS of 8-10 mm that had become its typical (124.2 mm mean joint error; now
            // 31.6 mm, the frames from 17 on 2-4 mm). Seed 4242's sequence 1: 9.43 -> 3.64 mm.
            // Re-initialisations, the perturbed starts and the SR305 open palm are unchanged.
            recover_rms_max_mm: 8.0,
            // Session 25, over the three held-out panels (120 sequences) with the demo's
            // forest: 4.28 / 5.18 / 4.65 mm mean joint error against 4.78 / 5.48 / 4.81 with
            // no energy test (82 sequences better by more than 0.05 mm, 16 worse), 96.4 / 95.1
            // / 96.7 % of frames within 40 mm against 94.6 / 94.2 / 96.5, re-initialisations
            // per 100 frames 0.42 / 0.55 / 0.53 (in view 0.04 / 0.33 / 0.26); oracle 2.03 /
            // 2.05 / 1.94 against 2.08 / 2.21 / 2.06 mm. The price is on the bad stretches,
            // which now try their recovery on more frames: +30 % of the bench's instructions
            // (docs/results.md, session 25).
            recover_energy_ratio: 2.0,
            // Trying again only every 5th frame once the tries lost: 4.29 / 5.19 / 4.63 mm,
            // 96.4 / 95.0 / 96.7 %, 0.38 / 0.58 / 0.55 (0.04 / 0.33 / 0.31), oracle 2.04 /
            // 2.05 / 1.95 mm, perturbed starts 113 of 120 within 3 frames (every frame: the
            // same 113), and the bench's fit mean 2.90-2.95 ms against 3.16-3.67 every frame
            // and 2.26-2.31 with no energy test (docs/results.md).
            recover_energy_every: 5,
            // 0.95, with `recover_replace` (session 22), over the three held-out panels (120
            // sequences) with the demo's forest: 4.92 / 5.48 / 7.12 mm mean joint error,
            // 0.32 / 0.38 / 0.43 re-initialisations per 100 frames (0.09 / 0.40 / 0.31 where
            // the hand stays in view); of 120 perturbed starts (`eval --perturb`, 20 sequences)
            // 108 back within 3 frames, 5 not at all. 1: 4.88 / 5.37 / 7.07 mm, 0.62 / 0.85 /
            // 0.95 (0.31 / 0.47 / 0.97), 110 and 3; 0.9: 4.93 / 5.48 / 7.32 mm, 0.22 / 0.35 /
            // 0.30 (0.00 / 0.33 / 0.10), 108 and 6. Before either (every point, no placing
            // afresh): 4.88 / 5.35 / 7.19 mm, 0.65 / 0.88 / 1.02 (0.40 / 0.53 / 1.18), 102 and 7;
            // 0.9 alone 91 and 16: without the articulation placed afresh, a fresh start is
            // what brought a wrong track back.
            recover_keep: 0.95,
            // Over 120 held-out sequences (seeds 31337, 4242, 777, 999, 2024 | 4711, 8080,
            // 1234, 5555 | 2468, 1357, 8642, 9753) with the demo's forest: 5.25 / 6.18 /
            // 7.53 mm mean joint error, 0.82 / 1.25 / 1.23 re-initialisations per 100 frames,
            // against 5.29 / 6.44 / 7.69 mm, 1.07 / 1.75 / 1.65 with none; 6 steps 5.20 /
            // 6.21 / 7.55 mm, 0.88 / 1.23 / 1.25; 15 5.24 / 6.30 / 7.51, 0.80 / 1.25 / 1.17.
            // Oracle labels 2.12 / 2.19 / 2.25 mm, 0.62 / 1.05 / 0.82, against 2.11 / 2.18 /
            // 2.24, 0.75 / 1.33 / 1.10. Taking the longer track without a fresh start when it
            // fits (6 steps) gave 0.60 / 1.00 / 0.92 re-initialisations, 5.14 / 6.06 / 7.61 mm,
            // but on the SR305 open palm two frames kept fingers curled that a fresh start
            // straightens (89.3 % inside the mask, 4 of 8 frames straight, against 91.6 %, 6).
            recover_extra_iterations: 10,
            // Over the 120 held-out sequences with the demo's forest: 5.19 / 6.07 / 7.63 mm,
            // 0.58 / 0.93 / 0.95 re-initialisations per 100 frames, against 5.25 / 6.18 /
            // 7.53 mm, 0.82 / 1.25 / 1.23 without; oracle labels 2.11 / 2.20 / 2.25 mm,
            // 0.45 / 0.85 / 0.68 against 2.12 / 2.19 / 2.25, 0.62 / 1.05 / 0.82. Of the
            // re-initialisations without it on panels B and C, 130 of 149 replaced a track
            // within 20 mm of the truth, and no better on average (6.0 mm before, 6.3 after).
            // The SR305 open palm is unchanged (91.6 % inside the mask, 6 of 8 frames straight).
            recover_digits: true,
            // Over the 120 held-out sequences with the demo's forest (with `recover_keep` 1):
            // 4.88 / 5.37 / 7.07 mm, 0.62 / 0.85 / 0.95 re-initialisations per 100 frames,
            // against 4.88 / 5.35 / 7.19 mm, 0.65 / 0.88 / 1.02 without; of 120 perturbed
            // starts 110 back within 3 frames and 3 not at all, against 102 and 7. Kept by
            // any lower energy (not `recover_gain`'s): 4.85 / 5.55 / 6.91 mm, 0.65 / 0.95 /
            // 1.00; with the last frame's angles placed even after a poor frame: 4.85 / 6.07 /
            // 6.94 mm, a lost track's angles placed again where the fresh start had found it.
            recover_replace: true,
            // Over the 120 held-out sequences with the demo's forest: 45° 4.90 / 5.34 /
            // 7.37 mm, 94.6 / 94.5 / 94.3 % within 40 mm, 0.67 / 0.92 / 0.98
            // re-initialisations per 100 frames, against 5.19 / 6.07 / 7.63 mm, 92.8 / 92.8 /
            // 93.1 %, 0.58 / 0.93 / 0.95 without; 60° 4.89 / 5.56 / 7.24 mm, 0.65 / 0.93 / 1.07;
            // 90° 5.08 / 5.69 / 7.45 mm, 0.60 / 0.98 / 1.03. Oracle labels (45°) 2.05 / 2.16 /
            // 2.14 mm against 2.11 / 2.20 / 2.25. On the SR305 open palm every digit straight
            // in 7 of 8 frames against 6 (a ring finger that curled 125° between two frames),
            // 92.8 % inside the mask against 91.6 %, with each of the three.
            flexion_jump_deg: Some(45.0),
            // 16 (with 45°): 4.88 / 5.35 / 7.19 mm, 0.65 / 0.88 / 1.02 re-initialisations,
            // oracle 2.05 / 2.16 / 2.14 mm, SR305 7 of 8 straight (92.2 % inside), the bench's
            // fit p95 10 ms; 32: 4.90 / 5.37 / 7.64 mm, 0.68 / 0.88 / 1.00; all 64 (as above):
            // 4.90 / 5.34 / 7.37 mm, 0.67 / 0.92 / 0.98, p95 17 ms.
            flexion_jump_points_per_bone: 16,
            // Over the 20 held-out sequences with the demo's forest (and follow_labels): 1.0
            // 6.80 mm, 87.1 % within 40 mm, 3.97 (re)initialisations per 100 frames; 0.8
            // 6.66 mm, 87.5 %, 3.17; 0.6 6.65 mm, 87.5 %, 2.77; 0.4 7.11 mm, 83.9 %, 2.20.
            recover_gain: 0.6,
            // Over the 20 held-out sequences (seeds 31337, 4242, 777) with the demo's forest:
            // 6.80 mm, 87.1 % of frames within 40 mm, 3.97 (re)initialisations per 100 frames,
            // against 7.64 mm, 85.2 %, 5.90 without; oracle labels 2.43 against 2.76 mm. The
            // sequences' hands move up to 27 mm a frame, beyond the point-to-plane terms' reach
            // from the last frame's pose.
            follow_labels: true,
            // Over the 40 held-out sequences (seeds 31337, 4242, 777, 999, 2024) with the
            // demo's forest: 5.54 mm mean joint error, 91.3 % of frames within 40 mm, 1.43
            // re-initialisations per 100 frames, against 5.75 mm, 91.7 %, 1.63 with the shift
            // alone; on 40 more (seeds 4711, 8080, 1234, 5555) 6.26 mm, 91.6 %, 2.10 against
            // 6.31 mm, 91.7 %, 2.35. Oracle labels: 2.25 against 2.41 mm (0.68 against 1.08
            // re-initialisations per 100 frames) and 2.44 against 2.48 mm (1.63 against 2.15).
            // Those sequences turn the hand by up to 40° a frame. Without the residual limit:
            // 5.79 / 6.42 mm, 1.32 / 1.95 re-initialisations, but on the real SR305 open palm
            // 88.8 % of the digits inside the mask against 91.6 %, 5 of 8 frames straight
            // against 6; with it the SR305 figures are unchanged. Checking the turn on every
            // point (64 a bone, no residual limit) gave 5.62 / 6.17 mm, at twice the check's
            // cost; taking it unchecked 5.57 / 7.20 mm.
            follow_turn: Some(TurnLimits {
                min_bones: 4,
                min_spread_mm: 10.0,
                max_angle: 0.8,
                max_residual_mm: 15.0,
                check_points_per_bone: 16,
            }),
            // Measured with the demo's forest, mean joint error / frames within 40 mm: on the
            // held-out 4 x 150 frames (seed 31337) labels only 20.9 mm / 46.7 %, margin 3 mm
            // 13.7, 5 mm 10.7 / 75.5 %, 7 mm 12.4, 10 mm 14.5; on another 8 x 150 (seed
            // 4242) labels only 20.2 / 44.3 %, 3 mm 12.5, 5 mm 9.5 / 78.7 %, 8 mm 13.0.
            reassign_mm: Some(5.0),
            // Every 2nd step, on the same two held-out sets: 12.8 mm / 70.7 % and 7.8 mm /
            // 83.7 %, against every step 14.0 / 58.7 and 8.6 / 81.8, at about half the
            // search's cost. (The figures move by a few mm with any change: a track that
            // loses a finger for 50 frames dominates a sequence's mean.)
            reassign_every: 2,
            // Off: over the 20 held-out sequences with the demo's forest, 0 / 2 / 5 / 10 gave
            // 4.80 / 4.72 / 4.85 / 4.62 mm, 95.4 / 93.8 / 93.4 / 94.8 % of frames within
            // 40 mm, 1.57 / 1.50 / 1.43 / 1.67 re-initialisations per 100 frames; oracle
            // labels 2.22 / 2.21 / 2.26 / 2.28 mm. On 4 of them the solves ending with
            // neighbouring digits' capsules more than 3 mm into each other went from 17.9 to
            // 13.7 (2), 13.7 (5) and 10.8 % (10); at 10 the SR305 open palm with the `ci`
            // forest fell to 5 straight frames (its CI bound is 6).
            collision_weight: 0.0,
            estimate_scale: false,
            scale_range: (0.75, 1.3),
            scale_prior_sd: 0.07,
            scale_temporal: 1000.0,
        }
    }
}

/// [`RefineParams`] that passed [`RefineParams::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidRefineParams(pub(super) RefineParams);

impl ValidRefineParams {
    /// The settings.
    pub fn get(&self) -> &RefineParams {
        &self.0
    }
}

impl RefineParams {
    /// Validates every parameter; the error names the first that is out of range.
    pub fn check(self) -> Result<ValidRefineParams> {
        let bad = |name: &'static str, message: String| Err(Error::Param { name, message });
        let p = &self.priors;
        for (name, x) in [
            ("refine.huber_mm", self.huber_mm),
            ("refine.probability_power", self.probability_power),
            ("refine.silhouette_huber_mm", self.silhouette_huber_mm),
            ("refine.forearm_weight", self.forearm_weight),
            ("refine.silhouette_weight", self.silhouette_weight),
            ("refine.free_space_weight", self.free_space_weight),
            ("refine.collision_weight", self.collision_weight),
            ("refine.centroid_weight", self.centroid_weight),
            (
                "refine.centroid_tracking_weight",
                self.centroid_tracking_weight,
            ),
            ("refine.centroid_slack_mm", self.centroid_slack_mm),
            ("refine.priors.temporal", p.temporal),
            ("refine.priors.temporal_hidden", p.temporal_hidden),
            ("refine.priors.coupling", p.coupling),
            ("refine.priors.dip_pip_ratio", p.dip_pip_ratio),
            ("refine.damping", self.damping),
            ("refine.settle", self.settle),
            ("refine.momentum", self.momentum),
            ("refine.recover_rms_mm", self.recover_rms_mm),
            ("refine.recover_ratio", self.recover_ratio),
            ("refine.recover_rms_max_mm", self.recover_rms_max_mm),
            ("refine.recover_energy_ratio", self.recover_energy_ratio),
            ("refine.recover_gain", self.recover_gain),
            ("refine.scale_temporal", self.scale_temporal),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return bad(name, format!("{x} is not a non-negative number"));
            }
        }
        if !(self.recover_keep > 0.0 && self.recover_keep <= 1.0) {
            return bad(
                "refine.recover_keep",
                format!("{} is not a share in (0, 1]", self.recover_keep),
            );
        }
        let (lo, hi) = self.scale_range;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= 1.0 && hi >= 1.0) {
            return bad(
                "refine.scale_range",
                format!("({lo}, {hi}) must hold 1 and be positive"),
            );
        }
        if let Some(j) = self.flexion_jump_deg
            && !(j.is_finite() && j > 0.0)
        {
            return bad(
                "refine.flexion_jump_deg",
                format!("{j} is not a positive number of degrees"),
            );
        }
        if let Some(m) = self.reassign_mm
            && !(m.is_finite() && m >= 0.0)
        {
            return bad(
                "refine.reassign_mm",
                format!("{m} is not a non-negative number"),
            );
        }
        if let Some(t) = &self.follow_turn {
            if t.min_bones < 3 || t.check_points_per_bone == 0 {
                return bad(
                    "refine.follow_turn",
                    format!(
                        "min_bones ({}) must be at least 3 and check_points_per_bone ({}) at least 1",
                        t.min_bones, t.check_points_per_bone
                    ),
                );
            }
            let non_negative = |x: f32| x.is_finite() && x >= 0.0;
            if !(non_negative(t.min_spread_mm)
                && non_negative(t.max_residual_mm)
                && t.max_angle > 0.0
                && t.max_angle <= std::f32::consts::PI)
            {
                return bad(
                    "refine.follow_turn",
                    format!(
                        "min_spread_mm ({}) and max_residual_mm ({}) must be non-negative numbers and max_angle ({}) in (0, π]",
                        t.min_spread_mm, t.max_residual_mm, t.max_angle
                    ),
                );
            }
        }
        if !(self.scale_prior_sd.is_finite() && self.scale_prior_sd > 0.0) {
            return bad("refine.scale_prior_sd", "must be positive".into());
        }
        if self.huber_mm <= 0.0 {
            return bad("refine.huber_mm", "must be positive".into());
        }
        if self.iterations == 0
            || self.init_iterations == 0
            || self.init_trial_iterations == 0
            || self.recover_trial_iterations == 0
            || self.flexion_jump_points_per_bone == 0
            || self.points_per_bone == 0
            || self.reassign_every == 0
        {
            return bad(
                "refine.iterations",
                "iterations, init_iterations, init_trial_iterations, recover_trial_iterations, flexion_jump_points_per_bone, points_per_bone and reassign_every must be at least 1"
                    .into(),
            );
        }
        Ok(ValidRefineParams(self))
    }
}
