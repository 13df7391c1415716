//! Scoring prediction files against a ground-truth file: what `cargo xtask score` does.

use crate::metrics::{JointErrors, Summary};
use crate::{Error, Result};
use handpose_depth::labels::{JointFrame, read_joint_file};
use handpose_depth::{Dataset, Intrinsics};
use nalgebra::Point3;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// How a joint file gives its joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum JointFormat {
    /// `(u, v, d)`: pixels, pixels, mm (the benchmarks' usual files).
    #[default]
    Uvd,
    /// `(x, y, z)` in mm in the camera frame, y as the dataset's intrinsics say (e.g. DenseReg's
    /// original ICVL release).
    Xyz,
}

impl FromStr for JointFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "uvd" => Ok(JointFormat::Uvd),
            "xyz" => Ok(JointFormat::Xyz),
            other => Err(format!(
                "unknown joint format {other:?}: expected uvd or xyz"
            )),
        }
    }
}

/// A selection of frames: `A..B` (half-open, 0-based), `A..=B`, `A..` or `..B`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    /// First frame.
    pub start: usize,
    /// One past the last frame; `None` = to the end.
    pub end: Option<usize>,
}

impl FrameRange {
    /// Every frame.
    pub const ALL: FrameRange = FrameRange {
        start: 0,
        end: None,
    };

    /// The range within a sequence of `len` frames; an error if it is empty or runs past it.
    pub fn resolve(&self, len: usize) -> Result<Range<usize>> {
        let end = self.end.unwrap_or(len);
        if self.start >= end || end > len {
            return Err(Error::FrameRange {
                range: self.to_string(),
                message: format!("must be a non-empty part of the {len} frames (0..{len})"),
            });
        }
        Ok(self.start..end)
    }
}

impl std::fmt::Display for FrameRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.end {
            Some(e) => write!(f, "{}..{}", self.start, e),
            None => write!(f, "{}..", self.start),
        }
    }
}

impl FromStr for FrameRange {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let bad = |message: &str| Error::FrameRange {
            range: s.to_owned(),
            message: message.to_owned(),
        };
        let (a, b, inclusive) = if let Some((a, b)) = s.split_once("..=") {
            (a, b, true)
        } else if let Some((a, b)) = s.split_once("..") {
            (a, b, false)
        } else {
            return Err(bad(
                "expected A..B, A..=B, A.. or ..B (0-based frame indices)",
            ));
        };
        let num = |t: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| bad(&format!("{t:?} is not a frame index")))
        };
        let start = if a.trim().is_empty() { 0 } else { num(a)? };
        let end = if b.trim().is_empty() {
            if inclusive {
                return Err(bad("A..= needs an end"));
            }
            None
        } else {
            Some(num(b)? + usize::from(inclusive))
        };
        if end.is_some_and(|e| e <= start) {
            return Err(bad("the range is empty"));
        }
        Ok(FrameRange { start, end })
    }
}

/// One prediction file on the command line: `[NAME=][uvd:|xyz:]PATH`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PredictionSpec {
    /// The method's name for tables and plots; the file stem when `None`.
    pub name: Option<String>,
    /// The file.
    pub path: PathBuf,
    /// Its joint format; `None` = the request's default.
    pub format: Option<JointFormat>,
}

impl PredictionSpec {
    /// A spec for `path` with no name and the default format.
    pub fn new(path: impl Into<PathBuf>) -> Self {
        PredictionSpec {
            name: None,
            path: path.into(),
            format: None,
        }
    }

    /// The name to show: the given one or the file's stem.
    pub fn display_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            self.path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| self.path.display().to_string())
        })
    }
}

impl FromStr for PredictionSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, rest) = match s.split_once('=') {
            Some((n, r)) if !n.is_empty() => (Some(n.to_owned()), r),
            _ => (None, s),
        };
        let (format, path) = if let Some(p) = rest.strip_prefix("xyz:") {
            (Some(JointFormat::Xyz), p)
        } else if let Some(p) = rest.strip_prefix("uvd:") {
            (Some(JointFormat::Uvd), p)
        } else {
            (None, rest)
        };
        if path.is_empty() {
            return Err(format!("{s:?}: no file name"));
        }
        Ok(PredictionSpec {
            name,
            path: path.into(),
            format,
        })
    }
}

/// What to score: a ground-truth file, prediction files and the frames to use.
#[derive(Clone, Debug)]
pub struct ScoreRequest {
    /// The benchmark: its joint count and evaluation intrinsics.
    pub dataset: Dataset,
    /// The ground-truth file (`(u, v, d)` unless `gt_format` says otherwise).
    pub gt: PathBuf,
    /// The ground truth's format.
    pub gt_format: JointFormat,
    /// The prediction files.
    pub predictions: Vec<PredictionSpec>,
    /// The format of predictions that do not name one.
    pub pred_format: JointFormat,
    /// Which frames to score (see [`score_sequences`] for how files of different lengths align).
    pub frames: FrameRange,
}

impl ScoreRequest {
    /// Scoring `predictions` against `gt` on every frame, all files in uvd.
    pub fn new(dataset: Dataset, gt: impl Into<PathBuf>, predictions: Vec<PredictionSpec>) -> Self {
        ScoreRequest {
            dataset,
            gt: gt.into(),
            gt_format: JointFormat::Uvd,
            predictions,
            pred_format: JointFormat::Uvd,
            frames: FrameRange::ALL,
        }
    }
}

/// One scored prediction file: its summary and the per-joint errors behind it.
#[derive(Clone, Debug)]
pub struct Scored {
    /// The figures.
    pub summary: Summary,
    /// The per-joint errors of the scored frames.
    pub errors: JointErrors,
}

/// A joint file read and converted to camera-frame millimetres.
#[derive(Clone, Debug)]
pub struct JointSequence {
    /// The file it came from.
    pub path: PathBuf,
    /// The image name of each line, where the file gives one.
    pub names: Vec<Option<String>>,
    /// The joints of each frame, camera frame, mm.
    pub xyz: Vec<Vec<Point3<f32>>>,
}

impl JointSequence {
    /// Reads `path`, expecting `dataset`'s joint count on every line, and converts `(u, v, d)`
    /// files to mm with the dataset's evaluation intrinsics.
    pub fn read(path: impl AsRef<Path>, dataset: Dataset, format: JointFormat) -> Result<Self> {
        let path = path.as_ref();
        let frames = read_joint_file(path, dataset.joint_count())?;
        Ok(Self::from_frames(
            path,
            frames,
            &dataset.intrinsics(),
            format,
        ))
    }

    /// Converts frames already in memory; `path` only names them in errors.
    pub fn from_frames(
        path: impl Into<PathBuf>,
        frames: Vec<JointFrame>,
        intrinsics: &Intrinsics,
        format: JointFormat,
    ) -> Self {
        let mut names = Vec::with_capacity(frames.len());
        let mut xyz = Vec::with_capacity(frames.len());
        for f in frames {
            names.push(f.name);
            xyz.push(match format {
                JointFormat::Xyz => f.joints,
                JointFormat::Uvd => f.joints.iter().map(|p| intrinsics.uvd_to_xyz(p)).collect(),
            });
        }
        JointSequence {
            path: path.into(),
            names,
            xyz,
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.xyz.len()
    }

    /// True if there are no frames.
    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }
}

/// Image names are compared with `/` for `\` (one release was written on Windows), and a name
/// matches another that ends with it (one file may keep a leading folder such as `Depth/`).
fn same_image(a: &str, b: &str) -> bool {
    let a = a.replace('\\', "/");
    let b = b.replace('\\', "/");
    a == b || a.ends_with(&format!("/{b}")) || b.ends_with(&format!("/{a}"))
}

/// Scores `pred` against `gt` on the frames `frames`.
///
/// The range indexes the longer of the two files (the whole sequence). Each file holds either
/// that many frames, and the range is cut from it, or exactly the range's frames: so a
/// sequence-1 ground truth (702 lines) scores the first 702 lines of a 1596-line release with
/// `0..702`, and a 702-line release scores against the 1596-line ground truth the same way.
/// Where both files name their images, the names must agree line by line, which catches files
/// in a different order.
pub fn score_sequences(
    dataset: Dataset,
    gt: &JointSequence,
    pred: &JointSequence,
    frames: FrameRange,
    name: &str,
) -> Result<Scored> {
    let total = gt.len().max(pred.len());
    let range = frames.resolve(total)?;
    let cut = |len: usize| {
        if len == total {
            Some(range.clone())
        } else if len == range.len() {
            Some(0..len)
        } else {
            None
        }
    };
    let (Some(gt_range), Some(pred_range)) = (cut(gt.len()), cut(pred.len())) else {
        let range_note = if range.len() == total {
            " (to score part of a sequence, select its frames: --frames A..B)".to_owned()
        } else {
            format!(
                " (the selected frames {}..{} are {}; each file must have {} or {})",
                range.start,
                range.end,
                range.len(),
                total,
                range.len()
            )
        };
        return Err(Error::FrameCount {
            gt: gt.path.clone(),
            gt_frames: gt.len(),
            pred: pred.path.clone(),
            pred_frames: pred.len(),
            range_note,
        });
    };
    for (k, (g, p)) in gt.names[gt_range.clone()]
        .iter()
        .zip(&pred.names[pred_range.clone()])
        .enumerate()
    {
        if let (Some(g), Some(p)) = (g, p)
            && !same_image(g, p)
        {
            return Err(Error::NameMismatch {
                gt: gt.path.clone(),
                pred: pred.path.clone(),
                line: pred_range.start + k + 1,
                expected: g.clone(),
                found: p.clone(),
            });
        }
    }
    let errors =
        JointErrors::from_xyz(&gt.xyz[gt_range], &pred.xyz[pred_range]).map_err(|e| match e {
            Error::JointCount {
                frame,
                expected,
                found,
                what,
            } => Error::JointCount {
                what: if what == "ground truth" {
                    gt.path.display().to_string()
                } else {
                    pred.path.display().to_string()
                },
                frame,
                expected,
                found,
            },
            other => other,
        })?;
    let summary = Summary::new(
        name,
        pred.path.display().to_string(),
        dataset.name(),
        range.start,
        &errors,
    );
    Ok(Scored { summary, errors })
}

/// Reads the ground truth and every prediction file of `request` and scores each, in order.
pub fn score_files(request: &ScoreRequest) -> Result<Vec<Scored>> {
    if request.predictions.is_empty() {
        return Err(Error::Empty("no prediction files".into()));
    }
    let gt = JointSequence::read(&request.gt, request.dataset, request.gt_format)?;
    request
        .predictions
        .iter()
        .map(|spec| {
            let format = spec.format.unwrap_or(request.pred_format);
            let pred = JointSequence::read(&spec.path, request.dataset, format)?;
            score_sequences(
                request.dataset,
                &gt,
                &pred,
                request.frames,
                &spec.display_name(),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges_parse_in_all_forms() {
        let r = |s: &str| s.parse::<FrameRange>().unwrap();
        assert_eq!(
            r("0..702"),
            FrameRange {
                start: 0,
                end: Some(702)
            }
        );
        assert_eq!(
            r("702.."),
            FrameRange {
                start: 702,
                end: None
            }
        );
        assert_eq!(
            r("..10"),
            FrameRange {
                start: 0,
                end: Some(10)
            }
        );
        assert_eq!(
            r("3..=5"),
            FrameRange {
                start: 3,
                end: Some(6)
            }
        );
        assert_eq!(r("702..").resolve(1596).unwrap(), 702..1596);
        for bad in ["5", "a..3", "5..5", "6..2", "2..="] {
            assert!(bad.parse::<FrameRange>().is_err(), "{bad}");
        }
        assert!(r("0..2000").resolve(1596).is_err());
    }

    #[test]
    fn prediction_specs_carry_name_and_format() {
        let s: PredictionSpec = "DenseReg=xyz:a/b.txt".parse().unwrap();
        assert_eq!(s.name.as_deref(), Some("DenseReg"));
        assert_eq!(s.format, Some(JointFormat::Xyz));
        assert_eq!(s.path, PathBuf::from("a/b.txt"));
        let s: PredictionSpec = "dir/V2V.txt".parse().unwrap();
        assert_eq!((s.name.as_deref(), s.format), (None, None));
        assert_eq!(s.display_name(), "V2V");
        assert!("X=".parse::<PredictionSpec>().is_err());
    }

    #[test]
    fn names_compare_across_path_separators_and_prefixes() {
        assert!(same_image(
            "test_seq_1\\image_0000.png",
            "test_seq_1/image_0000.png"
        ));
        assert!(same_image(
            "Depth/test_seq_1/image_0000.png",
            "test_seq_1/image_0000.png"
        ));
        assert!(!same_image(
            "test_seq_1/image_0001.png",
            "test_seq_1/image_0000.png"
        ));
    }

    /// Frame `i` of a sequence has both joints at x = `first + i`, z = 300 + `offset`.
    fn seq_from(path: &str, names: &[Option<&str>], first: usize, offset: f32) -> JointSequence {
        let frames = names
            .iter()
            .enumerate()
            .map(|(i, n)| JointFrame {
                name: n.map(str::to_owned),
                joints: vec![Point3::new((first + i) as f32, 0.0, 300.0 + offset); 2],
            })
            .collect();
        JointSequence::from_frames(path, frames, &Intrinsics::ICVL, JointFormat::Xyz)
    }

    fn seq(path: &str, names: &[Option<&str>], offset: f32) -> JointSequence {
        seq_from(path, names, 0, offset)
    }

    #[test]
    fn predictions_may_cover_all_frames_or_only_the_range() {
        let gt = seq("gt.txt", &[None; 4], 0.0);
        let full = seq("full.txt", &[None; 4], 3.0);
        let part = seq_from("part.txt", &[None; 2], 2, 3.0);
        let r = "2..4".parse().unwrap();
        let a = score_sequences(Dataset::Icvl, &gt, &full, r, "a").unwrap();
        let b = score_sequences(Dataset::Icvl, &gt, &part, r, "b").unwrap();
        // The other way round: a short ground truth against a long prediction file.
        let c = score_sequences(Dataset::Icvl, &part, &gt, r, "c").unwrap();
        assert_eq!(a.summary.frames, 2);
        assert_eq!(a.summary.first_frame, 2);
        assert!((a.summary.mean_error_mm - 3.0).abs() < 1e-9);
        assert_eq!(a.errors, b.errors);
        assert_eq!(a.errors, c.errors);
        let short = seq("short.txt", &[None; 3], 0.0);
        let e = score_sequences(Dataset::Icvl, &gt, &short, FrameRange::ALL, "c").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(
            e,
            Error::FrameCount {
                gt_frames: 4,
                pred_frames: 3,
                ..
            }
        ));
        assert!(msg.contains("short.txt") && msg.contains("gt.txt") && msg.contains("A..B"));
        let e = score_sequences(Dataset::Icvl, &gt, &short, "1..3".parse().unwrap(), "c");
        assert!(e.unwrap_err().to_string().contains("must have 4 or 2"));
    }

    #[test]
    fn image_names_out_of_order_are_caught() {
        let gt = seq("gt.txt", &[Some("a.png"), Some("b.png")], 0.0);
        let pred = seq("p.txt", &[Some("b.png"), Some("a.png")], 0.0);
        let e = score_sequences(Dataset::Icvl, &gt, &pred, FrameRange::ALL, "p").unwrap_err();
        assert!(matches!(e, Error::NameMismatch { line: 1, .. }), "{e}");
        let unnamed = seq("q.txt", &[None, None], 0.0);
        assert!(score_sequences(Dataset::Icvl, &gt, &unnamed, FrameRange::ALL, "q").is_ok());
    }
}

#[cfg(test)]
mod file_tests {
    use super::*;

    #[test]
    fn a_line_of_the_wrong_shape_names_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let line = |n: usize| {
            (0..n)
                .map(|i| format!("{}.5", 100 + i))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let gt = dir.path().join("gt.txt");
        let pred = dir.path().join("pred.txt");
        std::fs::write(&gt, format!("{}\n{}\n", line(48), line(48))).unwrap();
        // 14 joints (NYU's shape) where ICVL's 16 are expected.
        std::fs::write(&pred, format!("{}\n{}\n", line(48), line(42))).unwrap();
        let r = ScoreRequest::new(Dataset::Icvl, &gt, vec![PredictionSpec::new(&pred)]);
        let e = score_files(&r).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::Depth(_)), "{msg}");
        assert!(
            msg.contains("pred.txt:2") && msg.contains("expected 48"),
            "{msg}"
        );
        // The same files as NYU: the ground truth is now the wrong shape, on line 1.
        let r = ScoreRequest::new(Dataset::Nyu, &gt, vec![PredictionSpec::new(&pred)]);
        assert!(
            score_files(&r)
                .unwrap_err()
                .to_string()
                .contains("gt.txt:1")
        );
        let missing = ScoreRequest::new(Dataset::Icvl, dir.path().join("none.txt"), vec![]);
        assert!(matches!(score_files(&missing), Err(Error::Empty(_))));
        let missing = ScoreRequest::new(
            Dataset::Icvl,
            &gt,
            vec![PredictionSpec::new(dir.path().join("none.txt"))],
        );
        assert!(
            score_files(&missing)
                .unwrap_err()
                .to_string()
                .contains("none.txt")
        );
    }
}
