//! The benchmarks' joints as landmarks of the model's bones, and ICVL joints → bone points.
//!
//! Every landmark is a point fixed in one bone's frame (or a joint centre, the mean of its two
//! anchors), so it can be computed from the 17 bone poses alone: the fitter has nothing else.
//! The mappings, and the measurements behind them, are documented in `docs/model.md`.

use crate::{Bone, Finger, HandModel, Joint};
use handpose_depth::Dataset;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// A named point of the hand model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Landmark {
    /// The centre of a joint.
    Joint(Joint),
    /// A digit's tip (on its distal bone).
    Tip(Finger),
    /// The centre of the palm, halfway from the wrist to the knuckles.
    PalmCentre,
    /// ICVL's "palm" joint, the middle of the knuckle line.
    IcvlPalm,
    /// NYU's palm point (PALM_3), four fifths of the way from the wrist to the knuckles.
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
    Landmark::IcvlPalm,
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
            Landmark::IcvlPalm => (Bone::Palm, lm.icvl_palm),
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

    /// [`HandModel::benchmark_joints`] into a reused buffer (cleared first), for per-frame use.
    pub fn benchmark_joints_into(
        &self,
        poses: &[Isometry3<f32>; 17],
        d: Dataset,
        out: &mut Vec<Point3<f32>>,
    ) {
        out.clear();
        out.extend(
            benchmark_landmarks(d)
                .iter()
                .map(|&l| self.landmark(l, poses)),
        );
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

impl HandModel {
    /// Estimates the 17 bone centre points (see [`HandModel::bone_centre_points`]) from ICVL's
    /// 16 joints (mm, any frame), for the paper's nearest-neighbour labelling of annotated real
    /// frames.
    ///
    /// ICVL gives the finger joints at PIP, DIP and tip and the thumb's at MCP, IP and tip (see
    /// `docs/model.md`), so the middle and distal centres of the fingers and the proximal and
    /// distal centres of the thumb are midpoints of ICVL joints. What ICVL does not give (the
    /// knuckles, the thumb's CMC, the wrist, the forearm) comes from this model's palm placed on
    /// the ICVL joints: a frame built the same way on both (x along the index–pinky root line,
    /// y towards the thumb root made perpendicular to x) carries the rest hand, scaled by the
    /// ratio of index–pinky root distances, onto ICVL's palm point. The proximal phalanges are then centred
    /// between the placed knuckles and ICVL's roots, the thumb metacarpal between the placed
    /// CMC and ICVL's thumb root. The placed palm turns with the thumb's CMC joint, so the palm
    /// and forearm points are the least certain (on curled test poses of the mean hand, within
    /// 6 and 19 mm; the digits within 6 mm).
    pub fn icvl_bone_points(&self, j: &[Point3<f32>; 16]) -> [Point3<f32>; 17] {
        let mid = |a: Point3<f32>, b: Point3<f32>| Point3::from((a.coords + b.coords) * 0.5);
        let rest = self.bone_poses(&crate::HandPose::rest(Isometry3::identity()));
        let centres = self.bone_centre_points(&rest);
        let icvl_rest = self.icvl_joints(&rest);
        // The same construction on the model's rest joints and on the ICVL joints gives the
        // rotation and scale that carry the rest hand onto the ICVL hand.
        let (r_rest, w_rest) = icvl_palm_frame(&icvl_rest);
        let (r_icvl, w_icvl) = icvl_palm_frame(j);
        let s = if w_rest > 1e-6 && w_icvl > 1e-6 {
            w_icvl / w_rest
        } else {
            1.0
        };
        let rot = r_icvl * r_rest.transpose();
        let place = |p: Point3<f32>| j[0] + rot * ((p - icvl_rest[0]) * s);
        let knuckle = |jt: Joint| place(self.joint_centre(jt, &rest));
        let mut out = [Point3::origin(); 17];
        out[0] = place(centres[0]);
        out[1] = place(centres[1]);
        out[2] = mid(knuckle(Joint::ThumbCmc), j[1]);
        out[3] = mid(j[1], j[2]);
        out[4] = mid(j[2], j[3]);
        for f in 1..5 {
            let (root, m, tip) = (j[1 + 3 * f], j[2 + 3 * f], j[3 + 3 * f]);
            let b = 2 + 3 * f;
            out[b] = mid(knuckle(Finger::ALL[f].joints()[0]), root);
            out[b + 1] = mid(root, m);
            out[b + 2] = mid(m, tip);
        }
        out
    }
}

/// A frame on ICVL-ordered joints: x along the index–pinky root line; y towards the thumb root
/// (made perpendicular to x), z = x × y; and the index–pinky root distance. The thumb root is
/// used, not the finger roots, because it moves least with a curling hand (only the CMC joint
/// moves it, by tens of degrees; the fingers' roots swing with the MCPs by up to 100°). If the
/// thumb root lies on the x axis, the mean finger root takes its place.
fn icvl_palm_frame(j: &[Point3<f32>; 16]) -> (Matrix3<f32>, f32) {
    let across = j[4] - j[13];
    let x = if across.norm() > 1e-6 {
        across.normalize()
    } else {
        Vector3::x()
    };
    let perp = |v: Vector3<f32>| v - x * x.dot(&v);
    let thumb = perp(j[1] - j[0]);
    let roots = perp((j[4].coords + j[7].coords + j[10].coords + j[13].coords) / 4.0 - j[0].coords);
    let w = [thumb, roots, perp(Vector3::y()), perp(Vector3::z())]
        .into_iter()
        .find(|v| v.norm() > 1e-3)
        .map(|v| v.normalize())
        .unwrap_or_else(Vector3::y);
    (Matrix3::from_columns(&[x, w, x.cross(&w)]), across.norm())
}

/// [`HandModel::icvl_bone_points`] with the mean hand ([`HandModel::mean`]).
pub fn icvl_bone_points(j: &[Point3<f32>; 16]) -> [Point3<f32>; 17] {
    static MEAN: std::sync::OnceLock<HandModel> = std::sync::OnceLock::new();
    MEAN.get_or_init(HandModel::mean).icvl_bone_points(j)
}
