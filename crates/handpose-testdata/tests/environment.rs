//! The helper under the real environment variables. They are process-global, so each case
//! runs this test binary again as a child with its own environment, instead of setting them
//! here where parallel tests would see them.

use handpose_testdata::{DATA_ENV, REQUIRE_ENV, require_data};
use std::path::Path;
use std::process::{Command, Output};

/// Marks the child process; the `child` test does nothing without it.
const CHILD_ENV: &str = "HANDPOSE_TESTDATA_CHILD";

#[test]
fn child() {
    if std::env::var_os(CHILD_ENV).is_none() {
        return;
    }
    let path = require_data!("nyu/frame.png");
    println!("found {}", path.display());
}

/// Runs `child` with `HANDPOSE_DATA=data` and, if asked, `HANDPOSE_REQUIRE_DATA=1`.
fn run_child(data: &Path, require: bool) -> Output {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args(["--exact", "child", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, "1")
        .env(DATA_ENV, data)
        .env_remove(REQUIRE_ENV);
    if require {
        cmd.env(REQUIRE_ENV, "1");
    }
    cmd.output().unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn present_data_is_handed_over() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("nyu")).unwrap();
    std::fs::write(tmp.path().join("nyu/frame.png"), b"").unwrap();
    let out = run_child(tmp.path(), true);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let want = format!("found {}", tmp.path().join("nyu/frame.png").display());
    assert!(text(&out.stdout).contains(&want), "{}", text(&out.stdout));
    assert!(!text(&out.stderr).contains("skipped"));
}

#[test]
fn a_variable_pointing_nowhere_skips_and_says_why() {
    let tmp = tempfile::tempdir().unwrap();
    let nowhere = tmp.path().join("nonexistent");
    let out = run_child(&nowhere, false);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let want = format!(
        "skipped: child needs {} (set HANDPOSE_DATA or put the data at ../shared/data)",
        nowhere.join("nyu/frame.png").display()
    );
    assert!(text(&out.stderr).contains(&want), "{}", text(&out.stderr));
    assert!(!text(&out.stdout).contains("found"));
}

#[test]
fn a_missing_file_in_present_data_skips_too() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_child(tmp.path(), false);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("skipped: child needs"),
        "{}",
        text(&out.stderr)
    );
}

#[test]
fn requiring_the_data_turns_the_skip_into_a_failure() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_child(&tmp.path().join("nonexistent"), true);
    assert!(!out.status.success());
    let all = text(&out.stdout) + &text(&out.stderr);
    assert!(
        all.contains("not skipped (HANDPOSE_REQUIRE_DATA is set): child needs"),
        "{all}"
    );
}
