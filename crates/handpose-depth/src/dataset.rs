use crate::Intrinsics;
use serde::{Deserialize, Serialize};

/// The public benchmarks whose formats and joint sets handpose speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dataset {
    /// ICVL (Tang et al. 2014): 320x240, 16 joints.
    Icvl,
    /// NYU (Tompson et al. 2014): 640x480, 14 evaluation joints.
    Nyu,
    /// MSRA 2015 (Sun et al.): 320x240, 21 joints.
    Msra,
}

impl Dataset {
    /// Number of joints in the benchmark's label and prediction files.
    pub fn joint_count(self) -> usize {
        match self {
            Dataset::Icvl => 16,
            Dataset::Nyu => 14,
            Dataset::Msra => 21,
        }
    }

    /// The intrinsics the benchmark's evaluation uses.
    pub fn intrinsics(self) -> Intrinsics {
        match self {
            Dataset::Icvl => Intrinsics::ICVL,
            Dataset::Nyu => Intrinsics::NYU,
            Dataset::Msra => Intrinsics::MSRA,
        }
    }

    /// Image size (width, height) in pixels.
    pub fn image_size(self) -> (u32, u32) {
        match self {
            Dataset::Icvl | Dataset::Msra => (320, 240),
            Dataset::Nyu => (640, 480),
        }
    }

    /// Lower-case name as used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Dataset::Icvl => "icvl",
            Dataset::Nyu => "nyu",
            Dataset::Msra => "msra",
        }
    }
}

impl std::str::FromStr for Dataset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "icvl" => Ok(Dataset::Icvl),
            "nyu" => Ok(Dataset::Nyu),
            "msra" => Ok(Dataset::Msra),
            other => Err(format!(
                "unknown dataset {other:?}: expected icvl, nyu or msra"
            )),
        }
    }
}

impl std::fmt::Display for Dataset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
