//! Sensor realism applied to a clean render: depth noise, quantisation, dropout at depth
//! discontinuities, small holes and a structured-light projector's shadows. Every effect is
//! optional; [`SensorParams::default`], [`SensorParams::kinect_v1`] and
//! [`SensorParams::sr305`] are the cameras of ICVL, NYU and the SR305 recordings.
//!
//! The effects act on the renderer's f32 depth (mm) and labels in place; a pixel that loses its
//! reading gets depth `INFINITY` (written as 0) and label [`NO_DEPTH`].

use crate::render::{BACKGROUND, NO_DEPTH};
use crate::{Error, Result};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

/// Gaussian depth noise whose standard deviation grows with depth squared, as for triangulating
/// and time-of-flight sensors alike: `sigma(z) = sigma_mm + sigma_at_1m_mm * (z / 1 m)^2`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthNoise {
    /// The depth-independent part, mm.
    pub sigma_mm: f32,
    /// The part that scales with depth squared, mm at 1 m.
    pub sigma_at_1m_mm: f32,
}

/// Depth quantisation with a step that grows with depth squared (disparity quantisation);
/// never finer than the 1 mm of the `u16` output.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantisation {
    /// Step in mm at 1 m (a Kinect v1 has about 2.8 mm).
    pub step_at_1m_mm: f32,
}

/// Readings lost at depth discontinuities (mixed pixels at silhouettes).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeDropout {
    /// A neighbour this much nearer or farther (mm), or without a reading, makes an edge.
    pub threshold_mm: f32,
    /// Probability that an edge pixel loses its reading.
    pub probability: f32,
    /// How many pixels wide the edge band is (1 = the edge pixels themselves).
    pub width_px: u32,
}

/// Small round holes (specular spots, sensor dropouts) on the hand.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Holes {
    /// Mean number of holes a frame (Poisson).
    pub mean_count: f32,
    /// Smallest radius, pixels.
    pub min_radius_px: f32,
    /// Largest radius, pixels.
    pub max_radius_px: f32,
}

/// The shadow of a structured-light projector beside the camera: a surface point whose ray to
/// the projector is blocked by a nearer surface gets no pattern, hence no depth. With the
/// projector on the image's left (`projector_x_mm < 0`), the shadow is a band on the right of
/// every nearer object, `f·|b|·(1/z_near − 1/z_far)` pixels wide.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectorShadow {
    /// The projector's x in the camera frame (mm; x grows to the image's right). A Kinect v1's
    /// projector is 75 mm from its depth camera; on the real NYU frame the shadows lie on the
    /// right of the hand and arm (597 of 711 gaps between surfaces > 50 mm apart), 68 mm wide
    /// by their median width, so NYU's is at −75.
    pub projector_x_mm: f32,
}

/// The nearer surface spreading over the farther one at depth edges, as a stereo matcher's
/// correlation window does (a Kinect v1 matches 9 × 9 blocks at 640 × 480): a pixel within
/// `radius_px` (a square window) of a surface more than `threshold_mm` nearer than it, or
/// without a reading of its own because nothing is behind it (no pattern there but the near
/// surface's), reads that surface's depth, and shows it (its label). The projector's shadow
/// stays dark. On the real NYU frame the fingers measure
/// 20–24 mm across between tip and PIP (rows through the annotated joints), where the mean
/// hand's are 14–17 mm: about 2 pixels too many on each side at 640 × 480.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeFattening {
    /// How far the nearer surface spreads, pixels.
    pub radius_px: u32,
    /// A neighbour this much nearer (mm) is another surface.
    pub threshold_mm: f32,
}

/// Unchecked sensor parameters; [`check`](SensorParams::check) them before use.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorParams {
    /// Nearer readings are dropped (mm).
    pub min_range_mm: f32,
    /// Farther readings are dropped (mm).
    pub max_range_mm: f32,
    /// Depth noise, or `None`.
    pub noise: Option<DepthNoise>,
    /// Quantisation beyond whole millimetres, or `None`.
    pub quantisation: Option<Quantisation>,
    /// Dropout at discontinuities, or `None`.
    pub edge_dropout: Option<EdgeDropout>,
    /// Holes, or `None`.
    pub holes: Option<Holes>,
    /// A structured-light projector's shadows, or `None` (time of flight).
    // Left out when `None`, so that parameters written before it keep their bytes (and the
    // forest cache its keys).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shadow: Option<ProjectorShadow>,
    /// The nearer surface spreading over depth edges, or `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fattening: Option<EdgeFattening>,
}

impl Default for SensorParams {
    /// A short-range time-of-flight camera like ICVL's (Creative Senz3D class): about 2 mm
    /// noise on a hand at 400 mm, ragged silhouettes, a few holes.
    fn default() -> Self {
        SensorParams {
            min_range_mm: 150.0,
            max_range_mm: 2000.0,
            noise: Some(DepthNoise {
                sigma_mm: 1.0,
                sigma_at_1m_mm: 6.0,
            }),
            quantisation: Some(Quantisation { step_at_1m_mm: 2.8 }),
            edge_dropout: Some(EdgeDropout {
                threshold_mm: 15.0,
                probability: 0.5,
                width_px: 1,
            }),
            holes: Some(Holes {
                mean_count: 3.0,
                min_radius_px: 1.0,
                max_radius_px: 3.0,
            }),
            shadow: None,
            fattening: None,
        }
    }
}

impl SensorParams {
    /// A perfect sensor: only the range limits and the 1 mm of the output.
    pub fn clean() -> Self {
        SensorParams {
            noise: None,
            quantisation: None,
            edge_dropout: None,
            holes: None,
            shadow: None,
            fattening: None,
            ..SensorParams::default()
        }
    }

    /// A Kinect v1 as NYU recorded with (structured light, 640 × 480): the projector's shadow
    /// beside every depth edge, disparity steps of 1/8 pixel (2.8 mm at 1 m, growing with
    /// depth squared: the real NYU frame's readings step by 3 mm near 1 m and by 10 mm near
    /// 1.85 m), little noise beyond them, few holes, readings from 0.5 m.
    pub fn kinect_v1() -> Self {
        SensorParams {
            min_range_mm: 500.0,
            max_range_mm: 2000.0,
            noise: Some(DepthNoise {
                sigma_mm: 0.5,
                sigma_at_1m_mm: 1.4,
            }),
            quantisation: Some(Quantisation { step_at_1m_mm: 2.8 }),
            edge_dropout: Some(EdgeDropout {
                threshold_mm: 15.0,
                probability: 0.3,
                width_px: 1,
            }),
            holes: Some(Holes {
                mean_count: 1.0,
                min_radius_px: 1.0,
                max_radius_px: 3.0,
            }),
            shadow: Some(ProjectorShadow {
                projector_x_mm: -75.0,
            }),
            fattening: Some(EdgeFattening {
                radius_px: 2,
                threshold_mm: 15.0,
            }),
        }
    }

    /// An Intel RealSense SR305 (coded light, 640 × 480, 0.2–1.5 m) as in the Ondris
    /// recordings: ragged silhouettes two pixels wide and more holes than ICVL's camera. No
    /// projector shadow: on the recordings' frames the gaps beside depth edges lie on either
    /// side (120–178 with the nearer surface on the left against 25–265 on the right), so
    /// neither a side nor a baseline can be read off them.
    pub fn sr305() -> Self {
        SensorParams {
            min_range_mm: 200.0,
            max_range_mm: 1500.0,
            noise: Some(DepthNoise {
                sigma_mm: 1.0,
                sigma_at_1m_mm: 4.0,
            }),
            quantisation: None,
            edge_dropout: Some(EdgeDropout {
                threshold_mm: 15.0,
                probability: 0.6,
                width_px: 2,
            }),
            holes: Some(Holes {
                mean_count: 4.0,
                min_radius_px: 1.0,
                max_radius_px: 4.0,
            }),
            shadow: None,
            fattening: None,
        }
    }

    /// Validates every value.
    pub fn check(self) -> Result<ValidSensorParams> {
        let finite_nonneg = |name: &'static str, v: f32| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::param(name, format!("{v} must be finite and >= 0")))
            }
        };
        let within = |name: &'static str, v: u32, range: std::ops::RangeInclusive<u32>| {
            if range.contains(&v) {
                Ok(())
            } else {
                Err(Error::param(
                    name,
                    format!("{v} must be {}..={}", range.start(), range.end()),
                ))
            }
        };
        finite_nonneg("min_range_mm", self.min_range_mm)?;
        finite_nonneg("max_range_mm", self.max_range_mm)?;
        if self.max_range_mm <= self.min_range_mm {
            return Err(Error::param(
                "max_range_mm",
                format!(
                    "{} must exceed min_range_mm {}",
                    self.max_range_mm, self.min_range_mm
                ),
            ));
        }
        if let Some(n) = &self.noise {
            finite_nonneg("noise.sigma_mm", n.sigma_mm)?;
            finite_nonneg("noise.sigma_at_1m_mm", n.sigma_at_1m_mm)?;
        }
        if let Some(q) = &self.quantisation {
            finite_nonneg("quantisation.step_at_1m_mm", q.step_at_1m_mm)?;
        }
        if let Some(e) = &self.edge_dropout {
            finite_nonneg("edge_dropout.threshold_mm", e.threshold_mm)?;
            if !(0.0..=1.0).contains(&e.probability) {
                return Err(Error::param(
                    "edge_dropout.probability",
                    format!("{} must be in [0, 1]", e.probability),
                ));
            }
            within("edge_dropout.width_px", e.width_px, 1..=8)?;
        }
        if let Some(h) = &self.holes {
            finite_nonneg("holes.mean_count", h.mean_count)?;
            if h.mean_count > 100.0 {
                return Err(Error::param(
                    "holes.mean_count",
                    format!("{} must be <= 100", h.mean_count),
                ));
            }
            finite_nonneg("holes.min_radius_px", h.min_radius_px)?;
            if !(h.max_radius_px.is_finite() && h.max_radius_px >= h.min_radius_px) {
                return Err(Error::param(
                    "holes.max_radius_px",
                    format!(
                        "{} must be finite and >= min_radius_px {}",
                        h.max_radius_px, h.min_radius_px
                    ),
                ));
            }
        }
        if let Some(sh) = &self.shadow
            && !(sh.projector_x_mm.is_finite() && sh.projector_x_mm.abs() <= 1000.0)
        {
            return Err(Error::param(
                "shadow.projector_x_mm",
                format!("{} must be finite, within ±1000 mm", sh.projector_x_mm),
            ));
        }
        if let Some(f) = &self.fattening {
            finite_nonneg("fattening.threshold_mm", f.threshold_mm)?;
            within("fattening.radius_px", f.radius_px, 0..=8)?;
        }
        Ok(ValidSensorParams(self))
    }
}

/// Checked sensor parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValidSensorParams(SensorParams);

impl ValidSensorParams {
    /// The parameters.
    pub fn params(&self) -> &SensorParams {
        &self.0
    }
}

/// Applies a [`ValidSensorParams`] to frames, reusing its scratch buffers.
#[derive(Clone, Debug)]
pub struct Sensor {
    config: ValidSensorParams,
    edge: Vec<u8>,
    edge_next: Vec<u8>,
    shadowed: Vec<bool>,
    spread: Vec<(f32, u8)>,
    near: Vec<usize>,
}

impl Sensor {
    /// A sensor with `config`.
    pub fn new(config: ValidSensorParams) -> Sensor {
        Sensor {
            config,
            edge: Vec::new(),
            edge_next: Vec::new(),
            shadowed: Vec::new(),
            spread: Vec::new(),
            near: Vec::new(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ValidSensorParams {
        &self.config
    }

    /// Degrades a clean render in place: `depth` (mm, `INFINITY` = none) and `labels`, row-major
    /// with `width` columns, seen with a horizontal focal length of `focal_px` pixels (which
    /// sizes the projector's shadows). All randomness comes from `rng`, in a fixed pixel order.
    pub fn apply(
        &mut self,
        depth: &mut [f32],
        labels: &mut [u8],
        width: usize,
        focal_px: f32,
        rng: &mut impl RngCore,
    ) {
        let p = self.config.0;
        debug_assert_eq!(depth.len(), labels.len());
        let height = depth.len() / width.max(1);
        // Shadows and discontinuities are properties of the true surface: find them before
        // noise, and the edges before the shadows make new ones.
        if let Some(e) = p.edge_dropout {
            self.mark_edges(depth, width, height, e);
        }
        if let Some(sh) = p.shadow {
            self.cast_shadow(depth, width, focal_px, sh);
        }
        if let Some(f) = p.fattening {
            self.fatten(depth, labels, width, f);
        }
        if let Some(e) = p.edge_dropout {
            for (z, &edge) in depth.iter_mut().zip(&self.edge) {
                if edge != 0 && rng.random::<f32>() < e.probability {
                    *z = f32::INFINITY;
                }
            }
        }
        if let Some(h) = p.holes {
            punch_holes(depth, labels, width, height, h, rng);
        }
        for z in depth.iter_mut() {
            if !z.is_finite() {
                continue;
            }
            let m = *z * 1e-3;
            if let Some(n) = p.noise {
                let sigma = n.sigma_mm + n.sigma_at_1m_mm * m * m;
                *z += sigma * fast_normal(rng);
            }
            if let Some(q) = p.quantisation {
                let step = (q.step_at_1m_mm * m * m).max(1.0);
                *z = (*z / step).round() * step;
            }
            if *z < p.min_range_mm || *z > p.max_range_mm {
                *z = f32::INFINITY;
            }
        }
        for (z, l) in depth.iter().zip(labels.iter_mut()) {
            if !z.is_finite() {
                *l = NO_DEPTH;
            }
        }
    }

    /// Removes the readings the projector cannot light. In the projector's image a point at
    /// pixel `u` and depth `z` lies at `u − f·b/z`; walking a row from the projector's side,
    /// a point whose projector coordinate falls behind the farthest one reached so far is
    /// hidden from the projector by a nearer surface already passed (the ordering constraint of
    /// a rectified pair), so it is dark.
    fn cast_shadow(&mut self, depth: &mut [f32], w: usize, focal_px: f32, sh: ProjectorShadow) {
        let shift = focal_px * sh.projector_x_mm;
        // Walking away from the projector, `side * u_projector` must keep growing.
        let side = if sh.projector_x_mm < 0.0 { 1.0 } else { -1.0 };
        // Half a pixel of slack: a sloped surface's rounding must not shadow itself.
        const SLACK_PX: f32 = 0.5;
        self.shadowed.clear();
        self.shadowed.resize(depth.len(), false);
        for (row, dark) in depth.chunks_exact(w).zip(self.shadowed.chunks_exact_mut(w)) {
            let mut reach = f32::NEG_INFINITY;
            for k in 0..w {
                let u = if side > 0.0 { k } else { w - 1 - k };
                let z = row[u];
                if !z.is_finite() {
                    continue;
                }
                let q = side * (u as f32 - shift / z);
                if q < reach - SLACK_PX {
                    dark[u] = true;
                } else {
                    reach = reach.max(q);
                }
            }
        }
        for (z, &dark) in depth.iter_mut().zip(&self.shadowed) {
            if dark {
                *z = f32::INFINITY;
            }
        }
    }

    /// A square window's nearer surface, as two passes (rows, then columns): a pixel takes the
    /// depth and label of the nearest pixel within the radius that is the near side of a jump
    /// of more than the threshold along the line, or of an edge against no reading (so a steep
    /// but unbroken surface keeps its depths), and is more than the threshold nearer than it
    /// (any reading is nearer than none).
    fn fatten(&mut self, depth: &mut [f32], labels: &mut [u8], w: usize, f: EdgeFattening) {
        let h = depth.len() / w.max(1);
        let (r, t) = (f.radius_px as usize, f.threshold_mm);
        for (step, count, lines, stride) in [(1, w, h, w), (w, h, w, 1)] {
            // `lines` lines of `count` pixels `step` apart, their starts `stride` apart.
            self.spread.clear();
            self.spread
                .extend(depth.iter().zip(labels.iter()).map(|(&z, &l)| (z, l)));
            let at = |line: usize, k: usize| line * stride + k * step;
            for line in 0..lines {
                // The near sides of the line's jumps; most lines have a handful.
                self.near.clear();
                let zs = |k: usize| self.spread[at(line, k)].0;
                for k in 0..count {
                    // A neighbour without a reading (nothing there, or the projector's
                    // shadow) is farther too: it has no pattern of its own, so a window there
                    // matches the near surface's.
                    let (zk, far) = (zs(k), |n: usize| zs(n) > zs(k) + t);
                    if zk.is_finite() && ((k > 0 && far(k - 1)) || (k + 1 < count && far(k + 1))) {
                        self.near.push(k);
                    }
                }
                let mut first = 0;
                for k in 0..count {
                    while first < self.near.len() && self.near[first] + r < k {
                        first += 1;
                    }
                    let zi = zs(k);
                    // The projector's shadow stays dark: on the real NYU frame the shadows
                    // are as wide as the geometry makes them, less about a pixel.
                    if self.shadowed.get(at(line, k)).copied().unwrap_or(false) {
                        continue;
                    }
                    let mut best: Option<(f32, u8)> = None;
                    for &j in self.near[first..].iter().take_while(|&&j| j <= k + r) {
                        let c = self.spread[at(line, j)];
                        if c.0 + t < zi && best.is_none_or(|b| c.0 < b.0) {
                            best = Some(c);
                        }
                    }
                    if let Some((zb, lb)) = best {
                        depth[at(line, k)] = zb;
                        labels[at(line, k)] = lb;
                    }
                }
            }
        }
    }

    fn mark_edges(&mut self, depth: &[f32], w: usize, h: usize, e: EdgeDropout) {
        self.edge.clear();
        self.edge.resize(depth.len(), 0);
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let z = depth[i];
                if !z.is_finite() {
                    continue;
                }
                let differs = |j: usize| {
                    let n = depth[j];
                    !n.is_finite() || (n - z).abs() > e.threshold_mm
                };
                if (x > 0 && differs(i - 1))
                    || (x + 1 < w && differs(i + 1))
                    || (y > 0 && differs(i - w))
                    || (y + 1 < h && differs(i + w))
                {
                    self.edge[i] = 1;
                }
            }
        }
        for _ in 1..e.width_px {
            self.edge_next.clone_from(&self.edge);
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    if self.edge[i] != 0 && depth[i].is_finite() {
                        continue;
                    }
                    let near = (x > 0 && self.edge[i - 1] != 0)
                        || (x + 1 < w && self.edge[i + 1] != 0)
                        || (y > 0 && self.edge[i - w] != 0)
                        || (y + 1 < h && self.edge[i + w] != 0);
                    if near && depth[i].is_finite() {
                        self.edge_next[i] = 1;
                    }
                }
            }
            std::mem::swap(&mut self.edge, &mut self.edge_next);
        }
    }
}

/// Punches round holes centred on hand pixels (labels below [`BACKGROUND`]).
fn punch_holes(
    depth: &mut [f32],
    labels: &[u8],
    w: usize,
    h: usize,
    holes: Holes,
    rng: &mut impl RngCore,
) {
    let count = poisson(holes.mean_count, rng);
    for _ in 0..count {
        // Rejection sampling of a hand pixel; a frame without hand simply gets no hole.
        let mut centre = None;
        for _ in 0..64 {
            let i = rng.random_range(0..depth.len());
            if labels[i] < BACKGROUND && depth[i].is_finite() {
                centre = Some(i);
                break;
            }
        }
        let Some(c) = centre else { continue };
        let r =
            holes.min_radius_px + rng.random::<f32>() * (holes.max_radius_px - holes.min_radius_px);
        let (cx, cy) = ((c % w) as i64, (c / w) as i64);
        let ri = r.ceil() as i64;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                let (x, y) = (cx + dx, cy + dy);
                if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                    continue;
                }
                if ((dx * dx + dy * dy) as f32) <= r * r {
                    depth[y as usize * w + x as usize] = f32::INFINITY;
                }
            }
        }
    }
}

/// A Poisson variate by Knuth's product method (fine for the small means used here).
fn poisson(mean: f32, rng: &mut impl RngCore) -> u32 {
    let limit = (-mean).exp();
    let mut k = 0;
    let mut p = rng.random::<f32>();
    while p > limit && k < 1000 {
        k += 1;
        p *= rng.random::<f32>();
    }
    k
}

/// An approximately standard normal variate from one 64-bit draw: the sum of four 16-bit
/// uniforms (Irwin–Hall), rescaled to unit variance. Bounded at ±3.46: sensor noise has no
/// use for farther tails, and this is several times cheaper than Box–Muller per pixel.
#[inline]
pub fn fast_normal(rng: &mut impl RngCore) -> f32 {
    let r = rng.next_u64();
    let s = (r & 0xffff) + ((r >> 16) & 0xffff) + ((r >> 32) & 0xffff) + (r >> 48);
    // Four U(0, 65535): mean 2 * 65535, variance 4 * 65536^2 / 12.
    const MEAN: f32 = 2.0 * 65535.0;
    const INV_SD: f32 = 1.0 / (65536.0 * 0.577_350_3);
    (s as f32 - MEAN) * INV_SD
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    /// A 40x30 scene: wall at 800 mm, a 10x10 "hand" square at 400 mm labelled 1.
    fn scene() -> (Vec<f32>, Vec<u8>) {
        let (w, h) = (40, 30);
        let mut d = vec![800.0f32; w * h];
        let mut l = vec![BACKGROUND; w * h];
        for y in 10..20 {
            for x in 15..25 {
                d[y * w + x] = 400.0;
                l[y * w + x] = 1;
            }
        }
        (d, l)
    }

    #[test]
    fn the_fast_normal_has_unit_variance_and_zero_mean() {
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let n = 200_000;
        let xs: Vec<f32> = (0..n).map(|_| fast_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f32>() / n as f32;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / n as f32;
        // Standard errors at n = 2e5: mean 0.0022, variance about 0.003.
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.015, "{var}");
    }

    #[test]
    fn noise_grows_with_depth_squared() {
        let params = SensorParams {
            noise: Some(DepthNoise {
                sigma_mm: 0.0,
                sigma_at_1m_mm: 8.0,
            }),
            ..SensorParams::clean()
        };
        let mut s = Sensor::new(params.check().unwrap());
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        let sd_at = |z: f32, s: &mut Sensor, rng: &mut Pcg64Mcg| {
            let mut d = vec![z; 20_000];
            let mut l = vec![1u8; 20_000];
            s.apply(&mut d, &mut l, 200, 240.0, rng);
            (d.iter().map(|v| (v - z) * (v - z)).sum::<f32>() / d.len() as f32).sqrt()
        };
        let near = sd_at(500.0, &mut s, &mut rng);
        let far = sd_at(1000.0, &mut s, &mut rng);
        // Expected 2 mm and 8 mm; 20,000 samples give the sd to about 1 %.
        assert!((near - 2.0).abs() < 0.1, "{near}");
        assert!((far - 8.0).abs() < 0.3, "{far}");
    }

    #[test]
    fn edge_dropout_only_removes_pixels_at_discontinuities() {
        let params = SensorParams {
            edge_dropout: Some(EdgeDropout {
                threshold_mm: 20.0,
                probability: 1.0,
                width_px: 1,
            }),
            ..SensorParams::clean()
        };
        let mut s = Sensor::new(params.check().unwrap());
        let (mut d, mut l) = scene();
        s.apply(&mut d, &mut l, 40, 240.0, &mut Pcg64Mcg::seed_from_u64(3));
        // The square's border (36 px) and the wall's ring around it (40 px) go, nothing else.
        let lost: Vec<usize> = (0..d.len()).filter(|&i| !d[i].is_finite()).collect();
        assert_eq!(lost.len(), 36 + 40);
        assert!(lost.iter().all(|&i| l[i] == NO_DEPTH));
        assert!(d[15 * 40 + 20].is_finite() && d[0].is_finite());
    }

    #[test]
    fn holes_land_on_the_hand_and_quantisation_snaps_far_depths() {
        let params = SensorParams {
            holes: Some(Holes {
                mean_count: 4.0,
                min_radius_px: 1.0,
                max_radius_px: 1.0,
            }),
            quantisation: Some(Quantisation { step_at_1m_mm: 8.0 }),
            ..SensorParams::clean()
        };
        let mut s = Sensor::new(params.check().unwrap());
        let mut any = false;
        for seed in 0..20 {
            let (mut d, mut l) = scene();
            s.apply(
                &mut d,
                &mut l,
                40,
                240.0,
                &mut Pcg64Mcg::seed_from_u64(seed),
            );
            for y in 0..30 {
                for x in 0..40 {
                    let i = y * 40 + x;
                    if !d[i].is_finite() {
                        any = true;
                        // A radius-1 hole centred on the square reaches at most 1 px outside.
                        assert!((14..=25).contains(&x) && (9..=20).contains(&y), "{x},{y}");
                    }
                }
            }
            // At 800 mm the step is 8 * 0.64 = 5.12 mm: 800 -> 798.72 (156 steps).
            assert!((d[0] - 156.0 * 5.12).abs() < 1e-2, "{}", d[0]);
        }
        assert!(any, "20 frames with 4 holes on average made none");
    }

    /// Only the shadow: a clean sensor with a projector at `x_mm`.
    fn shadow_only(x_mm: f32) -> Sensor {
        let params = SensorParams {
            shadow: Some(ProjectorShadow {
                projector_x_mm: x_mm,
            }),
            ..SensorParams::clean()
        };
        Sensor::new(params.check().unwrap())
    }

    /// Columns of row 15 without a reading.
    fn dark_columns(d: &[f32]) -> Vec<usize> {
        (0..40).filter(|&x| !d[15 * 40 + x].is_finite()).collect()
    }

    #[test]
    fn the_projector_shadow_falls_on_the_side_away_from_the_projector() {
        // Square at 400 mm over the wall at 800, f = 240 px, |b| = 75 mm: the shadow is
        // 240 * 75 * (1/400 - 1/800) = 22.5 px wide in theory, cut at the image's edge.
        let width = |x_mm: f32| {
            let (mut d, mut l) = scene();
            shadow_only(x_mm).apply(&mut d, &mut l, 40, 240.0, &mut Pcg64Mcg::seed_from_u64(1));
            // The square itself is always lit.
            assert!((15..25).all(|x| d[15 * 40 + x] == 400.0), "{x_mm}");
            assert!(
                d[0].is_finite() && d[5 * 40 + 20].is_finite(),
                "rows above stay lit"
            );
            assert!(
                l.iter()
                    .zip(&d)
                    .all(|(&l, z)| z.is_finite() || l == NO_DEPTH)
            );
            dark_columns(&d)
        };
        // Projector on the left: dark from the square's right edge to the image's (15 px).
        assert_eq!(width(-75.0), (25..40).collect::<Vec<_>>());
        // On the right: dark on the square's left, as far as the wall is (15 px).
        assert_eq!(width(75.0), (0..15).collect::<Vec<_>>());
        // A narrower baseline, a narrower band: 240 * 20 * (1/400 - 1/800) = 6 px, less the
        // half pixel of slack (the wall's pixel 30 meets the square's last in the projector).
        assert_eq!(width(-20.0), (25..30).collect::<Vec<_>>());
    }

    #[test]
    fn a_sloped_surface_does_not_shadow_itself() {
        // One plane receding from 400 to 478 mm across the image (about 50 degrees to the
        // image plane), nothing in front of it: both the camera and the projector see its
        // front. (At 10 mm a pixel it would turn its back to a projector 75 mm away, and be
        // dark, as on a real Kinect.)
        let (w, h) = (40, 30);
        let mut d: Vec<f32> = (0..w * h).map(|i| 400.0 + 2.0 * (i % w) as f32).collect();
        let mut l = vec![1u8; w * h];
        for x_mm in [-75.0, 75.0] {
            let mut dd = d.clone();
            shadow_only(x_mm).apply(&mut dd, &mut l, w, 240.0, &mut Pcg64Mcg::seed_from_u64(1));
            assert!(dd.iter().all(|z| z.is_finite()), "{x_mm}");
        }
        d.reverse();
        shadow_only(-75.0).apply(&mut d, &mut l, w, 240.0, &mut Pcg64Mcg::seed_from_u64(1));
        assert!(d.iter().all(|z| z.is_finite()));
    }

    #[test]
    fn the_nearer_surface_spreads_over_the_farther_by_the_radius() {
        let params = SensorParams {
            fattening: Some(EdgeFattening {
                radius_px: 2,
                threshold_mm: 15.0,
            }),
            ..SensorParams::clean()
        };
        let mut s = Sensor::new(params.check().unwrap());
        let (mut d, mut l) = scene();
        s.apply(&mut d, &mut l, 40, 240.0, &mut Pcg64Mcg::seed_from_u64(1));
        // The 10 x 10 square grows to 14 x 14 (a square window), labels and all.
        let grown: Vec<usize> = (0..d.len()).filter(|&i| d[i] == 400.0).collect();
        assert_eq!(grown.len(), 14 * 14);
        for &i in &grown {
            let (x, y) = (i % 40, i / 40);
            assert!((13..27).contains(&x) && (8..22).contains(&y), "{x},{y}");
            assert_eq!(l[i], 1);
        }
        assert!(d.iter().all(|&z| z == 400.0 || z == 800.0));
        // With nothing behind it (no reading) it grows the same: there is no pattern there
        // but its own.
        let (mut d, mut l) = scene();
        d.iter_mut()
            .filter(|z| **z == 800.0)
            .for_each(|z| *z = f32::INFINITY);
        s.apply(&mut d, &mut l, 40, 240.0, &mut Pcg64Mcg::seed_from_u64(1));
        assert_eq!(d.iter().filter(|z| z.is_finite()).count(), 14 * 14);
        assert!(d.iter().all(|&z| z == 400.0 || z.is_infinite()));
        // A steep but unbroken slope (10 mm a pixel, under the threshold) is left alone.
        let mut d: Vec<f32> = (0..40 * 30)
            .map(|i| 400.0 + 10.0 * (i % 40) as f32)
            .collect();
        let before = d.clone();
        let mut l = vec![1u8; d.len()];
        s.apply(&mut d, &mut l, 40, 240.0, &mut Pcg64Mcg::seed_from_u64(1));
        assert_eq!(d, before);
    }

    #[test]
    fn the_presets_are_valid_and_only_the_kinect_casts_shadows() {
        for p in [
            SensorParams::default(),
            SensorParams::kinect_v1(),
            SensorParams::sr305(),
            SensorParams::clean(),
        ] {
            assert!(p.check().is_ok(), "{p:?}");
        }
        assert!(SensorParams::kinect_v1().shadow.is_some());
        assert!(SensorParams::default().shadow.is_none() && SensorParams::sr305().shadow.is_none());
        let p = SensorParams {
            shadow: Some(ProjectorShadow {
                projector_x_mm: f32::NAN,
            }),
            ..SensorParams::default()
        };
        assert!(
            p.check()
                .unwrap_err()
                .to_string()
                .contains("projector_x_mm")
        );
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = SensorParams::default();
        p.edge_dropout.as_mut().unwrap().probability = 1.5;
        let e = p.check().unwrap_err();
        assert!(e.to_string().contains("edge_dropout.probability"), "{e}");
        let p = SensorParams {
            max_range_mm: 100.0,
            ..SensorParams::default()
        };
        assert!(p.check().is_err());
    }

    #[test]
    fn the_same_seed_gives_the_same_frame() {
        let mut s = Sensor::new(SensorParams::default().check().unwrap());
        let run = |s: &mut Sensor| {
            let (mut d, mut l) = scene();
            s.apply(&mut d, &mut l, 40, 240.0, &mut Pcg64Mcg::seed_from_u64(9));
            (d, l)
        };
        let a = run(&mut s);
        let b = run(&mut s);
        assert_eq!(a.1, b.1);
        assert!(
            a.0.iter()
                .zip(&b.0)
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
    }
}
