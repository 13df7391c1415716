//! The benchmarks' error measures, computed as the public evaluation scripts compute them.
//!
//! awesome-hand-pose-estimation `evaluation/src/util.py` back-projects both the ground truth and
//! the prediction from `(u, v, d)` to millimetres with the dataset's intrinsics and takes the
//! Euclidean distance per joint; `compute_error.py` then counts a frame (or a joint) as a
//! success when its error is `<=` the threshold, for thresholds 0, 1, 2, … mm.

use crate::{Error, Result};
use handpose_depth::Intrinsics;
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The thresholds of the success-rate curves: 0, 1, …, 80 mm (the paper's Fig. 5b axis).
pub const CURVE_THRESHOLDS_MM: std::ops::RangeInclusive<u32> = 0..=80;

/// The threshold the paper and the benchmarks quote: frames whose worst joint is within 40 mm.
pub const HEADLINE_THRESHOLD_MM: f64 = 40.0;

/// Per-joint Euclidean errors in mm of a run of frames: `frames × joints`, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct JointErrors {
    joints: usize,
    errors: Vec<f64>,
}

impl JointErrors {
    /// Errors between camera-frame joints in mm: `gt[f][j]` against `pred[f][j]`.
    ///
    /// Every frame must have the same number of joints in both inputs; the counts are checked,
    /// not assumed.
    pub fn from_xyz(gt: &[Vec<Point3<f32>>], pred: &[Vec<Point3<f32>>]) -> Result<Self> {
        Self::from_fn(gt, pred, |p| *p)
    }

    /// Errors between `(u, v, d)` joints (px, px, mm), both back-projected with `intrinsics`.
    pub fn from_uvd(
        gt: &[Vec<Point3<f32>>],
        pred: &[Vec<Point3<f32>>],
        intrinsics: &Intrinsics,
    ) -> Result<Self> {
        Self::from_fn(gt, pred, |p| intrinsics.uvd_to_xyz(p))
    }

    fn from_fn(
        gt: &[Vec<Point3<f32>>],
        pred: &[Vec<Point3<f32>>],
        to_xyz: impl Fn(&Point3<f32>) -> Point3<f32>,
    ) -> Result<Self> {
        if gt.len() != pred.len() {
            return Err(Error::FrameCount {
                gt: "ground truth".into(),
                gt_frames: gt.len(),
                pred: "predictions".into(),
                pred_frames: pred.len(),
                range_note: String::new(),
            });
        }
        let joints = match gt.first() {
            Some(f) if !f.is_empty() => f.len(),
            Some(_) => return Err(Error::Empty("the ground truth has no joints".into())),
            None => return Err(Error::Empty("no frames".into())),
        };
        let mut errors = Vec::with_capacity(gt.len() * joints);
        for (f, (g, p)) in gt.iter().zip(pred).enumerate() {
            for (what, n) in [("ground truth", g.len()), ("predictions", p.len())] {
                if n != joints {
                    return Err(Error::JointCount {
                        what: what.into(),
                        frame: f,
                        expected: joints,
                        found: n,
                    });
                }
            }
            errors.extend(
                g.iter()
                    .zip(p)
                    .map(|(a, b)| distance(&to_xyz(a), &to_xyz(b))),
            );
        }
        Ok(JointErrors { joints, errors })
    }

    /// Errors from a ready `frames × joints` row-major buffer (e.g. computed elsewhere).
    pub fn from_errors(joints: usize, errors: Vec<f64>) -> Result<Self> {
        if joints == 0 || errors.is_empty() {
            return Err(Error::Empty("no joint errors".into()));
        }
        if !errors.len().is_multiple_of(joints) {
            return Err(Error::JointCount {
                what: "error buffer".into(),
                frame: errors.len() / joints,
                expected: joints,
                found: errors.len() % joints,
            });
        }
        Ok(JointErrors { joints, errors })
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.errors.len() / self.joints
    }

    /// Number of joints per frame.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// The errors of frame `f`, one per joint (mm). Panics if `f >= frames()`.
    pub fn frame(&self, f: usize) -> &[f64] {
        &self.errors[f * self.joints..(f + 1) * self.joints]
    }

    /// All errors, row-major `frames × joints`.
    pub fn as_slice(&self) -> &[f64] {
        &self.errors
    }

    /// The errors of the frames in `range` (0-based, half-open).
    pub fn slice(&self, range: Range<usize>) -> Result<JointErrors> {
        if range.start >= range.end || range.end > self.frames() {
            return Err(Error::FrameRange {
                range: format!("{}..{}", range.start, range.end),
                message: format!("must be a non-empty part of 0..{}", self.frames()),
            });
        }
        Ok(JointErrors {
            joints: self.joints,
            errors: self.errors[range.start * self.joints..range.end * self.joints].to_vec(),
        })
    }

    /// Mean over all joints of all frames (mm): the benchmarks' "mean joint error".
    pub fn mean(&self) -> f64 {
        // Sums run in index order so the figure does not depend on how it was computed.
        self.errors.iter().sum::<f64>() / self.errors.len() as f64
    }

    /// Mean error of each joint over the frames (mm), in the dataset's joint order.
    pub fn per_joint_mean(&self) -> Vec<f64> {
        let mut sums = vec![0.0; self.joints];
        for row in self.errors.chunks_exact(self.joints) {
            for (s, e) in sums.iter_mut().zip(row) {
                *s += e;
            }
        }
        let n = self.frames() as f64;
        sums.iter().map(|s| s / n).collect()
    }

    /// Mean over the joints of each frame (mm): the paper's Fig. 4 series.
    pub fn per_frame_mean(&self) -> Vec<f64> {
        self.errors
            .chunks_exact(self.joints)
            .map(|r| r.iter().sum::<f64>() / self.joints as f64)
            .collect()
    }

    /// Worst joint of each frame (mm).
    pub fn per_frame_max(&self) -> Vec<f64> {
        self.errors
            .chunks_exact(self.joints)
            .map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            .collect()
    }

    /// Fraction of frames whose worst joint error is `<= d` mm.
    pub fn frames_max_within(&self, d: f64) -> f64 {
        fraction_within(&self.per_frame_max(), d)
    }

    /// Fraction of frames whose mean joint error is `<= d` mm.
    pub fn frames_mean_within(&self, d: f64) -> f64 {
        fraction_within(&self.per_frame_mean(), d)
    }

    /// Fraction of all joints (of all frames) whose error is `<= d` mm.
    pub fn joints_within(&self, d: f64) -> f64 {
        fraction_within(&self.errors, d)
    }

    /// [`frames_max_within`](Self::frames_max_within) for each of [`CURVE_THRESHOLDS_MM`].
    pub fn max_frame_curve(&self) -> Vec<f64> {
        curve(&self.per_frame_max())
    }

    /// [`frames_mean_within`](Self::frames_mean_within) for each of [`CURVE_THRESHOLDS_MM`].
    pub fn mean_frame_curve(&self) -> Vec<f64> {
        curve(&self.per_frame_mean())
    }

    /// [`joints_within`](Self::joints_within) for each of [`CURVE_THRESHOLDS_MM`].
    pub fn joint_curve(&self) -> Vec<f64> {
        curve(&self.errors)
    }
}

/// Euclidean distance, accumulated in f64 so that 1596 × 16 errors sum without drift.
fn distance(a: &Point3<f32>, b: &Point3<f32>) -> f64 {
    let dx = a.x as f64 - b.x as f64;
    let dy = a.y as f64 - b.y as f64;
    let dz = a.z as f64 - b.z as f64;
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Fraction of `values` that are `<= d` (the scripts' `np.where(err <= th)`).
pub fn fraction_within(values: &[f64], d: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.iter().filter(|&&v| v <= d).count() as f64 / values.len() as f64
}

/// `fraction_within(values, D)` for D in [`CURVE_THRESHOLDS_MM`], by one sort instead of 81 scans.
pub fn curve(values: &[f64]) -> Vec<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len().max(1) as f64;
    CURVE_THRESHOLDS_MM
        .map(|d| sorted.partition_point(|&v| v <= d as f64) as f64 / n)
        .collect()
}

/// Cumulative moving average: element `i` is the mean of `values[0..=i]` (the paper's Fig. 4,
/// "the normalised mean error of all previous frames").
pub fn cumulative_moving_average(values: &[f64]) -> Vec<f64> {
    let mut sum = 0.0;
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            sum += v;
            sum / (i + 1) as f64
        })
        .collect()
}

/// The figures the benchmarks report for one prediction file, ready for JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The method's name (as given, or the file's stem).
    pub name: String,
    /// The prediction file.
    pub file: String,
    /// The dataset whose intrinsics were used.
    pub dataset: String,
    /// The first scored frame (0-based index into the ground truth).
    pub first_frame: usize,
    /// Number of scored frames.
    pub frames: usize,
    /// Joints per frame.
    pub joints: usize,
    /// Mean over all joints and frames, mm.
    pub mean_error_mm: f64,
    /// Fraction (0..1) of frames whose worst joint is within 40 mm.
    pub frames_within_40mm: f64,
    /// Fraction (0..1) of frames whose mean joint error is within 40 mm.
    pub frames_mean_within_40mm: f64,
    /// Fraction (0..1) of joints within 40 mm.
    pub joints_within_40mm: f64,
    /// Mean error of each joint, mm, in the dataset's joint order.
    pub per_joint_mean_mm: Vec<f64>,
    /// Median of the per-frame mean error, mm.
    pub median_frame_mean_mm: f64,
    /// The frame (0-based, into the ground truth) with the largest mean error, and that error.
    pub worst_frame: (usize, f64),
    /// Fraction of frames whose worst joint is within D, for D = 0, 1, …, 80 mm.
    pub max_frame_curve: Vec<f64>,
    /// Fraction of frames whose mean error is within D, for D = 0, 1, …, 80 mm.
    pub mean_frame_curve: Vec<f64>,
    /// Fraction of joints within D, for D = 0, 1, …, 80 mm.
    pub joint_curve: Vec<f64>,
}

impl Summary {
    /// The summary of `errors`, whose frame 0 is ground-truth frame `first_frame`.
    pub fn new(
        name: impl Into<String>,
        file: impl Into<String>,
        dataset: impl Into<String>,
        first_frame: usize,
        errors: &JointErrors,
    ) -> Summary {
        let frame_mean = errors.per_frame_mean();
        let (worst, worst_err) =
            frame_mean
                .iter()
                .enumerate()
                .fold(
                    (0, f64::NEG_INFINITY),
                    |acc, (i, &e)| if e > acc.1 { (i, e) } else { acc },
                );
        let mut sorted = frame_mean.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        };
        Summary {
            name: name.into(),
            file: file.into(),
            dataset: dataset.into(),
            first_frame,
            frames: errors.frames(),
            joints: errors.joints(),
            mean_error_mm: errors.mean(),
            frames_within_40mm: errors.frames_max_within(HEADLINE_THRESHOLD_MM),
            frames_mean_within_40mm: fraction_within(&frame_mean, HEADLINE_THRESHOLD_MM),
            joints_within_40mm: errors.joints_within(HEADLINE_THRESHOLD_MM),
            per_joint_mean_mm: errors.per_joint_mean(),
            median_frame_mean_mm: median,
            worst_frame: (first_frame + worst, worst_err),
            max_frame_curve: errors.max_frame_curve(),
            mean_frame_curve: curve(&frame_mean),
            joint_curve: errors.joint_curve(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors_2x2() -> JointErrors {
        // Frame 0: joints at 3 mm and 4 mm; frame 1: 0 mm and 50 mm.
        JointErrors::from_errors(2, vec![3.0, 4.0, 0.0, 50.0]).unwrap()
    }

    #[test]
    fn means_and_fractions_follow_the_definitions() {
        let e = errors_2x2();
        assert_eq!(e.frames(), 2);
        assert_eq!(e.mean(), 57.0 / 4.0);
        assert_eq!(e.per_joint_mean(), vec![1.5, 27.0]);
        assert_eq!(e.per_frame_mean(), vec![3.5, 25.0]);
        assert_eq!(e.per_frame_max(), vec![4.0, 50.0]);
        assert_eq!(e.frames_max_within(40.0), 0.5);
        assert_eq!(e.frames_mean_within(40.0), 1.0);
        assert_eq!(e.joints_within(40.0), 0.75);
    }

    #[test]
    fn thresholds_are_inclusive_like_the_scripts() {
        let e = errors_2x2();
        // `<=`: a frame whose worst joint is exactly 4 mm counts at D = 4.
        let c = e.max_frame_curve();
        assert_eq!(c.len(), 81);
        assert_eq!((c[3], c[4], c[49], c[50], c[80]), (0.0, 0.5, 0.5, 1.0, 1.0));
        assert_eq!(e.joint_curve()[0], 0.25);
        assert_eq!(e.mean_frame_curve()[3], 0.0);
        assert_eq!(e.mean_frame_curve()[4], 0.5);
    }

    #[test]
    fn curve_matches_a_scan_at_every_threshold() {
        let values: Vec<f64> = (0..200).map(|i| ((i * 37) % 97) as f64 * 0.9).collect();
        let c = curve(&values);
        for (d, &f) in CURVE_THRESHOLDS_MM.zip(&c) {
            assert_eq!(f, fraction_within(&values, d as f64), "D = {d}");
        }
    }

    #[test]
    fn cumulative_moving_average_is_the_mean_of_the_prefix() {
        assert_eq!(
            cumulative_moving_average(&[2.0, 4.0, 9.0]),
            vec![2.0, 3.0, 5.0]
        );
        assert!(cumulative_moving_average(&[]).is_empty());
    }

    #[test]
    fn uvd_errors_are_measured_after_back_projection() {
        let k = Intrinsics::ICVL;
        // The same pixel 10 mm further away: the error is the 3D distance, not 10.
        let gt = vec![vec![Point3::new(200.0, 100.0, 300.0)]];
        let pred = vec![vec![Point3::new(200.0, 100.0, 310.0)]];
        let e = JointErrors::from_uvd(&gt, &pred, &k).unwrap();
        let a = k.back_project(200.0, 100.0, 300.0);
        let b = k.back_project(200.0, 100.0, 310.0);
        assert!((e.mean() - (a - b).norm() as f64).abs() < 1e-4);
        assert!(e.mean() > 10.0);
    }

    #[test]
    fn mismatched_counts_are_typed_errors() {
        let one = vec![Point3::new(1.0, 2.0, 3.0)];
        let two = vec![one[0], one[0]];
        let e = JointErrors::from_xyz(std::slice::from_ref(&one), &[one.clone(), one.clone()])
            .unwrap_err();
        assert!(
            matches!(
                e,
                Error::FrameCount {
                    gt_frames: 1,
                    pred_frames: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = JointErrors::from_xyz(std::slice::from_ref(&one), &[two]).unwrap_err();
        assert!(
            matches!(
                e,
                Error::JointCount {
                    expected: 1,
                    found: 2,
                    ..
                }
            ),
            "{e}"
        );
        assert!(matches!(
            JointErrors::from_xyz(&[], &[]),
            Err(Error::Empty(_))
        ));
        assert!(JointErrors::from_errors(3, vec![1.0; 4]).is_err());
    }

    #[test]
    fn slicing_keeps_the_frames_in_range_and_rejects_bad_ranges() {
        let e = errors_2x2();
        assert_eq!(e.slice(1..2).unwrap().as_slice(), &[0.0, 50.0]);
        assert!(e.slice(1..3).is_err());
        assert!(e.slice(1..1).is_err());
    }

    #[test]
    fn summary_reports_the_worst_frame_and_the_median() {
        let s = Summary::new("m", "f.txt", "icvl", 10, &errors_2x2());
        assert_eq!(s.worst_frame, (11, 25.0));
        assert_eq!(s.median_frame_mean_mm, (3.5 + 25.0) / 2.0);
        assert_eq!(s.frames_within_40mm, 0.5);
        assert_eq!(s.max_frame_curve.len(), 81);
    }
}
