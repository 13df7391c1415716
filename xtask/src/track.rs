//! `cargo xtask track --source SOURCE [--forest FILE]`: tracks a live camera or a recording,
//! writing one JSON line per frame (the poses file of docs/formats.md), overlays and a recording
//! as asked, and stopping cleanly on Ctrl-C. Without --forest it uses the default forest, trained
//! on the first use on a machine and cached (`cargo xtask forests`). `--rerun` shows it live in
//! Rerun (`rerun_logger`).

use crate::cli::{Camera, MethodArg};
use crate::rerun_logger::{self, RerunLogger};
use anyhow::{Context, Result, bail};
use handpose::Pipeline;
use handpose::depth::io::DepthUnit;
use handpose::depth::{
    DepthSource, FrameFiles, FrameFormat, IcvlSequence, Intrinsics, LabelledSource, Recorder,
    Recording,
};
use handpose::track::Status;
use handpose::track::record::FrameRecord;
use handpose_experiment::overlay::Overlay;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The version of the poses file's line format (docs/formats.md, "The poses file"), written in
/// every line: raised whenever a field is removed, renamed or changes its meaning or unit, so that
/// a reader can refuse lines it does not know. Adding a field keeps the version.
pub const POSES_FORMAT_VERSION: u32 = 1;

/// One line of the poses file: the format's version, then the tracker's record.
#[derive(serde::Serialize)]
struct PosesLine<'a> {
    version: u32,
    #[serde(flatten)]
    record: &'a FrameRecord,
}

/// Arguments of `track`.
#[derive(clap::Args)]
pub struct Args {
    /// `openni2` (first device), `oni:FILE`, `v4l2:/dev/videoN`, `dir:PATH` (a recording or a
    /// folder of PNG/EXR frames) or `icvl:LABELS` (an ICVL-layout labels file).
    #[arg(long)]
    pub source: String,
    /// The forest (from `cargo xtask train`); without it the default forest, which the first
    /// use on a machine trains (minutes, once) and caches (`cargo xtask forests` lists it).
    #[arg(long)]
    pub forest: Option<PathBuf>,
    /// An auto-context chain (`cargo xtask context`, trained on this forest's output) that
    /// relabels the forest's voxels before the fit.
    #[arg(long)]
    pub context: Option<PathBuf>,
    /// A hand model file (JSON or MessagePack); the mean hand if not given.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The estimator (the refined fit measured best; `combined` is the paper's).
    #[arg(long, value_enum, default_value = "refined")]
    pub method: MethodArg,
    /// The user's hand size relative to the mean hand (the online estimate starts there).
    #[arg(long)]
    pub hand_scale: Option<f32>,
    /// Write one JSON line per frame here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write a `[depth | labels | model]` PNG per frame into this folder.
    #[arg(long)]
    pub overlay: Option<PathBuf>,
    /// With --overlay, only every Nth frame.
    #[arg(long, default_value_t = 1)]
    pub overlay_every: usize,
    /// Record the frames into this folder (our recording format) while tracking.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Stop after this many frames.
    #[arg(long)]
    pub max_frames: Option<usize>,
    /// Intrinsics for `dir:` frame folders and `v4l2:` cameras.
    #[arg(long, value_enum)]
    pub camera: Option<Camera>,
    /// Millimetres per depth unit for `dir:` PNG folders and `v4l2:` (e.g. 0.125 for the SR305).
    #[arg(long)]
    pub depth_unit: Option<f64>,
    /// A live camera (`openni2`, `v4l2:`) that delivers no frame for this many seconds ends
    /// the run with an error instead of hanging.
    #[arg(long, default_value_t = 5.0)]
    pub frame_timeout: f64,
    /// Show the tracking live in a Rerun viewer (depth, labelled cloud, fitted hulls, joints,
    /// fit error and times): connects to a running viewer or starts `rerun` from the PATH
    /// (`pip install rerun-sdk==0.36.3`). Builds the logger on first use (minutes, once).
    #[arg(long, conflicts_with = "rerun_save")]
    pub rerun: bool,
    /// Write the Rerun view into this `.rrd` file instead (open it later with `rerun FILE`).
    #[arg(long)]
    pub rerun_save: Option<PathBuf>,
}

/// Opens a source named as on the command line; a live camera is read through a
/// [`Watchdog`](handpose::depth::Watchdog) of `timeout`.
pub fn open_source(
    spec: &str,
    camera: Option<Camera>,
    unit: Option<f64>,
    timeout: Duration,
) -> Result<Box<dyn DepthSource>> {
    let unit = match unit {
        Some(u) => Some(DepthUnit::new(u)?),
        // The SR305 recordings store 0.125 mm per unit (as `inspect --camera sr305` assumes).
        None if camera == Some(Camera::Sr305) => Some(DepthUnit::SR305),
        None => None,
    };
    let (kind, arg) = spec.split_once(':').unwrap_or((spec, ""));
    Ok(match kind {
        "openni2" | "oni" => open_openni(kind, arg, timeout)?,
        "v4l2" => open_v4l2(arg, camera, unit, timeout)?,
        "dir" => {
            let dir = Path::new(arg);
            if Recording::is_recording(dir) {
                Box::new(Recording::open(dir).with_context(|| format!("opening recording {arg}"))?)
            } else {
                let k = camera.map_or(Intrinsics::ICVL, Camera::intrinsics);
                let mut files = FrameFiles::folder(dir, k)?;
                if let Some(u) = unit {
                    files = files.with_format(FrameFormat::Png(u));
                }
                Box::new(files)
            }
        }
        "icvl" => Box::new(IcvlSequence::open(arg)?.depth_only()),
        _ => bail!(
            "unknown source {spec:?}: expected openni2, oni:FILE, v4l2:/dev/videoN, dir:PATH or icvl:LABELS"
        ),
    })
}

#[cfg(feature = "openni2")]
fn open_openni(kind: &str, arg: &str, timeout: Duration) -> Result<Box<dyn DepthSource>> {
    use handpose::depth::source::openni::OpenNiCamera;
    let name = format!("{kind}:{arg}");
    let arg = arg.to_string();
    Ok(match kind {
        "openni2" if arg.is_empty() => Box::new(handpose::depth::Watchdog::open(
            name,
            timeout,
            OpenNiCamera::open_default,
        )?),
        "openni2" => Box::new(handpose::depth::Watchdog::open(name, timeout, move || {
            OpenNiCamera::open_uri(&arg)
        })?),
        // A file: nothing live to wait for.
        _ => Box::new(OpenNiCamera::open_file(&arg)?),
    })
}

#[cfg(not(feature = "openni2"))]
fn open_openni(kind: &str, _arg: &str, _: Duration) -> Result<Box<dyn DepthSource>> {
    bail!(
        "source {kind}: this xtask was built without OpenNI2; install libopenni2-dev and run \
         `cargo xtask-cam track ...` (the same command with the openni2 feature)"
    )
}

#[cfg(feature = "v4l2")]
fn open_v4l2(
    path: &str,
    camera: Option<Camera>,
    unit: Option<DepthUnit>,
    timeout: Duration,
) -> Result<Box<dyn DepthSource>> {
    use handpose::depth::source::v4l2::V4l2Camera;
    let k = camera.map_or(Intrinsics::SR305, Camera::intrinsics);
    let path = path.to_string();
    let name = format!("v4l2:{path}");
    Ok(Box::new(handpose::depth::Watchdog::open(
        name,
        timeout,
        move || {
            let cam = V4l2Camera::open(&path, k)?;
            Ok(match unit {
                Some(u) => cam.with_unit(u),
                None => cam,
            })
        },
    )?))
}

#[cfg(not(feature = "v4l2"))]
fn open_v4l2(
    path: &str,
    _: Option<Camera>,
    _: Option<DepthUnit>,
    _: Duration,
) -> Result<Box<dyn DepthSource>> {
    bail!("source v4l2:{path}: this xtask was built without the v4l2 feature")
}

/// Runs `track`.
pub fn run(args: Args) -> Result<()> {
    if args.method.estimator().1 {
        bail!(
            "--method {}: oracle labels come from a dataset's label images; use it with `eval`",
            args.method.name()
        );
    }
    if !(args.frame_timeout.is_finite() && args.frame_timeout > 0.0) {
        bail!(
            "--frame-timeout {}: expected seconds > 0",
            args.frame_timeout
        );
    }
    let timeout = Duration::from_secs_f64(args.frame_timeout);
    let source = open_source(&args.source, args.camera, args.depth_unit, timeout)?;
    let mut builder = Pipeline::builder().method(args.method.into());
    if let Some(f) = &args.forest {
        builder = builder.forest_file(f);
    }
    if let Some(c) = &args.context {
        builder = builder.context_file(c);
    }
    if let Some(m) = &args.model {
        builder = builder.model_file(m);
    }
    if let Some(s) = args.hand_scale {
        builder = builder.hand_scale(s);
    }
    let mut pipeline = builder.build().with_context(|| match &args.forest {
        Some(f) => format!("loading {}", f.display()),
        None => "getting the default forest".to_string(),
    })?;

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .context("installing the Ctrl-C handler")?;
    }
    let mut out = match &args.out {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(d) = &args.overlay {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let mut recorder = match &args.record {
        Some(d) => Some(Recorder::create(d, source.intrinsics())?),
        None => None,
    };
    let mut rerun = match (&args.rerun_save, args.rerun) {
        (Some(p), _) => Some(RerunLogger::start(&rerun_logger::Target::Save(p.clone()))?),
        (None, true) => Some(RerunLogger::start(&rerun_logger::Target::Viewer)?),
        (None, false) => None,
    };
    let mut overlay = Overlay::new();
    let every = args.overlay_every.max(1);

    let bar = ProgressBar::new_spinner();
    bar.set_style(ProgressStyle::with_template("{spinner} {elapsed} {msg}")?);
    let started = Instant::now();
    let (mut frames, mut found) = (0usize, 0usize);
    let mut result = Ok(());
    for frame in source {
        if stop.load(Ordering::SeqCst) || args.max_frames.is_some_and(|m| frames >= m) {
            break;
        }
        let frame = match frame {
            Ok(f) => f,
            Err(e) => {
                result = Err(anyhow::Error::from(e).context(format!("reading frame {frames}")));
                break;
            }
        };
        if let Some(r) = recorder.as_mut() {
            r.write(&frame)?;
        }
        let hand = pipeline.track(&frame)?;
        if hand.status != Status::NoHand {
            found += 1;
        }
        if let Some(w) = out.as_mut() {
            // One flushed line per frame, so that a stop at any moment leaves whole lines.
            let line = PosesLine {
                version: POSES_FORMAT_VERSION,
                record: &FrameRecord::new(&frame, &hand),
            };
            writeln!(w, "{}", serde_json::to_string(&line)?)?;
            w.flush()?;
        }
        if let Some(r) = rerun.as_mut() {
            r.send(&frame, &hand, pipeline.tracker())?;
        }
        if let Some(dir) = &args.overlay
            && frames % every == 0
        {
            let img = overlay.draw(&frame, &hand, pipeline.tracker())?;
            let p = dir.join(format!("frame_{:05}.png", frame.index));
            img.save(&p)
                .with_context(|| format!("writing {}", p.display()))?;
        }
        frames += 1;
        let fps = frames as f64 / started.elapsed().as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "frame {frames}  {fps:.1} fps  {:?}  fit error {:.1} mm  scale {:.2}",
            hand.status, hand.residual.total, hand.scale
        ));
        bar.tick();
    }
    bar.finish_and_clear();
    if let Some(r) = recorder {
        let path = r.finish()?;
        eprintln!("recording: {}", path.display());
    }
    if let Some(w) = out.as_mut() {
        w.flush()?;
    }
    if let Some(r) = rerun {
        r.finish()?;
        if let Some(p) = &args.rerun_save {
            eprintln!(
                "rerun view: {} (open it with `rerun {}`)",
                p.display(),
                p.display()
            );
        }
    }
    let secs = started.elapsed().as_secs_f64();
    eprintln!(
        "{frames} frames in {secs:.1} s ({:.1} fps including I/O), hand found in {found}{}",
        frames as f64 / secs.max(1e-9),
        if stop.load(Ordering::SeqCst) {
            " (stopped by Ctrl-C)"
        } else {
            ""
        }
    );
    if let Some(p) = &args.out {
        eprintln!("poses: {}", p.display());
    }
    result
}
