//! Tracks the first OpenNI2 depth camera for 300 frames.
//!
//! ```sh
//! cargo run --release -p handpose --features openni2 --example track_openni2 -- FOREST
//! ```
//! Needs Debian's `libopenni2-dev` and `OPENNI2_REDIST64=/usr/lib/x86_64-linux-gnu`.

#[cfg(feature = "openni2")]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    use handpose::Pipeline;
    use handpose::depth::source::openni::{OpenNiCamera, devices};

    let Some(forest) = std::env::args().nth(1) else {
        eprintln!("usage: track_openni2 FOREST");
        std::process::exit(2);
    };
    for d in devices()? {
        eprintln!("found {d:?}");
    }
    let camera = OpenNiCamera::open_default()?;
    let mut pipeline = Pipeline::builder().forest_file(forest).build()?;
    for result in pipeline.run(camera).take(300) {
        let (frame, hand) = result?;
        println!(
            "frame {:5}  {:?}  fit error {:5.1} mm  scale {:.2}",
            frame.index, hand.status, hand.residual.total, hand.scale
        );
    }
    Ok(())
}

#[cfg(not(feature = "openni2"))]
fn main() {
    eprintln!("build with --features openni2 (needs libopenni2-dev)");
    std::process::exit(2);
}
