//! The built-in hand: bone lengths from anthropometric proportions, shaped as low-polygon hulls.
//!
//! Segment lengths are fractions of hand length (wrist crease to the middle fingertip) from
//! Buchholz, Armstrong and Goldstein (1992), "Anthropometric data for describing the kinematics
//! of the human hand", Ergonomics 35(3), Table 2; widths are fractions of hand breadth
//! (metacarpal breadth). The mean adult hand is 189 mm long and 84 mm broad.

use crate::model::WATER_DENSITY;
use crate::{Error, HandModel, JointLimits, JointSpec, Landmarks, Result};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Segment lengths as fractions of hand length (Buchholz et al. 1992), thumb first; for the
/// thumb `[metacarpal, proximal, distal]`, for the fingers `[proximal, middle, distal]`.
pub const SEGMENT_LENGTHS: [[f32; 3]; 5] = [
    [0.251, 0.196, 0.158],
    [0.265, 0.143, 0.097],
    [0.277, 0.170, 0.108],
    [0.259, 0.165, 0.107],
    [0.206, 0.117, 0.093],
];

/// Finger metacarpal lengths as fractions of hand length (Buchholz et al. 1992), index first.
pub const METACARPAL_LENGTHS: [f32; 4] = [0.374, 0.373, 0.336, 0.295];

/// The size of a hand to build: overall length and breadth plus per-digit length factors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandDimensions {
    /// Hand length, wrist crease to the tip of the middle finger (mm).
    pub length: f32,
    /// Hand breadth across the metacarpal heads (mm).
    pub breadth: f32,
    /// Each digit's length relative to the proportions (1 = Buchholz's mean), thumb first.
    pub finger_lengths: [f32; 5],
    /// Length of the visible forearm, from its cut end to the wrist joint (mm).
    pub forearm_length: f32,
}

impl HandDimensions {
    /// The mean adult hand: 189 mm long, 84 mm broad, 150 mm of forearm.
    pub const MEAN: HandDimensions = HandDimensions {
        length: 189.0,
        breadth: 84.0,
        finger_lengths: [1.0; 5],
        forearm_length: 150.0,
    };

    fn check(&self) -> Result<()> {
        let named = [
            ("length", self.length),
            ("breadth", self.breadth),
            ("forearm_length", self.forearm_length),
        ];
        for (what, v) in named.into_iter().chain(
            self.finger_lengths
                .iter()
                .map(|&f| ("finger length factor", f)),
        ) {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::value(
                    format!("hand dimensions: {what}"),
                    format!("{v} is not a positive number"),
                ));
            }
        }
        Ok(())
    }
}

impl Default for HandDimensions {
    fn default() -> Self {
        HandDimensions::MEAN
    }
}

/// Eight points of an octagon at height `z`, `w` wide (x) and `t` thick (y), centred at `y0`;
/// its flat sides touch the width and thickness.
fn octagon(z: f32, w: f32, t: f32, y0: f32) -> impl Iterator<Item = Point3<f32>> {
    let k = 1.0 / (std::f32::consts::PI / 8.0).cos();
    (0..8).map(move |i| {
        let a = std::f32::consts::PI / 8.0 + i as f32 * std::f32::consts::FRAC_PI_4;
        Point3::new(0.5 * w * k * a.cos(), y0 + 0.5 * t * k * a.sin(), z)
    })
}

/// A digit bone of length `len` from width `w0` to `w1` (thickness 0.9× width), reaching back
/// over the joint by a quarter of its width so that flexed joints show no gap; a distal bone
/// gets a rounded tip.
fn phalanx(len: f32, w0: f32, w1: f32, distal: bool) -> Vec<Point3<f32>> {
    let mut v: Vec<Point3<f32>> = octagon(-0.25 * w0, w0, 0.9 * w0, 0.0).collect();
    if distal {
        v.extend(octagon(0.65 * len, w1, 0.9 * w1, 0.0));
        for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
            v.push(Point3::new(sx * 0.22 * w1, sy * 0.2 * w1, len));
        }
    } else {
        v.extend(octagon(len, w1, 0.9 * w1, 0.0));
    }
    v
}

fn rot_y_deg(a: f32) -> UnitQuaternion<f32> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a.to_radians())
}

impl HandModel {
    /// The mean adult right hand (189 × 84 mm).
    pub fn mean() -> HandModel {
        HandModel::from_dimensions(&HandDimensions::MEAN)
            .expect("the built-in dimensions are valid")
    }

    /// A right hand of the given dimensions. See `docs/model.md` for the frames and limits.
    pub fn from_dimensions(d: &HandDimensions) -> Result<HandModel> {
        d.check()?;
        let (hl, hb) = (d.length, d.breadth);
        let seg = |f: usize, s: usize| SEGMENT_LENGTHS[f][s] * hl * d.finger_lengths[f];
        // Wrist joint centre to the middle finger's MCP: hand length less the middle finger.
        let palm_len = hl * (1.0 - SEGMENT_LENGTHS[2].iter().sum::<f32>());
        // Knuckle positions (palm frame), index first: across the breadth; the knuckle line
        // falls back towards the little finger (metacarpal lengths).
        let mcp_x = [0.36 * hb, 0.12 * hb, -0.12 * hb, -0.35 * hb];
        let mcp_z: [f32; 4] = std::array::from_fn(|i| {
            palm_len - 0.8 * (METACARPAL_LENGTHS[1] - METACARPAL_LENGTHS[i]) * hl
        });
        // Spread of the straight fingers at rest, degrees towards the thumb.
        let splay = [6.0, 0.0, -5.0, -11.0];
        // Digit widths at the proximal phalanx (fractions of breadth), thumb first.
        let width = [0.25, 0.238, 0.232, 0.220, 0.196].map(|w| w * hb);

        let mut hulls: Vec<Vec<Point3<f32>>> = Vec::with_capacity(17);
        // Forearm: its frame's origin at the cut end, +z towards the wrist.
        let lf = d.forearm_length;
        let mut fore: Vec<Point3<f32>> = octagon(0.0, 0.85 * hb, 0.68 * hb, 0.0).collect();
        fore.extend(octagon(lf, 0.70 * hb, 0.42 * hb, -0.02 * hb));
        hulls.push(fore);
        // Palm: wrist ring, a fuller ring at mid-palm (thenar/hypothenar), and a knuckle edge
        // that follows the MCP line.
        let mut palm: Vec<Point3<f32>> =
            octagon(-0.02 * hl, 0.70 * hb, 0.33 * hb, -0.02 * hb).collect();
        palm.extend(octagon(0.5 * palm_len, 0.98 * hb, 0.36 * hb, -0.04 * hb));
        let knuckle_z = |x: f32| {
            let t = ((x - mcp_x[3]) / (mcp_x[0] - mcp_x[3])).clamp(0.0, 1.0);
            let base = mcp_z[3] + t * (mcp_z[0] - mcp_z[3]);
            // The middle knuckle stands proud of the straight line.
            base.max(mcp_z[1] - (x - mcp_x[1]).abs() * 0.15)
        };
        palm.extend(
            octagon(0.0, hb, 0.27 * hb, 0.0).map(|p| Point3::new(p.x, p.y, knuckle_z(p.x))),
        );
        hulls.push(palm);

        let mut joints = Vec::with_capacity(16);
        let deg = JointLimits::degrees;
        // Wrist: forearm -> palm.
        joints.push(JointSpec {
            parent: 0,
            child: 1,
            anchor_parent: Point3::new(0.0, 0.0, lf),
            anchor_child: Point3::origin(),
            frame: UnitQuaternion::identity(),
            limits: deg((-70.0, 70.0), (-20.0, 30.0), (0.0, 0.0)),
        });

        // Thumb: the metacarpal leaves the CMC joint radially, distally and palmar; its frame
        // is pronated so that its flexion axis (x) bends the thumb across the palm.
        let cmc = Point3::new(0.24 * hb, -0.12 * hb, 0.09 * hl);
        let dir = Vector3::new(0.55, -0.35, 0.76).normalize();
        let nail = Vector3::new(0.8, 0.55, -0.25);
        let thumb_frame = UnitQuaternion::face_towards(&dir, &nail);
        let tw = width[0];
        hulls.push(phalanx(seg(0, 0), 1.1 * tw, tw, false));
        hulls.push(phalanx(seg(0, 1), tw, 0.92 * tw, false));
        hulls.push(phalanx(seg(0, 2), 0.92 * tw, 0.8 * tw, true));
        let thumb_limits = [
            // CMC: flexion across the palm, abduction away from it (towards the palm side).
            deg((-20.0, 20.0), (-5.0, 35.0), (0.0, 0.0)),
            deg((-10.0, 55.0), (-5.0, 5.0), (0.0, 0.0)),
            deg((0.0, 80.0), (0.0, 0.0), (0.0, 0.0)),
        ];
        joints.push(JointSpec {
            parent: 1,
            child: 2,
            anchor_parent: cmc,
            anchor_child: Point3::origin(),
            frame: thumb_frame,
            limits: thumb_limits[0],
        });
        for (s, limits) in thumb_limits.iter().enumerate().skip(1) {
            joints.push(JointSpec {
                parent: 1 + s,
                child: 2 + s,
                anchor_parent: Point3::new(0.0, 0.0, seg(0, s - 1)),
                anchor_child: Point3::origin(),
                frame: UnitQuaternion::identity(),
                limits: *limits,
            });
        }

        // Fingers.
        let spread = [(-10.0, 20.0), (-10.0, 10.0), (-10.0, 10.0), (-30.0, 10.0)];
        for f in 1..5 {
            let w = width[f];
            let widths = [w, 0.86 * w, 0.78 * w, 0.68 * w];
            for s in 0..3 {
                hulls.push(phalanx(seg(f, s), widths[s], widths[s + 1], s == 2));
            }
            let first = hulls.len() - 3;
            joints.push(JointSpec {
                parent: 1,
                child: first,
                anchor_parent: Point3::new(mcp_x[f - 1], 0.0, mcp_z[f - 1]),
                anchor_child: Point3::origin(),
                frame: rot_y_deg(splay[f - 1]),
                limits: deg((-5.0, 100.0), spread[f - 1], (0.0, 0.0)),
            });
            for (s, flex) in [(1, (-5.0, 100.0)), (2, (-5.0, 90.0))] {
                joints.push(JointSpec {
                    parent: first + s - 1,
                    child: first + s,
                    anchor_parent: Point3::new(0.0, 0.0, seg(f, s - 1)),
                    anchor_child: Point3::origin(),
                    frame: UnitQuaternion::identity(),
                    limits: deg(flex, (0.0, 0.0), (0.0, 0.0)),
                });
            }
        }

        let landmarks = Landmarks {
            palm_centre: Point3::new(0.0, 0.0, 0.5 * palm_len),
            // Fitted to the ICVL and NYU ground truth's distances (docs/model.md).
            icvl_palm: Point3::new(0.0, 0.0, 1.02 * palm_len),
            palm_distal: Point3::new(0.09 * hb, 0.0, 0.80 * palm_len),
            wrist_radial: Point3::new(0.175 * hb, 0.0, 0.0),
            wrist_ulnar: Point3::new(-0.175 * hb, 0.0, 0.0),
            tips: std::array::from_fn(|f| Point3::new(0.0, 0.0, seg(f, 2))),
        };
        HandModel::new(
            format!(
                "right hand {:.0} x {:.0} mm (Buchholz 1992 proportions)",
                hl, hb
            ),
            hulls,
            joints,
            landmarks,
            WATER_DENSITY,
        )
    }
}
