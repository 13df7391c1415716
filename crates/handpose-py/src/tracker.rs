//! `handpose.Tracker`: a [`Pipeline`] (forest, hand model, tracker state) fed with numpy depth.

use crate::convert;
use crate::error::to_py;
use crate::hand::Hand;
use handpose::Pipeline;
use handpose::depth::Intrinsics;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Tracks one hand through a stream of depth frames: segmentation, voxels, forest labels and
/// the model fit, with the state (the previous pose, the hand-size estimate) carried from one
/// `track` call to the next.
///
/// `forest`: a `.forest` file (`cargo xtask train`, `cargo xtask demo` or
/// `handpose.train_synthetic_forest`). `intrinsics`: `(fx, fy, cx, cy)` in pixels, or a
/// dataset's name (`"icvl"`, `"nyu"`, `"msra"`); y down unless `y_up`. `method`: `"refined"`
/// (the default and best measured), `"combined"` (the paper's), `"forest-only"` or
/// `"model-only"`. `model`: a hand model file (the mean hand if not given). `hand_scale`: the
/// user's hand size relative to the model, where the online estimate starts.
#[pyclass(module = "handpose")]
pub struct Tracker {
    pipeline: Pipeline,
    intrinsics: Intrinsics,
    frames: u64,
}

#[pymethods]
impl Tracker {
    #[new]
    #[pyo3(signature = (forest, intrinsics, *, method = "refined", model = None, hand_scale = None, y_up = false))]
    fn new(
        forest: PathBuf,
        intrinsics: &Bound<'_, PyAny>,
        method: &str,
        model: Option<PathBuf>,
        hand_scale: Option<f32>,
        y_up: bool,
    ) -> PyResult<Self> {
        let intrinsics = convert::intrinsics(intrinsics, y_up)?;
        let mut builder = Pipeline::builder()
            .forest_file(&forest)
            .method(convert::method(method)?);
        if let Some(m) = model {
            builder = builder.model_file(m);
        }
        if let Some(s) = hand_scale {
            builder = builder.hand_scale(s);
        }
        Ok(Tracker {
            pipeline: builder.build().map_err(to_py)?,
            intrinsics,
            frames: 0,
        })
    }

    /// Tracks one frame: `depth` is an H × W `numpy.uint16` array of millimetres (0 = no
    /// reading). Frames are numbered in call order and timed at 30 fps unless `timestamp_us`
    /// is given. A frame without a hand is no error: the result's status says so.
    #[pyo3(signature = (depth, *, timestamp_us = None))]
    fn track(
        &mut self,
        py: Python<'_>,
        depth: &Bound<'_, PyAny>,
        timestamp_us: Option<u64>,
    ) -> PyResult<Hand> {
        let index = self.frames;
        let timestamp = timestamp_us.unwrap_or(index * 1_000_000 / 30);
        let frame = convert::depth_frame(depth, self.intrinsics)?.with_time(index, timestamp);
        // Other Python threads run while the frame is tracked.
        let pipeline = &mut self.pipeline;
        let hand = py.detach(|| pipeline.track(&frame)).map_err(to_py)?;
        self.frames += 1;
        let tracker = self.pipeline.tracker();
        Ok(Hand::new(
            &frame,
            hand,
            tracker.last_labels(),
            tracker.last_points(),
        ))
    }

    /// Forgets the track and the hand: the next frame starts afresh (a new user, a cut).
    fn reset(&mut self) {
        self.pipeline.reset();
    }

    /// The camera: `(fx, fy, cx, cy)` in pixels.
    #[getter]
    fn intrinsics(&self) -> (f32, f32, f32, f32) {
        convert::intrinsics_tuple(&self.intrinsics)
    }

    /// The current hand-size estimate (1 = the model's size).
    #[getter]
    fn scale(&self) -> f32 {
        self.pipeline.tracker().scale()
    }
}
