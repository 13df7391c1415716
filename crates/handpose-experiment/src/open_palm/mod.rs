//! Is an open palm fitted as one? On frames of a hand held open, fingers stretched and apart,
//! the fitted fingers should lie on the hand's silhouette and be straight. Issue 12 asks, on
//! the real SR305 open-palm sequence (`sr305_ondris/20210326-230536`, 8 frames), for
//!
//! - at least [`GOAL_INSIDE_FRACTION`] of the fitted fingers' visible surface points to project
//!   inside the hand mask, and
//! - every finger's summed flexion below [`GOAL_FLEXION_DEG`] in at least
//!   [`GOAL_STRAIGHT_FRAMES`] of the 8 frames.
//!
//! Neither needs ground truth, which these frames do not have: an open palm is its own answer.
//!
//! "Visible" is the fitted model's own: points spread evenly over the hulls of the five digits'
//! bones, on faces turned towards the camera and not behind another bone of the model (a ray
//! cast against every other hull), so a finger the model hides behind its palm is not asked to
//! match the mask; a point within [`RIM_PX`] of a mask pixel is inside. Flexion is the sum of a digit's three flexion angles (MCP, PIP, DIP; the
//! thumb's CMC, MCP, IP), signed as the model's joints are (hyperextension negative);
//! abduction and twist do not count.

mod surface;
#[cfg(test)]
mod tests;

use crate::{Error, Result, TrackerSetup};
use handpose_depth::io::{DepthUnit, read_depth_png_with};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_model::{Finger, HandModel};
use handpose_track::{Method, Status, TrackedHand};
use std::path::Path;
use surface::ModelSurface;

/// The SR305 open-palm sequence, relative to the data folder.
pub const SR305_OPEN_PALM: &str = "sr305_ondris/20210326-230536";
/// Issue 12's goal: this share of the fingers' visible surface inside the hand mask.
pub const GOAL_INSIDE_FRACTION: f64 = 0.9;
/// Issue 12's goal: every finger's summed flexion below this (degrees) ...
pub const GOAL_FLEXION_DEG: f32 = 40.0;
/// ... in at least this many of the sequence's 8 frames.
pub const GOAL_STRAIGHT_FRAMES: usize = 7;
/// Spacing of the surface points (mm, model at scale 1): a 2 mm grid puts 100–300 points on a
/// finger bone, so one pixel's worth of misfit moves the fraction visibly.
pub const DEFAULT_SPACING_MM: f32 = 2.0;

/// How far from the mask (pixels, in both directions) a point still counts as inside it.
///
/// A point on a finger's side faces projects onto the finger's outline, and whether the
/// nearest pixel centre's ray still hits the finger is a coin toss: the flat model drawn into
/// its own mask by the renderer left 6 % of its visible points a pixel outside. One pixel
/// (about 1 mm at the SR305's 45 cm) takes that rounding out and nothing more.
pub const RIM_PX: i32 = 1;

/// One digit's figures in one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerFigures {
    /// The digit.
    pub finger: Finger,
    /// Its three joints' flexion angles summed (degrees; negative = hyperextended).
    pub flexion_deg: f32,
    /// Its bones' surface points the camera sees on the fitted model.
    pub visible: usize,
    /// Of those, the ones that project inside the hand mask.
    pub inside: usize,
}

/// One frame's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct PalmFrame {
    /// The frame's name (its file stem).
    pub name: String,
    /// What the tracker did.
    pub status: Status,
    /// Per digit, thumb first; `None` when the tracker found no hand.
    pub fingers: Option<[FingerFigures; 5]>,
}

impl PalmFrame {
    /// Visible surface points of all five digits.
    pub fn visible(&self) -> usize {
        self.fingers
            .map_or(0, |f| f.iter().map(|f| f.visible).sum())
    }

    /// Of those, the ones inside the mask.
    pub fn inside(&self) -> usize {
        self.fingers.map_or(0, |f| f.iter().map(|f| f.inside).sum())
    }

    /// The share of the digits' visible surface inside the mask; `None` without a hand or
    /// without a visible point.
    pub fn inside_fraction(&self) -> Option<f64> {
        let v = self.visible();
        (v > 0).then(|| self.inside() as f64 / v as f64)
    }

    /// The largest summed flexion of the five digits (degrees), `None` without a hand.
    pub fn max_flexion_deg(&self) -> Option<f32> {
        self.fingers
            .map(|f| f.iter().map(|f| f.flexion_deg).fold(f32::MIN, f32::max))
    }

    /// Whether a hand was found and every digit's summed flexion is below `limit_deg`.
    pub fn straight(&self, limit_deg: f32) -> bool {
        self.max_flexion_deg().is_some_and(|m| m < limit_deg)
    }
}

/// The figures of a whole sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct OpenPalmReport {
    /// The estimator.
    pub method: Method,
    /// Per frame, in order.
    pub frames: Vec<PalmFrame>,
}

impl OpenPalmReport {
    /// The share of all frames' visible digit surface inside the masks (points pooled over
    /// the frames: the criterion counts samples, not frames); `None` without a visible point.
    pub fn inside_fraction(&self) -> Option<f64> {
        let v: usize = self.frames.iter().map(PalmFrame::visible).sum();
        let i: usize = self.frames.iter().map(PalmFrame::inside).sum();
        (v > 0).then(|| i as f64 / v as f64)
    }

    /// Frames in which every digit's summed flexion is below `limit_deg`.
    pub fn straight_frames(&self, limit_deg: f32) -> usize {
        self.frames.iter().filter(|f| f.straight(limit_deg)).count()
    }

    /// Whether both of issue 12's goals are met.
    pub fn meets_goal(&self) -> bool {
        self.inside_fraction()
            .is_some_and(|f| f >= GOAL_INSIDE_FRACTION)
            && self.straight_frames(GOAL_FLEXION_DEG) >= GOAL_STRAIGHT_FRAMES
    }
}

/// The measurement, with the model's surface points made once.
#[derive(Clone, Debug)]
pub struct OpenPalmCheck {
    surface: ModelSurface,
}

impl OpenPalmCheck {
    /// Surface points about `spacing_mm` apart on every bone of `model`: the tracker's model at
    /// scale 1 (a [`TrackedHand`]'s bone poses are those of this model scaled by its `scale`).
    pub fn new(model: &HandModel, spacing_mm: f32) -> Result<OpenPalmCheck> {
        if !(spacing_mm.is_finite() && spacing_mm >= 0.1) {
            return Err(Error::Param {
                name: "spacing_mm",
                message: format!("{spacing_mm}: expected a finite spacing of at least 0.1 mm"),
            });
        }
        Ok(OpenPalmCheck {
            surface: ModelSurface::new(model, spacing_mm),
        })
    }

    /// The five digits' figures of `hand` against `mask` (a frame whose non-zero pixels are the
    /// hand, as [`handpose_track::Tracker::last_masked`] gives it) seen through `intrinsics`.
    /// A point counts as inside when a mask pixel lies within [`RIM_PX`] of where it projects;
    /// one that projects off the image counts as outside.
    pub fn measure(
        &self,
        hand: &TrackedHand,
        mask: &DepthFrame,
        intrinsics: &Intrinsics,
    ) -> [FingerFigures; 5] {
        let (w, h) = (mask.width() as i32, mask.height() as i32);
        let depth = mask.depth();
        let in_mask = |p: &nalgebra::Point3<f32>| {
            if p.z <= 1.0 {
                return false;
            }
            let uv = intrinsics.project(p);
            let (u, v) = (uv.x.round() as i32, uv.y.round() as i32);
            (v - RIM_PX..=v + RIM_PX).any(|y| {
                (u - RIM_PX..=u + RIM_PX)
                    .any(|x| x >= 0 && y >= 0 && x < w && y < h && depth[(y * w + x) as usize] > 0)
            })
        };
        let s = hand.scale;
        Finger::ALL.map(|finger| {
            let (mut visible, mut inside) = (0, 0);
            for bone in finger.bones() {
                let pose = &hand.bone_poses[bone.index()];
                for sp in self.surface.points(bone) {
                    let p = pose * (sp.point * s);
                    // Faces turned away from the camera are the far side of a convex body.
                    if (pose.rotation * sp.normal).dot(&p.coords) >= 0.0
                        || self.surface.hidden(&p, bone, &hand.bone_poses, s)
                    {
                        continue;
                    }
                    visible += 1;
                    inside += usize::from(in_mask(&p));
                }
            }
            let flexion_deg = finger
                .joints()
                .iter()
                .map(|&j| hand.pose.angles(j).flex.to_degrees())
                .sum();
            FingerFigures {
                finger,
                flexion_deg,
                visible,
                inside,
            }
        })
    }
}

/// The numbered depth PNGs of `dir` (`30.png`, `50.png`, …) in numerical order, each named by
/// its stem, read in `unit` with `intrinsics`. Files whose stem is not a number are passed
/// over; a folder without any, or a file that does not decode, is an error naming it.
pub fn numbered_frames(
    dir: &Path,
    intrinsics: &Intrinsics,
    unit: DepthUnit,
) -> Result<Vec<(String, DepthFrame)>> {
    let io = |source| Error::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut numbered = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let path = entry.map_err(io)?.path();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
            && let Some(n) = path
                .file_stem()
                .and_then(|s| s.to_str())
                .and_then(|s| s.parse::<u64>().ok())
        {
            numbered.push((n, path));
        }
    }
    if numbered.is_empty() {
        return Err(Error::Dataset {
            path: dir.to_path_buf(),
            message: "no numbered depth PNGs (30.png, 50.png, ...) in this folder".into(),
        });
    }
    numbered.sort();
    numbered
        .into_iter()
        .map(|(n, path)| Ok((n.to_string(), read_depth_png_with(&path, intrinsics, unit)?)))
        .collect()
}

/// The SR305 open-palm sequence in `data` (the data folder), 0.125 mm units read as mm.
pub fn sr305_open_palm(data: &Path) -> Result<Vec<(String, DepthFrame)>> {
    numbered_frames(
        &data.join(SR305_OPEN_PALM),
        &Intrinsics::SR305,
        DepthUnit::SR305,
    )
}

/// Tracks `frames` in order with a fresh tracker of `setup` running `method` and measures every
/// frame (surface points `spacing_mm` apart).
pub fn run_open_palm(
    setup: &TrackerSetup,
    method: Method,
    frames: &[(String, DepthFrame)],
    spacing_mm: f32,
) -> Result<OpenPalmReport> {
    // Real recordings come without label images.
    if setup.oracle {
        return Err(Error::NoLabels);
    }
    let check = OpenPalmCheck::new(&setup.model, spacing_mm)?;
    let mut tracker = setup.tracker(method)?;
    let mut out = Vec::with_capacity(frames.len());
    for (name, frame) in frames {
        let hand = tracker.track(frame)?;
        let fingers = match (hand.status, tracker.last_masked()) {
            (Status::NoHand, _) | (_, None) => None,
            (_, Some(mask)) => Some(check.measure(&hand, mask, &frame.intrinsics)),
        };
        out.push(PalmFrame {
            name: name.clone(),
            status: hand.status,
            fingers,
        });
    }
    Ok(OpenPalmReport {
        method,
        frames: out,
    })
}
