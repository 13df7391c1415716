//! One tracked frame as a viewer draws it: the depth image, the labelled cloud, the bones' poses
//! and hulls, the joints, the fit error and the stage times. It serialises, so that a viewer in
//! another process (the Rerun logger, `crates/handpose-rerun`, which the workspace leaves out
//! for its size) draws what `cargo xtask track` tracks without linking the tracker's loop twice.

use crate::record::FrameRecord;
use crate::{Status, TrackedHand, Tracker};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_model::HandModel;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};

/// The version of [`Snapshot`]'s serialised form: a viewer refuses snapshots of another, since
/// MessagePack of changed fields would otherwise be misread rather than rejected.
pub const SNAPSHOT_VERSION: u32 = 1;

/// One bone's hull as a triangle mesh in the bone's own frame (mm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HullMesh {
    /// The hull's corners.
    pub vertices: Vec<[f32; 3]>,
    /// Counter-clockwise (seen from outside) triangles, indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// What a viewer needs of one tracked frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// [`SNAPSHOT_VERSION`] when written.
    pub version: u32,
    /// The frame's camera.
    pub intrinsics: Intrinsics,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The whole depth image, row-major, mm (0 = no reading).
    pub depth: Vec<u16>,
    /// The hand's voxels (camera frame, mm); empty with no hand.
    pub points: Vec<[f32; 3]>,
    /// Each voxel's bone label (0–16; 255 none), as `points`.
    pub labels: Vec<u8>,
    /// The 17 hulls at the model's current size, in label order; bone `b`'s world vertices
    /// are `record.bones[b]`'s pose applied to `hulls[b]`.
    pub hulls: Vec<HullMesh>,
    /// The line the poses file holds for the frame: status, bone poses, joints, fit error,
    /// scale, stage times.
    pub record: FrameRecord,
}

impl HullMesh {
    /// The hulls of `model`, in label order.
    pub fn of_model(model: &HandModel) -> Vec<HullMesh> {
        model
            .bones
            .iter()
            .map(|b| HullMesh {
                vertices: b.hull.iter().map(|p| [p.x, p.y, p.z]).collect(),
                triangles: b.triangles.iter().map(|t| t.map(u32::from)).collect(),
            })
            .collect()
    }
}

impl Snapshot {
    /// Writes the snapshot to `out` as one MessagePack value (fields by name), the form the
    /// logger reads one after another from its input.
    pub fn write_to(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        rmp_serde::encode::write_named(out, self).map_err(std::io::Error::other)
    }

    /// The snapshot of `hand`, which `tracker` tracked on `frame` just now (the cloud and
    /// labels are the tracker's last).
    pub fn new(frame: &DepthFrame, hand: &TrackedHand, tracker: &Tracker) -> Snapshot {
        let found = hand.status != Status::NoHand;
        let p3 = |p: &Point3<f32>| [p.x, p.y, p.z];
        let (points, labels) = if found {
            (
                tracker.last_points().iter().map(p3).collect(),
                tracker.last_labels().to_vec(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        Snapshot {
            version: SNAPSHOT_VERSION,
            intrinsics: frame.intrinsics,
            width: frame.width(),
            height: frame.height(),
            depth: frame.depth().to_vec(),
            points,
            labels,
            hulls: HullMesh::of_model(tracker.model()),
            record: FrameRecord::new(frame, hand),
        }
    }
}
