//! "No allocation per frame once warm": a counting allocator watches this thread while the
//! extractor runs on frames it has seen the size of.

mod common;

use common::{frames, scene};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_voxel::{ExtractorParams, HandExtractor, Hint};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // `const` thread-locals need no allocation of their own.
    static WATCHING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: every call goes on unchanged to `System`, which keeps `GlobalAlloc`'s contract; the
// counting around it neither allocates nor unwinds (an atomic add, and a `const` thread-local
// with no destructor, which stays readable even while a thread is torn down).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if WATCHING.with(|w| w.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: our caller's guarantee for `alloc` (a layout of non-zero size) is `System`'s.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by this allocator with `layout`, so by `System` (every
        // allocation here is `System`'s).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if WATCHING.with(|w| w.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: as for `dealloc`, and our caller guarantees `new_size` fits `realloc`'s terms.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn watched<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    WATCHING.with(|w| w.set(true));
    let out = f();
    WATCHING.with(|w| w.set(false));
    (out, ALLOCATIONS.load(Ordering::Relaxed) - before)
}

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
