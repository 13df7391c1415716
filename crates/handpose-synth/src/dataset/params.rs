//! What a dataset is made from, and its validation.

use crate::sampler::{PoseParams, ValidPoseParams};
use crate::sensor::{SensorParams, ValidSensorParams};
use crate::{Error, Result};
use handpose_depth::Intrinsics;
use handpose_model::HandDimensions;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// How hand shapes vary between sequences.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShapeParams {
    /// Hand length range, mm (wrist crease to middle fingertip; adults about 165–215).
    pub length_mm: (f32, f32),
    /// Breadth as a fraction of length (the mean hand: 84 / 189 = 0.44).
    pub breadth_ratio: (f32, f32),
    /// Each digit's length factor is drawn uniformly within 1 ± this.
    pub finger_length_var: f32,
    /// Visible forearm length range, mm.
    pub forearm_mm: (f32, f32),
}

impl Default for ShapeParams {
    fn default() -> Self {
        ShapeParams {
            length_mm: (165.0, 210.0),
            breadth_ratio: (0.40, 0.48),
            finger_length_var: 0.06,
            forearm_mm: (120.0, 220.0),
        }
    }
}

impl ShapeParams {
    /// A hand the same for every sequence: the model's mean.
    pub fn mean_only() -> Self {
        let m = HandDimensions::MEAN;
        ShapeParams {
            length_mm: (m.length, m.length),
            breadth_ratio: (m.breadth / m.length, m.breadth / m.length),
            finger_length_var: 0.0,
            forearm_mm: (m.forearm_length, m.forearm_length),
        }
    }

    fn check(&self) -> Result<()> {
        for (name, (a, b), lo) in [
            ("shape.length_mm", self.length_mm, 50.0),
            ("shape.breadth_ratio", self.breadth_ratio, 0.1),
            ("shape.forearm_mm", self.forearm_mm, 10.0),
        ] {
            if !(a.is_finite() && b.is_finite() && a >= lo && b >= a) {
                return Err(Error::param(
                    name,
                    format!("({a}, {b}) must satisfy {lo} <= min <= max"),
                ));
            }
        }
        if !(0.0..0.5).contains(&self.finger_length_var) {
            return Err(Error::param(
                "shape.finger_length_var",
                format!("{} must be in [0, 0.5)", self.finger_length_var),
            ));
        }
        Ok(())
    }

    /// Draws one hand's dimensions.
    pub fn sample(&self, rng: &mut impl Rng) -> HandDimensions {
        let u = |rng: &mut Pcg64Mcg, (a, b): (f32, f32)| a + (b - a) * rng.random::<f32>();
        let mut r = Pcg64Mcg::seed_from_u64(rng.random());
        let length = u(&mut r, self.length_mm);
        let breadth = length * u(&mut r, self.breadth_ratio);
        let v = self.finger_length_var;
        let finger_lengths = std::array::from_fn(|_| u(&mut r, (1.0 - v, 1.0 + v)));
        HandDimensions {
            length,
            breadth,
            finger_lengths,
            forearm_length: u(&mut r, self.forearm_mm),
        }
    }
}

/// What is behind the hand, drawn per sequence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneParams {
    /// How far the arm continues beyond the model's forearm, mm (0 = the forearm ends in
    /// mid-air). Real arms leave the hand's neighbourhood; see
    /// [`HandRenderer::with_arm`](crate::HandRenderer::with_arm).
    #[serde(default = "default_arm_mm")]
    pub arm_mm: f32,
    /// Probability of a wall behind the hand.
    pub wall_prob: f32,
    /// Probability of a table under the hand (if there is no wall).
    pub table_prob: f32,
    /// Gap between the hand's farthest point over the sequence and the wall, mm.
    pub wall_gap_mm: (f32, f32),
    /// Largest tilt of the wall from facing the camera, degrees.
    pub wall_tilt_deg: f32,
    /// Gap between the hand's lowest point over the sequence and the table, mm.
    pub table_gap_mm: (f32, f32),
    /// Angle between the table's surface and the optical axis, degrees (0 = seen edge-on).
    pub table_slant_deg: (f32, f32),
}

fn default_arm_mm() -> f32 {
    250.0
}

impl Default for SceneParams {
    fn default() -> Self {
        SceneParams {
            arm_mm: default_arm_mm(),
            wall_prob: 0.45,
            table_prob: 0.35,
            wall_gap_mm: (80.0, 600.0),
            wall_tilt_deg: 30.0,
            table_gap_mm: (20.0, 150.0),
            table_slant_deg: (15.0, 60.0),
        }
    }
}

impl SceneParams {
    /// No background at all: only the hand has depth.
    pub fn empty() -> Self {
        SceneParams {
            wall_prob: 0.0,
            table_prob: 0.0,
            ..SceneParams::default()
        }
    }

    fn check(&self) -> Result<()> {
        if !(self.arm_mm.is_finite() && (0.0..=1000.0).contains(&self.arm_mm)) {
            return Err(Error::param(
                "scene.arm_mm",
                format!("{} must be in [0, 1000]", self.arm_mm),
            ));
        }
        for (name, v) in [
            ("scene.wall_prob", self.wall_prob),
            ("scene.table_prob", self.table_prob),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::param(name, format!("{v} must be in [0, 1]")));
            }
        }
        for (name, (a, b)) in [
            ("scene.wall_gap_mm", self.wall_gap_mm),
            ("scene.table_gap_mm", self.table_gap_mm),
        ] {
            if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= a) {
                return Err(Error::param(
                    name,
                    format!("({a}, {b}) must satisfy 0 <= min <= max"),
                ));
            }
        }
        let (s0, s1) = self.table_slant_deg;
        if !(0.0..=90.0).contains(&s0) || !(s0..=90.0).contains(&s1) {
            return Err(Error::param(
                "scene.table_slant_deg",
                format!("({s0}, {s1}) must satisfy 0 <= min <= max <= 90"),
            ));
        }
        if !(0.0..=80.0).contains(&self.wall_tilt_deg) {
            return Err(Error::param(
                "scene.wall_tilt_deg",
                format!("{} must be in [0, 80]", self.wall_tilt_deg),
            ));
        }
        Ok(())
    }
}

/// Unchecked parameters of a synthetic dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthParams {
    /// The seed everything is drawn from.
    pub seed: u64,
    /// Number of sequences.
    pub sequences: usize,
    /// Frames per sequence.
    pub frames: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The camera.
    pub intrinsics: Intrinsics,
    /// Poses and motion.
    pub pose: PoseParams,
    /// Hand shapes.
    pub shape: ShapeParams,
    /// Backgrounds.
    pub scene: SceneParams,
    /// Sensor realism.
    pub sensor: SensorParams,
    /// The sensor works at this many times the written frames' resolution (1–4), and each
    /// written pixel is every `render_scale`-th of its (as `DepthFrame::downsampled` halves a
    /// real frame): a Kinect v1 computes 640 × 480 depth, which NYU's pipeline halves, so
    /// its shadows and edges are a 640 × 480 sensor's. 1 renders at the written size.
    // Left out at 1 so that every dataset and forest recipe written before it keeps its bytes
    // (and the forest cache its keys).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub render_scale: u32,
}

fn one() -> u32 {
    1
}

fn is_one(v: &u32) -> bool {
    *v == 1
}

impl SynthParams {
    /// ICVL-like data: 320×240 through ICVL's intrinsics, default poses, shapes, scenes and
    /// sensor.
    pub fn icvl(seed: u64, sequences: usize, frames: usize) -> Self {
        SynthParams {
            seed,
            sequences,
            frames,
            width: 320,
            height: 240,
            intrinsics: Intrinsics::ICVL,
            pose: PoseParams::default(),
            shape: ShapeParams::default(),
            scene: SceneParams::default(),
            sensor: SensorParams::default(),
            render_scale: 1,
        }
    }

    /// NYU-like data: a Kinect v1 ([`SensorParams::kinect_v1`]) at 640 × 480 through NYU's
    /// intrinsics (y down, so a right hand stays a right hand), written at 320 × 240; palms
    /// 650–1050 mm away, as NYU's test hands are.
    pub fn nyu(seed: u64, sequences: usize, frames: usize) -> Self {
        Self::camera(
            seed,
            sequences,
            frames,
            Intrinsics::NYU,
            SensorParams::kinect_v1(),
            (650.0, 1050.0),
        )
    }

    /// Data like the Ondris SR305 recordings: [`SensorParams::sr305`] at 640 × 480 through
    /// the SR305's intrinsics, written at 320 × 240; palms 300–600 mm away.
    pub fn sr305(seed: u64, sequences: usize, frames: usize) -> Self {
        Self::camera(
            seed,
            sequences,
            frames,
            Intrinsics::SR305,
            SensorParams::sr305(),
            (300.0, 600.0),
        )
    }

    /// Data like BigHand2.2M / HANDS2017's (an SR300, the SR305's coded-light predecessor):
    /// [`SensorParams::sr305`] at 640 × 480 through BigHand's intrinsics, written at 320 × 240;
    /// palms 450–900 mm away (the shared BigHand frame's hand and arm span 561–1030 mm).
    pub fn bighand(seed: u64, sequences: usize, frames: usize) -> Self {
        Self::camera(
            seed,
            sequences,
            frames,
            Intrinsics::BIGHAND,
            SensorParams::sr305(),
            (450.0, 900.0),
        )
    }

    /// A 640 × 480 camera with `intrinsics` and `sensor`, written at half its resolution.
    fn camera(
        seed: u64,
        sequences: usize,
        frames: usize,
        intrinsics: Intrinsics,
        sensor: SensorParams,
        depth_range_mm: (f32, f32),
    ) -> Self {
        let mut p = Self::icvl(seed, sequences, frames);
        p.intrinsics = Intrinsics {
            y_axis: handpose_depth::YAxis::Down,
            ..intrinsics
        }
        .scaled(0.5);
        p.sensor = sensor;
        p.render_scale = 2;
        p.pose.depth_range_mm = depth_range_mm;
        p
    }

    /// The same at another image size, with ICVL's intrinsics scaled to it (by width).
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.intrinsics = Intrinsics::ICVL.scaled(width as f32 / 320.0);
        self.intrinsics.cy = height as f32 * 0.5;
        self.width = width;
        self.height = height;
        self
    }

    /// Validates every value.
    pub fn check(self) -> Result<ValidSynthParams> {
        if self.sequences == 0 || self.frames == 0 {
            return Err(Error::param(
                "sequences/frames",
                format!(
                    "{} x {} frames: both must be >= 1",
                    self.sequences, self.frames
                ),
            ));
        }
        if self.frames > 9999 {
            return Err(Error::param(
                "frames",
                format!(
                    "{} frames: image_NNNN names allow at most 9999",
                    self.frames
                ),
            ));
        }
        if !(16..=4096).contains(&self.width) || !(16..=4096).contains(&self.height) {
            return Err(Error::param(
                "width/height",
                format!("{}x{} must be within 16..=4096", self.width, self.height),
            ));
        }
        let k = &self.intrinsics;
        if ![k.fx, k.fy, k.cx, k.cy].iter().all(|v| v.is_finite()) || k.fx <= 0.0 || k.fy <= 0.0 {
            return Err(Error::param("intrinsics", format!("{k:?} is not a camera")));
        }
        if !(1..=4).contains(&self.render_scale) {
            return Err(Error::param(
                "render_scale",
                format!("{} must be 1..=4", self.render_scale),
            ));
        }
        let pose = self.pose.check()?;
        self.shape.check()?;
        self.scene.check()?;
        let sensor = self.sensor.check()?;
        Ok(ValidSynthParams {
            params: self,
            pose,
            sensor,
        })
    }
}

/// Checked [`SynthParams`].
#[derive(Clone, Debug)]
pub struct ValidSynthParams {
    // Open to the planning, rendering and writing next door, closed to everyone else so that
    // only `check` can make one.
    pub(super) params: SynthParams,
    pub(super) pose: ValidPoseParams,
    pub(super) sensor: ValidSensorParams,
}

impl ValidSynthParams {
    /// The parameters.
    pub fn params(&self) -> &SynthParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_sizes_and_counts_are_errors() {
        assert!(SynthParams::icvl(0, 0, 5).check().is_err());
        assert!(SynthParams::icvl(0, 1, 5).with_size(8, 8).check().is_err());
        assert!(SynthParams::icvl(0, 1, 10_000).check().is_err());
        let mut p = SynthParams::nyu(0, 1, 5);
        p.render_scale = 5;
        assert!(p.check().unwrap_err().to_string().contains("render_scale"));
    }

    /// The forest cache keys a recipe by its parameters' JSON: the camera presets' fields must
    /// not change the JSON of parameters that do not use them (a first version did, and every
    /// cached forest went stale).
    #[test]
    fn parameters_without_a_camera_model_serialise_as_before_and_presets_round_trip() {
        let icvl = serde_json::to_string(&SynthParams::icvl(1, 200, 30)).unwrap();
        assert!(
            !icvl.contains("render_scale") && !icvl.contains("shadow"),
            "{icvl}"
        );
        for p in [
            SynthParams::nyu(1, 2, 3),
            SynthParams::sr305(1, 2, 3),
            SynthParams::bighand(1, 2, 3),
        ] {
            let text = serde_json::to_string(&p).unwrap();
            assert!(text.contains("\"render_scale\":2"), "{text}");
            let back: SynthParams = serde_json::from_str(&text).unwrap();
            assert_eq!(back, p);
            assert!(p.check().is_ok());
        }
        let old: SynthParams = serde_json::from_str(&icvl).unwrap();
        assert_eq!(old.render_scale, 1);
        assert_eq!(old.sensor.shadow, None);
    }
}
