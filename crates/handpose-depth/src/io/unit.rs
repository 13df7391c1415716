use crate::{Error, Result};
use std::path::Path;

/// How many millimetres one stored depth unit is.
///
/// Most depth PNGs store millimetres; the RealSense SR305 recordings store eighths of a
/// millimetre, and EXR files commonly store metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthUnit {
    mm_per_unit: f64,
}

impl DepthUnit {
    /// One unit is one millimetre (ICVL, NYU, BigHand, our own files).
    pub const MILLIMETRE: DepthUnit = DepthUnit { mm_per_unit: 1.0 };
    /// One unit is one metre (common in EXR renders).
    pub const METRE: DepthUnit = DepthUnit {
        mm_per_unit: 1000.0,
    };
    /// The Intel RealSense SR305 as recorded by Ondris et al.: 0.125 mm per unit.
    pub const SR305: DepthUnit = DepthUnit { mm_per_unit: 0.125 };

    /// A unit of `mm_per_unit` millimetres; errors unless it is finite and positive.
    pub fn new(mm_per_unit: f64) -> Result<Self> {
        if mm_per_unit.is_finite() && mm_per_unit > 0.0 {
            Ok(DepthUnit { mm_per_unit })
        } else {
            Err(Error::InvalidParameter {
                name: "mm_per_unit",
                message: format!("must be finite and > 0, found {mm_per_unit}"),
            })
        }
    }

    /// Millimetres per stored unit.
    pub fn mm_per_unit(self) -> f64 {
        self.mm_per_unit
    }

    /// True for millimetres, where values pass through unchanged.
    pub fn is_millimetre(self) -> bool {
        self.mm_per_unit == 1.0
    }

    /// A stored value in this unit to whole millimetres (rounded), or an error naming the
    /// pixel if it is NaN, negative, infinite or beyond what `u16` millimetres can hold.
    pub(crate) fn to_mm(self, value: f64, path: &Path, x: u32, y: u32) -> Result<u16> {
        if value.is_nan() || value < 0.0 || value.is_infinite() {
            return Err(Error::format(
                path,
                format!(
                    "pixel ({x}, {y}) holds {value}: depth must be a finite number >= 0 (0 = no reading)"
                ),
            ));
        }
        let mm = (value * self.mm_per_unit).round();
        if mm > f64::from(u16::MAX) {
            return Err(Error::format(
                path,
                format!(
                    "pixel ({x}, {y}) holds {value} ({mm} mm): beyond the {} mm that u16 millimetres hold",
                    u16::MAX
                ),
            ));
        }
        Ok(mm as u16)
    }
}

impl Default for DepthUnit {
    fn default() -> Self {
        DepthUnit::MILLIMETRE
    }
}
