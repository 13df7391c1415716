//! `cargo xtask inspect PATH`: what is in a depth file, label file, sequence or recording.

use crate::cli::Camera;
use anyhow::{Context, Result, bail};
use handpose::depth::io::{self, DepthUnit};
use handpose::depth::labels::read_joint_file;
use handpose::depth::source::Recording;
use handpose::depth::{
    DepthFrame, FrameFiles, FrameFormat, IcvlSequence, Intrinsics, LabelledSource, OniFile,
};
use std::path::{Path, PathBuf};

/// How to read PATH.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// 16-bit grayscale depth PNG.
    Png,
    /// One-channel OpenEXR depth.
    Exr,
    /// NYU's packed-RGB depth PNG.
    Nyu,
    /// MSRA 2015 `.bin`.
    Msra,
    /// An ICVL labels file (`name u v d x16`), with its first frame if it can be found.
    Icvl,
    /// An OpenNI `.oni` recording's streams.
    Oni,
    /// A handpose recording folder (manifest.json).
    Recording,
    /// A folder of frame files.
    Folder,
}

/// Arguments of `inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// The file or folder to inspect.
    pub path: PathBuf,
    /// How to read it (default: from the extension, or the folder's contents).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// The camera whose intrinsics to report (default: the format's dataset, else ICVL).
    #[arg(long, value_enum)]
    pub camera: Option<Camera>,
    /// Millimetres per stored depth unit (0.125 for the SR305 recordings): PNG, folders of
    /// PNGs, and EXR files that do not state their unit.
    #[arg(long)]
    pub mm_per_unit: Option<f64>,
}

fn guess(path: &Path) -> Result<Format> {
    if path.is_dir() {
        return Ok(if Recording::is_recording(path) {
            Format::Recording
        } else {
            Format::Folder
        });
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    Ok(match ext.as_deref() {
        Some("png") => Format::Png,
        Some("exr") => Format::Exr,
        Some("bin") => Format::Msra,
        Some("txt") => Format::Icvl,
        Some("oni") => Format::Oni,
        _ => bail!(
            "{}: cannot tell the format from the name; pass --format png|exr|nyu|msra|icvl|oni|recording|folder",
            path.display()
        ),
    })
}

fn print_frame(what: &str, f: &DepthFrame) {
    let k = &f.intrinsics;
    println!("{what}");
    println!("  size        {} x {}", f.width(), f.height());
    let total = f.width() as usize * f.height() as usize;
    let valid = f.valid_count();
    println!(
        "  valid       {valid} of {total} pixels ({:.1} %)",
        100.0 * valid as f64 / total.max(1) as f64
    );
    match f.depth_range() {
        Some((lo, hi)) => println!("  depth       {lo} .. {hi} mm"),
        None => println!("  depth       no readings"),
    }
    println!(
        "  intrinsics  fx {} fy {} cx {} cy {} y {:?}",
        k.fx, k.fy, k.cx, k.cy, k.y_axis
    );
    if f.index != 0 || f.timestamp_us != 0 {
        println!("  frame       index {} at {} us", f.index, f.timestamp_us);
    }
}

/// Runs `inspect`.
pub fn run(args: Args) -> Result<()> {
    let path = &args.path;
    let format = match args.format {
        Some(f) => f,
        None => guess(path)?,
    };
    let default_camera = match format {
        Format::Nyu => Camera::Nyu,
        Format::Msra => Camera::Msra,
        _ => Camera::Icvl,
    };
    let k = args.camera.unwrap_or(default_camera).intrinsics();
    // The SR305 preset is the Ondris recordings' camera, which stores eighths of a millimetre.
    let unit = match (args.mm_per_unit, args.camera) {
        (Some(u), _) => DepthUnit::new(u)?,
        (None, Some(Camera::Sr305)) => DepthUnit::SR305,
        (None, _) => DepthUnit::MILLIMETRE,
    };
    let name = path.display().to_string();
    match format {
        Format::Png => print_frame(&name, &io::read_depth_png_with(path, &k, unit)?),
        Format::Exr => {
            let f = if unit.is_millimetre() && args.mm_per_unit.is_none() {
                io::read_depth_exr(path, &k)?
            } else {
                io::read_depth_exr_with(path, &k, unit)?
            };
            print_frame(&name, &f)
        }
        Format::Nyu => print_frame(&name, &io::read_nyu_png(path, &k)?),
        Format::Msra => print_frame(&name, &io::read_msra_bin(path, &k)?),
        Format::Icvl => inspect_icvl(path, k)?,
        Format::Oni => {
            let info = io::read_oni_info(path)?;
            let (a, b, c, d) = info.version;
            println!("{name}");
            println!("  format      OpenNI recording, version {a}.{b}.{c}.{d}");
            println!("  streams     {}", info.describe_nodes());
            if info.depth_node().is_none() {
                bail!("{name}: the recording has no depth stream");
            }
            let mut frames = OniFile::open(path)?;
            if let Some(c) = args.camera {
                frames = frames.with_intrinsics(c.intrinsics());
            }
            println!("  depth       {} frames", frames.len());
            if let Some(f) = frames.next() {
                print_frame("  first frame:", &f?);
            }
        }
        Format::Recording => {
            let rec = Recording::open(path)?;
            let n = rec.len();
            println!("{name}: handpose recording of {n} frames");
            let mut rec = rec;
            match rec.next() {
                Some(f) => print_frame("  first frame:", &f?),
                None => println!("  (no frames)"),
            }
        }
        Format::Folder => {
            let mut files = FrameFiles::folder(path, k)?;
            if !unit.is_millimetre() {
                files = files.with_format(FrameFormat::Png(unit));
            }
            println!("{name}: {} frame files", files.len());
            if let Some(f) = files.next() {
                print_frame("  first frame:", &f?);
            }
        }
    }
    Ok(())
}

fn inspect_icvl(path: &Path, k: Intrinsics) -> Result<()> {
    let frames = read_joint_file(path, 16)?;
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for j in frames.iter().flat_map(|f| &f.joints) {
        for (a, v) in [j.x, j.y, j.z].into_iter().enumerate() {
            lo[a] = lo[a].min(v);
            hi[a] = hi[a].max(v);
        }
    }
    println!("{}", path.display());
    println!("  frames      {} x 16 joints", frames.len());
    println!(
        "  joints      u {:.1} .. {:.1} px, v {:.1} .. {:.1} px, d {:.1} .. {:.1} mm",
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
    );
    if frames.iter().all(|f| f.name.is_some()) {
        let seq = IcvlSequence::open(path)?.with_intrinsics(k);
        println!("  intrinsics  {:?}", seq.intrinsics());
        match seq.resolve(0) {
            Ok((depth, labels)) => {
                let first = seq
                    .load(0)
                    .with_context(|| format!("first frame {}", depth.display()))?;
                print_frame(&format!("  first frame {}:", depth.display()), &first.frame);
                if let Some(l) = labels {
                    println!("  labels      {}", l.display());
                }
            }
            Err(e) => println!("  frames      not found here ({e})"),
        }
    } else {
        println!("  (no image names: a prediction or combined ground-truth file)");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(rel: &str) -> PathBuf {
        handpose_experiment::testdata::default_data_dir().join(rel)
    }

    fn args(path: PathBuf, format: Option<Format>) -> Args {
        Args {
            path,
            format,
            camera: None,
            mm_per_unit: None,
        }
    }

    #[test]
    fn good_input_succeeds_and_bad_input_fails() {
        handpose_experiment::testdata::require_data!("nyu");
        let nyu = data("nyu/frames/depth_1_0000001.png");
        assert!(run(args(nyu.clone(), Some(Format::Nyu))).is_ok());
        // The same file as a 16-bit PNG, NYU's colour image, a depth-less .oni, a missing file.
        assert!(run(args(nyu, None)).is_err());
        assert!(
            run(args(
                data("nyu/frames/rgb_1_0000001.png"),
                Some(Format::Nyu)
            ))
            .is_err()
        );
        assert!(run(args(data("oni/recording.oni"), None)).is_err());
        assert!(run(args(data("nope.png"), None)).is_err());
        assert!(run(args(data("icvl/groundtruth/test_seq_2.txt"), None)).is_ok());
        // A label file with the wrong joint count is refused.
        assert!(
            run(args(
                data("nyu/groundtruth/nyu_test_groundtruth_label.txt"),
                None
            ))
            .is_err()
        );
    }
}
