//! Trains a small forest on synthetic frames and saves it.
//!
//! ```sh
//! cargo run --release -p handpose-experiment --example train_synthetic -- OUT.forest
//! ```
//! The `ci` experiment's settings (8 sequences of 40 rendered frames, the `ci` forest preset):
//! seconds in release. For real work use `cargo xtask synth` and `cargo xtask train`.

use handpose_experiment::{ExperimentSpec, train_synthetic_forest};
use handpose_forest::TrainProgress;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(out) = std::env::args().nth(1) else {
        eprintln!("usage: train_synthetic OUT.forest");
        std::process::exit(2);
    };
    let spec = ExperimentSpec::ci();
    // One line per tree level on stderr.
    let progress = |e: TrainProgress| {
        if let TrainProgress::LevelFinished(level) = e {
            eprintln!("{level}");
        }
    };
    let forest = train_synthetic_forest(
        &spec.forest.clone().check()?,
        &spec.train_config()?,
        &progress,
    )?;
    forest.save(&out)?;
    println!(
        "{} nodes, {} classes, written to {out}",
        forest.num_nodes(),
        forest.num_classes()
    );
    Ok(())
}
