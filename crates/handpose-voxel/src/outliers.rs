//! The isolated-outlier test: a hand pixel is kept only with enough hand points near it.

use crate::ExtractorParams;
use crate::raster::Raster;
use nalgebra::Point3;

/// The test's parameters for one frame: a hand point needs `min_neighbours` other hand points
/// within `outlier_radius_mm` among the pixels of its `(2·outlier_window+1)²` window.
#[derive(Clone, Copy, Debug)]
pub(crate) struct OutlierTest {
    raster: Raster,
    radius2: f32,
    min_neighbours: u32,
    window: usize,
    /// The 3×3 ring as index offsets.
    ring: [isize; 8],
}

impl OutlierTest {
    /// The test of `p` on frames of `raster`'s size.
    pub fn new(raster: Raster, p: &ExtractorParams) -> Self {
        OutlierTest {
            raster,
            radius2: p.outlier_radius_mm * p.outlier_radius_mm,
            min_neighbours: p.min_neighbours,
            window: p.outlier_window as usize,
            ring: raster.offsets(),
        }
    }

    /// Whether hand pixel `i` at `(x, y)`, whose point is `q`, has enough hand neighbours;
    /// `mask` says which pixels are hand and `xyz` holds their points. The 3×3 ring is tried
    /// first: nearly every hand pixel passes there.
    #[inline]
    pub fn keeps(
        &self,
        mask: &[bool],
        xyz: &[Point3<f32>],
        i: usize,
        (x, y): (usize, usize),
        q: &Point3<f32>,
    ) -> bool {
        let (w, h) = (self.raster.w, self.raster.h);
        let near = |j: usize| mask[j] && (xyz[j] - q).norm_squared() <= self.radius2;
        if x >= 1 && y >= 1 && x + 1 < w && y + 1 < h {
            let mut n = 0u32;
            for &off in &self.ring {
                if near((i as isize + off) as usize) {
                    n += 1;
                    if n >= self.min_neighbours {
                        return true;
                    }
                }
            }
            if self.window == 1 {
                return false;
            }
        }
        let win = self.window;
        let mut n = 0u32;
        for ny in y.saturating_sub(win)..=(y + win).min(h - 1) {
            for nx in x.saturating_sub(win)..=(x + win).min(w - 1) {
                let j = ny * w + nx;
                if j != i && near(j) {
                    n += 1;
                    if n >= self.min_neighbours {
                        return true;
                    }
                }
            }
        }
        false
    }
}
