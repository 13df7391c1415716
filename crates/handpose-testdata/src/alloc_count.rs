//! "No allocation per frame once warm", as a test checks it: an allocator that counts the
//! allocations of the thread watching, and [`watched`] around the code under test.
//!
//! A `#[global_allocator]` must be declared in the test binary itself, so each test declares
//! one of these:
//!
//! ```no_run
//! #[global_allocator]
//! static GLOBAL: handpose_testdata::alloc_count::Counting = handpose_testdata::alloc_count::Counting;
//!
//! let (_, allocations) = handpose_testdata::alloc_count::watched(|| {
//!     // the warm loop
//! });
//! assert_eq!(allocations, 0);
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts the allocations and reallocations made while [`watched`] runs, on its thread only
/// (other test threads allocate as they like).
pub struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // `const` thread-locals need no allocation of their own.
    static WATCHING: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if WATCHING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every call goes on unchanged to `System`, which keeps `GlobalAlloc`'s contract; the
// counting around it neither allocates nor unwinds (an atomic add, and a `const` thread-local
// with no destructor, which stays readable even while a thread is torn down).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: our caller's guarantee for `alloc` (a layout of non-zero size) is `System`'s.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by this allocator with `layout`, so by `System` (every
        // allocation here is `System`'s).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: as for `dealloc`, and our caller guarantees `new_size` fits `realloc`'s terms.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Runs `f` and returns its result with the number of allocations it made on this thread
/// (0 unless the binary's global allocator is [`Counting`]).
pub fn watched<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    WATCHING.with(|w| w.set(true));
    let out = f();
    WATCHING.with(|w| w.set(false));
    (out, ALLOCATIONS.load(Ordering::Relaxed) - before)
}
