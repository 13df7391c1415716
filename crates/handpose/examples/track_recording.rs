//! Tracks a recorded sequence and prints one line per frame.
//!
//! ```sh
//! cargo run --release -p handpose --example track_recording -- FOREST DIR
//! ```
//! `DIR` is a recording made by `cargo xtask track --record DIR` (or [`Recorder`]), or any folder
//! of 16-bit PNG depth frames in millimetres (ICVL intrinsics are assumed for a bare folder).
//!
//! [`Recorder`]: handpose::depth::Recorder

use handpose::Pipeline;
use handpose::depth::{DepthSource, FrameFiles, Intrinsics, Recording};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (Some(forest), Some(dir)) = (args.next(), args.next()) else {
        eprintln!("usage: track_recording FOREST DIR");
        std::process::exit(2);
    };
    let dir = Path::new(&dir);
    let source: Box<dyn DepthSource> = if Recording::is_recording(dir) {
        Box::new(Recording::open(dir)?)
    } else {
        Box::new(FrameFiles::folder(dir, Intrinsics::ICVL)?)
    };
    let mut pipeline = Pipeline::builder().forest_file(forest).build()?;
    for result in pipeline.run(source) {
        let (frame, hand) = result?;
        let palm = hand.joints[0];
        println!(
            "frame {:5}  {:?}  palm ({:7.1}, {:7.1}, {:7.1}) mm  fit error {:5.1} mm  {:.2} ms",
            frame.index,
            hand.status,
            palm.x,
            palm.y,
            palm.z,
            hand.residual.total,
            hand.timings.total().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
