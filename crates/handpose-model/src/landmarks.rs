//! The benchmarks' joints as landmarks of the model's bones, and ICVL joints → bone points.
//!
//! Every landmark is a point fixed in one bone's frame (or a joint centre, the mean of its two
//! anchors), so it can be computed from the 17 bone poses alone: the fitter has nothing else.
//! The mappings, and the measurements behind them, are documented in `docs/model.md`.

use crate::{Bone, Finger, HandModel, Joint};
use handpose_depth::Dataset;
use nalgebra::{Isometry3, Point3, Vector3};

/// A named point of the hand model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Landmark {
    /// The centre of a joint.
    Joint(Joint),
    /// A digit's tip (on its distal bone).
    Tip(Finger),
    /// The centre of the palm (ICVL's "palm").
    PalmCentre,
    /// NYU's palm point, nearer the knuckles.
    PalmDistal,
    /// Radial side of the wrist (NYU PALM_2).
    WristRadial,
    /// Ulnar side of the wrist (NYU PALM_1).
    WristUlnar,
}

use Finger::{Index as I, Middle as M, Pinky as P, Ring as R, Thumb as T};
use Landmark::{Joint as J, Tip};

/// ICVL's 16 joints: palm; thumb root, mid, tip; then root, mid, tip of index … pinky.
pub const ICVL_LANDMARKS: [Landmark; 16] = [
    Landmark::PalmCentre,
    J(Joint::ThumbMcp),
    J(Joint::ThumbIp),
    Tip(T),
    J(Joint::IndexPip),
    J(Joint::IndexDip),
    Tip(I),
    J(Joint::MiddlePip),
    J(Joint::MiddleDip),
    Tip(M),
    J(Joint::RingPip),
    J(Joint::RingDip),
    Tip(R),
    J(Joint::PinkyPip),
    J(Joint::PinkyDip),
    Tip(P),
];

/// ICVL joint names, in file order.
pub const ICVL_NAMES: [&str; 16] = [
    "palm",
    "thumb_root",
    "thumb_mid",
    "thumb_tip",
    "index_root",
    "index_mid",
    "index_tip",
    "middle_root",
    "middle_mid",
    "middle_tip",
    "ring_root",
    "ring_mid",
    "ring_tip",
    "pinky_root",
    "pinky_mid",
    "pinky_tip",
];

/// NYU's 14 evaluation joints (ids 0 3 6 9 12 15 18 21 24 25 27 30 31 32 of its 36).
pub const NYU_LANDMARKS: [Landmark; 14] = [
    Tip(P),
    J(Joint::PinkyPip),
    Tip(R),
    J(Joint::RingPip),
    Tip(M),
    J(Joint::MiddlePip),
    Tip(I),
    J(Joint::IndexPip),
    Tip(T),
    J(Joint::ThumbIp),
    J(Joint::ThumbMcp),
    Landmark::WristUlnar,
    Landmark::WristRadial,
    Landmark::PalmDistal,
];

/// NYU joint names (its `joint_names`), in file order.
pub const NYU_NAMES: [&str; 14] = [
    "F1_KNU3_A",
    "F1_KNU2_B",
    "F2_KNU3_A",
    "F2_KNU2_B",
    "F3_KNU3_A",
    "F3_KNU2_B",
    "F4_KNU3_A",
    "F4_KNU2_B",
    "TH_KNU3_A",
    "TH_KNU3_B",
    "TH_KNU2_B",
    "PALM_1",
    "PALM_2",
    "PALM_3",
];

/// MSRA 2015's 21 joints: wrist; MCP, PIP, DIP, tip of index, middle, ring, little; thumb.
pub const MSRA_LANDMARKS: [Landmark; 21] = [
    J(Joint::Wrist),
    J(Joint::IndexMcp),
    J(Joint::IndexPip),
    J(Joint::IndexDip),
    Tip(I),
    J(Joint::MiddleMcp),
    J(Joint::MiddlePip),
    J(Joint::MiddleDip),
    Tip(M),
    J(Joint::RingMcp),
    J(Joint::RingPip),
    J(Joint::RingDip),
    Tip(R),
    J(Joint::PinkyMcp),
    J(Joint::PinkyPip),
    J(Joint::PinkyDip),
    Tip(P),
    J(Joint::ThumbCmc),
    J(Joint::ThumbMcp),
    J(Joint::ThumbIp),
    Tip(T),
];

/// MSRA joint names, in file order.
pub const MSRA_NAMES: [&str; 21] = [
    "wrist",
    "index_mcp",
    "index_pip",
    "index_dip",
    "index_tip",
    "middle_mcp",
    "middle_pip",
    "middle_dip",
    "middle_tip",
    "ring_mcp",
    "ring_pip",
    "ring_dip",
    "ring_tip",
    "little_mcp",
    "little_pip",
    "little_dip",
    "little_tip",
    "thumb_mcp",
    "thumb_pip",
    "thumb_dip",
    "thumb_tip",
];

/// The landmarks of a benchmark's joints, in its file order.
pub fn benchmark_landmarks(d: Dataset) -> &'static [Landmark] {
    match d {
        Dataset::Icvl => &ICVL_LANDMARKS,
        Dataset::Nyu => &NYU_LANDMARKS,
        Dataset::Msra => &MSRA_LANDMARKS,
    }
}

/// The names of a benchmark's joints, in its file order.
pub fn benchmark_joint_names(d: Dataset) -> &'static [&'static str] {
    match d {
        Dataset::Icvl => &ICVL_NAMES,
        Dataset::Nyu => &NYU_NAMES,
        Dataset::Msra => &MSRA_NAMES,
    }
}

impl HandModel {
    /// The bone a landmark rides on and its position in that bone's frame; for a joint centre,
    /// the child bone and the child-side anchor.
    pub fn landmark_local(&self, l: Landmark) -> (Bone, Point3<f32>) {
        let lm = &self.landmarks;
        match l {
            Landmark::Joint(j) => (j.child(), self.joint(j).anchor_child),
            Landmark::Tip(f) => (f.distal_bone(), lm.tips[f.index()]),
            Landmark::PalmCentre => (Bone::Palm, lm.palm_centre),
            Landmark::PalmDistal => (Bone::Palm, lm.palm_distal),
            Landmark::WristRadial => (Bone::Palm, lm.wrist_radial),
            Landmark::WristUlnar => (Bone::Palm, lm.wrist_ulnar),
        }
    }

    /// Where landmark `l` is for the given bone poses.
    pub fn landmark(&self, l: Landmark, poses: &[Isometry3<f32>; 17]) -> Point3<f32> {
        match l {
            Landmark::Joint(j) => self.joint_centre(j, poses),
            _ => {
                let (b, p) = self.landmark_local(l);
                poses[b.index()] * p
            }
        }
    }

    /// A benchmark's joints (mm, the frame of `poses`) in its file order.
    pub fn benchmark_joints(&self, poses: &[Isometry3<f32>; 17], d: Dataset) -> Vec<Point3<f32>> {
        benchmark_landmarks(d)
            .iter()
            .map(|&l| self.landmark(l, poses))
            .collect()
    }

    /// ICVL's 16 joints.
    pub fn icvl_joints(&self, poses: &[Isometry3<f32>; 17]) -> [Point3<f32>; 16] {
        ICVL_LANDMARKS.map(|l| self.landmark(l, poses))
    }

    /// NYU's 14 evaluation joints.
    pub fn nyu_joints(&self, poses: &[Isometry3<f32>; 17]) -> [Point3<f32>; 14] {
        NYU_LANDMARKS.map(|l| self.landmark(l, poses))
    }

    /// MSRA's 21 joints.
    pub fn msra_joints(&self, poses: &[Isometry3<f32>; 17]) -> [Point3<f32>; 21] {
        MSRA_LANDMARKS.map(|l| self.landmark(l, poses))
    }

    /// The centre point of each bone: the midpoint of its proximal joint and its distal joint
    /// (the tip for a distal bone; the middle finger's knuckle for the palm; the wrist for the
    /// forearm, whose proximal end is its frame's origin). These are the points the paper's
    /// nearest-neighbour labelling uses; [`icvl_bone_points`] estimates them from ICVL joints.
    pub fn bone_centre_points(&self, poses: &[Isometry3<f32>; 17]) -> [Point3<f32>; 17] {
        std::array::from_fn(|i| {
            let b = Bone::ALL[i];
            let (a, z) = match b {
                Bone::Forearm => (
                    poses[0] * Point3::origin(),
                    self.joint_centre(Joint::Wrist, poses),
                ),
                Bone::Palm => (
                    self.joint_centre(Joint::Wrist, poses),
                    self.joint_centre(Joint::MiddleMcp, poses),
                ),
                _ => {
                    let j = b.parent_joint().expect("not the forearm");
                    let end = match Joint::from_index(i) {
                        Some(next) if next.parent() == b => self.joint_centre(next, poses),
                        _ => self.landmark(Landmark::Tip(b.finger().expect("a digit bone")), poses),
                    };
                    (self.joint_centre(j, poses), end)
                }
            };
            Point3::from((a.coords + z.coords) * 0.5)
        })
    }
}

/// Estimates the 17 bone centre points from ICVL's 16 joints (mm, any frame), for the paper's
/// nearest-neighbour labelling of annotated real frames.
///
/// With ICVL's finger joints at PIP, DIP and tip (see `docs/model.md`), the middle and distal
/// bones' centres are the midpoints of root–mid and mid–tip. The proximal phalanx, whose MCP end
/// ICVL does not give, is centred half a proximal-phalanx length (1.7 × the middle phalanx, the
/// Buchholz ratio) from the root towards the palm point. The thumb's proximal and distal
/// centres are midpoints; its metacarpal's centre is halfway between the palm point and the
/// thumb root. The palm's centre is the palm point moved away from the knuckles by a third of
/// its distance to them; the forearm's is extrapolated beyond the wrist along the same line.
pub fn icvl_bone_points(j: &[Point3<f32>; 16]) -> [Point3<f32>; 17] {
    let mid = |a: Point3<f32>, b: Point3<f32>| Point3::from((a.coords + b.coords) * 0.5);
    let palm = j[0];
    let mut out = [Point3::origin(); 17];
    // Digits: ICVL joints 1 + 3f .. 3 + 3f, bones 2 + 3f .. 4 + 3f.
    for f in 0..5 {
        let (root, m, tip) = (j[1 + 3 * f], j[2 + 3 * f], j[3 + 3 * f]);
        let b = 2 + 3 * f;
        if f == 0 {
            out[b] = mid(palm, root);
        } else {
            let towards_palm = safe_normal(palm - root);
            let half_proximal = 0.5 * 1.7 * (m - root).norm();
            out[b] = root + towards_palm * half_proximal;
        }
        out[b + 1] = mid(root, m);
        out[b + 2] = mid(m, tip);
    }
    // The knuckle line: the mean of the four finger roots' proximal ends.
    let knuckles = (out[5].coords + out[8].coords + out[11].coords + out[14].coords) / 4.0;
    let along = palm.coords - knuckles;
    out[1] = Point3::from(palm.coords + along / 3.0);
    // The forearm's centre lies about one hand length beyond the palm centre.
    out[0] = Point3::from(palm.coords + safe_normal(along) * 2.0 * along.norm().max(1.0) * 1.8);
    out
}

fn safe_normal(v: Vector3<f32>) -> Vector3<f32> {
    let n = v.norm();
    if n > 1e-6 { v / n } else { Vector3::zeros() }
}
