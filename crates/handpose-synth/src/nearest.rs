//! The paper's labelling of annotated real frames: every hand pixel gets the bone whose centre
//! point is nearest in 3D (Krejov et al. 2015, §III-A).
//!
//! An annotation gives joints, not bone centres, so the joints are first mapped to a
//! [`Skeleton`]: for each of the 17 bones a segment between two (measured or estimated) joints
//! and its centre. Which pixels are hand comes from a given mask, or else from the annotation
//! itself: a pixel is hand when it lies within a radius of the skeleton's segments (the "depth
//! band around the joints"), which leaves out the wall, the table and the body behind the hand.

use crate::render::{BACKGROUND, NO_DEPTH};
use crate::{Error, Result};
use handpose_depth::{Dataset, DepthFrame, Intrinsics, LabelImage};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// The 17 bones as segments between joints, with their centre points (camera frame, mm).
///
/// Bone order is the project's: 0 forearm, 1 palm, 2–4 thumb, 5–7 index, 8–10 middle,
/// 11–13 ring, 14–16 pinky.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    /// The centre of each bone: the points the nearest-neighbour labelling uses.
    pub centres: [Point3<f32>; 17],
    /// Each bone's two end points (proximal, distal).
    pub segments: [(Point3<f32>, Point3<f32>); 17],
}

fn lerp(a: &Point3<f32>, b: &Point3<f32>, t: f32) -> Point3<f32> {
    a + (b - a) * t
}

/// Where the DIP joint lies on the segment PIP → tip: the middle phalanx is about 0.55 of the
/// PIP-to-tip length for the index to the little finger (Buchholz et al. 1992: middle
/// 0.143 / 0.141 / 0.135 / 0.111 of hand length, distal 0.097 / 0.102 / 0.107 / 0.098, plus the
/// pad beyond the bone).
const DIP_ON_PIP_TIP: f32 = 0.55;
/// Where the thumb's metacarpal centre lies on the segment wrist → thumb MCP: its CMC end sits
/// about a fifth of the way from the wrist, so its centre is at 0.6.
const THUMB_CMC_ON_WRIST_MCP: f32 = 0.2;
/// How far the forearm reaches beyond the wrist, as a multiple of the wrist–palm-centre
/// distance; its centre is placed at one such distance so that the nearest-neighbour boundary
/// between palm and forearm falls on the wrist.
const FOREARM_REACH: f32 = 2.0;

impl Skeleton {
    /// From a wrist, a palm centre and per digit (thumb, index, middle, ring, pinky) the MCP,
    /// PIP (thumb: IP) and tip.
    fn from_digits(wrist: Point3<f32>, palm: Point3<f32>, digits: [[Point3<f32>; 3]; 5]) -> Self {
        let arm_dir = wrist - palm;
        let arm_end = wrist + arm_dir * FOREARM_REACH;
        let mut segments = [(palm, palm); 17];
        segments[0] = (arm_end, wrist);
        // The palm's own segment, wrist to the middle finger's MCP.
        segments[1] = (wrist, digits[2][0]);
        let mut centres = [palm; 17];
        centres[0] = wrist + arm_dir;
        centres[1] = palm;
        let [t_mcp, t_ip, t_tip] = digits[0];
        let cmc = lerp(&wrist, &t_mcp, THUMB_CMC_ON_WRIST_MCP);
        segments[2] = (cmc, t_mcp);
        segments[3] = (t_mcp, t_ip);
        segments[4] = (t_ip, t_tip);
        for (f, [mcp, pip, tip]) in digits.iter().enumerate().skip(1) {
            let b = 5 + 3 * (f - 1);
            let dip = lerp(pip, tip, DIP_ON_PIP_TIP);
            segments[b] = (*mcp, *pip);
            segments[b + 1] = (*pip, dip);
            segments[b + 2] = (dip, *tip);
        }
        for b in 2..17 {
            centres[b] = lerp(&segments[b].0, &segments[b].1, 0.5);
        }
        Skeleton { centres, segments }
    }

    /// From ICVL's 16 joints (camera frame, mm): palm; thumb root, mid, tip; index root, mid,
    /// tip; middle …; ring …; pinky …, read as palm centre and per digit MCP, PIP (thumb: IP)
    /// and tip. ICVL has no wrist: it is placed opposite the middle finger's MCP, as far from
    /// the palm centre as that MCP.
    pub fn from_icvl(joints: &[Point3<f32>]) -> Result<Skeleton> {
        check_count(joints, Dataset::Icvl)?;
        let palm = joints[0];
        let wrist = palm + (palm - joints[7]);
        let d = |k: usize| [joints[k], joints[k + 1], joints[k + 2]];
        Ok(Skeleton::from_digits(
            wrist,
            palm,
            [d(1), d(4), d(7), d(10), d(13)],
        ))
    }

    /// From NYU's 14 evaluation joints (camera frame, mm), in the benchmark's order:
    /// pinky tip, pinky PIP, ring tip, ring PIP, middle tip, middle PIP, index tip, index PIP,
    /// thumb tip, thumb IP, thumb MCP, two wrist points, palm centre (F1 is the little finger;
    /// checked on test frame 1, where F1 is the digit farthest from the thumb).
    ///
    /// NYU has no finger MCPs: each is placed halfway between the palm centre and the finger's
    /// PIP, which is where it is for an extended finger.
    pub fn from_nyu(joints: &[Point3<f32>]) -> Result<Skeleton> {
        check_count(joints, Dataset::Nyu)?;
        let palm = joints[13];
        let wrist = lerp(&joints[11], &joints[12], 0.5);
        let finger = |tip: usize| {
            let pip = joints[tip + 1];
            [lerp(&palm, &pip, 0.5), pip, joints[tip]]
        };
        let thumb = [joints[10], joints[9], joints[8]];
        Ok(Skeleton::from_digits(
            wrist,
            palm,
            [thumb, finger(6), finger(4), finger(2), finger(0)],
        ))
    }

    /// From a benchmark's joints as `(u, v, d)`, back-projected with `intrinsics`.
    pub fn from_uvd(
        joints_uvd: &[Point3<f32>],
        dataset: Dataset,
        intrinsics: &Intrinsics,
    ) -> Result<Skeleton> {
        let xyz: Vec<Point3<f32>> = joints_uvd
            .iter()
            .map(|j| intrinsics.uvd_to_xyz(j))
            .collect();
        match dataset {
            Dataset::Icvl => Skeleton::from_icvl(&xyz),
            Dataset::Nyu => Skeleton::from_nyu(&xyz),
            Dataset::Msra => Err(Error::param(
                "dataset",
                "MSRA annotations are not mapped to bones yet (ICVL and NYU are)",
            )),
        }
    }

    /// Distance from `p` to the nearest bone segment.
    pub fn distance_to_segments(&self, p: &Point3<f32>) -> f32 {
        self.segments
            .iter()
            .map(|(a, b)| segment_distance_sq(p, a, b))
            .fold(f32::INFINITY, f32::min)
            .sqrt()
    }

    /// The bone whose centre is nearest to `p`.
    pub fn nearest_bone(&self, p: &Point3<f32>) -> u8 {
        let mut best = (f32::INFINITY, 0u8);
        for (i, c) in self.centres.iter().enumerate() {
            let d = (p - c).norm_squared();
            if d < best.0 {
                best = (d, i as u8);
            }
        }
        best.1
    }
}

fn check_count(joints: &[Point3<f32>], dataset: Dataset) -> Result<()> {
    if joints.len() != dataset.joint_count() {
        return Err(Error::JointCount {
            dataset,
            expected: dataset.joint_count(),
            found: joints.len(),
        });
    }
    Ok(())
}

fn segment_distance_sq(p: &Point3<f32>, a: &Point3<f32>, b: &Point3<f32>) -> f32 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm_squared()
}

/// Unchecked parameters of the nearest-neighbour labelling.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NearestParams {
    /// Without a mask, a pixel is hand when its 3D point is within this distance (mm) of a bone
    /// segment. Fingers are about 9 mm in radius around their axis and the palm reaches about
    /// 30 mm sideways from the segments between its centre and the knuckles.
    pub hand_radius_mm: f32,
}

impl Default for NearestParams {
    fn default() -> Self {
        NearestParams {
            hand_radius_mm: 25.0,
        }
    }
}

impl NearestParams {
    /// Validates the values.
    pub fn check(self) -> Result<NearestConfig> {
        if !(self.hand_radius_mm.is_finite() && self.hand_radius_mm > 0.0) {
            return Err(Error::param(
                "hand_radius_mm",
                format!("{} must be finite and > 0", self.hand_radius_mm),
            ));
        }
        Ok(NearestConfig(self))
    }
}

/// Checked [`NearestParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearestConfig(NearestParams);

/// Labels `frame` by nearest bone centre: hand pixels get 0..=16, other pixels with depth
/// [`BACKGROUND`], pixels without depth [`NO_DEPTH`].
///
/// `mask` (row-major, `true` = hand), if given, decides which pixels are hand; otherwise the
/// skeleton's radius does (see [`NearestParams::hand_radius_mm`]).
pub fn label_by_nearest_bone(
    frame: &DepthFrame,
    skeleton: &Skeleton,
    mask: Option<&[bool]>,
    config: &NearestConfig,
) -> Result<LabelImage> {
    let (w, h) = (frame.width(), frame.height());
    if let Some(m) = mask
        && m.len() != w as usize * h as usize
    {
        return Err(Error::SizeMismatch {
            what: "hand mask",
            frame_w: w,
            frame_h: h,
            other_w: m.len() as u32,
            other_h: 1,
        });
    }
    let k = frame.intrinsics;
    let r = config.0.hand_radius_mm;
    // Without a mask only pixels whose depth lies within the skeleton's depth range widened by
    // the radius can be hand: a cheap test before the 3D one.
    let (zmin, zmax) = skeleton
        .segments
        .iter()
        .flat_map(|(a, b)| [a.z, b.z])
        .fold((f32::MAX, f32::MIN), |(lo, hi), z| (lo.min(z), hi.max(z)));
    let mut out = LabelImage::filled(w, h, NO_DEPTH);
    let labels = out.labels_mut();
    for (i, (&d, l)) in frame.depth().iter().zip(labels.iter_mut()).enumerate() {
        if d == 0 {
            continue;
        }
        let (u, v) = ((i % w as usize) as f32, (i / w as usize) as f32);
        let z = d as f32;
        let is_hand = match mask {
            Some(m) => m[i],
            None => {
                z >= zmin - r && z <= zmax + r && {
                    let p = k.back_project(u, v, z);
                    skeleton.distance_to_segments(&p) <= r
                }
            }
        };
        *l = if is_hand {
            skeleton.nearest_bone(&k.back_project(u, v, z))
        } else {
            BACKGROUND
        };
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn icvl_line_1() -> Vec<Point3<f32>> {
        // test_seq_1/image_0000.png of ICVL's test ground truth.
        let v = [
            180.210, 145.428, 368.854, 164.594, 154.940, 355.870, 146.301, 143.254, 354.851,
            133.131, 132.517, 349.555, 163.659, 112.228, 357.785, 157.962, 93.967, 347.360,
            154.044, 81.149, 343.598, 178.515, 109.906, 363.064, 180.685, 87.304, 355.291, 182.110,
            72.304, 353.120, 190.175, 116.958, 365.381, 196.774, 97.626, 359.793, 201.308, 84.257,
            357.468, 201.443, 126.596, 369.032, 211.908, 115.275, 367.942, 220.080, 106.157,
            365.125,
        ];
        v.chunks(3)
            .map(|c| Intrinsics::ICVL.back_project(c[0], c[1], c[2]))
            .collect()
    }

    #[test]
    fn icvl_joints_map_to_bone_centres_between_them() {
        let j = icvl_line_1();
        let s = Skeleton::from_icvl(&j).unwrap();
        assert_eq!(s.centres[1], j[0]);
        // Index proximal: halfway between root and mid.
        assert!((s.centres[5] - lerp(&j[4], &j[5], 0.5)).norm() < 1e-4);
        // Thumb distal: halfway between mid and tip.
        assert!((s.centres[4] - lerp(&j[2], &j[3], 0.5)).norm() < 1e-4);
        // The forearm centre lies on the far side of the palm from the fingers.
        let to_fingers = j[7] - j[0];
        assert!((s.centres[0] - j[0]).dot(&to_fingers) < 0.0);
        // Every joint is the nearest point of its own bone's label: a pixel at a distal bone's
        // centre labels that bone.
        for b in 0..17 {
            assert_eq!(s.nearest_bone(&s.centres[b]), b as u8);
        }
    }

    #[test]
    fn wrong_joint_counts_are_errors() {
        let j = icvl_line_1();
        let e = Skeleton::from_nyu(&j).unwrap_err();
        assert!(
            matches!(
                e,
                Error::JointCount {
                    expected: 14,
                    found: 16,
                    ..
                }
            ),
            "{e}"
        );
        assert!(Skeleton::from_icvl(&j[..15]).is_err());
    }

    #[test]
    fn a_mask_of_the_wrong_size_is_an_error() {
        let s = Skeleton::from_icvl(&icvl_line_1()).unwrap();
        let f = DepthFrame::empty(8, 8, Intrinsics::ICVL);
        let cfg = NearestParams::default().check().unwrap();
        assert!(label_by_nearest_bone(&f, &s, Some(&[true; 10]), &cfg).is_err());
        assert!(
            NearestParams {
                hand_radius_mm: -1.0
            }
            .check()
            .is_err()
        );
    }
}
