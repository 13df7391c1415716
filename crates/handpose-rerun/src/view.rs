//! What of a tracked frame goes to which Rerun entity, and how.
//!
//! The camera sits at the origin of `world`, so the tracker's camera frame is the world's (in
//! metres, Rerun's unit, where the tracker has millimetres) and the depth image, back-projected
//! by its pinhole, lies on the cloud.

use crate::{Error, Result};
use handpose_depth::YAxis;
use handpose_model::{Bone, ICVL_NAMES};
use handpose_synth::vis::label_colour;
use handpose_track::Status;
use handpose_track::record::status_name;
use handpose_track::snapshot::{HullMesh, Snapshot};
use re_sdk::RecordingStream;
use re_sdk_types::archetypes::{
    AnnotationContext, Clear, DepthImage, LineStrips3D, Mesh3D, Pinhole, Points3D, Scalars,
    TextLog, Transform3D, ViewCoordinates,
};
use re_sdk_types::components;
use re_sdk_types::datatypes::{Quaternion, Rgba32};

/// The entity paths, for a reader of the recording (and the tests).
pub mod paths {
    /// The camera's pinhole; its child `depth` holds the depth image.
    pub const CAMERA: &str = "world/camera";
    /// The depth image (mm).
    pub const DEPTH: &str = "world/camera/depth";
    /// Everything of the hand; cleared on frames without one.
    pub const HAND: &str = "world/hand";
    /// The voxels, coloured by their forest label.
    pub const CLOUD: &str = "world/hand/cloud";
    /// The bones' poses, one child per bone (`world/hand/bones/palm`), each with its `hull`.
    pub const BONES: &str = "world/hand/bones";
    /// ICVL's 16 joints.
    pub const JOINTS: &str = "world/hand/joints";
    /// The joints joined palm → root → mid → tip, one strip per digit.
    pub const SKELETON: &str = "world/hand/skeleton";
    /// The fit error that recovery minimises (mm).
    pub const FIT_ERROR: &str = "fit/error_mm";
    /// The hand-size estimate (model scale).
    pub const SCALE: &str = "fit/scale";
    /// Per-stage times (ms): `timings/segmentation`, `forest`, `fit`, `total`.
    pub const TIMINGS: &str = "timings";
    /// The tracker's status, logged when it changes.
    pub const STATUS: &str = "status";
}

/// The viewer's layout: the 3-D view of the hand large on the left; on the right the depth
/// image (with the cloud and hulls projected onto it), the fit figures, the stage times in one
/// plot, and the status log. Without it the viewer gives every time series a view of its own.
pub fn layout() -> re_sdk::blueprint::Blueprint {
    use re_sdk::blueprint::components::PanelState;
    use re_sdk::blueprint::{
        Blueprint, BlueprintPanel, Horizontal, SelectionPanel, Spatial2DView, Spatial3DView,
        TextLogView, TimeSeriesView, Vertical,
    };
    Blueprint::new(
        Horizontal::new([
            // The depth image back-projected would be a wall round the hand, which the 2-D
            // view beside it shows anyway.
            Spatial3DView::new("hand")
                .with_origin("world")
                .with_contents(["+ $origin/**", "- /world/camera/depth"])
                .into(),
            Vertical::new([
                Spatial2DView::new("depth")
                    .with_origin(paths::CAMERA)
                    .into(),
                TimeSeriesView::new("fit error (mm) and scale")
                    .with_origin("fit")
                    .into(),
                TimeSeriesView::new("stage times (ms)")
                    .with_origin(paths::TIMINGS)
                    .into(),
                TextLogView::new("status").with_origin(paths::STATUS).into(),
            ])
            .with_row_shares([3.0, 1.5, 1.5, 1.0])
            .into(),
        ])
        .with_column_shares([3.0, 2.0]),
    )
    // The views need the room more than the entity tree and the selection do.
    .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
    .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
}

/// The class id of "no label" in the annotation context (the labels' own 255).
const NO_LABEL: u16 = 255;
/// Metres per millimetre: the snapshot is in mm, the view in metres, Rerun's unit, so that its
/// grid, measurements and the depth image's back-projection agree.
const M_PER_MM: f32 = 1e-3;
/// Voxel radius (m): about the voxel grid's spacing.
const CLOUD_RADIUS: f32 = 1.5e-3;
/// Joint radius (m).
const JOINT_RADIUS: f32 = 4e-3;
/// Skeleton line radius (m).
const BONE_LINE_RADIUS: f32 = 1.5e-3;

/// `p` (mm) in metres.
fn metres(p: &[f32; 3]) -> [f32; 3] {
    p.map(|c| c * M_PER_MM)
}

/// Logs snapshots to a Rerun recording stream, frame after frame.
pub struct RerunView {
    rec: RecordingStream,
    /// What was last logged of what changes rarely: logged again only when it changes.
    camera: Option<(handpose_depth::Intrinsics, u32, u32)>,
    hulls: Vec<HullMesh>,
    status: Option<String>,
    frames: usize,
}

impl RerunView {
    /// A view logging to `rec`.
    pub fn new(rec: RecordingStream) -> RerunView {
        RerunView {
            rec,
            camera: None,
            hulls: Vec::new(),
            status: None,
            frames: 0,
        }
    }

    /// The stream logged to.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Snapshots logged so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Logs one tracked frame on the `frame` (index) and `time` (timestamp) timelines.
    pub fn log(&mut self, s: &Snapshot) -> Result<()> {
        check(s)?;
        if self.frames == 0 {
            self.log_statics()?;
        }
        let rec = self.rec.clone();
        rec.set_time_sequence("frame", s.record.frame as i64);
        rec.set_duration_secs("time", s.record.timestamp_us as f64 * 1e-6);
        let camera = (s.intrinsics, s.width, s.height);
        if self.camera != Some(camera) {
            let k = s.intrinsics;
            // The pinhole's axes are those the tracker's points use, so that the depth image
            // back-projects onto them.
            let (xyz, world) = match k.y_axis {
                YAxis::Down => (components::ViewCoordinates::RDF, ViewCoordinates::RDF()),
                YAxis::Up => (components::ViewCoordinates::RUF, ViewCoordinates::RUF()),
            };
            // The 3-D view starts looking as the camera does.
            rec.log_static("world", &world)?;
            rec.log(
                paths::CAMERA,
                &Pinhole::from_focal_length_and_resolution(
                    [k.fx, k.fy],
                    [s.width as f32, s.height as f32],
                )
                .with_principal_point([k.cx, k.cy])
                .with_camera_xyz(xyz),
            )?;
            self.camera = Some(camera);
        }
        let bytes: Vec<u8> = s.depth.iter().flat_map(|d| d.to_le_bytes()).collect();
        rec.log(
            paths::DEPTH,
            &DepthImage::from_gray16(bytes, [s.width, s.height]).with_meter(1000.0),
        )?;
        self.log_figures(s)?;
        if !found(s) {
            rec.log(paths::HAND, &Clear::recursive())?;
            // A hand found again gets its hulls anew: the clear removed them.
            self.hulls.clear();
        } else {
            self.log_hand(s)?;
        }
        self.frames += 1;
        Ok(())
    }

    /// Waits until everything logged has reached the viewer or the file.
    pub fn flush(&self) -> Result<()> {
        self.rec.flush_blocking()?;
        Ok(())
    }

    /// The bones' names and colours, which every labelled entity below `world` shares.
    fn log_statics(&self) -> Result<()> {
        let rgba = |l: u8| {
            let [r, g, b] = label_colour(l);
            Rgba32::from_rgb(r, g, b)
        };
        let mut classes: Vec<(u16, &str, Rgba32)> = Bone::ALL
            .iter()
            .map(|b| (b.index() as u16, b.name(), rgba(b.index() as u8)))
            .collect();
        classes.push((NO_LABEL, "no label", rgba(NO_LABEL as u8)));
        self.rec
            .log_static("world", &AnnotationContext::new(classes))?;
        Ok(())
    }

    fn log_figures(&mut self, s: &Snapshot) -> Result<()> {
        let rec = &self.rec;
        let r = &s.record;
        if found(s) {
            rec.log(paths::FIT_ERROR, &Scalars::single(r.fit_error_mm as f64))?;
            rec.log(paths::SCALE, &Scalars::single(r.scale as f64))?;
        }
        let t = &r.timings_ms;
        for (name, ms) in [
            ("segmentation", t.segmentation),
            ("forest", t.forest),
            ("fit", t.fit),
            ("total", t.total),
        ] {
            rec.log(format!("{}/{name}", paths::TIMINGS), &Scalars::single(ms))?;
        }
        if self.status.as_deref() != Some(r.status.as_str()) {
            rec.log(paths::STATUS, &TextLog::new(r.status.clone()))?;
            self.status = Some(r.status.clone());
        }
        Ok(())
    }

    fn log_hand(&mut self, s: &Snapshot) -> Result<()> {
        let rec = &self.rec;
        rec.log(
            paths::CLOUD,
            &Points3D::new(s.points.iter().map(metres))
                .with_class_ids(s.labels.iter().map(|&l| l as u16))
                .with_radii([CLOUD_RADIUS]),
        )?;
        let log_hulls = self.hulls != s.hulls;
        for ((bone, pose), hull) in Bone::ALL.iter().zip(&s.record.bones).zip(&s.hulls) {
            let path = format!("{}/{}", paths::BONES, bone.name());
            let [x, y, z, w] = pose.rotation;
            rec.log(
                path.as_str(),
                &Transform3D::from_translation_rotation(
                    metres(&pose.position),
                    Quaternion::from_xyzw([x, y, z, w]),
                ),
            )?;
            if log_hulls {
                let [r, g, b] = label_colour(bone.index() as u8);
                rec.log(
                    format!("{path}/hull"),
                    &Mesh3D::new(hull.vertices.iter().map(metres))
                        .with_triangle_indices(hull.triangles.iter().copied())
                        .with_albedo_factor(Rgba32::from_unmultiplied_rgba(r, g, b, 200)),
                )?;
            }
        }
        if log_hulls {
            self.hulls = s.hulls.clone();
        }
        let joints = &s.record.icvl_joints_mm;
        rec.log(
            paths::JOINTS,
            &Points3D::new(joints.iter().map(metres))
                .with_radii([JOINT_RADIUS])
                .with_colors([Rgba32::WHITE]),
        )?;
        // ICVL's order: palm, then each digit's root, mid, tip.
        let strips = (0..5).map(|d| {
            std::iter::once(&joints[0])
                .chain(&joints[1 + 3 * d..4 + 3 * d])
                .map(metres)
                .collect::<Vec<_>>()
        });
        rec.log(
            paths::SKELETON,
            &LineStrips3D::new(strips)
                .with_radii([BONE_LINE_RADIUS])
                .with_colors([Rgba32::WHITE]),
        )?;
        Ok(())
    }
}

/// Whether the tracker found a hand in the snapshot's frame.
fn found(s: &Snapshot) -> bool {
    s.record.status != status_name(Status::NoHand)
}

/// Refuses a snapshot whose parts disagree, before any of it is logged.
fn check(s: &Snapshot) -> Result<()> {
    let bad = |message: String| {
        Err(Error::Inconsistent {
            frame: s.record.frame,
            message,
        })
    };
    let pixels = s.width as usize * s.height as usize;
    if s.depth.len() != pixels {
        return bad(format!(
            "{} depth values for a {} × {} image",
            s.depth.len(),
            s.width,
            s.height
        ));
    }
    if s.labels.len() != s.points.len() {
        return bad(format!(
            "{} labels for {} points",
            s.labels.len(),
            s.points.len()
        ));
    }
    if found(s) {
        if s.record.bones.len() != Bone::COUNT || s.hulls.len() != Bone::COUNT {
            return bad(format!(
                "{} bone poses and {} hulls, expected {} of each",
                s.record.bones.len(),
                s.hulls.len(),
                Bone::COUNT
            ));
        }
        if s.record.icvl_joints_mm.len() != ICVL_NAMES.len() {
            return bad(format!(
                "{} joints, expected {}",
                s.record.icvl_joints_mm.len(),
                ICVL_NAMES.len()
            ));
        }
        for (b, h) in s.hulls.iter().enumerate() {
            let n = h.vertices.len() as u32;
            if let Some(t) = h.triangles.iter().find(|t| t.iter().any(|&i| i >= n)) {
                return bad(format!("hull {b}: triangle {t:?} past its {n} corners"));
            }
        }
    }
    Ok(())
}
