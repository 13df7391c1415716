//! The dataset readers: `handpose.read_depth`, `handpose.read_joints` and
//! `handpose.IcvlSequence`, each the library's own reader.

use crate::convert;
use crate::error::to_py;
use handpose::depth::io::DepthUnit;
use handpose::depth::labels::read_joint_file;
use handpose::depth::{Error, FrameFormat, IcvlSequence as Sequence, Intrinsics, LabelledFrame};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// Reads one depth frame as an H × W `numpy.uint16` array of millimetres (0 = no reading).
///
/// The format follows the extension: `.png` (16-bit grayscale), `.exr` (one float channel with
/// its unit attribute) or `.bin` (MSRA 2015); `format="nyu"` reads NYU's packed-RGB PNGs.
/// `mm_per_unit` scales a PNG's values (0.125 for the SR305 recordings) and is the unit of an
/// EXR that does not state its own.
#[pyfunction]
#[pyo3(signature = (path, *, format = None, mm_per_unit = None))]
pub fn read_depth<'py>(
    py: Python<'py>,
    path: PathBuf,
    format: Option<&str>,
    mm_per_unit: Option<f64>,
) -> PyResult<Bound<'py, PyArray2<u16>>> {
    let unit = mm_per_unit.map(DepthUnit::new).transpose().map_err(to_py)?;
    let format = frame_format(&path, format, unit)?;
    // The depth alone is returned: the intrinsics do not change how a file decodes.
    let frame = format.read(&path, &Intrinsics::ICVL).map_err(to_py)?;
    Ok(convert::depth_array(py, &frame))
}

fn frame_format(path: &Path, name: Option<&str>, unit: Option<DepthUnit>) -> PyResult<FrameFormat> {
    let format = match name {
        None => FrameFormat::from_path(path).ok_or_else(|| {
            to_py(Error::format(
                path,
                "unknown depth format: expected a .png, .exr or .bin file (or format=\"nyu\")",
            ))
        })?,
        Some("png") => FrameFormat::Png(DepthUnit::MILLIMETRE),
        Some("exr") => FrameFormat::Exr(None),
        Some("bin" | "msra") => FrameFormat::MsraBin,
        Some("nyu") => FrameFormat::Nyu,
        Some(other) => {
            return Err(PyValueError::new_err(format!(
                "unknown depth format {other:?}: expected png, exr, bin or nyu"
            )));
        }
    };
    Ok(match (format, unit) {
        (FrameFormat::Png(_), Some(u)) => FrameFormat::Png(u),
        (FrameFormat::Exr(_), Some(u)) => FrameFormat::Exr(Some(u)),
        (f, None) => f,
        (_, Some(_)) => {
            return Err(PyValueError::new_err(
                "mm_per_unit applies to PNG and EXR files only",
            ));
        }
    })
}

/// Reads a benchmark joint file (ground truth or predictions: one frame a line, with or
/// without a leading image name) as an N × J × 3 float32 array, J being the dataset's joint
/// count, in the file's units (`(u, v, d)` for the usual files).
#[pyfunction]
#[pyo3(signature = (path, *, dataset = "icvl"))]
pub fn read_joints<'py>(
    py: Python<'py>,
    path: PathBuf,
    dataset: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let joints = convert::dataset(dataset)?.joint_count();
    let frames = read_joint_file(&path, joints).map_err(to_py)?;
    let frames: Vec<_> = frames.into_iter().map(|f| f.joints).collect();
    Ok(convert::joint_frames(py, &frames, joints))
}

/// An ICVL-layout sequence: a labels file (`name u v d ×16` a line) and the depth PNGs it
/// names (beside it or under its `Depth/`), with the label PNGs under `Labels/` where they
/// exist (the synthetic sets have them). Indexing loads a frame; iteration loads each in turn.
/// Depth at or beyond 32001 mm (ICVL's "no reading") reads as 0.
#[pyclass(module = "handpose", frozen)]
pub struct IcvlSequence {
    sequence: Sequence,
}

#[pymethods]
impl IcvlSequence {
    #[new]
    #[pyo3(signature = (labels_file, *, intrinsics = None, y_up = false))]
    fn new(
        labels_file: PathBuf,
        intrinsics: Option<&Bound<'_, PyAny>>,
        y_up: bool,
    ) -> PyResult<Self> {
        let mut sequence = Sequence::open(&labels_file).map_err(to_py)?;
        if let Some(k) = intrinsics {
            sequence = sequence.with_intrinsics(convert::intrinsics(k, y_up)?);
        }
        Ok(IcvlSequence { sequence })
    }

    fn __len__(&self) -> usize {
        self.sequence.len()
    }

    /// Frame `index` (negative counts from the end), read from its files.
    fn __getitem__(&self, index: isize) -> PyResult<IcvlFrame> {
        let len = self.sequence.len();
        let i = if index < 0 {
            len.checked_sub(index.unsigned_abs())
        } else {
            Some(index.unsigned_abs()).filter(|&i| i < len)
        }
        .ok_or_else(|| {
            PyIndexError::new_err(format!("frame {index} of a sequence of {len} frames"))
        })?;
        let frame = self.sequence.load(i).map_err(to_py)?;
        Ok(IcvlFrame {
            name: self.sequence.entries()[i].name.clone().unwrap_or_default(),
            frame,
        })
    }

    /// The frames' names as the labels file gives them (e.g. `test_seq_1/image_0000.png`).
    #[getter]
    fn names(&self) -> Vec<String> {
        self.sequence
            .entries()
            .iter()
            .map(|e| e.name.clone().unwrap_or_default())
            .collect()
    }

    /// Every frame's ground-truth joints, N × 16 × 3 float32 `(u, v, d)`.
    #[getter]
    fn joints_uvd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f32>> {
        let frames: Vec<_> = self
            .sequence
            .entries()
            .iter()
            .map(|e| e.joints.clone())
            .collect();
        convert::joint_frames(py, &frames, 16)
    }

    fn __repr__(&self) -> String {
        format!("IcvlSequence({} frames)", self.sequence.len())
    }
}

/// One frame of an [`IcvlSequence`]: its depth, ground-truth joints and, where the dataset has
/// them, per-pixel bone labels.
#[pyclass(module = "handpose", frozen)]
pub struct IcvlFrame {
    name: String,
    frame: LabelledFrame,
}

#[pymethods]
impl IcvlFrame {
    /// The name the labels file gives the frame.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The frame's index in the sequence.
    #[getter]
    fn index(&self) -> u64 {
        self.frame.frame.index
    }

    /// The depth, H × W `numpy.uint16` millimetres (0 = no reading).
    #[getter]
    fn depth<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u16>> {
        convert::depth_array(py, &self.frame.frame)
    }

    /// The ground-truth joints, 16 × 3 float32 `(u, v, d)`.
    #[getter]
    fn joints_uvd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        convert::points(py, &self.frame.joints)
    }

    /// The per-pixel bone labels, H × W uint8 (bones 0–16, 17 background, 255 none), or `None`
    /// where the dataset has no label images.
    #[getter]
    fn labels<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<u8>>> {
        self.frame.labels.as_ref().map(|l| {
            Array2::from_shape_vec(
                (l.height() as usize, l.width() as usize),
                l.labels().to_vec(),
            )
            .expect("a label image holds width x height labels")
            .into_pyarray(py)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "IcvlFrame({:?}, {}x{})",
            self.name,
            self.frame.frame.width(),
            self.frame.frame.height()
        )
    }
}
