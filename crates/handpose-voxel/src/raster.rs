//! The frame's pixel raster: pixel index to (column, row) without a division, and the
//! neighbour offsets every scan over the image uses.

/// The largest frame, in pixels (see [`RowDiv`]).
pub(crate) const MAX_PIXELS: usize = 1 << 22;

/// The 8 neighbour offsets (dx, dy); the first four are the 4-neighbourhood.
pub(crate) const NEIGHBOURS: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, -1),
    (1, -1),
    (-1, 1),
];

/// A frame's size and its row division: what the per-pixel loops need to walk the image.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Raster {
    /// Columns.
    pub w: usize,
    /// Rows.
    pub h: usize,
    div: RowDiv,
}

impl Raster {
    /// The raster of a `width` × `height` frame (`width * height` at most [`MAX_PIXELS`]).
    pub fn new(width: u32, height: u32) -> Self {
        Raster {
            w: width as usize,
            h: height as usize,
            div: RowDiv::new(width),
        }
    }

    /// (column, row) of pixel index `i`.
    #[inline(always)]
    pub fn xy(&self, i: usize) -> (usize, usize) {
        self.div.xy(i)
    }

    /// Whether `(x, y)` is on the image.
    #[inline(always)]
    pub fn inside(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h
    }

    /// [`NEIGHBOURS`] as index offsets in this raster.
    #[inline]
    pub fn offsets(&self) -> [isize; 8] {
        let w = self.w as isize;
        NEIGHBOURS.map(|(dx, dy)| dy as isize * w + dx as isize)
    }
}

/// Division by the row length as a multiplication: with `m = ⌈2⁴⁰ / w⌉`, `⌊i·m / 2⁴⁰⌋ = ⌊i / w⌋`
/// exactly for every `i < 2²²` and `w < 2¹⁶` (the error `m·w − 2⁴⁰ < w ≤ 2¹⁸ = 2⁴⁰⁻²²`), so the
/// hot loops need no hardware division.
#[derive(Clone, Copy, Debug)]
struct RowDiv {
    w: u64,
    m: u64,
}

impl RowDiv {
    fn new(w: u32) -> Self {
        let w = w.max(1) as u64;
        RowDiv {
            w,
            m: (1u64 << 40).div_ceil(w),
        }
    }

    /// (column, row) of pixel index `i`.
    #[inline(always)]
    fn xy(&self, i: usize) -> (usize, usize) {
        let y = ((i as u64 * self.m) >> 40) as usize;
        (i - y * self.w as usize, y)
    }
}

#[cfg(test)]
mod tests {
    use super::RowDiv;

    #[test]
    fn row_division_is_exact_for_every_supported_size() {
        for w in [1u32, 3, 320, 640, 641, 1000, 2047, 65535] {
            let d = RowDiv::new(w);
            let n = (1usize << 22) - 1;
            for i in (0..n)
                .step_by(997)
                .chain([n, w as usize - 1, w as usize, n - 1])
            {
                assert_eq!(d.xy(i), (i % w as usize, i / w as usize), "w {w} i {i}");
            }
        }
    }
}
