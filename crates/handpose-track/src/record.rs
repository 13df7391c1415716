//! One tracked frame as a JSON object: the line format of `cargo xtask track --out poses.jsonl`.

use crate::{Status, TrackedHand};
use handpose_depth::DepthFrame;
use serde::{Deserialize, Serialize};

/// A bone's world pose and centroid (camera frame, mm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoneRecord {
    /// Position of the bone's frame, mm.
    pub position: [f32; 3],
    /// Orientation as a unit quaternion `[x, y, z, w]`.
    pub rotation: [f32; 4],
    /// The bone's centroid, mm (the paper's output point).
    pub centroid: [f32; 3],
}

/// Per-stage times of one frame, milliseconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimingRecord {
    /// Segmentation, back-projection and voxel grid.
    pub segmentation: f64,
    /// Forest inference on the voxels.
    pub forest: f64,
    /// Rigid-body fit.
    pub fit: f64,
    /// All three.
    pub total: f64,
}

/// One line of a poses file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// The frame's index in its source.
    pub frame: u64,
    /// The frame's timestamp, microseconds.
    pub timestamp_us: u64,
    /// `tracked`, `initialised`, `recovered` or `no_hand`.
    pub status: String,
    /// The 17 bones in label order (forearm, palm, thumb ×3, index ×3, …); empty with no hand.
    pub bones: Vec<BoneRecord>,
    /// ICVL's 16 joints in the camera frame, mm; empty with no hand.
    pub icvl_joints_mm: Vec<[f32; 3]>,
    /// ICVL's 16 joints as `(u, v, d)`; empty with no hand.
    pub icvl_joints_uvd: Vec<[f32; 3]>,
    /// The fit residual (mm) that recovery minimises (named `fit_error_mm` in the file format).
    pub fit_error_mm: f32,
    /// The hand scale in use.
    pub scale: f32,
    /// Voxels of the hand.
    pub voxels: usize,
    /// Per-stage times.
    pub timings_ms: TimingRecord,
}

/// The status's name as written in poses files.
pub fn status_name(status: Status) -> &'static str {
    match status {
        Status::Tracked => "tracked",
        Status::Initialised => "initialised",
        Status::Recovered => "recovered",
        Status::NoHand => "no_hand",
    }
}

impl FrameRecord {
    /// The record of `hand`, tracked on `frame`.
    pub fn new(frame: &DepthFrame, hand: &TrackedHand) -> FrameRecord {
        let p3 = |p: &nalgebra::Point3<f32>| [p.x, p.y, p.z];
        let found = hand.status != Status::NoHand;
        let bones = if found {
            hand.bone_poses
                .iter()
                .zip(&hand.centroids)
                .map(|(iso, c)| {
                    let t = iso.translation.vector;
                    let q = iso.rotation.coords;
                    BoneRecord {
                        position: [t.x, t.y, t.z],
                        rotation: [q.x, q.y, q.z, q.w],
                        centroid: p3(c),
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        FrameRecord {
            frame: frame.index,
            timestamp_us: frame.timestamp_us,
            status: status_name(hand.status).to_string(),
            bones,
            icvl_joints_mm: if found {
                hand.joints.iter().map(p3).collect()
            } else {
                Vec::new()
            },
            icvl_joints_uvd: if found {
                hand.joints_uvd.iter().map(p3).collect()
            } else {
                Vec::new()
            },
            fit_error_mm: hand.residual.total,
            scale: hand.scale,
            voxels: hand.voxels,
            timings_ms: TimingRecord {
                segmentation: ms(hand.timings.segmentation),
                forest: ms(hand.timings.forest),
                fit: ms(hand.timings.fit),
                total: ms(hand.timings.total()),
            },
        }
    }

    /// The record as one line of JSON (no newline).
    pub fn to_json_line(&self) -> String {
        // Serialising plain numbers and strings cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }
}
