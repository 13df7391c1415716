//! `cargo xtask fuzz`: the parsers' fuzz targets (`crates/handpose-fuzz`) under AFL++
//! (`fuzz/`, built with `cargo afl`; install it once with `cargo install cargo-afl`).
//!
//! `seeds` writes the seed corpora into `fuzz/corpus/TARGET/`; `build` builds the AFL++
//! binaries; `run` fuzzes targets one after another (each for `--seconds`, or until
//! `--execs`), at `nice -n 15`, resuming where an earlier run into the same `--out` stopped;
//! `stats` prints the table of `docs/reliability.md` from the fuzzers' `fuzzer_stats`; `cmin`
//! minimises a run's queue into the committed corpus.

use anyhow::{Context, Result, bail};
use handpose_fuzz::{TARGETS, generated_seeds, shared_seeds};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Arguments of `fuzz`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub action: Action,
}

/// What `fuzz` does.
#[derive(clap::Subcommand)]
pub enum Action {
    /// Write each target's seeds into fuzz/corpus/TARGET/ (generated, and cut from the data).
    Seeds {
        /// The data folder (default: HANDPOSE_DATA, else ../shared/data); missing is no error.
        #[arg(long)]
        data: Option<PathBuf>,
    },
    /// Build the AFL++ binaries (`cargo afl build --release` in fuzz/).
    Build,
    /// Fuzz targets one after another (all without names), each for --seconds.
    Run {
        /// Targets (default: all).
        targets: Vec<String>,
        /// Seconds of fuzzing per target.
        #[arg(long, default_value_t = 60)]
        seconds: u64,
        /// Stop a target once it has done this many executions (AFL_EXIT_ON_TIME aside).
        #[arg(long)]
        execs: Option<u64>,
        /// Where the fuzzers' output goes: OUT/TARGET/default/{queue,crashes,fuzzer_stats}.
        #[arg(long, default_value = "target/fuzz")]
        out: PathBuf,
    },
    /// Print each target's executions, coverage and crashes from OUT/TARGET/default/fuzzer_stats.
    Stats {
        /// The fuzzers' output folder.
        #[arg(long, default_value = "target/fuzz")]
        out: PathBuf,
    },
    /// Minimise a target's queue (afl-cmin) into fuzz/corpus/TARGET/, replacing it.
    Cmin {
        /// The target.
        target: String,
        /// The fuzzers' output folder.
        #[arg(long, default_value = "target/fuzz")]
        out: PathBuf,
    },
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn check_target(name: &str) -> Result<()> {
    if handpose_fuzz::target(name).is_none() {
        let names: Vec<&str> = TARGETS.iter().map(|t| t.name).collect();
        bail!("no fuzz target {name:?}; the targets: {}", names.join(", "));
    }
    Ok(())
}

fn status(mut c: Command, what: &str) -> Result<()> {
    let s = c.status().with_context(|| format!("cannot run {what}"))?;
    if !s.success() {
        bail!("{what} failed ({s})");
    }
    Ok(())
}

fn binary(target: &str) -> PathBuf {
    root().join("fuzz/target/release").join(target)
}

/// `key : value` lines of an AFL++ `fuzzer_stats` file.
fn stats_of(path: &Path) -> Option<Vec<(String, String)>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(
        text.lines()
            .filter_map(|l| l.split_once(':'))
            .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
            .collect(),
    )
}

fn get<'a>(stats: &'a [(String, String)], key: &str) -> &'a str {
    stats
        .iter()
        .find(|(k, _)| k == key)
        .map_or("?", |(_, v)| v.as_str())
}

/// Runs `fuzz`.
pub fn run(args: Args) -> Result<()> {
    let root = root();
    match args.action {
        Action::Seeds { data } => {
            let data = data.or_else(handpose_testdata::data_dir);
            for t in TARGETS {
                let dir = root.join("fuzz/corpus").join(t.name);
                std::fs::create_dir_all(&dir)?;
                let mut seeds = generated_seeds(t.name);
                if let Some(d) = &data {
                    seeds.extend(shared_seeds(t.name, d));
                }
                for (name, bytes) in &seeds {
                    std::fs::write(dir.join(format!("seed_{name}")), bytes)?;
                }
                println!("{}: {} seeds in {}", t.name, seeds.len(), dir.display());
            }
            Ok(())
        }
        Action::Build => {
            let mut c = Command::new("cargo");
            c.args(["afl", "build", "--release"])
                .current_dir(root.join("fuzz"));
            status(
                c,
                "cargo afl build (install it with `cargo install cargo-afl`)",
            )
        }
        Action::Run {
            targets,
            seconds,
            execs,
            out,
        } => {
            let targets: Vec<String> = if targets.is_empty() {
                TARGETS.iter().map(|t| t.name.to_owned()).collect()
            } else {
                targets
            };
            for t in &targets {
                check_target(t)?;
                if !binary(t).exists() {
                    bail!(
                        "{} is not built: run `cargo xtask fuzz build`",
                        binary(t).display()
                    );
                }
            }
            let out = root.join(out);
            // AFL++ creates its own output folder but not the folders above it (a fresh
            // clone has no target/fuzz).
            std::fs::create_dir_all(&out)?;
            for t in &targets {
                let dir = out.join(t);
                // An earlier run's output is resumed (`-i -`), not started again.
                let input = if dir.join("default/fuzzer_stats").exists() {
                    "-".to_owned()
                } else {
                    root.join("fuzz/corpus").join(t).display().to_string()
                };
                let mut c = Command::new("nice");
                c.args(["-n", "15", "cargo", "afl", "fuzz", "-i", &input, "-o"])
                    .arg(&dir)
                    .args(["-V", &seconds.to_string()]);
                if let Some(n) = execs {
                    c.args(["-E", &n.to_string()]);
                }
                c.arg("--").arg(binary(t));
                c.env("AFL_NO_UI", "1")
                    .env("AFL_SKIP_CPUFREQ", "1")
                    .env("AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES", "1")
                    .env("AFL_AUTORESUME", "1");
                println!("fuzzing {t} for {seconds} s into {}", dir.display());
                status(c, &format!("cargo afl fuzz {t}"))?;
            }
            print_stats(&out)
        }
        Action::Stats { out } => print_stats(&root.join(out)),
        Action::Cmin { target, out } => {
            check_target(&target)?;
            let queue = root.join(&out).join(&target).join("default/queue");
            let corpus = root.join("fuzz/corpus").join(&target);
            let tmp = root.join(&out).join(format!("{target}.cmin"));
            let _ = std::fs::remove_dir_all(&tmp);
            // afl-cmin.bash: `cargo afl cmin` runs AFL++ 4.40c's Python afl-cmin, which finds no
            // coverage in these binaries ("0 unique tuples") and would empty the corpus.
            let bin = afl_bin_dir()?;
            let log = root.join(&out).join(format!("{target}.cmin.log"));
            let mut c = Command::new(bin.join("afl-cmin.bash"));
            c.arg("-i")
                .arg(&queue)
                .arg("-o")
                .arg(&tmp)
                .arg("--")
                .arg(binary(&target))
                .env("AFL_PATH", &bin)
                .stdout(std::fs::File::create(&log)?);
            status(c, "afl-cmin.bash")?;
            let kept = std::fs::read_dir(&tmp)?.count();
            if kept == 0 {
                bail!(
                    "afl-cmin kept no input of {} (see {})",
                    queue.display(),
                    log.display()
                );
            }
            std::fs::remove_dir_all(&corpus).ok();
            std::fs::rename(&tmp, &corpus)?;
            println!("{target}: {kept} inputs kept in {}", corpus.display());
            Ok(())
        }
    }
}

/// Where `cargo afl` built AFL++'s tools: `~/.local/share/afl.rs/RUSTC/AFL_RS/afl/bin`.
fn afl_bin_dir() -> Result<PathBuf> {
    let data = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .context("neither XDG_DATA_HOME nor HOME is set")?;
    let base = data.join("afl.rs");
    for rustc in std::fs::read_dir(&base).into_iter().flatten().flatten() {
        for afl in std::fs::read_dir(rustc.path())
            .into_iter()
            .flatten()
            .flatten()
        {
            let bin = afl.path().join("afl/bin");
            if bin.join("afl-cmin.bash").exists() {
                return Ok(bin);
            }
        }
    }
    bail!(
        "no AFL++ build under {} (install it with `cargo install cargo-afl`)",
        base.display()
    )
}

fn print_stats(out: &Path) -> Result<()> {
    println!(
        "| target | executions | time (s) | exec/s | edges (of map) | corpus | crashes | hangs |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for t in TARGETS {
        let Some(s) = stats_of(&out.join(t.name).join("default/fuzzer_stats")) else {
            continue;
        };
        let time = get(&s, "run_time");
        println!(
            "| {} | {} | {} | {} | {} ({}) | {} | {} | {} |",
            t.name,
            get(&s, "execs_done"),
            time,
            get(&s, "execs_per_sec"),
            get(&s, "edges_found"),
            get(&s, "total_edges"),
            get(&s, "corpus_count"),
            get(&s, "saved_crashes"),
            get(&s, "saved_hangs"),
        );
    }
    Ok(())
}
