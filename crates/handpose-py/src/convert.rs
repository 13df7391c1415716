//! Python arguments to the library's types and back: names of datasets, formats and methods,
//! intrinsics, depth and joint arrays.

use handpose::depth::{Dataset, DepthFrame, Intrinsics, YAxis};
use handpose::eval::JointFormat;
use handpose::track::Method;
use nalgebra::Point3;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `name` as a benchmark (`icvl`, `nyu`, `msra`), with the library's own parser and message.
pub fn dataset(name: &str) -> PyResult<Dataset> {
    name.parse().map_err(PyValueError::new_err)
}

/// `name` as a joint format (`uvd` or `xyz`).
pub fn joint_format(name: &str) -> PyResult<JointFormat> {
    name.parse().map_err(PyValueError::new_err)
}

/// `name` as one of the tracker's methods, named as `cargo xtask track --method` and the
/// reports name them (`refined`, `combined`, `forest-only`, `model-only`).
pub fn method(name: &str) -> PyResult<Method> {
    Method::ALL
        .into_iter()
        .find(|m| m.name() == name)
        .ok_or_else(|| {
            let names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
            PyValueError::new_err(format!(
                "unknown method {name:?}: expected one of {}",
                names.join(", ")
            ))
        })
}

/// The camera: a benchmark's name (its evaluation intrinsics) or `(fx, fy, cx, cy)` in pixels
/// with y down, or y up when `y_up`; checked as every frame's intrinsics are.
pub fn intrinsics(value: &Bound<'_, PyAny>, y_up: bool) -> PyResult<Intrinsics> {
    if let Ok(name) = value.extract::<String>() {
        return Ok(dataset(&name)?.intrinsics());
    }
    let (fx, fy, cx, cy) = value.extract::<(f32, f32, f32, f32)>().map_err(|_| {
        PyTypeError::new_err(format!(
            "intrinsics must be (fx, fy, cx, cy) in pixels or a dataset name, not {}",
            describe(value)
        ))
    })?;
    let k = Intrinsics {
        fx,
        fy,
        cx,
        cy,
        y_axis: if y_up { YAxis::Up } else { YAxis::Down },
    };
    k.check().map_err(crate::error::to_py)?;
    Ok(k)
}

/// `(fx, fy, cx, cy)` of `k`.
pub fn intrinsics_tuple(k: &Intrinsics) -> (f32, f32, f32, f32) {
    (k.fx, k.fy, k.cx, k.cy)
}

/// A depth frame from an H × W `numpy.uint16` array of millimetres (0 = no reading), in any
/// memory layout.
pub fn depth_frame(depth: &Bound<'_, PyAny>, k: Intrinsics) -> PyResult<DepthFrame> {
    let array = depth.cast::<PyArray2<u16>>().map_err(|_| {
        PyTypeError::new_err(format!(
            "depth must be a numpy.uint16 array of H x W millimetres, not {}",
            describe(depth)
        ))
    })?;
    let view = array.readonly();
    let view = view.as_array();
    let (h, w) = view.dim();
    let (Ok(w32), Ok(h32)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(PyValueError::new_err(format!(
            "depth of {h} x {w} pixels is too large"
        )));
    };
    DepthFrame::new(w32, h32, view.iter().copied().collect(), k).map_err(crate::error::to_py)
}

/// The frame's depth as an H × W `numpy.uint16` array.
pub fn depth_array<'py>(py: Python<'py>, frame: &DepthFrame) -> Bound<'py, PyArray2<u16>> {
    let shape = (frame.height() as usize, frame.width() as usize);
    Array2::from_shape_vec(shape, frame.depth().to_vec())
        .expect("a frame holds width x height pixels")
        .into_pyarray(py)
}

/// Points as an N × 3 `float32` array.
pub fn points<'py>(py: Python<'py>, points: &[Point3<f32>]) -> Bound<'py, PyArray2<f32>> {
    rows(py, points.iter().map(|p| [p.x, p.y, p.z]))
}

/// Rows of `N` numbers as an M × N `float32` array.
pub fn rows<'py, const N: usize>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = [f32; N]>,
) -> Bound<'py, PyArray2<f32>> {
    let n = rows.len();
    Array2::from_shape_vec((n, N), rows.flatten().collect())
        .expect("every row holds N numbers")
        .into_pyarray(py)
}

/// Numbers as a 1-D `float32` array.
pub fn vector<'py>(py: Python<'py>, v: &[f32]) -> Bound<'py, PyArray1<f32>> {
    Array1::from(v.to_vec()).into_pyarray(py)
}

/// Frames of joints as an N × J × 3 `float32` array (every frame holds `joints` joints).
pub fn joint_frames<'py>(
    py: Python<'py>,
    frames: &[Vec<Point3<f32>>],
    joints: usize,
) -> Bound<'py, PyArray3<f32>> {
    let flat = frames
        .iter()
        .flat_map(|f| f.iter().flat_map(|p| [p.x, p.y, p.z]))
        .collect();
    Array3::from_shape_vec((frames.len(), joints, 3), flat)
        .expect("every frame holds the dataset's joints")
        .into_pyarray(py)
}

/// Frames of `joints` joints from an array-like of N × (3·J) or N × J × 3 numbers (any numeric
/// dtype); `what` names the argument in errors.
pub fn joints_in(
    value: &Bound<'_, PyAny>,
    joints: usize,
    what: &str,
) -> PyResult<Vec<Vec<Point3<f32>>>> {
    let py = value.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let array = py
        .import("numpy")?
        .call_method("asarray", (value,), Some(&kwargs))
        .map_err(|e| PyTypeError::new_err(format!("{what} must be an array of numbers: {e}")))?;
    let array = array.cast::<PyArrayDyn<f64>>()?.readonly();
    let view = array.as_array();
    let shape = view.shape().to_vec();
    let fits = match shape.as_slice() {
        [_, n] => *n == 3 * joints,
        [_, j, 3] => *j == joints,
        _ => false,
    };
    if !fits {
        return Err(PyValueError::new_err(format!(
            "{what} has shape {shape:?}: expected N x {} or N x {joints} x 3 (the dataset's {joints} joints)",
            3 * joints
        )));
    }
    let flat: Vec<f32> = view.iter().map(|&v| v as f32).collect();
    Ok(flat
        .chunks_exact(3 * joints)
        .map(|frame| {
            frame
                .chunks_exact(3)
                .map(|p| Point3::new(p[0], p[1], p[2]))
                .collect()
        })
        .collect())
}

/// What a Python value is, for an error message: a numpy array's dtype and shape, else its type.
fn describe(value: &Bound<'_, PyAny>) -> String {
    let attr = |name: &str| {
        value
            .getattr(name)
            .and_then(|a| a.str().map(|s| s.to_string()))
    };
    match (attr("dtype"), attr("shape")) {
        (Ok(dtype), Ok(shape)) => format!("a {dtype} array of shape {shape}"),
        _ => value
            .get_type()
            .name()
            .map_or_else(|_| "that value".to_owned(), |n| format!("a {n}")),
    }
}
