//! "No allocation per frame once warm": a counting allocator watches this thread while the
//! extractor runs on frames it has seen the size of.

mod common;

use common::{frames, scene};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_testdata::alloc_count::{Counting, watched};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn warm_extractor_does_not_allocate() {
    let qvga: Vec<DepthFrame> = (0..4).map(|s| scene::icvl_with_wall(s).depth).collect();
    let empty = DepthFrame::empty(320, 240, Intrinsics::ICVL);
    let mut ex = HandExtractor::new(ExtractorParams::qvga().check().unwrap());
    // Warm up on every frame once: buffers grow to the largest hand.
    for f in qvga.iter().chain([&empty]) {
        ex.extract(f, None, None).unwrap();
    }
    let (found, n) = watched(|| {
        let mut found = 0;
        for _ in 0..3 {
            for f in qvga.iter().chain([&empty]) {
                if let Some(h) = ex.extract(f, None, None).unwrap() {
                    found += 1;
                    let c = h.centre;
                    ex.extract(f, Some(Hint::Previous(c)), None).unwrap();
                }
            }
        }
        found
    });
    assert_eq!(found, 12);
    assert_eq!(n, 0, "{n} allocations in 27 warm QVGA calls");

    handpose_testdata::require_data!("nyu");
    handpose_testdata::require_data!("hands2017");
    let vga = [frames::nyu(), frames::bighand()];
    let mut ex = HandExtractor::new(ExtractorParams::vga().check().unwrap());
    for f in &vga {
        ex.extract(f, None, None).unwrap();
    }
    let (_, n) = watched(|| {
        for f in vga.iter().chain(&vga) {
            assert!(ex.extract(f, None, None).unwrap().is_some());
        }
    });
    assert_eq!(n, 0, "{n} allocations in 4 warm VGA calls");
}
