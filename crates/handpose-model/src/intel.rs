//! Intel's hand model (`model_hand.json`, Melax et al., hand_tracking_samples) and its poses.
//!
//! The file is in metres; everything here is converted to millimetres. Its bodies use the same
//! frame convention as the built-in model (origin at the joint with the parent, `+z` along the
//! bone, `+y` dorsal, right hand), its joints `{rbi0, rbi1, p0, p1, jointframe, rangemin,
//! rangemax}` map one to one onto [`JointSpec`] (`jointframe` is `x y z w`, ranges in degrees
//! about the frame's x, y, z). One difference: Intel's thumb flexes about its y axis (IP
//! −80..0°), not x; the limits are loaded as they are, per axis.

use crate::model::WATER_DENSITY;
use crate::{Bone, Error, Finger, HandModel, JointLimits, JointSpec, Landmarks, Result};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
struct IntelFile {
    controlcages: Vec<IntelCage>,
    joints: Vec<IntelJoint>,
    #[serde(default)]
    pose: Vec<[f32; 7]>,
}

#[derive(Deserialize)]
struct IntelCage {
    verts: Vec<[f32; 3]>,
}

#[derive(Deserialize)]
struct IntelJoint {
    rbi0: usize,
    rbi1: usize,
    p0: [f32; 3],
    p1: [f32; 3],
    jointframe: [f32; 4],
    rangemin: [f32; 3],
    rangemax: [f32; 3],
}

fn mm(p: [f32; 3]) -> Point3<f32> {
    Point3::new(p[0] * 1000.0, p[1] * 1000.0, p[2] * 1000.0)
}

/// A rigid pose from Intel's `x y z qx qy qz qw` (metres) in millimetres.
fn pose7(v: &[f32]) -> Option<Isometry3<f32>> {
    let q = Quaternion::new(v[6], v[3], v[4], v[5]);
    if !v.iter().all(|c| c.is_finite()) || q.norm() < 1e-6 {
        return None;
    }
    Some(Isometry3::from_parts(
        Translation3::new(v[0] * 1000.0, v[1] * 1000.0, v[2] * 1000.0),
        UnitQuaternion::from_quaternion(q),
    ))
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

fn parse(text: &str, path: &Path) -> Result<IntelFile> {
    serde_json::from_str(text).map_err(|e| {
        Error::format(
            path,
            format!("line {}: not an Intel model_hand.json: {e}", e.line()),
        )
    })
}

impl HandModel {
    /// Loads Intel's `model_hand.json` (metres) as a model in millimetres.
    ///
    /// Landmarks the file does not have are derived from it: each tip is the point on the
    /// distal bone's axis at the hull's far end; the palm centre lies halfway from the wrist
    /// joint to the mean of the four knuckle anchors, ICVL's palm point at 102 % and NYU's at 80 %
    /// of the way (the fractions of the built-in model); the
    /// wrist sides are ±17.5 % of the palm hull's breadth from the wrist joint.
    pub fn from_intel_json(path: impl AsRef<Path>) -> Result<HandModel> {
        let path = path.as_ref();
        HandModel::from_intel_json_text(&read_text(path)?, path)
    }

    /// A model from the text of an Intel `model_hand.json`, as [`HandModel::from_intel_json`]
    /// reads a file; `path` only names the source in errors.
    pub fn from_intel_json_text(text: &str, path: &Path) -> Result<HandModel> {
        let file = parse(text, path)?;
        let hulls: Vec<Vec<Point3<f32>>> = file
            .controlcages
            .iter()
            .map(|c| c.verts.iter().map(|&v| mm(v)).collect())
            .collect();
        let mut joints = Vec::with_capacity(file.joints.len());
        for j in &file.joints {
            let f = j.jointframe;
            let q = Quaternion::new(f[3], f[0], f[1], f[2]);
            if q.norm() < 1e-6 {
                return Err(Error::format(
                    path,
                    "a joint's jointframe is a zero quaternion",
                ));
            }
            let r = f32::to_radians;
            joints.push(JointSpec {
                parent: j.rbi0,
                child: j.rbi1,
                anchor_parent: mm(j.p0),
                anchor_child: mm(j.p1),
                frame: UnitQuaternion::from_quaternion(q),
                limits: JointLimits {
                    min: j.rangemin.map(r),
                    max: j.rangemax.map(r),
                },
            });
        }
        let landmarks = derive_landmarks(&hulls, &joints);
        HandModel::new(
            format!(
                "Intel hand_tracking_samples model_hand.json ({})",
                path.display()
            ),
            hulls,
            joints,
            landmarks,
            WATER_DENSITY,
        )
        .map_err(|e| e.in_file(path))
    }
}

/// Landmarks from hulls and joints, for a model that stores none (see `from_intel_json`).
fn derive_landmarks(hulls: &[Vec<Point3<f32>>], joints: &[JointSpec]) -> Landmarks {
    let far_z = |b: usize| {
        hulls
            .get(b)
            .map(|h| h.iter().map(|p| p.z).fold(f32::MIN, f32::max))
            .filter(|z| z.is_finite())
            .unwrap_or(0.0)
    };
    let tips =
        std::array::from_fn(|f| Point3::new(0.0, 0.0, far_z(Finger::ALL[f].distal_bone().index())));
    let knuckles: Vec<Point3<f32>> = joints
        .iter()
        .filter(|j| j.parent == Bone::Palm.index() && j.child >= Bone::IndexProximal.index())
        .map(|j| j.anchor_parent)
        .collect();
    let k = if knuckles.is_empty() {
        Point3::origin()
    } else {
        Point3::from(
            knuckles
                .iter()
                .map(|p| p.coords)
                .sum::<nalgebra::Vector3<f32>>()
                / knuckles.len() as f32,
        )
    };
    let wrist = joints
        .iter()
        .find(|j| j.child == Bone::Palm.index())
        .map(|j| j.anchor_child)
        .unwrap_or_else(Point3::origin);
    let breadth = hulls
        .get(Bone::Palm.index())
        .map(|h| {
            let (lo, hi) = h.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
                (lo.min(p.x), hi.max(p.x))
            });
            hi - lo
        })
        .filter(|b| b.is_finite())
        .unwrap_or(0.0);
    let lerp = |t: f32| Point3::from(wrist.coords + (k.coords - wrist.coords) * t);
    Landmarks {
        palm_centre: lerp(0.5),
        icvl_palm: lerp(1.02),
        palm_distal: lerp(0.8),
        wrist_radial: wrist + nalgebra::Vector3::x() * 0.175 * breadth,
        wrist_ulnar: wrist - nalgebra::Vector3::x() * 0.175 * breadth,
        tips,
    }
}

/// Intel's stored poses are of each body's centre-of-mass frame (the physics engine moves the
/// body origin to the centre of mass), not of the frame its hull and anchors are given in: this
/// moves them back by the model's hull centroids. Fitting the offsets by least squares to keep
/// the joints together over the 70 stored poses gives the hull centroids to within 0.5 mm for the
/// 15 digit bones (see `docs/model.md`).
fn from_com_frames(model: &HandModel, com: [Isometry3<f32>; 17]) -> [Isometry3<f32>; 17] {
    std::array::from_fn(|i| com[i] * Translation3::from(-model.bones[i].centroid.coords))
}

/// The 17 bone poses stored in Intel's `model_hand.json` (`pose`), in millimetres, as poses of
/// `model`'s bone frames (`model` is the one loaded from the same file).
pub fn intel_json_pose(path: impl AsRef<Path>, model: &HandModel) -> Result<[Isometry3<f32>; 17]> {
    let path = path.as_ref();
    intel_json_pose_from_text(&read_text(path)?, path, model)
}

/// The 17 bone poses of the text of an Intel `model_hand.json`, as [`intel_json_pose`] reads a
/// file; `path` only names the source in errors.
pub fn intel_json_pose_from_text(
    text: &str,
    path: &Path,
    model: &HandModel,
) -> Result<[Isometry3<f32>; 17]> {
    let file = parse(text, path)?;
    if file.pose.len() != Bone::COUNT {
        return Err(Error::format(
            path,
            format!("pose has {} bodies, expected 17", file.pose.len()),
        ));
    }
    let mut out = [Isometry3::identity(); 17];
    for (i, p) in file.pose.iter().enumerate() {
        out[i] =
            pose7(p).ok_or_else(|| {
                Error::format(
                    path,
                    format!(
                        "pose {i} is not a rigid pose (expected x y z qx qy qz qw, finite, with a non-zero quaternion)"
                    ),
                )
            })?;
    }
    Ok(from_com_frames(model, out))
}

/// Reads an Intel `.pose` sequence: one frame a line, 17 bones × `x y z qx qy qz qw` (metres),
/// returned in millimetres as poses of `model`'s bone frames (see [`intel_json_pose`]).
pub fn read_intel_pose_file(
    path: impl AsRef<Path>,
    model: &HandModel,
) -> Result<Vec<[Isometry3<f32>; 17]>> {
    let path = path.as_ref();
    parse_intel_pose_text(&read_text(path)?, path, model)
}

/// Parses the text of an Intel `.pose` sequence, as [`read_intel_pose_file`] reads a file;
/// `path` only names the source in errors.
pub fn parse_intel_pose_text(
    text: &str,
    path: &Path,
    model: &HandModel,
) -> Result<Vec<[Isometry3<f32>; 17]>> {
    let mut frames = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let vals: Vec<f32> = line
            .split_whitespace()
            .map(|t| {
                t.parse::<f32>().map_err(|_| {
                    Error::parse(path, n + 1, format!("expected a number, found {t:?}"))
                })
            })
            .collect::<Result<_>>()?;
        if vals.len() != 17 * 7 {
            return Err(Error::parse(
                path,
                n + 1,
                format!("expected 119 numbers (17 bones x 7), found {}", vals.len()),
            ));
        }
        let mut poses = [Isometry3::identity(); 17];
        for (i, c) in vals.chunks_exact(7).enumerate() {
            poses[i] = pose7(c).ok_or_else(|| {
                Error::parse(
                    path,
                    n + 1,
                    format!(
                        "bone {i} is not a rigid pose (expected x y z qx qy qz qw, finite, with a non-zero quaternion)"
                    ),
                )
            })?;
        }
        frames.push(from_com_frames(model, poses));
    }
    if frames.is_empty() {
        return Err(Error::format(path, "no pose lines"));
    }
    Ok(frames)
}
