//! The fuzz targets of every parser of files someone else may have written, as plain functions
//! of the input's bytes, and the seed inputs each starts from.
//!
//! `fuzz/` (outside the workspace, so that `cargo test --workspace` needs no AFL++) wraps each
//! [`Target`] in an AFL++ binary (`cargo xtask fuzz`); this crate's tests replay the committed
//! corpora (`fuzz/corpus/<target>/`) and the minimised crash inputs (`fixtures/fuzz/<target>/`)
//! through the same functions, so CI runs every target on every input without a fuzzer. A
//! target panics (the fuzzer's crash) only if the parser does: every bad input must come back
//! as the crate's typed error. See `docs/reliability.md`.

use handpose_depth::io::{self, DepthUnit};
use handpose_depth::labels::parse_joint_text;
use handpose_depth::source::{Manifest, OniDepthStream, parse_journal};
use handpose_depth::{DepthFrame, Intrinsics};
use handpose_forest::Forest;
use handpose_model::{HandModel, intel_json_pose_from_text, parse_intel_pose_text};
use std::path::Path;
use std::sync::OnceLock;

mod seeds;

pub use seeds::{generated_seeds, shared_seeds};

/// One fuzz target: a parser's entry point on the input's bytes.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// The name of the target: its AFL++ binary, `fuzz/corpus/<name>/`, `fixtures/fuzz/<name>/`.
    pub name: &'static str,
    /// What it parses.
    pub what: &'static str,
    /// Runs the parser on the input: `true` if it was accepted, `false` if it was refused with
    /// a typed error. Panics only where the parser does.
    pub run: fn(&[u8]) -> bool,
}

/// Every target, one a parser.
pub const TARGETS: &[Target] = &[
    Target {
        name: "depth_png",
        what: "16-bit depth PNG (`io::depth_png_from_bytes`, in mm and in SR305 units)",
        run: depth_png,
    },
    Target {
        name: "label_png",
        what: "8-bit label PNG (`io::label_png_from_bytes`)",
        run: label_png,
    },
    Target {
        name: "nyu_png",
        what: "NYU RGB-packed depth PNG (`io::nyu_png_from_bytes`)",
        run: nyu_png,
    },
    Target {
        name: "exr",
        what: "OpenEXR depth with its `depthUnit` attribute (`io::depth_exr_from_bytes`, without and with a fallback unit)",
        run: exr,
    },
    Target {
        name: "msra_bin",
        what: "MSRA 2015 `.bin` depth (`io::msra_bin_from_bytes`)",
        run: msra_bin,
    },
    Target {
        name: "joints_icvl",
        what: "ICVL joint file, 16 joints a line (`labels::parse_joint_text`)",
        run: joints_icvl,
    },
    Target {
        name: "joints_nyu",
        what: "NYU joint file, 14 joints a line (`labels::parse_joint_text`)",
        run: joints_nyu,
    },
    Target {
        name: "joints_msra",
        what: "MSRA `joint.txt` (`io::parse_msra_joints`)",
        run: joints_msra,
    },
    Target {
        name: "recording",
        what: "our recording: manifest, journal and a frame PNG (`Manifest::from_json`, `parse_journal`, `Manifest::frame_from_png`)",
        run: recording,
    },
    Target {
        name: "oni",
        what: "`.oni` recording: container (`io::parse_oni_info`, `io::oni_info_from_reader`) and depth frames (`OniDepthStream`)",
        run: oni,
    },
    Target {
        name: "forest",
        what: "forest file (`Forest::from_bytes`), then labelling a small frame with it",
        run: forest,
    },
    Target {
        name: "model_json",
        what: "hand model JSON (`HandModel::from_json`)",
        run: model_json,
    },
    Target {
        name: "model_msgpack",
        what: "hand model MessagePack (`HandModel::from_msgpack`)",
        run: model_msgpack,
    },
    Target {
        name: "intel_json",
        what: "Intel's `model_hand.json` (`HandModel::from_intel_json_text`, `intel_json_pose_from_text`)",
        run: intel_json,
    },
    Target {
        name: "intel_pose",
        what: "Intel's `.pose` sequence (`parse_intel_pose_text`, on the mean model)",
        run: intel_pose,
    },
];

/// The target named `name`.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

/// The name errors give the input (the parsers name their file in every message).
fn path() -> &'static Path {
    Path::new("fuzz-input")
}

/// Runs `f` on the input as text, as the readers do (`read_to_string`: not UTF-8 is an I/O
/// error there, refused here).
fn text(data: &[u8], f: impl FnOnce(&str) -> bool) -> bool {
    std::str::from_utf8(data).is_ok_and(f)
}

/// Fails the target if an error's message does not name the input: every message must say
/// which file it is about.
fn named<T, E: std::fmt::Display>(r: Result<T, E>) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains("fuzz-input"), "an error that names no file: {m}");
            None
        }
    }
}

/// The 16-bit depth PNG reader, in millimetres and in the SR305's 1/8 mm.
pub fn depth_png(data: &[u8]) -> bool {
    let mm = named(io::depth_png_from_bytes(
        data,
        path(),
        &Intrinsics::ICVL,
        DepthUnit::MILLIMETRE,
    ));
    let sr = named(io::depth_png_from_bytes(
        data,
        path(),
        &Intrinsics::SR305,
        DepthUnit::SR305,
    ));
    // The unit changes the values, never whether the file is a PNG of the right kind, except
    // that 1/8 mm cannot overflow a u16 of millimetres.
    if let Some(f) = &mm {
        assert!(sr.is_some(), "read in mm but not in 1/8 mm");
        assert_eq!(f.depth().len(), (f.width() * f.height()) as usize);
    }
    mm.is_some()
}

/// The label PNG reader.
pub fn label_png(data: &[u8]) -> bool {
    named(io::label_png_from_bytes(data, path())).is_some_and(|l| {
        assert!(
            l.labels()
                .iter()
                .all(|&v| v <= io::MAX_LABEL || v == handpose_depth::LabelImage::NONE)
        );
        true
    })
}

/// The NYU packed-depth PNG reader.
pub fn nyu_png(data: &[u8]) -> bool {
    named(io::nyu_png_from_bytes(data, path(), &Intrinsics::NYU)).is_some()
}

/// The OpenEXR depth reader: as `read_depth_exr` (the file must state its unit) and as
/// `read_depth_exr_with` (millimetres unless stated).
pub fn exr(data: &[u8]) -> bool {
    let strict = named(io::depth_exr_from_bytes(
        data,
        path(),
        &Intrinsics::ICVL,
        None,
    ));
    let lenient = named(io::depth_exr_from_bytes(
        data,
        path(),
        &Intrinsics::ICVL,
        Some(DepthUnit::MILLIMETRE),
    ));
    if let Some(f) = &strict {
        assert_eq!(
            lenient.as_ref(),
            Some(f),
            "a stated unit must win over the fallback"
        );
    }
    strict.is_some() || lenient.is_some()
}

/// The MSRA `.bin` reader.
pub fn msra_bin(data: &[u8]) -> bool {
    named(io::msra_bin_from_bytes(data, path(), &Intrinsics::MSRA)).is_some()
}

/// ICVL's joint files (16 joints).
pub fn joints_icvl(data: &[u8]) -> bool {
    text(data, |t| named(parse_joint_text(t, path(), 16)).is_some())
}

/// NYU's joint files (14 joints).
pub fn joints_nyu(data: &[u8]) -> bool {
    text(data, |t| named(parse_joint_text(t, path(), 14)).is_some())
}

/// MSRA's `joint.txt`.
pub fn joints_msra(data: &[u8]) -> bool {
    text(data, |t| named(io::parse_msra_joints(t, path())).is_some())
}

/// What separates the manifest, the journal and the frame PNG in a `recording` input.
pub const RECORDING_SEPARATOR: &[u8] = b"\n--8<--\n";

/// Splits `data` at the first two [`RECORDING_SEPARATOR`]s (missing parts are empty).
pub fn recording_parts(data: &[u8]) -> [&[u8]; 3] {
    let mut parts = [&data[..0]; 3];
    let mut rest = data;
    for part in parts.iter_mut().take(2) {
        match rest
            .windows(RECORDING_SEPARATOR.len())
            .position(|w| w == RECORDING_SEPARATOR)
        {
            Some(i) => {
                *part = &rest[..i];
                rest = &rest[i + RECORDING_SEPARATOR.len()..];
            }
            None => {
                *part = rest;
                return parts;
            }
        }
    }
    parts[2] = rest;
    parts
}

/// Our recording format: `manifest.json`, then (if the part is not empty) an unfinished
/// recording's `frames.jsonl`, then the first frame's PNG, joined by [`RECORDING_SEPARATOR`];
/// the steps `Recording::open` and `Recording::load` take.
pub fn recording(data: &[u8]) -> bool {
    let [manifest, journal, png] = recording_parts(data);
    let Ok(manifest) = std::str::from_utf8(manifest) else {
        return false;
    };
    let Some(mut manifest) = named(Manifest::from_json(manifest, path())) else {
        return false;
    };
    if !journal.is_empty() {
        let Some(frames) = named(parse_journal(journal, path())) else {
            return false;
        };
        manifest.frames = frames;
    }
    if manifest.frames.is_empty() {
        return true;
    }
    named(manifest.frame_from_png(0, png, path())).is_some_and(|f| {
        assert_eq!((f.width(), f.height()), (manifest.width, manifest.height));
        true
    })
}

/// The `.oni` reader: the container read from memory and streamed (they must agree, errors
/// included), then every depth frame (at most 16) decoded.
pub fn oni(data: &[u8]) -> bool {
    let parsed = io::parse_oni_info(data, path()).map_err(|e| e.to_string());
    let streamed = io::oni_info_from_reader(std::io::Cursor::new(data), data.len() as u64, path())
        .map_err(|e| e.to_string());
    assert_eq!(
        parsed, streamed,
        "parse_oni_info and oni_info_from_reader disagree"
    );
    let Some(info) = named(streamed) else {
        return false;
    };
    let Some(stream) = named(OniDepthStream::new(&info, path())) else {
        return false;
    };
    let mut all = true;
    for (i, r) in stream.records().iter().enumerate().take(16) {
        let payload = &data[r.offset..r.offset + r.len];
        all &= named(stream.decode(i, payload, path())).is_some();
    }
    all
}

/// A small frame to label with a fuzzed forest: a near blob on a far wall, with holes.
fn probe_frame() -> &'static DepthFrame {
    static FRAME: OnceLock<DepthFrame> = OnceLock::new();
    FRAME.get_or_init(|| {
        let (w, h) = (12u32, 9u32);
        let depth = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                match (x + 2 * y) % 7 {
                    0 => 0,
                    _ if (3..9).contains(&x) && (2..7).contains(&y) => {
                        400 + (x * 13 + y * 7) as u16
                    }
                    _ => 1500,
                }
            })
            .collect();
        DepthFrame::new(w, h, depth, Intrinsics::ICVL).expect("a valid frame")
    })
}

/// The forest file reader; a forest it accepts must label a frame without panicking.
pub fn forest(data: &[u8]) -> bool {
    let Some(forest) = named(Forest::from_bytes(data, path())) else {
        return false;
    };
    let labels = forest.label_frame(probe_frame());
    assert_eq!(labels.labels().len(), probe_frame().depth().len());
    true
}

/// Our hand-model JSON.
pub fn model_json(data: &[u8]) -> bool {
    text(data, |t| named(HandModel::from_json(t, path())).is_some())
}

/// Our hand-model MessagePack.
pub fn model_msgpack(data: &[u8]) -> bool {
    named(HandModel::from_msgpack(data, path())).is_some()
}

/// Intel's `model_hand.json`: the model, then the pose it stores.
pub fn intel_json(data: &[u8]) -> bool {
    text(data, |t| {
        let Some(model) = named(HandModel::from_intel_json_text(t, path())) else {
            return false;
        };
        named(intel_json_pose_from_text(t, path(), &model)).is_some()
    })
}

/// Intel's `.pose` sequences, as poses of the mean model.
pub fn intel_pose(data: &[u8]) -> bool {
    static MODEL: OnceLock<HandModel> = OnceLock::new();
    let model = MODEL.get_or_init(HandModel::mean);
    text(data, |t| {
        named(parse_intel_pose_text(t, path(), model)).is_some()
    })
}
