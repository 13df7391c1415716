//! `cargo xtask train` across workers and processes (timely-dataflow, loopback only): the
//! forest file is byte-identical for one process, two in-process workers and two processes;
//! a killed peer makes the other fail fast with a clear error; a run stopped after a level
//! and resumed from its checkpoint, and trees trained one by one then joined, give the same
//! file as one uninterrupted run. Every child is killed by its id if it outlives a deadline.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Longest any one child may run.
const DEADLINE: Duration = Duration::from_secs(60);

fn xtask() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
}

/// Runs `cmd`, which must fail, and returns what it wrote to stderr.
fn failure(cmd: &mut Command) -> String {
    let o = cmd.output().unwrap();
    assert!(!o.status.success(), "{cmd:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small synthetic dataset in the ICVL layout.
fn dataset(dir: &Path) -> PathBuf {
    let out = dir.join("data");
    let status = xtask()
        .args([
            "synth", "--seqs", "3", "--frames", "20", "--seed", "5", "--out",
        ])
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    out
}

/// `train` on the ci preset with fewer, shallower trees.
const SMALL_TRAIN: [&str; 7] = [
    "train",
    "--preset",
    "ci",
    "--trees",
    "2",
    "--max-depth",
    "8",
];

/// [`SMALL_TRAIN`] on `data` into `out`, nothing held out (the holdout's value is item 8).
fn train_args(data: &Path, out: &Path) -> Vec<String> {
    let rest = [
        "--holdout",
        "0",
        "--round-timeout",
        "30",
        "--connect-timeout",
        "30",
        "--data",
    ];
    SMALL_TRAIN
        .iter()
        .chain(&rest)
        .map(|s| s.to_string())
        .chain([
            data.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ])
        .collect()
}

/// Waits for `child` until the deadline, then kills it by its id and fails.
fn wait(mut child: Child, what: &str) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {DEADLINE:?}, killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn run(args: &[String], extra: &[&str], what: &str) -> ExitStatus {
    let child = xtask()
        .args(args)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait(child, what)
}

/// A hosts file of two loopback ports no other test of this run uses.
fn hosts(dir: &Path, slot: u16) -> PathBuf {
    let base = 21000 + (std::process::id() % 400) as u16 * 20 + slot * 2;
    let path = dir.join(format!("hosts{slot}.txt"));
    std::fs::write(&path, format!("127.0.0.1:{base}\n127.0.0.1:{}\n", base + 1)).unwrap();
    path
}

fn cluster_child(args: &[String], hosts: &Path, process: usize) -> Command {
    let mut c = xtask();
    c.args(args)
        .args([
            "--processes",
            "2",
            "--process",
            &process.to_string(),
            "--hosts",
        ])
        .arg(hosts);
    c
}

#[test]
fn one_process_two_workers_and_two_processes_write_the_same_forest() {
    let tmp = tempfile::tempdir().unwrap();
    let data = dataset(tmp.path());
    let single = tmp.path().join("single.forest");
    assert!(run(&train_args(&data, &single), &[], "single").success());

    let threads = tmp.path().join("threads.forest");
    assert!(
        run(
            &train_args(&data, &threads),
            &["--workers", "2"],
            "2 workers"
        )
        .success()
    );

    let procs = tmp.path().join("procs.forest");
    let hosts = hosts(tmp.path(), 0);
    let args = train_args(&data, &procs);
    let p1 = cluster_child(&args, &hosts, 1)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let p0 = cluster_child(&args, &hosts, 0)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    assert!(wait(p0, "process 0").success());
    assert!(wait(p1, "process 1").success());

    let a = std::fs::read(&single).unwrap();
    assert!(a.len() > 1000);
    assert!(a == std::fs::read(&threads).unwrap(), "2 workers differ");
    assert!(a == std::fs::read(&procs).unwrap(), "2 processes differ");
}

#[test]
fn a_killed_peer_makes_the_other_process_fail_with_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let data = dataset(tmp.path());
    let hosts = hosts(tmp.path(), 1);
    let mut args = train_args(&data, &tmp.path().join("never.forest"));
    // Deep enough that the run is far from done when the peer dies.
    args[6] = "12".into();
    let mut p1 = cluster_child(&args, &hosts, 1)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut p0 = cluster_child(&args, &hosts, 0)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = p0.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line.clone());
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    // Kill process 1 once process 0 has reported a level: training is under way.
    let start = Instant::now();
    loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(l) if l.contains("level  1:") => break,
            _ if start.elapsed() > DEADLINE => {
                let _ = p0.kill();
                let _ = p1.kill();
                panic!("no level reported within {DEADLINE:?}");
            }
            _ => {}
        }
    }
    p1.kill().unwrap();
    p1.wait().unwrap();
    let killed_at = Instant::now();
    let status = wait(p0, "process 0 after its peer was killed");
    let text = reader.join().unwrap();
    assert!(!status.success(), "{text}");
    assert!(text.contains("lost a peer of the cluster"), "{text}");
    assert!(
        killed_at.elapsed() < Duration::from_secs(30),
        "took {:?}",
        killed_at.elapsed()
    );
    assert!(!tmp.path().join("never.forest").exists());
}

#[test]
fn a_run_stopped_after_level_3_and_resumed_equals_an_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let data = dataset(tmp.path());
    let whole = tmp.path().join("whole.forest");
    assert!(run(&train_args(&data, &whole), &[], "uninterrupted").success());
    let want = std::fs::read(&whole).unwrap();

    for workers in [None, Some("2")] {
        let ckpt = tmp.path().join(format!("ckpt-{workers:?}"));
        let out = tmp.path().join(format!("resumed-{workers:?}.forest"));
        let mut extra = vec!["--checkpoint", ckpt.to_str().unwrap()];
        if let Some(w) = workers {
            extra.extend(["--workers", w]);
        }
        let args = train_args(&data, &out);
        let mut stop = extra.clone();
        stop.extend(["--stop-after-level", "3"]);
        assert!(run(&args, &stop, "stopped").success());
        assert!(!out.exists(), "a stopped run writes no forest");
        assert!(ckpt.join("checkpoint.bin").exists());
        let mut resume = extra.clone();
        resume.push("--resume");
        assert!(run(&args, &resume, "resumed").success());
        assert!(
            std::fs::read(&out).unwrap() == want,
            "resumed with workers {workers:?} differs"
        );
    }

    // A damaged checkpoint is an error naming the file, not a panic.
    let ckpt = tmp.path().join("ckpt-None");
    std::fs::write(ckpt.join("checkpoint.bin"), b"HPCHKPT\0garbage").unwrap();
    let err = failure(
        xtask()
            .args(train_args(&data, &tmp.path().join("x.forest")))
            .args(["--checkpoint", ckpt.to_str().unwrap(), "--resume"]),
    );
    assert!(err.contains("checkpoint.bin: corrupt checkpoint"), "{err}");
}

#[test]
fn trees_trained_one_by_one_and_joined_equal_the_forest_trained_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let data = dataset(tmp.path());
    let whole = tmp.path().join("whole.forest");
    assert!(run(&train_args(&data, &whole), &[], "whole").success());
    let mut parts = Vec::new();
    for t in ["0", "1"] {
        let out = tmp.path().join(format!("tree{t}.forest"));
        assert!(run(&train_args(&data, &out), &["--tree", t], "one tree").success());
        parts.push(out);
    }
    let joined = tmp.path().join("joined.forest");
    let status = xtask()
        .arg("forest-join")
        .args(&parts)
        .arg("--out")
        .arg(&joined)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert!(std::fs::read(&joined).unwrap() == std::fs::read(&whole).unwrap());
}

#[test]
fn a_bad_hosts_file_is_an_error_naming_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let hosts = tmp.path().join("hosts.txt");
    std::fs::write(&hosts, "127.0.0.1:2101\nnot-a-host-line\n").unwrap();
    let err = failure(
        xtask()
            .args(train_args(tmp.path(), &tmp.path().join("x.forest")))
            .args(["--processes", "2", "--process", "0", "--hosts"])
            .arg(&hosts),
    );
    assert!(err.contains("hosts.txt:2:"), "{err}");
}

#[test]
fn shards_written_then_read_train_the_forest_of_the_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let data = dataset(tmp.path());
    // The folders with one sequence of three held out, as `shard` holds it out.
    let mut args = train_args(&data, &tmp.path().join("folders.forest"));
    args[8] = "0.34".into();
    assert!(run(&args, &[], "from folders").success());

    let shards = tmp.path().join("shards");
    let status = xtask()
        .args(["shard", "--shards", "2", "--holdout", "0.34", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&shards)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let manifest = std::fs::read_to_string(shards.join("manifest.json")).unwrap();
    assert!(manifest.contains("\"frames\": 40"), "{manifest}");
    assert!(manifest.contains("sha256"), "{manifest}");

    let want = std::fs::read(tmp.path().join("folders.forest")).unwrap();
    for workers in [None, Some("2")] {
        let out = tmp.path().join(format!("shards-{workers:?}.forest"));
        let mut c = xtask();
        c.args(SMALL_TRAIN)
            .arg("--manifest")
            .arg(shards.join("manifest.json"))
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        if let Some(w) = workers {
            c.args(["--workers", w]);
        }
        assert!(wait(c.spawn().unwrap(), "from shards").success());
        assert!(
            std::fs::read(&out).unwrap() == want,
            "from shards with workers {workers:?} differs"
        );
    }
}
