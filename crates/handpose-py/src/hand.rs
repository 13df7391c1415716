//! `handpose.Hand`: one tracked frame as numpy arrays (joints, voxels and their labels, bone
//! poses), with the status, the fit error and the stage timings.

use crate::convert;
use handpose::depth::DepthFrame;
use handpose::track::record::{FrameRecord, TimingRecord, status_name};
use handpose::track::{Status, TrackedHand};
use nalgebra::{Isometry3, Point3, UnitQuaternion};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The tracker's answer for one frame. Camera frame, mm; y as the intrinsics say (down unless
/// `y_up`); rotations are unit quaternions `[x, y, z, w]`. With no hand (`status ==
/// "no_hand"`) the joints are NaN, so that frames stack into one array whatever happened.
#[pyclass(module = "handpose", frozen)]
pub struct Hand {
    hand: TrackedHand,
    timings: TimingRecord,
    frame_index: u64,
    timestamp_us: u64,
    labels: Vec<u8>,
    points: Vec<Point3<f32>>,
}

impl Hand {
    /// The answer `hand` for `frame`, with the tracker's voxels and their labels.
    pub fn new(
        frame: &DepthFrame,
        hand: TrackedHand,
        labels: &[u8],
        points: &[Point3<f32>],
    ) -> Self {
        Hand {
            // The poses file's own conversion, so that both give the same milliseconds.
            timings: FrameRecord::new(frame, &hand).timings_ms,
            hand,
            frame_index: frame.index,
            timestamp_us: frame.timestamp_us,
            labels: labels.to_vec(),
            points: points.to_vec(),
        }
    }

    fn found(&self) -> bool {
        self.hand.status != Status::NoHand
    }

    /// `points`, or NaN in their place when there is no hand.
    fn joints<'py>(&self, py: Python<'py>, points: &[Point3<f32>]) -> Bound<'py, PyArray2<f32>> {
        if self.found() {
            convert::points(py, points)
        } else {
            convert::rows(py, points.iter().map(|_| [f32::NAN; 3]))
        }
    }
}

fn quaternion(q: &UnitQuaternion<f32>) -> [f32; 4] {
    [q.i, q.j, q.k, q.w]
}

fn position(iso: &Isometry3<f32>) -> [f32; 3] {
    let t = iso.translation.vector;
    [t.x, t.y, t.z]
}

#[pymethods]
impl Hand {
    /// `"tracked"`, `"initialised"`, `"recovered"` or `"no_hand"` (as in the poses file).
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.hand.status)
    }

    /// Whether the frame had a hand (every status but `"no_hand"`).
    #[getter(found)]
    fn found_py(&self) -> bool {
        self.found()
    }

    /// Why the segmentation found no hand (`None` when it found one).
    #[getter]
    fn rejection(&self) -> Option<String> {
        self.hand.rejection.map(|r| format!("{r:?}"))
    }

    /// The frame's index in its source (the order of `track` calls unless given).
    #[getter]
    fn frame(&self) -> u64 {
        self.frame_index
    }

    /// The frame's timestamp, microseconds.
    #[getter]
    fn timestamp_us(&self) -> u64 {
        self.timestamp_us
    }

    /// ICVL's 16 joints (palm; thumb, index, middle, ring, pinky: root, mid, tip), 16 × 3
    /// float32, camera frame, mm.
    #[getter]
    fn joints_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.joints(py, &self.hand.joints)
    }

    /// The same joints as `(u, v, d)`: pixels, pixels, mm; 16 × 3 float32.
    #[getter]
    fn joints_uvd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.joints(py, &self.hand.joints_uvd)
    }

    /// The hand's voxels (N × 3 float32, mm), in the order of `labels`.
    #[getter]
    fn voxels_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        convert::points(py, &self.points)
    }

    /// Each voxel's bone label (N uint8, bones 0–16 in label order: forearm, palm, thumb ×3,
    /// index ×3, middle ×3, ring ×3, pinky ×3; 255 = none).
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        PyArray1::from_slice(py, &self.labels)
    }

    /// Number of voxels of the segmented hand.
    #[getter]
    fn voxels(&self) -> usize {
        self.hand.voxels
    }

    /// Each of the 17 bones' frame origin, 17 × 3 float32, mm (label order).
    #[getter]
    fn bone_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        convert::rows(py, self.hand.bone_poses.iter().map(position))
    }

    /// Each bone's orientation, 17 × 4 float32 `[x, y, z, w]`.
    #[getter]
    fn bone_rotations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        convert::rows(
            py,
            self.hand.bone_poses.iter().map(|b| quaternion(&b.rotation)),
        )
    }

    /// Each bone's centroid (the paper's output points), 17 × 3 float32, mm.
    #[getter]
    fn centroids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        convert::points(py, &self.hand.centroids)
    }

    /// The hand pose: `root_position` (3, mm) and `root_rotation` (4) of the palm's frame, and
    /// `joint_rotations` (16 × 4), each joint's rotation in its joint frame in the hand model's
    /// joint order.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pose = &self.hand.pose;
        let d = PyDict::new(py);
        d.set_item("root_position", convert::vector(py, &position(&pose.root)))?;
        d.set_item(
            "root_rotation",
            convert::vector(py, &quaternion(&pose.root.rotation)),
        )?;
        d.set_item(
            "joint_rotations",
            convert::rows(py, pose.joints.iter().map(quaternion)),
        )?;
        Ok(d)
    }

    /// The fit residual against this frame's labelled voxels, mm (`fit_error_mm` in the
    /// poses file).
    #[getter]
    fn fit_error_mm(&self) -> f32 {
        self.hand.residual.total
    }

    /// The hand scale in use (the online hand-size estimate; 1 = the model's size).
    #[getter]
    fn scale(&self) -> f32 {
        self.hand.scale
    }

    /// Per-stage wall-clock times in milliseconds: `segmentation`, `forest`, `fit`, `total`.
    #[getter]
    fn timings_ms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.timings;
        let d = PyDict::new(py);
        d.set_item("segmentation", t.segmentation)?;
        d.set_item("forest", t.forest)?;
        d.set_item("fit", t.fit)?;
        d.set_item("total", t.total)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Hand(frame={}, status={:?}, voxels={}, fit_error_mm={:.1}, scale={:.3})",
            self.frame_index,
            self.status(),
            self.hand.voxels,
            self.hand.residual.total,
            self.hand.scale
        )
    }
}
