//! The Python module `handpose` (built by maturin from this crate; see `pyproject.toml`): the
//! tracker on numpy depth arrays, the dataset readers, the benchmark metrics and the synthetic
//! data, each a thin layer over the Rust library's own API, so that Python and `cargo xtask`
//! give the same answers.
//!
//! ```python
//! import handpose
//! t = handpose.Tracker(forest="hand.forest", intrinsics=(240.99, 240.96, 160.0, 120.0))
//! hand = t.track(depth)          # depth: H x W numpy.uint16, mm
//! hand.joints_mm                 # 16 x 3 float32, camera frame
//! ```

mod convert;
mod error;
mod hand;
mod readers;
mod score;
mod synthetic;
mod tracker;

use pyo3::prelude::*;

/// 3D hand pose from depth frames: a decision forest guiding a hand model (Krejov et al.,
/// FG 2015), with the ICVL / NYU / MSRA readers and benchmark metrics.
#[pymodule]
#[pyo3(name = "handpose")]
fn handpose_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("HandposeError", m.py().get_type::<error::HandposeError>())?;
    m.add(
        "ICVL_JOINTS",
        handpose::eval::joint_names(handpose::depth::Dataset::Icvl).to_vec(),
    )?;
    m.add_class::<tracker::Tracker>()?;
    m.add_class::<hand::Hand>()?;
    m.add_class::<readers::IcvlSequence>()?;
    m.add_class::<readers::IcvlFrame>()?;
    m.add_function(wrap_pyfunction!(readers::read_depth, m)?)?;
    m.add_function(wrap_pyfunction!(readers::read_joints, m)?)?;
    m.add_function(wrap_pyfunction!(score::score, m)?)?;
    m.add_function(wrap_pyfunction!(score::score_files, m)?)?;
    m.add_function(wrap_pyfunction!(synthetic::synthesize, m)?)?;
    m.add_function(wrap_pyfunction!(synthetic::train_synthetic_forest, m)?)?;
    Ok(())
}
