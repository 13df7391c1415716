//! Where the real data is, looked up at run time, for the tests and the xtask's defaults; and
//! the bad-input tests' shared check ([`bad_input::report`]); the no-allocation tests' counting
//! allocator ([`alloc_count`]).
//!
//! The real data sets (ICVL, NYU, BigHand, the SR305 recordings, Intel's hand model, an `.oni`
//! recording; `SOURCES.md` in the data folder lists them) are not in the repository. They are
//! looked for, in this order:
//!
//! 1. [`DATA_ENV`] (`HANDPOSE_DATA`), if set and not empty; a relative path is taken from the
//!    current directory. A folder that does not exist then means *no data*: the search never
//!    falls back to the next place, so `HANDPOSE_DATA=/nonexistent cargo test` tries what a
//!    clone without the data does.
//! 2. `shared/data` beside the checkout (`<workspace root>/../shared/data`). The workspace root
//!    is the nearest folder above the current directory, else above the running executable,
//!    whose `Cargo.toml` has a `[workspace]` table; so tests (run in their crate's folder) and
//!    `cargo xtask` (run wherever the user is, built into `target/`) both find it.
//!
//! Nothing is fixed at compile time: a binary built on one machine carries no path of it.
//!
//! A test that needs the data starts with [`require_data!`]: without the data it prints why it
//! skipped and returns; with [`REQUIRE_ENV`] (`HANDPOSE_REQUIRE_DATA=1`, which `.ci/run` sets)
//! it fails instead, so CI can never skip it.
//!
//! ```no_run
//! #[test]
//! fn the_nyu_frame_decodes() {
//!     let nyu = handpose_testdata::require_data!("nyu/frames");
//!     let _frame = nyu.join("depth_1_0000001.png");
//! }
//! ```

pub mod alloc_count;
pub mod bad_input;
mod locate;
mod require;

pub use locate::{DATA_ENV, data_dir, default_data_dir};
pub use require::{REQUIRE_ENV, require};

/// `path` if the data holds `relative`, else returns from the enclosing function (a test
/// returning `()`) after [`require`] has said why; with `HANDPOSE_REQUIRE_DATA=1`, a failure.
#[macro_export]
macro_rules! require_data {
    ($relative:expr) => {
        match $crate::require($relative) {
            ::core::option::Option::Some(path) => path,
            ::core::option::Option::None => return,
        }
    };
}
