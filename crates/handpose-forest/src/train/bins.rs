//! Feature values as threshold bins: every (sample, candidate) pair's bin, eight candidates at a
//! time with AVX2 when the processor has it.

use super::candidate::Candidate;
use super::sample::Sample;
use super::sweep::Ctx;
use crate::data::TrainingSet;
#[cfg(target_arch = "x86_64")]
use crate::feature::avx2::Probes;
use crate::feature::{evaluate, inv_metres};

/// The bin of a feature value: the number of the candidate's thresholds `<= f`.
#[inline(always)]
pub(super) fn bin(f: i32, lo: i32, shift: u32, k: usize) -> usize {
    // f < lo + j * step  <=>  bin <= j, for the grid t_j = lo + j * step, j in 0..k.
    let b = (f.wrapping_sub(lo) >> shift) + 1;
    b.clamp(0, k as i32) as usize
}

/// The bin of every (sample, candidate) into `bins` (`[sample][candidate]`), with AVX2 when the
/// processor has it (bit-identical bins: the same float operations in the same order, see
/// `compute_bins_avx2`).
pub(super) fn compute_bins(
    set: &TrainingSet,
    samples: &[Sample],
    cands: &[Candidate],
    ctx: &Ctx,
    bins: &mut [u8],
) {
    debug_assert!(
        ctx.thresholds <= crate::params::MAX_THRESHOLDS
            && bins.len() == samples.len() * cands.len()
    );
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor supports AVX2 (checked just above), the kernel's only
        // requirement; its reads stay inside `set`'s store (see its `# Safety`).
        unsafe { compute_bins_avx2(set, samples, cands, ctx, bins) };
        return;
    }
    compute_bins_scalar(set, samples, cands, ctx, bins);
}

#[inline(never)]
fn compute_bins_scalar(
    set: &TrainingSet,
    samples: &[Sample],
    cands: &[Candidate],
    ctx: &Ctx,
    bins: &mut [u8],
) {
    let (shift, k) = (ctx.shift, ctx.thresholds);
    for (s, row) in samples.iter().zip(bins.chunks_exact_mut(cands.len())) {
        let v = set.view(s.img);
        let (x, y, inv) = (s.x as f32, s.y as f32, inv_metres(s.depth));
        for (b, cand) in row.iter_mut().zip(cands) {
            let f = evaluate(&v, x, y, inv, &cand.offsets);
            *b = bin(f, cand.lo, shift, k) as u8;
        }
    }
}

/// Eight candidates at a time: probe coordinates, bounds, gathers of the depth, bins.
///
/// # Safety
/// The processor must support AVX2. The memory reads are sound for any `TrainingSet`: a
/// gather reads the u16 pair starting at a pixel of the sample's image crop (or its first), and
/// the store follows every image with a padding 0.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn compute_bins_avx2(
    set: &TrainingSet,
    samples: &[Sample],
    cands: &[Candidate],
    ctx: &Ctx,
    bins: &mut [u8],
) {
    use std::arch::x86_64::*;
    let (shift, k) = (ctx.shift, ctx.thresholds);
    let nc = cands.len();
    let lanes = nc / 8 * 8;
    // Structure of arrays for the vector part.
    let soa =
        |f: &dyn Fn(&Candidate) -> f32| -> Vec<f32> { cands[..lanes].iter().map(f).collect() };
    let (ux, uy) = (soa(&|c| c.offsets.u[0]), soa(&|c| c.offsets.u[1]));
    let (vx, vy) = (soa(&|c| c.offsets.v[0]), soa(&|c| c.offsets.v[1]));
    let lo: Vec<i32> = cands[..lanes].iter().map(|c| c.lo).collect();
    // SAFETY: AVX2 is available (the caller's contract). Loads read 8 values at `c` of the
    // `lanes`-long vectors above with `c + 8 <= lanes`; each store writes 8 bytes at `row + c`
    // with `c + 8 <= lanes <= nc = row.len()`; the depth reads gather 4 bytes at a u16 index
    // that is either 0 or inside the image's crop (`Probes::read` masks it), and the store
    // keeps a padding 0 after every image, so the pair's second half is readable too and
    // `read::<false>` needs no clamp.
    unsafe {
        let shift_v = _mm_cvtsi32_si128(shift as i32);
        let zero = _mm256_setzero_si256();
        let one = _mm256_set1_epi32(1);
        let kmax = _mm256_set1_epi32(k as i32);
        for (s, row) in samples.iter().zip(bins.chunks_exact_mut(nc)) {
            let im = set.images[s.img as usize];
            let (x, y, inv) = (s.x as f32, s.y as f32, inv_metres(s.depth));
            let probes = Probes {
                x: _mm256_set1_ps(x),
                y: _mm256_set1_ps(y),
                inv: _mm256_set1_ps(inv),
                x0: _mm256_set1_epi32(im.x0 as i32),
                y0: _mm256_set1_epi32(im.y0 as i32),
                w: _mm256_set1_epi32(im.w as i32),
                h: _mm256_set1_epi32(im.h as i32),
                data: set.depth.as_ptr().add(im.start) as *const i32,
                last_pair: zero,
            };
            let read = |ox: __m256, oy: __m256| probes.read::<false>(ox, oy);
            let out = row.as_mut_ptr();
            let mut c = 0;
            while c < lanes {
                let a = read(
                    _mm256_loadu_ps(ux.as_ptr().add(c)),
                    _mm256_loadu_ps(uy.as_ptr().add(c)),
                );
                let b = read(
                    _mm256_loadu_ps(vx.as_ptr().add(c)),
                    _mm256_loadu_ps(vy.as_ptr().add(c)),
                );
                let f = _mm256_sub_epi32(a, b);
                let lov = _mm256_loadu_si256(lo.as_ptr().add(c) as *const __m256i);
                let bv = _mm256_add_epi32(_mm256_sra_epi32(_mm256_sub_epi32(f, lov), shift_v), one);
                let bv = _mm256_min_epi32(_mm256_max_epi32(bv, zero), kmax);
                // 8 × i32 (each 0..=k <= 255) to 8 bytes in order.
                let p16 = _mm256_packus_epi32(bv, bv);
                let p8 = _mm256_packus_epi16(p16, p16);
                let packed = _mm_unpacklo_epi32(
                    _mm256_castsi256_si128(p8),
                    _mm256_extracti128_si256::<1>(p8),
                );
                _mm_storel_epi64(out.add(c) as *mut __m128i, packed);
                c += 8;
            }
            if lanes < nc {
                let v = set.view(s.img);
                for (cc, cand) in cands.iter().enumerate().skip(lanes) {
                    let f = evaluate(&v, x, y, inv, &cand.offsets);
                    row[cc] = bin(f, cand.lo, shift, k) as u8;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::TrainingSet;
    use crate::feature::BACKGROUND_MM;
    use crate::params::ForestParams;
    use crate::train::candidate::node_candidates;
    use crate::train::sample::sample_pixels;
    use handpose_depth::{DepthFrame, Intrinsics, LabelImage};

    #[test]
    fn bins_agree_with_threshold_comparisons() {
        let (lo, shift, k) = (-37, 3u32, 10usize);
        for f in -200..200 {
            let b = bin(f, lo, shift, k);
            for j in 0..k {
                let t = lo + ((j as i32) << shift);
                assert_eq!(f < t, b <= j, "f {f} j {j} bin {b}");
            }
        }
        assert_eq!(bin(BACKGROUND_MM, lo, shift, k), k);
        assert_eq!(bin(-BACKGROUND_MM, lo, shift, k), 0);
    }

    #[test]
    fn vector_and_scalar_bins_agree() {
        // A frame with steps, holes and edges so that probes land on and off the readings.
        let (w, h) = (40u32, 30u32);
        let depth: Vec<u16> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (5..35).contains(&x) && (4..26).contains(&y) && (x * 7 + y * 3) % 11 != 0 {
                    (400 + x * 3 + y * 5) as u16
                } else {
                    0
                }
            })
            .collect();
        let labels: Vec<u8> = (0..w * h).map(|i| ((i % w) / 3 % 17) as u8).collect();
        let p = ForestParams {
            candidate_offsets: 29,
            radius: 15.0,
            ..ForestParams::ci()
        }
        .check()
        .unwrap();
        let mut set = TrainingSet::new(&p);
        let d = DepthFrame::new(w, h, depth, Intrinsics::ICVL).unwrap();
        set.push(&d, &LabelImage::new(w, h, labels).unwrap())
            .unwrap();
        let samples = sample_pixels(&set, 0);
        let ctx = Ctx {
            classes: 17,
            thresholds: p.thresholds,
            shift: p.threshold_shift(),
            w: vec![1.0; 17],
            lnw: vec![0.0; 17],
            nlnn: vec![0.0; 4],
        };
        let cands = node_candidates(&p, 0, 0, &ctx);
        let n = cands.len() * samples.len();
        let mut scalar = vec![0u8; n];
        compute_bins_scalar(&set, &samples, &cands, &ctx, &mut scalar);
        // Every bin occurs: probes land on the hand, off it and off the crop.
        let mut seen = [false; 256];
        for &x in &scalar {
            seen[x as usize] = true;
        }
        assert!(seen[0] && seen[p.thresholds] && seen.iter().filter(|&&x| x).count() > 3);

        // The vector kernel itself, not the dispatcher, which would fall back to the scalar
        // code on a processor without AVX2 and compare it with itself.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut vector = vec![0u8; n];
            // SAFETY: AVX2 checked just above, the kernel's only requirement.
            unsafe { compute_bins_avx2(&set, &samples, &cands, &ctx, &mut vector) };
            assert_eq!(scalar, vector);
            return;
        }
        eprintln!("vector_and_scalar_bins_agree: skipped, this processor has no AVX2");
    }
}
