//! `cargo xtask eval`: runs the tracker over a labelled ICVL-layout sequence, writes its
//! predictions in the benchmark's format and scores them as `score` does; optionally writes a
//! markdown report with the figures, our methods beside the published ICVL results.

use crate::cli::MethodArg;
use anyhow::{Context, Result, bail};
use handpose::depth::labels::{JointFrame, write_joint_file};
use handpose::depth::{Dataset, IcvlSequence, Intrinsics, LabelledSource};
use handpose::eval::{FrameRange, JointFormat, JointSequence, Scored, plot};
use handpose::forest::Forest;
use handpose::model::{Bone, HandDimensions};
use handpose::synth::dataset::Manifest;
use handpose::track::Method;
use handpose_experiment::published::published_beside;
use handpose_experiment::run::labelled_frames;
use handpose_experiment::{MethodRun, PerturbSpec, TrackerSetup, run_method};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `eval`.
#[derive(clap::Args)]
pub struct Args {
    /// The benchmark whose joints the tracker reports (ICVL's 16 for now).
    #[arg(long, default_value = "icvl")]
    pub dataset: Dataset,
    /// The labels file (`name u v d x16` a line); names resolve against its folder or `Depth/`.
    #[arg(long)]
    pub labels: PathBuf,
    /// The trained forest (`cargo xtask train`).
    #[arg(long)]
    pub forest: PathBuf,
    /// The estimators to run, each over the whole sequence.
    #[arg(long, value_enum, num_args = 1.., default_value = "combined")]
    pub method: Vec<MethodArg>,
    /// Frames to run, 0-based: A..B, A..=B, A.. or ..B.
    #[arg(long)]
    pub frames: Option<FrameRange>,
    /// Camera intrinsics as `fx,fy,cx,cy` (default: the dataset's; synthetic sets read
    /// `manifest.json` beside the labels file when it exists).
    #[arg(long)]
    pub intrinsics: Option<String>,
    /// Print one JSON object per method (the `score` keys plus fps and tracker counts).
    #[arg(long)]
    pub json: bool,
    /// Write a markdown report with figures into this folder.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write the predictions here (benchmark format, one line per frame with its image name).
    /// With several methods, the method's name is added before the extension.
    #[arg(long)]
    pub pred_out: Option<PathBuf>,
    /// Published ICVL results to set beside ours in the report.
    #[arg(long, default_value_os_t = handpose_experiment::testdata::default_data_dir().join("icvl/results"))]
    pub published: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Write `[depth | voxel labels | fitted model]` pictures of the tracked frames here,
    /// named `<method>-<frame>.png`.
    #[arg(long)]
    pub overlays: Option<PathBuf>,
    /// With `--overlays`, draw every Nth frame.
    #[arg(long, default_value_t = 10)]
    pub overlay_every: usize,
    /// Fix the model's scale (1 = the mean adult hand) instead of estimating it.
    #[arg(long, conflicts_with = "hand_length")]
    pub hand_scale: Option<f32>,
    /// Fix the hand's length (wrist crease to middle fingertip, mm; the mean adult hand is
    /// 189 mm) instead of estimating it.
    #[arg(long)]
    pub hand_length: Option<f32>,
    /// Also measure frames to converge from perturbed starts: every 25th frame from frame 10,
    /// the tracked palm moved 30 mm and turned 20° (seeded), then 10 frames tracked on and
    /// compared with the unperturbed track (docs/fit.md).
    #[arg(long)]
    pub perturb: bool,
    /// Average each voxel's forest distribution with those of the voxels within this radius
    /// (mm) before its label is read (0: off, the default; see `TrackerParams::label_vote_mm`).
    #[arg(long, default_value_t = 0.0)]
    pub label_vote: f32,
    /// An auto-context chain (`cargo xtask context`) that relabels the forest's voxels from
    /// the labels around them, stage after stage, before any vote.
    #[arg(long)]
    pub context: Option<PathBuf>,
}

/// One method's run (its score and what the tracker did) and where its predictions went.
struct Run {
    run: MethodRun,
    pred_file: Option<PathBuf>,
    /// The method's name as the command line gives it (`oracle` is the refined fit's).
    name: &'static str,
}

/// Runs `eval`.
pub fn run(args: Args) -> Result<()> {
    if args.dataset != Dataset::Icvl {
        bail!(
            "eval: the tracker reports ICVL's 16 joints; --dataset {} is not supported yet",
            args.dataset
        );
    }
    let intrinsics = intrinsics_for(&args)?;
    let seq = IcvlSequence::open(&args.labels)
        .with_context(|| format!("opening {}", args.labels.display()))?
        .with_intrinsics(intrinsics);
    let range = args
        .frames
        .unwrap_or(FrameRange::ALL)
        .resolve(seq.len())
        .context("--frames")?;
    // Every frame must exist before minutes of tracking start: a missing one is named now.
    for i in range.clone() {
        seq.resolve(i)
            .with_context(|| format!("frame {i} of {}", args.labels.display()))?;
    }
    let mut setup = TrackerSetup::new(
        Forest::load(&args.forest).with_context(|| format!("loading {}", args.forest.display()))?,
    );
    setup.perturb = args.perturb.then(PerturbSpec::default);
    setup.params.label_vote_mm = args.label_vote;
    setup.context = crate::context::load_chain(args.context.as_deref())?;
    let fixed_scale = args
        .hand_scale
        .or(args.hand_length.map(|l| l / HandDimensions::MEAN.length));
    if let Some(s) = fixed_scale {
        setup.params.hand_scale = s;
        setup.params.estimate_scale = false;
        setup.params.refine.estimate_scale = false;
    }
    let entries: Vec<JointFrame> = seq.entries()[range.clone()].to_vec();
    let first = seq
        .load(range.start)
        .with_context(|| format!("frame {} of {}", range.start, args.labels.display()))?;
    let out_of_view = frames_out_of_view(
        &entries,
        first.frame.width() as f32,
        first.frame.height() as f32,
    );
    let gt =
        JointSequence::from_frames(&args.labels, entries.clone(), &intrinsics, JointFormat::Uvd);
    // The tracker alone is timed on one thread, as the fps asks.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut runs = Vec::new();
    for &m in &args.method {
        let (method, oracle) = m.estimator();
        let setup = TrackerSetup {
            oracle,
            ..setup.clone()
        };
        let mut run =
            pool.install(|| track(&args, &seq, range.clone(), &gt, &setup, method, m.name()))?;
        let pred_file = match &args.pred_out {
            Some(p) => {
                let path = if args.method.len() > 1 {
                    with_suffix(p, m.name())
                } else {
                    p.clone()
                };
                if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
                    std::fs::create_dir_all(parent)
                        .with_context(|| format!("creating {}", parent.display()))?;
                }
                write_joint_file(&path, &run.predictions)
                    .with_context(|| format!("writing {}", path.display()))?;
                Some(path)
            }
            None => None,
        };
        let name = format!("ours ({})", m.name());
        let summary = &mut run.scored.summary;
        summary.file = pred_file
            .as_ref()
            .map_or_else(|| name.clone(), |p| p.display().to_string());
        summary.name = name;
        // Frame numbers in the summary refer to the labels file.
        summary.first_frame = range.start;
        summary.worst_frame.0 += range.start;
        runs.push(Run {
            run,
            pred_file,
            name: m.name(),
        });
    }
    for r in &runs {
        let st = &r.run.stats;
        if args.json {
            let mut v = serde_json::to_value(&r.run.scored.summary)?;
            let o = v.as_object_mut().expect("a summary is an object");
            o.insert("method".into(), r.name.into());
            o.insert("fps".into(), st.fps().into());
            let ms = st.ms_per_stage();
            o.insert(
                "ms_per_stage".into(),
                serde_json::json!({
                    "segmentation": ms[0],
                    "forest": ms[1],
                    "fit": ms[2],
                }),
            );
            o.insert("no_hand_frames".into(), st.no_hand_frames().into());
            o.insert("initialisations".into(), st.initialisations().into());
            o.insert("reinitialisations".into(), st.reinitialisations().into());
            o.insert("frames_out_of_view".into(), out_of_view.into());
            o.insert("final_scale".into(), (r.run.final_scale as f64).into());
            o.insert(
                "final_digit_lengths".into(),
                r.run.final_digit_lengths.map(f64::from).to_vec().into(),
            );
            for (k, v) in fit_alone(&r.run) {
                o.insert(k.into(), v);
            }
            if let Some(p) = &r.pred_file {
                o.insert("predictions".into(), p.display().to_string().into());
            }
            println!("{}", serde_json::to_string(&v)?);
        } else {
            let s = &r.run.scored.summary;
            println!(
                "{}: {} frames, mean {:.2} mm, {:.1} % of frames with worst joint within 40 mm, \
                 {:.1} fps (one thread), {} no-hand, {} initialisations ({} after the first \
                 frame with a hand), {} frames with a true joint outside the image",
                s.name,
                s.frames,
                s.mean_error_mm,
                100.0 * s.frames_within_40mm,
                st.fps(),
                st.no_hand_frames(),
                st.initialisations(),
                st.reinitialisations(),
                out_of_view
            );
            println!("  {}", fit_alone_line(&r.run));
        }
    }
    if let Some(dir) = &args.report {
        let file = write_report(dir, &args, &gt, range.start, &runs)?;
        eprintln!("report: {}", file.display());
    }
    Ok(())
}

/// The frames of `uvd` (joints as pixel column, row and depth) with a joint outside the
/// `width` × `height` image: the re-initialisation bound is for sequences where the
/// hand never leaves the view, and these frames tell which sequences those are.
fn frames_out_of_view(uvd: &[JointFrame], width: f32, height: f32) -> usize {
    uvd.iter()
        .filter(|f| {
            f.joints
                .iter()
                .any(|j| !((0.0..width).contains(&j.x) && (0.0..height).contains(&j.y)))
        })
        .count()
}

/// The intrinsics: `--intrinsics`, else a synthetic set's manifest, else the dataset's.
fn intrinsics_for(args: &Args) -> Result<Intrinsics> {
    if let Some(s) = &args.intrinsics {
        let v: Vec<f32> = s
            .split(',')
            .map(|t| t.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("--intrinsics {s:?}: expected fx,fy,cx,cy"))?;
        let [fx, fy, cx, cy] = v[..] else {
            bail!("--intrinsics {s:?}: expected four numbers fx,fy,cx,cy");
        };
        return Ok(Intrinsics {
            fx,
            fy,
            cx,
            cy,
            ..args.dataset.intrinsics()
        });
    }
    let manifest = args
        .labels
        .parent()
        .unwrap_or(Path::new("."))
        .join("manifest.json");
    if manifest.is_file() {
        let text = std::fs::read_to_string(&manifest)
            .with_context(|| format!("reading {}", manifest.display()))?;
        let m: Manifest = serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is not a synthetic dataset's manifest",
                manifest.display()
            )
        })?;
        return Ok(m.intrinsics);
    }
    Ok(args.dataset.intrinsics())
}

/// The figures of the fit alone as `--json` keys; `null` where a figure is absent (no label
/// images for the split, no `--perturb`).
fn fit_alone(run: &MethodRun) -> Vec<(&'static str, serde_json::Value)> {
    use serde_json::Value;
    let st = &run.stats;
    let split = run.split.as_ref();
    let conv = run.convergence.as_ref();
    let opt = |v: Option<f64>| v.map_or(Value::Null, Value::from);
    vec![
        (
            "mean_error_seen_mm",
            opt(split.and_then(|s| s.mean_seen_mm)),
        ),
        (
            "mean_error_hidden_mm",
            opt(split.and_then(|s| s.mean_hidden_mm)),
        ),
        (
            "joints_seen",
            split.map_or(Value::Null, |s| s.joints_seen.into()),
        ),
        (
            "joints_hidden",
            split.map_or(Value::Null, |s| s.joints_hidden.into()),
        ),
        ("fit_ms_median", opt(st.fit_ms_quantile(0.5))),
        ("fit_ms_p95", opt(st.fit_ms_quantile(0.95))),
        ("steps_mean", opt(st.steps_mean())),
        (
            "voxel_accuracy",
            opt(run.voxel_labels.as_ref().map(|c| c.overall())),
        ),
        (
            "voxel_mean_bone_accuracy",
            opt(run
                .voxel_labels
                .as_ref()
                .and_then(|c| c.mean_recall(0..Bone::COUNT))),
        ),
        (
            "voxel_digit_accuracy",
            opt(run
                .voxel_labels
                .as_ref()
                .and_then(|c| c.mean_recall(Bone::ThumbMetacarpal.index()..Bone::COUNT))),
        ),
        (
            "voxel_per_bone_accuracy",
            run.voxel_labels.as_ref().map_or(Value::Null, |c| {
                Value::from(
                    (0..Bone::COUNT)
                        .map(|b| (c.row(b) > 0).then(|| c.recall(b)))
                        .collect::<Vec<_>>(),
                )
            }),
        ),
        (
            "voxel_part_counts",
            run.voxel_labels.as_ref().map_or(Value::Null, |c| {
                Value::from(c.parts().iter().map(|r| r.to_vec()).collect::<Vec<_>>())
            }),
        ),
        (
            "hand_pixels_kept",
            opt(run.mask_recall.as_ref().and_then(|m| m.mean())),
        ),
        (
            "frames_hand_kept_under_90",
            run.mask_recall
                .as_ref()
                .map_or(Value::Null, |m| m.frames_below(0.9).into()),
        ),
        (
            "worst_hand_kept",
            run.mask_recall
                .as_ref()
                .and_then(|m| m.worst())
                .map_or(Value::Null, |(f, share)| serde_json::json!([f, share])),
        ),
        ("inits_per_100", st.inits_per_100().into()),
        ("reinits_per_100", st.reinits_per_100().into()),
        ("converge_frames_median", opt(conv.and_then(|c| c.median()))),
        (
            "converge_frames_max",
            conv.and_then(|c| c.max()).map_or(Value::Null, Value::from),
        ),
        ("converged_within_3", opt(conv.and_then(|c| c.within(3)))),
        (
            "perturb_starts",
            conv.map_or(Value::Null, |c| c.starts.len().into()),
        ),
        (
            "perturb_not_converged",
            conv.map_or(Value::Null, |c| c.not_converged().into()),
        ),
        (
            "perturb_skipped",
            conv.map_or(Value::Null, |c| c.skipped.into()),
        ),
        (
            "perturb_replay_diff_mm",
            conv.map_or(Value::Null, |c| c.replay_diff_max_mm().into()),
        ),
        // Each start's errors beside the reference's, to see which starts stay away and how.
        (
            "perturb_outcomes",
            conv.map_or(Value::Null, |c| {
                Value::from(
                    c.starts
                        .iter()
                        .map(|s| {
                            serde_json::json!({
                                "sequence": s.sequence,
                                "start": s.start,
                                "frames_to_converge": s.frames_to_converge,
                                "errors_mm": s.errors_mm,
                                "reference_mm": s.reference_mm,
                            })
                        })
                        .collect::<Vec<_>>(),
                )
            }),
        ),
    ]
}

/// The figures of the fit alone as one line of text.
fn fit_alone_line(run: &MethodRun) -> String {
    let st = &run.stats;
    let mm = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{v:.2} mm"));
    let mut line = match &run.split {
        Some(s) => format!(
            "seen {} ({} joints), hidden {} ({} joints)",
            mm(s.mean_seen_mm),
            s.joints_seen,
            mm(s.mean_hidden_mm),
            s.joints_hidden
        ),
        None => "seen/hidden: no label images".to_owned(),
    };
    let ms = |q| st.fit_ms_quantile(q).unwrap_or(f64::NAN);
    let _ = write!(
        line,
        "; fit {:.2} ms median, {:.2} ms p95, {:.1} steps; {:.2} initialisations per 100 frames, \
         {:.2} re-initialisations",
        ms(0.5),
        ms(0.95),
        st.steps_mean().unwrap_or(f64::NAN),
        st.inits_per_100(),
        st.reinits_per_100()
    );
    if let Some(c) = &run.convergence {
        let _ = write!(
            line,
            "; perturbed: {} starts, converged in {} frames median, {} max, {:.0} % within 3 \
             ({} not within {}, {} skipped)",
            c.starts.len(),
            c.median()
                .map_or_else(|| "-".to_owned(), |m| format!("{m:.0}")),
            c.max().map_or_else(|| "-".to_owned(), |m| m.to_string()),
            100.0 * c.within(3).unwrap_or(f64::NAN),
            c.not_converged(),
            c.frames,
            c.skipped
        );
    }
    line
}

fn with_suffix(p: &Path, suffix: &str) -> PathBuf {
    let stem = p
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match p.extension() {
        Some(e) => format!("{stem}-{suffix}.{}", e.to_string_lossy()),
        None => format!("{stem}-{suffix}"),
    };
    p.with_file_name(name)
}

/// Tracks frames `range` with `method` through the experiments' run-and-score loop, with a
/// progress bar; the predictions are named as the labels file names the frames.
fn track(
    args: &Args,
    seq: &IcvlSequence,
    range: std::ops::Range<usize>,
    gt: &JointSequence,
    setup: &TrackerSetup,
    method: Method,
    name: &str,
) -> Result<MethodRun> {
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(range.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>14} [{bar:40}] {pos}/{len} {per_sec} eta {eta}")?
            .progress_chars("=> "),
    );
    bar.set_prefix(name.to_string());
    let first = range.start;
    let frames = labelled_frames(|i| seq.load(i), range);
    if let Some(dir) = &args.overlays {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut overlay = handpose_experiment::overlay::Overlay::new();
    let mut index = first;
    let run = run_method(
        setup,
        method,
        [frames],
        gt,
        args.dataset,
        &seq.intrinsics(),
        &mut |frame: &handpose::depth::LabelledFrame, hand, tracker| {
            bar.inc(1);
            if let Some(dir) = &args.overlays
                && (index - first).is_multiple_of(args.overlay_every.max(1))
            {
                let path = dir.join(format!("{name}-{index:05}.png"));
                overlay.draw(&frame.frame, hand, tracker)?.save(&path)?;
            }
            index += 1;
            Ok(())
        },
    )?;
    bar.finish_and_clear();
    Ok(run)
}

/// Writes `report.md` and its figures into `dir`; returns the report's path.
fn write_report(
    dir: &Path,
    args: &Args,
    gt: &JointSequence,
    first_frame: usize,
    runs: &[Run],
) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let published = published_beside(&args.published, gt, first_frame);
    let mut all: Vec<Scored> = runs.iter().map(|r| r.run.scored.clone()).collect();
    all.extend(published.iter().cloned());
    let figures = plot::write_figures(dir, "eval-", args.dataset, &all)?;
    // The per-frame figure with every published method shows only averages; ours alone keeps
    // the per-frame series (the paper's Fig. 4).
    let ours_figs = if published.is_empty() {
        Vec::new()
    } else {
        let ours_only: Vec<Scored> = runs.iter().map(|r| r.run.scored.clone()).collect();
        plot::write_figures(dir, "eval-ours-", args.dataset, &ours_only)?
    };
    let mut md = String::new();
    let frames = gt.len();
    writeln!(md, "# Evaluation report\n")?;
    writeln!(
        md,
        "- labels: `{}` ({frames} frames from {first_frame})",
        args.labels.display()
    )?;
    writeln!(md, "- forest: `{}`", args.forest.display())?;
    writeln!(
        md,
        "- dataset protocol: {} (joints back-projected with its intrinsics, \
        errors in mm; a frame counts within D when its worst joint is)\n",
        args.dataset
    )?;
    writeln!(
        md,
        "| method | frames | mean (mm) | worst joint ≤ 40 mm | mean ≤ 40 mm | \
        joints ≤ 40 mm | fps (1 thread) | ms seg / forest / fit | no hand | inits (re-inits) |"
    )?;
    writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")?;
    let row = |md: &mut String, s: &handpose::eval::Summary, extra: &str| {
        writeln!(
            md,
            "| {} | {} | {:.2} | {:.1} % | {:.1} % | {:.1} % | {extra} |",
            s.name,
            s.frames,
            s.mean_error_mm,
            100.0 * s.frames_within_40mm,
            100.0 * s.frames_mean_within_40mm,
            100.0 * s.joints_within_40mm
        )
    };
    for r in runs {
        let st = &r.run.stats;
        let ms = st.ms_per_stage();
        let extra = format!(
            "{:.1} | {:.1} / {:.1} / {:.1} | {} | {} ({})",
            st.fps(),
            ms[0],
            ms[1],
            ms[2],
            st.no_hand_frames(),
            st.initialisations(),
            st.reinitialisations()
        );
        row(&mut md, &r.run.scored.summary, &extra)?;
    }
    for p in &published {
        row(&mut md, &p.summary, " | | | ")?;
    }
    if !published.is_empty() {
        writeln!(
            md,
            "\nPublished rows: the authors' released predictions on the same frames \
            (`{}`), scored here by the same code.",
            args.published.display()
        )?;
    }
    writeln!(md, "\n## Figures\n")?;
    let mut sections = vec![
        (
            "Fraction of frames whose worst joint is within D",
            "eval-success",
        ),
        ("Mean error per joint", "eval-joints"),
        (
            "Per-frame mean error and its cumulative moving average",
            "eval-frames",
        ),
    ];
    if !ours_figs.is_empty() {
        sections.push(("Ours alone: per-frame mean error", "eval-ours-frames"));
    }
    for (title, stem) in sections {
        writeln!(md, "### {title}\n\n![{title}]({stem}.png)\n")?;
    }
    writeln!(md, "## Per-joint mean error (mm)\n")?;
    let names = handpose::eval::joint_names(args.dataset);
    write!(md, "| joint |")?;
    for r in runs {
        write!(md, " {} |", r.run.scored.summary.name)?;
    }
    writeln!(md, "\n|---|{}", "---:|".repeat(runs.len()))?;
    for (j, n) in names.iter().enumerate() {
        write!(md, "| {n} |")?;
        for r in runs {
            write!(md, " {:.2} |", r.run.scored.summary.per_joint_mean_mm[j])?;
        }
        writeln!(md)?;
    }
    let files: Vec<String> = figures
        .iter()
        .chain(&ours_figs)
        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    writeln!(md, "\nFiles: {}", files.join(", "))?;
    let path = dir.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame counts as out of view when any joint's pixel lies outside the image, on
    /// either side and on the far edge itself (columns 0 to width − 1 are the image's).
    #[test]
    fn a_frame_is_out_of_view_when_any_joint_leaves_the_image() {
        let frame = |pts: &[(f32, f32)]| JointFrame {
            name: None,
            joints: pts
                .iter()
                .map(|&(u, v)| nalgebra::Point3::new(u, v, 400.0))
                .collect(),
        };
        let frames = [
            frame(&[(10.0, 10.0), (319.5, 239.5)]),
            frame(&[(10.0, 10.0), (320.0, 100.0)]),
            frame(&[(-0.5, 100.0)]),
            frame(&[(100.0, 240.0)]),
            frame(&[(0.0, 0.0)]),
        ];
        assert_eq!(frames_out_of_view(&frames, 320.0, 240.0), 3);
    }

    #[test]
    fn several_methods_get_one_prediction_file_each() {
        let p = Path::new("out/pred.txt");
        assert_eq!(
            with_suffix(p, "combined"),
            PathBuf::from("out/pred-combined.txt")
        );
        assert_eq!(
            with_suffix(Path::new("pred"), "model-only"),
            PathBuf::from("pred-model-only")
        );
    }
}
