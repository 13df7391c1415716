//! A test's access to one piece of the data: the path, or a printed skip (a failure in CI).

use crate::locate::lookup_here;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The environment variable that turns a skip into a failure: set to anything but empty or
/// `0` (`.ci/run` sets `1`), a test whose data is missing panics instead of returning.
pub const REQUIRE_ENV: &str = "HANDPOSE_REQUIRE_DATA";

/// The path of `relative` inside the data folder, if it exists there.
///
/// Otherwise prints `skipped: <test> needs <path> (set HANDPOSE_DATA or put the data at
/// ../shared/data)` to stderr and returns `None`; `<test>` is the running test's name (the
/// caller's source line outside a test harness) and `<path>` where the file was looked for.
///
/// # Panics
///
/// With `HANDPOSE_REQUIRE_DATA` set, instead of returning `None`, with the same explanation.
#[track_caller]
pub fn require(relative: impl AsRef<Path>) -> Option<PathBuf> {
    let found = lookup_here();
    let path = found.path.join(relative.as_ref());
    if found.exists && path.exists() {
        return Some(path);
    }
    let why = format!(
        "{} needs {} (set {} or put the data at ../shared/data)",
        test_name(),
        path.display(),
        crate::DATA_ENV
    );
    if required(std::env::var_os(REQUIRE_ENV).as_deref()) {
        panic!("not skipped ({REQUIRE_ENV} is set): {why}");
    }
    // Straight to the stream rather than `eprintln!`, which the test harness captures and
    // shows only for failing tests: a skip has to be visible in a passing run.
    let _ = writeln!(std::io::stderr().lock(), "skipped: {why}");
    None
}

/// Whether the variable's value asks for the data to be there.
fn required(value: Option<&std::ffi::OsStr>) -> bool {
    value.is_some_and(|v| !v.is_empty() && v != "0")
}

/// libtest runs each test on a thread named after it; elsewhere the caller's line says more.
#[track_caller]
fn test_name() -> String {
    match std::thread::current().name() {
        Some(name) if name != "main" => name.to_owned(),
        _ => std::panic::Location::caller().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::OsStr;

    #[test]
    fn only_an_empty_or_zero_value_allows_skipping() {
        assert!(!required(None));
        assert!(!required(Some(OsStr::new(""))));
        assert!(!required(Some(OsStr::new("0"))));
        assert!(required(Some(OsStr::new("1"))));
        assert!(required(Some(OsStr::new("yes"))));
    }

    #[test]
    fn a_test_is_named_by_its_thread() {
        assert_eq!(test_name(), "require::tests::a_test_is_named_by_its_thread");
        let elsewhere = std::thread::Builder::new()
            .spawn(|| test_name())
            .unwrap()
            .join()
            .unwrap();
        assert!(elsewhere.contains("require.rs"), "{elsewhere}");
    }
}
