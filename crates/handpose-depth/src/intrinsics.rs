use crate::{Error, Result};
use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};

/// Which way the camera frame's y axis points.
///
/// Image rows grow downwards. ICVL's evaluation keeps y down (`y = (v - cy) d / fy`); NYU's and
/// MSRA's keep y up (`y = (cy - v) d / fy`). Distances do not depend on the choice, but joint
/// files given in xyz do, so the convention travels with the intrinsics.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum YAxis {
    /// y grows with the image row (the computer-vision convention).
    #[default]
    Down,
    /// y shrinks with the image row.
    Up,
}

/// A pinhole camera: focal lengths and principal point in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Focal length along image columns, pixels.
    pub fx: f32,
    /// Focal length along image rows, pixels.
    pub fy: f32,
    /// Principal point column, pixels.
    pub cx: f32,
    /// Principal point row, pixels.
    pub cy: f32,
    /// Sign convention of the camera frame's y axis.
    #[serde(default)]
    pub y_axis: YAxis,
}

// The presets keep the digits their sources publish, beyond f32's precision, so that they can be
// compared with those sources by eye.
#[allow(clippy::excessive_precision)]
impl Intrinsics {
    /// ICVL (Intel Creative camera) as the de-facto evaluation scripts use it.
    pub const ICVL: Intrinsics = Intrinsics {
        fx: 240.99,
        fy: 240.96,
        cx: 160.0,
        cy: 120.0,
        y_axis: YAxis::Down,
    };
    /// NYU (Kinect 1), y up as in the dataset's own `convert_uvd_to_xyz.m`.
    pub const NYU: Intrinsics = Intrinsics {
        fx: 588.036865,
        fy: 587.075073,
        cx: 320.0,
        cy: 240.0,
        y_axis: YAxis::Up,
    };
    /// MSRA 2015 (Sun et al.), y up.
    pub const MSRA: Intrinsics = Intrinsics {
        fx: 241.42,
        fy: 241.42,
        cx: 160.0,
        cy: 120.0,
        y_axis: YAxis::Up,
    };
    /// HANDS2017 / BigHand2.2M (Intel RealSense SR300), from V2V-PoseNet's `world2pixel.py`.
    pub const BIGHAND: Intrinsics = Intrinsics {
        fx: 475.065948,
        fy: 475.065857,
        cx: 315.944855,
        cy: 245.287079,
        y_axis: YAxis::Down,
    };
    /// The Intel RealSense SR305 of the Ondris recordings (its readme.txt).
    pub const SR305: Intrinsics = Intrinsics {
        fx: 476.007,
        fy: 476.007,
        cx: 313.683,
        cy: 242.755,
        y_axis: YAxis::Down,
    };

    /// Errors unless the focal lengths are finite and > 0 and the principal point is finite:
    /// anything else back-projects every pixel to infinity or NaN.
    pub fn check(&self) -> Result<()> {
        let bad = [("fx", self.fx), ("fy", self.fy)]
            .into_iter()
            .find(|(_, f)| !(f.is_finite() && *f > 0.0))
            .map(|(n, f)| format!("{n} = {f}: focal lengths must be finite and > 0 pixels"))
            .or_else(|| {
                [("cx", self.cx), ("cy", self.cy)]
                    .into_iter()
                    .find(|(_, c)| !c.is_finite())
                    .map(|(n, c)| format!("{n} = {c}: the principal point must be finite"))
            });
        match bad {
            None => Ok(()),
            Some(message) => Err(Error::InvalidParameter {
                name: "intrinsics",
                message,
            }),
        }
    }

    /// These intrinsics for an image scaled by `s` (e.g. 0.5 for a half-size image).
    pub fn scaled(&self, s: f32) -> Intrinsics {
        Intrinsics {
            fx: self.fx * s,
            fy: self.fy * s,
            cx: self.cx * s,
            cy: self.cy * s,
            ..*self
        }
    }

    fn y_sign(&self) -> f32 {
        match self.y_axis {
            YAxis::Down => 1.0,
            YAxis::Up => -1.0,
        }
    }

    /// Pixel (u, v) and depth d (mm) to a camera-frame point in mm.
    #[inline]
    pub fn back_project(&self, u: f32, v: f32, d: f32) -> Point3<f32> {
        Point3::new(
            (u - self.cx) * d / self.fx,
            self.y_sign() * (v - self.cy) * d / self.fy,
            d,
        )
    }

    /// A `(u, v, d)` triple, as the benchmarks' label files give it, to a camera-frame point.
    #[inline]
    pub fn uvd_to_xyz(&self, uvd: &Point3<f32>) -> Point3<f32> {
        self.back_project(uvd.x, uvd.y, uvd.z)
    }

    /// A camera-frame point to its `(u, v, d)` triple (pixels, pixels, mm).
    #[inline]
    pub fn xyz_to_uvd(&self, p: &Point3<f32>) -> Point3<f32> {
        let uv = self.project(p);
        Point3::new(uv.x, uv.y, p.z)
    }

    /// A camera-frame point (mm, z > 0) to its pixel position.
    #[inline]
    pub fn project(&self, p: &Point3<f32>) -> Point2<f32> {
        Point2::new(
            self.fx * p.x / p.z + self.cx,
            self.y_sign() * self.fy * p.y / p.z + self.cy,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_inverts_back_project_for_both_y_conventions() {
        for k in [Intrinsics::ICVL, Intrinsics::NYU, Intrinsics::MSRA] {
            let p = k.back_project(201.5, 37.25, 812.0);
            let uv = k.project(&p);
            assert!(
                (uv.x - 201.5).abs() < 1e-3 && (uv.y - 37.25).abs() < 1e-3,
                "{k:?}"
            );
            assert_eq!(p.z, 812.0);
        }
    }

    #[test]
    fn y_axis_sign_follows_the_convention() {
        // A pixel above the principal point: y < 0 when y points down, > 0 when it points up.
        assert!(Intrinsics::ICVL.back_project(160.0, 100.0, 500.0).y < 0.0);
        assert!(Intrinsics::NYU.back_project(320.0, 200.0, 500.0).y > 0.0);
    }

    #[test]
    fn icvl_back_projection_matches_the_evaluation_script() {
        // x = (u - cx) d / fx, y = (v - cy) d / fy (awesome-hand-pose-estimation util.py).
        let p = Intrinsics::ICVL.back_project(180.21, 145.428, 368.854);
        assert!((p.x - (180.21 - 160.0) * 368.854 / 240.99).abs() < 1e-4);
        assert!((p.y - (145.428 - 120.0) * 368.854 / 240.96).abs() < 1e-4);
    }
}
