//! Segmentation and voxel-grid parameters: unchecked [`ExtractorParams`], checked into
//! [`ValidExtractorParams`] by [`ExtractorParams::check`].

use crate::{Error, Result};

/// The most objects a frame may try (`max_seed_attempts`).
const MAX_SEED_ATTEMPTS: u32 = 10_000;

/// Parameters of the [`HandExtractor`](crate::HandExtractor), not yet checked.
///
/// Lengths are millimetres, areas mm². The defaults ([`ExtractorParams::default`], the same as
/// [`ExtractorParams::qvga`]) suit 320×240 ICVL-like frames of a hand at 0.2–0.8 m;
/// [`ExtractorParams::vga`] suits 640×480 Kinect/RealSense frames at 0.4–1.2 m.
/// `docs/segmentation.md` explains each choice and the figures behind it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractorParams {
    /// Readings nearer than this are ignored (sensor minimum range, dust on the lens).
    pub min_depth_mm: u16,
    /// Readings farther than this are ignored (used when the call gives no depth band).
    pub max_depth_mm: u16,
    /// Region growing joins two neighbouring pixels when their depths differ by less than
    /// this plus `step_per_spacing` pixel spacings (so it tolerates surfaces seen at a slant at
    /// any distance, but not the jump from a finger to the wall behind it).
    pub max_step_mm: f32,
    /// See `max_step_mm`: how many pixel footprints (`z / f`) of slant are also allowed.
    pub step_per_spacing: f32,
    /// Parts of the hand that region growing does not reach (a finger whose base is hidden
    /// behind curled ones, a fingertip curled towards the camera in front of the rest) are
    /// joined across a depth step of at most this (mm) from the hand, if they stay inside the
    /// hand sphere and cover `min_part_area_mm2`..=`max_part_area_mm2`; 0 joins none. On
    /// `handpose-synth` sequences the parts joined were 20–78 mm in front of or behind the
    /// hand; a wall is at least 80 mm behind it there.
    pub max_part_step_mm: f32,
    /// See `max_part_step_mm`: a part must cover at least this surface (mm²). The clusters of
    /// readings SR305 frames show just outside the silhouette (in 230536/30, 30–80 mm in front
    /// of the hand) cover 3–21 mm²; on `handpose-synth` sequences a 40 mm² minimum lost a ring
    /// fingertip of 26 pixels, 25 loses none.
    pub min_part_area_mm2: f32,
    /// See `max_part_step_mm`: a part must cover at most this surface (mm²), above two
    /// fingers side by side (a large hand's index and middle finger, touching, covered more
    /// than 4,000 mm² at 380 mm: `tests/finger_pair_part.rs` in `handpose-experiment`) and
    /// well below a wall's or a table's share of the hand sphere (which a wall or table also
    /// leaves, and is rejected for).
    pub max_part_area_mm2: f32,
    /// Radius of the sphere around the hand centre that is kept: the fingertips are about
    /// 100 mm from the palm centre, the wrist about 90 mm, so 150 mm keeps the whole hand and
    /// about 50 mm of forearm and drops the rest of the arm.
    pub hand_radius_mm: f32,
    /// With a [`Hint::Previous`](crate::Hint::Previous) a part may also lie within
    /// `hand_radius_mm` plus this of where the hand was (see `max_part_step_mm`): the hand
    /// has moved since, by up to 27 mm a frame on `handpose-synth` sequences.
    pub hint_motion_mm: f32,
    /// Region growing never leaves a sphere of this radius around the seed, which bounds the
    /// work when the nearest object is a wall, a table or a whole body.
    pub grow_radius_mm: f32,
    /// Without a hint the hand is the object's free end (the point geodesically farthest from
    /// where the object leaves the image or the growing sphere, i.e. from the arm's root); the
    /// first centre estimate is the centroid of the object's points within this distance of
    /// that end. About a hand's length from the fingertips, so it covers fingers and palm.
    pub end_radius_mm: f32,
    /// Mean-shift refinements of the centre inside the hand sphere (each moves the centre to
    /// the centroid of the object's points within `hand_radius_mm`). Few, because many would
    /// walk down the forearm.
    pub centre_iterations: u32,
    /// A connected object smaller than this (in mm² of surface) is sensor noise: skipped, and
    /// the next nearest object is tried.
    pub speck_area_mm2: f32,
    /// How many objects (specks included) are tried before the frame is declared empty.
    pub max_seed_attempts: u32,
    /// How many objects larger than a speck that are not a hand (a table reaching nearer to
    /// the camera than the hand, a wall) are passed over before the frame has no hand.
    pub max_objects: u32,
    /// The kept hand must cover at least this surface (mm²); less is "no hand".
    pub min_area_mm2: f32,
    /// The kept hand must cover at most this surface (mm²): a wall or table fills the whole
    /// sphere's cross-section (π·150² ≈ 70,700 mm²), an open hand with 50 mm of forearm
    /// about 15,000–25,000.
    pub max_area_mm2: f32,
    /// The object may continue beyond the hand sphere only through a cut this long (mm,
    /// measured along the sphere's boundary in the image): the forearm's cut is 60–100 mm,
    /// a wall's or a table's is most of the sphere's circumference (≈ 940 mm).
    pub max_cut_mm: f32,
    /// The kept hand's 3D bounding box must have a diagonal of at least this (mm).
    pub min_extent_mm: f32,
    /// At least this many voxels, or "no hand".
    pub min_voxels: usize,
    /// Isolated-outlier removal: a hand point needs `min_neighbours` other hand points within
    /// `outlier_radius_mm` among the pixels of its `(2·outlier_window+1)²` neighbourhood.
    pub outlier_radius_mm: f32,
    /// See `outlier_radius_mm`.
    pub min_neighbours: u32,
    /// See `outlier_radius_mm`.
    pub outlier_window: u32,
    /// Edge length of the cubic voxels (mm).
    pub voxel_mm: f32,
}

impl Default for ExtractorParams {
    fn default() -> Self {
        Self::qvga()
    }
}

impl ExtractorParams {
    /// For 320×240 frames (ICVL, MSRA, Intel Creative / SR300 at QVGA): a hand at 400 mm has
    /// pixels 1.7 mm apart, about 6,000 hand pixels; 4 mm voxels leave about 1,000–1,500
    /// points, the reference tracker's count.
    pub fn qvga() -> Self {
        ExtractorParams {
            min_depth_mm: 100,
            max_depth_mm: 3000,
            max_step_mm: 8.0,
            step_per_spacing: 3.0,
            max_part_step_mm: 80.0,
            min_part_area_mm2: 25.0,
            max_part_area_mm2: 8000.0,
            hand_radius_mm: 150.0,
            hint_motion_mm: 30.0,
            grow_radius_mm: 300.0,
            end_radius_mm: 150.0,
            centre_iterations: 0,
            speck_area_mm2: 300.0,
            max_seed_attempts: 32,
            max_objects: 4,
            min_area_mm2: 4000.0,
            max_area_mm2: 45000.0,
            max_cut_mm: 300.0,
            min_extent_mm: 60.0,
            min_voxels: 150,
            outlier_radius_mm: 10.0,
            min_neighbours: 3,
            outlier_window: 2,
            voxel_mm: 4.0,
        }
    }

    /// For 640×480 frames (NYU's Kinect, BigHand's SR300, the SR305): a hand at 800 mm has
    /// pixels about 1.4 mm apart, at 500 mm 0.9 mm, so four times the pixels of a QVGA frame
    /// for the same hand; the same 4 mm voxels keep the same point count. The wider outlier
    /// window spans the same few millimetres as QVGA's.
    pub fn vga() -> Self {
        ExtractorParams {
            outlier_window: 3,
            min_neighbours: 5,
            ..Self::qvga()
        }
    }

    /// The preset for a frame of this size: [`vga`](Self::vga) from 480 rows up, else
    /// [`qvga`](Self::qvga).
    pub fn for_size(width: u32, height: u32) -> Self {
        if width >= 640 || height >= 480 {
            Self::vga()
        } else {
            Self::qvga()
        }
    }

    /// Checks every value; the error names the parameter and what was expected.
    pub fn check(&self) -> Result<ValidExtractorParams> {
        let p = self;
        let positive = [
            ("max_step_mm", p.max_step_mm),
            ("hand_radius_mm", p.hand_radius_mm),
            ("grow_radius_mm", p.grow_radius_mm),
            ("end_radius_mm", p.end_radius_mm),
            ("max_area_mm2", p.max_area_mm2),
            ("max_cut_mm", p.max_cut_mm),
            ("outlier_radius_mm", p.outlier_radius_mm),
            ("voxel_mm", p.voxel_mm),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Param {
                    name,
                    message: format!("must be a positive finite number, found {v}"),
                });
            }
        }
        let non_negative = [
            ("step_per_spacing", p.step_per_spacing),
            ("max_part_step_mm", p.max_part_step_mm),
            ("min_part_area_mm2", p.min_part_area_mm2),
            ("max_part_area_mm2", p.max_part_area_mm2),
            ("hint_motion_mm", p.hint_motion_mm),
            ("speck_area_mm2", p.speck_area_mm2),
            ("min_area_mm2", p.min_area_mm2),
            ("min_extent_mm", p.min_extent_mm),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Param {
                    name,
                    message: format!("must be a finite number ≥ 0, found {v}"),
                });
            }
        }
        if p.min_depth_mm == 0 || p.min_depth_mm >= p.max_depth_mm {
            return Err(Error::Param {
                name: "min_depth_mm",
                message: format!(
                    "need 0 < min_depth_mm < max_depth_mm, found {}..{}",
                    p.min_depth_mm, p.max_depth_mm
                ),
            });
        }
        if p.grow_radius_mm < p.hand_radius_mm {
            return Err(Error::Param {
                name: "grow_radius_mm",
                message: format!(
                    "must be at least hand_radius_mm ({}), found {}",
                    p.hand_radius_mm, p.grow_radius_mm
                ),
            });
        }
        if p.min_part_area_mm2 > p.max_part_area_mm2 {
            return Err(Error::Param {
                name: "min_part_area_mm2",
                message: format!(
                    "must be at most max_part_area_mm2 ({}), found {}",
                    p.max_part_area_mm2, p.min_part_area_mm2
                ),
            });
        }
        if p.min_area_mm2 >= p.max_area_mm2 {
            return Err(Error::Param {
                name: "min_area_mm2",
                message: format!(
                    "must be below max_area_mm2 ({}), found {}",
                    p.max_area_mm2, p.min_area_mm2
                ),
            });
        }
        if p.max_objects == 0 {
            return Err(Error::Param {
                name: "max_objects",
                message: "must be at least 1".into(),
            });
        }
        // The upper bound keeps the growing generations of one frame well inside a u32.
        if !(1..=MAX_SEED_ATTEMPTS).contains(&p.max_seed_attempts) {
            return Err(Error::Param {
                name: "max_seed_attempts",
                message: format!(
                    "must be in 1..={MAX_SEED_ATTEMPTS}, found {}",
                    p.max_seed_attempts
                ),
            });
        }
        if p.outlier_window == 0 || p.outlier_window > 8 {
            return Err(Error::Param {
                name: "outlier_window",
                message: format!("must be in 1..=8, found {}", p.outlier_window),
            });
        }
        let window_pixels = (2 * p.outlier_window + 1).pow(2) - 1;
        if p.min_neighbours > window_pixels {
            return Err(Error::Param {
                name: "min_neighbours",
                message: format!(
                    "a window of half-size {} has only {window_pixels} neighbours, found {}",
                    p.outlier_window, p.min_neighbours
                ),
            });
        }
        // The voxel key packs each axis into 14 bits.
        if 2.0 * p.hand_radius_mm / p.voxel_mm > 16_000.0 {
            return Err(Error::Param {
                name: "voxel_mm",
                message: format!(
                    "too small for hand_radius_mm {}: at most 16,000 voxels an axis",
                    p.hand_radius_mm
                ),
            });
        }
        Ok(ValidExtractorParams(*p))
    }
}

/// Parameters that passed [`ExtractorParams::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct ValidExtractorParams(ExtractorParams);

impl ValidExtractorParams {
    /// The checked values.
    pub fn get(&self) -> &ExtractorParams {
        &self.0
    }
}

impl std::ops::Deref for ValidExtractorParams {
    type Target = ExtractorParams;
    fn deref(&self) -> &ExtractorParams {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_pass_and_bad_values_name_the_parameter() {
        ExtractorParams::qvga().check().unwrap();
        ExtractorParams::vga().check().unwrap();
        let bad = ExtractorParams {
            voxel_mm: 0.0,
            ..Default::default()
        };
        let e = bad.check().unwrap_err().to_string();
        assert!(e.contains("voxel_mm"), "{e}");
        let bad = ExtractorParams {
            grow_radius_mm: 100.0,
            ..Default::default()
        };
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("grow_radius_mm")
        );
        let bad = ExtractorParams {
            min_neighbours: 30,
            ..Default::default()
        };
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("min_neighbours")
        );
        let bad = ExtractorParams {
            min_part_area_mm2: 9000.0,
            ..Default::default()
        };
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("min_part_area_mm2")
        );
        let bad = ExtractorParams {
            max_seed_attempts: u32::MAX,
            ..Default::default()
        };
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("max_seed_attempts")
        );
        let bad = ExtractorParams {
            max_step_mm: f32::NAN,
            ..Default::default()
        };
        assert!(bad.check().is_err());
    }
}
