//! The depth-comparison feature of Eq. 1: `f = I(x + u / I(x)) − I(x + v / I(x))`.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// Depth (mm) read by a probe that lands off the image or on a pixel with no reading (which in
/// the forest's input includes everything that is not hand).
pub const BACKGROUND_MM: i32 = 10_000;

/// A feature's two offsets in pixel·metres: at depth `d` mm an offset `u` moves the probe by
/// `u * 1000 / d` pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Offsets {
    /// First offset (column, row), pixel·metres.
    pub u: [f32; 2],
    /// Second offset (column, row), pixel·metres.
    pub v: [f32; 2],
}

impl Offsets {
    /// A random pair uniform in the disc of `radius`; with probability `p_zero` one of the two
    /// (either, at random) is zero.
    pub(crate) fn random(rng: &mut impl Rng, radius: f32, p_zero: f32) -> Self {
        let mut disc = || {
            let r = radius * rng.random::<f32>().sqrt();
            let a = rng.random::<f32>() * std::f32::consts::TAU;
            [r * a.cos(), r * a.sin()]
        };
        let mut u = disc();
        let mut v = disc();
        if rng.random::<f32>() < p_zero {
            if rng.random::<bool>() {
                u = [0.0; 2];
            } else {
                v = [0.0; 2];
            }
        }
        Offsets { u, v }
    }
}

/// A read-only window onto depth: the full frame at inference, the hand's bounding box in the
/// compact training store. Outside the window reads [`BACKGROUND_MM`], which is exact because a
/// crop keeps every pixel with a reading.
#[derive(Clone, Copy)]
pub(crate) struct DepthView<'a> {
    pub data: &'a [u16],
    pub x0: i32,
    pub y0: i32,
    pub w: u32,
    pub h: u32,
}

impl DepthView<'_> {
    /// The depth a probe reads. Written without branches (selects), because whether a probe
    /// lands on the hand is close to a coin toss for many offsets and a mispredicted branch
    /// costs more than the load.
    #[inline(always)]
    pub fn read(&self, x: i32, y: i32) -> i32 {
        let lx = x.wrapping_sub(self.x0) as u32;
        let ly = y.wrapping_sub(self.y0) as u32;
        let inside = (lx < self.w) & (ly < self.h);
        let idx = if inside {
            (ly * self.w + lx) as usize
        } else {
            0
        };
        let d = self.data.get(idx).copied().unwrap_or(0);
        if inside & (d != 0) {
            d as i32
        } else {
            BACKGROUND_MM
        }
    }
}

impl DepthView<'_> {
    /// The stored depth (0 off the window or without a reading).
    #[inline(always)]
    pub fn raw(&self, x: i32, y: i32) -> u16 {
        let lx = x.wrapping_sub(self.x0) as u32;
        let ly = y.wrapping_sub(self.y0) as u32;
        if lx < self.w && ly < self.h {
            self.data[(ly * self.w + lx) as usize]
        } else {
            0
        }
    }
}

/// Added before the truncating conversion so that it floors (see [`probe`]).
pub(crate) const BIAS: f32 = 32768.0;

/// The probe's pixel coordinate: `x + round(offset / depth_m)`. The bias makes the truncating
/// conversion a floor without calling `floorf`; saturation keeps far probes far.
#[inline(always)]
fn probe(x: f32, offset: f32, inv_m: f32) -> i32 {
    ((x + offset * inv_m + (0.5 + BIAS)) as i32).wrapping_sub(BIAS as i32)
}

/// Eq. 1 at pixel (`x`, `y`) whose depth is `1000 / inv_m` mm.
#[inline(always)]
pub(crate) fn evaluate(view: &DepthView, x: f32, y: f32, inv_m: f32, o: &Offsets) -> i32 {
    let a = view.read(probe(x, o.u[0], inv_m), probe(y, o.u[1], inv_m));
    let b = view.read(probe(x, o.v[0], inv_m), probe(y, o.v[1], inv_m));
    a - b
}

/// Eq. 1's probes for eight lanes at once with AVX2, shared by training and inference: the same
/// float operations in the same order as [`probe`] and [`DepthView::read`], so the vector code
/// gives the scalar code's values bit for bit.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use std::arch::x86_64::*;

    /// Eight pixels (coordinates, `1 / depth_m`) and the depth window their probes read.
    #[derive(Clone, Copy)]
    pub(crate) struct Probes {
        pub x: __m256,
        pub y: __m256,
        pub inv: __m256,
        pub x0: __m256i,
        pub y0: __m256i,
        pub w: __m256i,
        pub h: __m256i,
        /// The window's depth as dwords (a gather reads 4 bytes at a u16 index).
        pub data: *const i32,
        /// The last u16 index a 4-byte read may start at, when the depth has no padding after
        /// its last value (see [`Probes::read`]).
        pub last_pair: __m256i,
    }

    impl Probes {
        /// The depth each lane's probe at offset (`ox`, `oy`) reads. With `CLAMP` the 4-byte
        /// gather starts at most at `last_pair` and shifts the wanted half down, for depth
        /// without padding; without it the caller guarantees a readable u16 after every value.
        ///
        /// # Safety
        /// AVX2 must be available, and `data` must be readable at every index `0..w·h` (plus
        /// one u16 of padding without `CLAMP`).
        #[target_feature(enable = "avx2")]
        #[inline]
        pub unsafe fn read<const CLAMP: bool>(&self, ox: __m256, oy: __m256) -> __m256i {
            let bias = super::BIAS;
            let half_bias = _mm256_set1_ps(0.5 + bias);
            let bias_i = _mm256_set1_epi32(bias as i32);
            let minus1 = _mm256_set1_epi32(-1);
            let zero = _mm256_setzero_si256();
            let px = _mm256_add_ps(
                _mm256_add_ps(self.x, _mm256_mul_ps(ox, self.inv)),
                half_bias,
            );
            let py = _mm256_add_ps(
                _mm256_add_ps(self.y, _mm256_mul_ps(oy, self.inv)),
                half_bias,
            );
            let lx = _mm256_sub_epi32(_mm256_sub_epi32(_mm256_cvttps_epi32(px), bias_i), self.x0);
            let ly = _mm256_sub_epi32(_mm256_sub_epi32(_mm256_cvttps_epi32(py), bias_i), self.y0);
            let inside = _mm256_and_si256(
                _mm256_and_si256(
                    _mm256_cmpgt_epi32(lx, minus1),
                    _mm256_cmpgt_epi32(self.w, lx),
                ),
                _mm256_and_si256(
                    _mm256_cmpgt_epi32(ly, minus1),
                    _mm256_cmpgt_epi32(self.h, ly),
                ),
            );
            let idx =
                _mm256_and_si256(_mm256_add_epi32(_mm256_mullo_epi32(ly, self.w), lx), inside);
            // SAFETY: the caller guarantees AVX2 (this function's `# Safety`); `idx` is 0 or
            // inside the window (masked above), and the caller guarantees the 4 bytes read from
            // it (or, with `CLAMP`, from the clamped start) are readable.
            let d = unsafe {
                if CLAMP {
                    let pair = _mm256_min_epi32(idx, self.last_pair);
                    let shift = _mm256_slli_epi32(_mm256_sub_epi32(idx, pair), 4);
                    _mm256_srlv_epi32(_mm256_i32gather_epi32::<2>(self.data, pair), shift)
                } else {
                    _mm256_i32gather_epi32::<2>(self.data, idx)
                }
            };
            let d = _mm256_and_si256(d, _mm256_set1_epi32(0xffff));
            let valid = _mm256_andnot_si256(_mm256_cmpeq_epi32(d, zero), inside);
            _mm256_blendv_epi8(_mm256_set1_epi32(super::BACKGROUND_MM), d, valid)
        }
    }
}

/// `1 / depth_in_m` for a depth in mm.
#[inline(always)]
pub(crate) fn inv_metres(depth_mm: u16) -> f32 {
    1000.0 / depth_mm as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn offsets_scale_with_inverse_depth_and_off_image_reads_background() {
        // A 5x1 strip: depth 500 everywhere but column 3 at 400.
        let data = [500u16, 500, 500, 400, 0];
        let view = DepthView {
            data: &data,
            x0: 0,
            y0: 0,
            w: 5,
            h: 1,
        };
        let inv = inv_metres(500); // 2 per metre: an offset of 1.5 px·m moves 3 px.
        let o = Offsets {
            u: [1.5, 0.0],
            v: [0.0, 0.0],
        };
        assert_eq!(evaluate(&view, 0.0, 0.0, inv, &o), 400 - 500);
        // Column 4 has no reading; column 5 is off the image: both read the constant.
        assert_eq!(evaluate(&view, 1.0, 0.0, inv, &o), BACKGROUND_MM - 500);
        assert_eq!(evaluate(&view, 2.0, 0.0, inv, &o), BACKGROUND_MM - 500);
        let left = Offsets {
            u: [-1.5, 0.0],
            v: [0.0, 0.0],
        };
        assert_eq!(evaluate(&view, 1.0, 0.0, inv, &left), BACKGROUND_MM - 500);
    }

    #[test]
    fn random_offsets_stay_in_the_radius_and_are_sometimes_zero() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
        let mut zeros = 0;
        for _ in 0..2000 {
            let o = Offsets::random(&mut rng, 20.0, 0.25);
            for p in [o.u, o.v] {
                assert!(p[0].hypot(p[1]) <= 20.0 + 1e-4);
            }
            zeros += usize::from(o.u == [0.0; 2] || o.v == [0.0; 2]);
        }
        // 25 % of 2000 = 500; binomial sd ≈ 19.
        assert!((420..580).contains(&zeros), "{zeros}");
    }
}
