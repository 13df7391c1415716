//! Synthetic data from Python: `handpose.synthesize` writes a labelled dataset in the ICVL
//! layout, `handpose.train_synthetic_forest` trains the forest the CI regression or the demo
//! trains, so that a forest and frames to track are there without a camera or a download.

use crate::error::to_py;
use handpose::synth::dataset::{SceneParams, SynthParams, write_dataset};
use handpose::synth::sensor::SensorParams;
use handpose_experiment::{ExperimentSpec, icvl_like_poses};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Renders a synthetic labelled dataset into `out` (created) in the ICVL layout:
/// `<seq>.txt` (the labels file `handpose.IcvlSequence` opens), `Depth/<seq>/image_NNNN.png`,
/// `Labels/<seq>/image_NNNN.png` and `manifest.json`; 320 × 240 frames with ICVL's
/// intrinsics, each sequence a new hand shape. The same seed writes the same bytes.
/// `icvl_poses`: the palm towards the camera within 30° (ICVL's test poses); `noise` and
/// `background`: the sensor's effects and a wall or table behind the hand. Returns the labels
/// files, one per sequence.
#[pyfunction]
#[pyo3(signature = (out, *, sequences = 1, frames = 30, seed = 0, icvl_poses = true, noise = true, background = true))]
// One parameter per Python keyword argument.
#[allow(clippy::too_many_arguments)]
pub fn synthesize(
    py: Python<'_>,
    out: PathBuf,
    sequences: usize,
    frames: usize,
    seed: u64,
    icvl_poses: bool,
    noise: bool,
    background: bool,
) -> PyResult<Vec<PathBuf>> {
    let mut params = SynthParams::icvl(seed, sequences, frames);
    if icvl_poses {
        params.pose = icvl_like_poses();
    }
    if !noise {
        params.sensor = SensorParams::clean();
    }
    if !background {
        params.scene = SceneParams::empty();
    }
    let config = params.check().map_err(to_py)?;
    let manifest = py
        .detach(|| write_dataset(&out, &config, &|| {}))
        .map_err(to_py)?;
    Ok(manifest
        .sequences
        .iter()
        .map(|s| out.join(format!("{}.txt", s.name)))
        .collect())
}

/// Trains a forest on the synthetic training set of an experiment and saves it to `out`:
/// `preset="ci"`, the CI regression's (24 × 40 frames, two trees of depth 12: seconds to a
/// minute on two cores), or `"demo"`, `cargo xtask demo`'s (200 × 30 frames, three trees of
/// depth 18: minutes). Deterministic: the same preset gives the same forest.
#[pyfunction]
#[pyo3(signature = (out, *, preset = "ci"))]
pub fn train_synthetic_forest(py: Python<'_>, out: PathBuf, preset: &str) -> PyResult<PathBuf> {
    let spec = match preset {
        "ci" => ExperimentSpec::ci(),
        "demo" => ExperimentSpec::demo(),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown forest preset {other:?}: expected ci or demo"
            )));
        }
    };
    py.detach(|| -> handpose_experiment::Result<()> {
        spec.train_forest()?.save(&out)?;
        Ok(())
    })
    .map_err(to_py)?;
    Ok(out)
}
