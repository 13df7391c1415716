//! `cargo xtask demo`: the whole method on a fresh machine in a few minutes. Renders a held-out
//! test sequence, gets the forest from the forest cache (the default forest, which `track`
//! uses too, or with --quick the CI's small one; trained there on first use), tracks the test
//! sequence with the combined method and both baselines, and writes a report with figures,
//! plots, overlays and the predictions in the benchmark's format.

use anyhow::{Context, Result};
use handpose::cache::{ForestCache, StderrReport, Training};
use handpose::depth::Dataset;
use handpose::depth::labels::write_joint_file;
use handpose::eval::joint_names;
use handpose::eval::plot::{Series, frame_errors, joint_error_bars, success_curves};
use handpose::synth::dataset::write_dataset;
use handpose::track::Method;
use handpose_experiment::overlay::Overlay;
use handpose_experiment::{
    ExperimentSpec, MethodRun, TrackerSetup, run_method, synthetic_sequences, synthetic_truth,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Where the demo keeps its test data and its report (the forest is in the forest cache,
    /// `cargo xtask forests`).
    #[arg(long, default_value = "target/handpose-demo")]
    pub dir: PathBuf,
    /// The small CI experiment (well under a minute) instead of the demo's (a few minutes).
    #[arg(long)]
    pub quick: bool,
    /// Train the forest again even if it is cached.
    #[arg(long)]
    pub retrain: bool,
    /// Write an overlay for every Nth test frame.
    #[arg(long, default_value_t = 10)]
    pub overlay_every: usize,
}

/// A short stable name for the experiment's settings, which names the folder of its held-out
/// test sequences: a hash of what the data and the forest are made from (both synthetic sets'
/// parameters and the forest's), as the files record them.
fn settings_key(spec: &ExperimentSpec) -> Result<String> {
    let settings = serde_json::json!({
        "train": spec.train_config()?.params(),
        "test": spec.test_config()?.params(),
        "forest": spec.forest,
    });
    let h = handpose::depth::seed::hash_bytes(&serde_json::to_vec(&settings)?);
    Ok(format!("{h:016x}"))
}

/// Runs `demo`.
pub fn run(args: Args) -> Result<()> {
    let started = Instant::now();
    let spec = if args.quick {
        ExperimentSpec::ci()
    } else {
        ExperimentSpec::demo()
    };
    let key = settings_key(&spec)?;
    let dir = &args.dir;
    let report = dir.join("report");
    std::fs::create_dir_all(report.join("overlays"))
        .with_context(|| format!("creating {}", report.display()))?;

    // The held-out sequence, also on disk in the ICVL layout so that `track` and `eval` can
    // replay it.
    let test_cfg = spec.test_config()?;
    let test_dir = dir.join(format!("test-{key}"));
    if !test_dir.join("manifest.json").is_file() {
        eprintln!(
            "writing the held-out test sequence to {}",
            test_dir.display()
        );
        write_dataset(&test_dir, &test_cfg, &|| {})?;
    }
    let sequences = synthetic_sequences(&test_cfg)?;
    let total_frames: usize = sequences.iter().map(Vec::len).sum();

    // The forest: the default one (the CI's with --quick), from the forest cache, where `track`
    // finds it too.
    let recipe = crate::forests::RecipeArg::from_quick(args.quick).recipe();
    let training = if args.retrain {
        Training::Always
    } else {
        Training::IfMissing
    };
    let progress = StderrReport::default();
    let cached = ForestCache::user()?.get(&recipe, training, &|e| progress.report(e))?;
    let forest_path = cached.path;
    let trained_s = cached.trained.then_some(cached.record.training_seconds);
    let forest = cached.forest;
    let setup = TrackerSetup::new(forest);
    let k = test_cfg.params().intrinsics;
    let truth = synthetic_truth(&sequences, &k);
    let mut runs: Vec<MethodRun> = Vec::new();
    // Overlays of the paper's method and the refinement, every Nth frame of each sequence: the
    // same frames side by side.
    let mut overlay = Overlay::new();
    let mut overlays = Vec::new();
    for method in Method::ALL {
        eprintln!(
            "tracking {total_frames} frames with the {} method",
            method.name()
        );
        let (mut s, mut i) = (0, 0);
        let mut draw = |f: &&handpose::synth::dataset::SynthFrame,
                        hand: &handpose::track::TrackedHand,
                        tracker: &handpose::track::Tracker|
         -> handpose_experiment::Result<()> {
            let drawn = matches!(method, Method::Combined | Method::Refined);
            if drawn && i % args.overlay_every.max(1) == 0 {
                let p = report
                    .join("overlays")
                    .join(format!("synth_{s:03}_{i:04}-{}.png", method.name()));
                overlay.draw(&f.depth, hand, tracker)?.save(&p)?;
                overlays.push(p);
            }
            i += 1;
            if i == sequences[s].len() {
                (s, i) = (s + 1, 0);
            }
            Ok(())
        };
        runs.push(run_method(
            &setup,
            method,
            sequences.iter().map(|seq| seq.iter().map(Ok)),
            &truth,
            Dataset::Icvl,
            &k,
            &mut draw,
        )?);
    }

    let figures = write_plots(&report, &runs)?;
    for r in &runs {
        write_joint_file(
            report.join(format!("{}.txt", r.method.name())),
            &r.predictions,
        )?;
    }
    let md = write_report(
        &report,
        &spec,
        &test_dir,
        &forest_path,
        trained_s,
        &runs,
        &figures,
        &overlays,
    )?;

    println!();
    println!("{}", summary_table(&runs));
    println!("report: {}", md.display());
    // The default forest is `track`'s own; the CI's must be named.
    let forest_arg = if args.quick {
        format!(" --forest {}", forest_path.display())
    } else {
        String::new()
    };
    println!(
        "replay:  cargo xtask track --source icvl:{}{forest_arg} --overlay {}",
        test_dir.join("synth_000.txt").display(),
        dir.join("track-overlays").display()
    );
    println!("demo finished in {:.0} s", started.elapsed().as_secs_f64());
    Ok(())
}

fn summary_table(runs: &[MethodRun]) -> String {
    let mut s = String::from(
        "| method | mean joint error (mm) | frames with worst joint within 40 mm | fps (1 thread) |\n|---|---|---|---|\n",
    );
    for r in runs {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.1} % | {:.0} |",
            r.method.name(),
            r.scored.summary.mean_error_mm,
            100.0 * r.scored.summary.frames_within_40mm,
            r.stats.fps()
        );
    }
    s
}

/// One named series per method.
fn series<'a>(names: &[&'a str], values: Vec<&'a [f64]>) -> Vec<Series<'a>> {
    names
        .iter()
        .zip(values)
        .map(|(&name, values)| Series { name, values })
        .collect()
}

fn write_plots(report: &Path, runs: &[MethodRun]) -> Result<Vec<PathBuf>> {
    let names: Vec<&str> = runs.iter().map(|r| r.method.name()).collect();
    let frame_means: Vec<Vec<f64>> = runs
        .iter()
        .map(|r| r.scored.errors.per_frame_mean())
        .collect();
    let mut out = success_curves(
        &report.join("success"),
        "Synthetic held-out sequence: frames whose worst joint is within D",
        "Fraction of frames within distance",
        &series(
            &names,
            runs.iter()
                .map(|r| r.scored.summary.max_frame_curve.as_slice())
                .collect(),
        ),
    )?;
    out.extend(joint_error_bars(
        &report.join("joints"),
        "Synthetic held-out sequence: mean error per ICVL joint",
        joint_names(Dataset::Icvl),
        &series(
            &names,
            runs.iter()
                .map(|r| r.scored.summary.per_joint_mean_mm.as_slice())
                .collect(),
        ),
    )?);
    out.extend(frame_errors(
        &report.join("frames"),
        "Synthetic held-out sequence: per-frame mean joint error and its cumulative moving average",
        0,
        &series(&names, frame_means.iter().map(Vec::as_slice).collect()),
    )?);
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn write_report(
    report: &Path,
    spec: &ExperimentSpec,
    test_dir: &Path,
    forest_path: &Path,
    trained_s: Option<f64>,
    runs: &[MethodRun],
    figures: &[PathBuf],
    overlays: &[PathBuf],
) -> Result<PathBuf> {
    let rel = |p: &Path| p.strip_prefix(report).unwrap_or(p).display().to_string();
    let mut md = String::from("# handpose demo report\n\n");
    let _ = writeln!(
        md,
        "Forest `{}` ({} trees, depth {}, {} candidate offsets, {} thresholds), trained on {} synthetic \
         sequences x {} frames (seed {}){}. Held-out test sequences: {} x {} frames, seed {}, noise \
         and background on, in `{}`.\n",
        forest_path.display(),
        spec.forest.trees,
        spec.forest.max_depth,
        spec.forest.candidate_offsets,
        spec.forest.thresholds,
        spec.train_sequences,
        spec.train_frames,
        spec.train_seed,
        trained_s.map_or(" (loaded from the cache)".to_string(), |s| format!(
            " in {s:.0} s"
        )),
        spec.test_sequences,
        spec.test_frames,
        spec.test_seed,
        test_dir.display()
    );
    md.push_str(&summary_table(runs));
    md.push('\n');
    let _ = writeln!(
        md,
        "| method | per-stage ms (segmentation, forest, fit) | no-hand frames | (re)initialisations | final hand scale |\n|---|---|---|---|---|"
    );
    for r in runs {
        let _ = writeln!(
            md,
            "| {} | {:.3}, {:.3}, {:.3} | {} | {} | {:.3} |",
            r.method.name(),
            r.stats.ms_per_stage()[0],
            r.stats.ms_per_stage()[1],
            r.stats.ms_per_stage()[2],
            r.stats.no_hand_frames(),
            r.stats.initialisations(),
            r.final_scale
        );
    }
    md.push_str("\n## Figures\n\n");
    for f in figures
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let _ = writeln!(md, "![{}]({})\n", rel(f), rel(f));
    }
    md.push_str(
        "## Overlays (depth | forest labels of the voxels | fitted model), combined and refined\n\n",
    );
    for f in overlays {
        let _ = writeln!(md, "![{}]({})\n", rel(f), rel(f));
    }
    md.push_str("Predictions in the ICVL format: ");
    md.push_str(
        &runs
            .iter()
            .map(|r| format!("`{}.txt`", r.method.name()))
            .collect::<Vec<_>>()
            .join(", "),
    );
    md.push_str(".\n");
    let path = report.join("README.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}
