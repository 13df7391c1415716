//! The benchmark metrics: `handpose.score` on arrays and `handpose.score_files` on files, both
//! returning the figures `cargo xtask score --json` prints.

use crate::convert;
use crate::error::to_py;
use handpose::depth::labels::JointFrame;
use handpose::eval::{
    FrameRange, JointSequence, PredictionSpec, ScoreRequest, Summary, score_files as score_all,
    score_sequences,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Scores predicted joints against the ground truth on a benchmark's terms.
///
/// `gt` and `pred`: N × (3·J) or N × J × 3 arrays (any numeric dtype) of the dataset's J joints
/// in its order (ICVL 16, NYU 14, MSRA 21), as `(u, v, d)` (pixels, pixels, mm; converted with
/// the dataset's evaluation intrinsics) or, with `*_format="xyz"`, camera-frame mm. `frames`:
/// `"A..B"`, `"A..=B"`, `"A.."` or `"..B"` (0-based), every frame if not given; either array
/// may hold all frames or exactly the selected ones. Returns the dict of
/// `cargo xtask score --json`: `mean_error_mm`, `frames_within_40mm`, `per_joint_mean_mm`, …
/// (`file` is `"<pred array>"`).
#[pyfunction]
#[pyo3(signature = (gt, pred, *, dataset = "icvl", gt_format = "uvd", pred_format = "uvd", frames = None, name = "prediction"))]
// One parameter per Python keyword argument.
#[allow(clippy::too_many_arguments)]
pub fn score<'py>(
    py: Python<'py>,
    gt: &Bound<'py, PyAny>,
    pred: &Bound<'py, PyAny>,
    dataset: &str,
    gt_format: &str,
    pred_format: &str,
    frames: Option<&str>,
    name: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let dataset = convert::dataset(dataset)?;
    let joints = dataset.joint_count();
    let sequence = |value, what: &str, format: &str| -> PyResult<JointSequence> {
        let frames = convert::joints_in(value, joints, what)?
            .into_iter()
            .map(|joints| JointFrame { name: None, joints })
            .collect();
        Ok(JointSequence::from_frames(
            format!("<{what} array>"),
            frames,
            &dataset.intrinsics(),
            convert::joint_format(format)?,
        ))
    };
    let gt = sequence(gt, "gt", gt_format)?;
    let pred = sequence(pred, "pred", pred_format)?;
    let scored = score_sequences(dataset, &gt, &pred, frame_range(frames)?, name).map_err(to_py)?;
    summary_dict(py, &scored.summary)
}

/// Scores prediction files against a ground-truth file, as `cargo xtask score` does: `pred` is
/// one file or a list, each `[NAME=][uvd:|xyz:]PATH`. Returns one dict per file, in order.
#[pyfunction]
#[pyo3(signature = (gt, pred, *, dataset = "icvl", gt_format = "uvd", pred_format = "uvd", frames = None))]
pub fn score_files<'py>(
    py: Python<'py>,
    gt: PathBuf,
    pred: &Bound<'py, PyAny>,
    dataset: &str,
    gt_format: &str,
    pred_format: &str,
    frames: Option<&str>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let specs: Vec<String> = match pred.extract::<String>() {
        Ok(one) => vec![one],
        Err(_) => pred.extract()?,
    };
    let predictions = specs
        .iter()
        .map(|s| s.parse::<PredictionSpec>().map_err(PyValueError::new_err))
        .collect::<PyResult<_>>()?;
    let request = ScoreRequest {
        dataset: convert::dataset(dataset)?,
        gt,
        gt_format: convert::joint_format(gt_format)?,
        predictions,
        pred_format: convert::joint_format(pred_format)?,
        frames: frame_range(frames)?,
    };
    let scored = py.detach(|| score_all(&request)).map_err(to_py)?;
    scored
        .iter()
        .map(|s| summary_dict(py, &s.summary))
        .collect()
}

fn frame_range(frames: Option<&str>) -> PyResult<FrameRange> {
    frames.map_or(Ok(FrameRange::ALL), |f| f.parse().map_err(to_py))
}

/// The summary as the dict that `cargo xtask score --json`'s line decodes to: the same
/// serialisation, so the keys and values cannot drift apart.
fn summary_dict<'py>(py: Python<'py>, summary: &Summary) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_string(summary)
        .map_err(|e| PyValueError::new_err(format!("serialising the summary: {e}")))?;
    py.import("json")?.call_method1("loads", (json,))
}
