//! Runs the stage N times on the hand-made 320×240 scene with a wall, for profilers that count
//! CPU time or instructions rather than wall time (the bench machine is shared):
//!
//! `perf stat -e task-clock target/release/examples/extract_loop 2001` minus the same with `1`,
//! divided by 2,000; or `valgrind --tool=callgrind` the same way.

#[path = "../tests/common/scene.rs"]
mod scene;

use handpose_voxel::{ExtractorParams, HandExtractor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = match std::env::args().nth(1) {
        Some(a) => a.parse()?,
        None => 1000,
    };
    let frame = scene::icvl_with_wall(7).depth;
    let mut ex = HandExtractor::new(ExtractorParams::qvga().check()?);
    let mut voxels = 0;
    for _ in 0..n {
        let hand = ex.extract(std::hint::black_box(&frame), None, None)?;
        voxels += hand.map_or(0, |h| h.points.len());
    }
    println!("{n} frames, {voxels} voxels in all");
    Ok(())
}
