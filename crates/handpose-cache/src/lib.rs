//! handpose's default forest: a forest that is there without asking for one.
//!
//! A [`Recipe`] says what a forest is trained on (synthetic frames from `handpose-synth`, the
//! forest's parameters); [`Recipe::default_forest`] is the default one, `cargo xtask demo`'s,
//! on which the project's figures were measured. A [`ForestCache`] keeps trained forests in the
//! user's cache folder (`$HANDPOSE_CACHE`, else on Linux `$XDG_CACHE_HOME/handpose` or
//! `~/.cache/handpose`), each under a key ([`Recipe::key`]) that hashes the recipe together with
//! the versions of the trainer ([`handpose_forest::TRAINER_VERSION`]), the generator
//! ([`handpose_synth::GENERATOR_VERSION`]), this crate's training set
//! ([`TRAINING_SET_VERSION`]) and the crates, so that new code trains anew instead of reusing a
//! forest it would not train. Beside each forest a JSON [`Record`] says what it was trained on,
//! when, how long it took, and the hash of its bytes, by which a damaged file is noticed.
//! [`DefaultForest`] puts it together: the first use trains (minutes, with a notice and progress
//! on stderr), later uses load.
//!
//! ```no_run
//! # fn main() -> handpose_cache::Result<()> {
//! use handpose_cache::{DefaultForest, Training};
//! // Trains on first use, then loads from the cache.
//! let forest = DefaultForest::new().get()?.forest;
//! // Never trains: a typed error if it is not cached yet.
//! let cached = DefaultForest::new().training(Training::Never).get();
//! # Ok(()) }
//! ```
//!
//! The files: `<cache>/forests/<name>-<key>.forest`, `.json` (the record), `.lock` (held while
//! one process looks the entry up or trains it, so that a second one waits rather than training
//! the same forest beside it). Writes go to a temporary file renamed over the target, so a
//! training killed half-way leaves no half forest.

mod cache;
mod default;
mod error;
pub mod recipe;
pub mod record;
mod report;
pub mod synthetic;

pub use cache::{Cached, Entry, EntryPaths, ForestCache, Status, Training};
pub use default::DefaultForest;
pub use error::{Error, Result};
pub use recipe::{Recipe, TRAINING_SET_VERSION, Trained, Versions};
pub use record::Record;
pub use report::{Event, StderrReport, human_duration};

/// The environment variable that moves the user's cache ([`ForestCache::user`]) elsewhere.
pub const CACHE_ENV: &str = "HANDPOSE_CACHE";
