//! Seed inputs: small valid files each target's own writer makes (no data needed), and small
//! files or slices cut from the real data (`../shared/data`) where it is there.

use crate::RECORDING_SEPARATOR;
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image, Layer, LayerAttributes,
    SmallVec, Text, WritableImage,
};
use handpose_depth::io::{self, DepthUnit};
use handpose_depth::source::Recorder;
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use handpose_forest::{DataDescription, Forest, ForestParams, Header, Node, Offsets, Tree};
use handpose_model::HandModel;
use std::path::Path;

/// A named seed input.
pub type Seed = (String, Vec<u8>);

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("handpose-fuzz-")
        .tempdir()
        .expect("a temporary folder")
}

/// A `w` x `h` frame: a near blob on a far wall, some pixels without a reading.
fn frame(w: u32, h: u32, k: Intrinsics) -> DepthFrame {
    let depth = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if (x * 7 + y * 3) % 11 == 0 {
                0
            } else if x > w / 4 && x < 3 * w / 4 && y > h / 4 {
                350 + (x * 17 + y * 5) as u16
            } else {
                1200 + (i % 13) as u16
            }
        })
        .collect();
    DepthFrame::new(w, h, depth, k).expect("a valid frame")
}

/// Writes with `write` into a temporary file and returns its bytes.
fn written(name: &str, write: impl FnOnce(&Path)) -> Seed {
    let dir = tmp();
    let p = dir.path().join(name);
    write(&p);
    (
        name.to_owned(),
        std::fs::read(&p).expect("the file just written"),
    )
}

fn pngs() -> Vec<Seed> {
    let labels = LabelImage::new(5, 4, (0..20).map(|i| [0, 7, 16, 17, 255][i % 5]).collect())
        .expect("a valid label image");
    vec![
        written("depth_7x5.png", |p| {
            io::write_depth_png(p, &frame(7, 5, Intrinsics::ICVL)).unwrap()
        }),
        written("depth_1x1.png", |p| {
            io::write_depth_png(p, &DepthFrame::empty(1, 1, Intrinsics::ICVL)).unwrap()
        }),
        written("depth_33x2.png", |p| {
            io::write_depth_png(p, &frame(33, 2, Intrinsics::ICVL)).unwrap()
        }),
        written("labels_5x4.png", |p| {
            io::write_label_png(p, &labels).unwrap()
        }),
        written("nyu_6x4.png", |p| {
            io::write_nyu_png(p, &frame(6, 4, Intrinsics::NYU)).unwrap()
        }),
    ]
}

/// A one-layer EXR of `channels` (name, samples) over `w` x `h`, with `unit` as its
/// `depthUnit` attribute if given.
fn exr_file(
    name: &str,
    (w, h): (usize, usize),
    channels: Vec<(&str, Vec<f32>)>,
    unit: Option<AttributeValue>,
    encoding: Encoding,
) -> Seed {
    written(name, |p| {
        let mut attributes = LayerAttributes::named("depth");
        if let Some(u) = unit {
            attributes
                .other
                .insert(Text::from(io::EXR_UNIT_ATTRIBUTE), u);
        }
        let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
        for (n, s) in channels {
            list.push(AnyChannel::new(n, FlatSamples::F32(s)));
        }
        let layer = Layer::new((w, h), attributes, encoding, AnyChannels::sort(list));
        Image::from_layer(layer).write().to_file(p).unwrap();
    })
}

fn exrs() -> Vec<Seed> {
    let f = frame(6, 5, Intrinsics::ICVL);
    let mm: Vec<f32> = f.depth().iter().map(|&d| f32::from(d)).collect();
    let text = |t: &str| Some(AttributeValue::Text(Text::from(t)));
    vec![
        written("mm.exr", |p| io::write_depth_exr(p, &f).unwrap()),
        written("m.exr", |p| {
            io::write_depth_exr_with(p, &f, DepthUnit::METRE).unwrap()
        }),
        written("eighth_mm.exr", |p| {
            io::write_depth_exr_with(p, &f, DepthUnit::SR305).unwrap()
        }),
        exr_file(
            "uncompressed.exr",
            (6, 5),
            vec![("Z", mm.clone())],
            text("mm"),
            Encoding::UNCOMPRESSED,
        ),
        exr_file(
            "rle_two_channels.exr",
            (6, 5),
            vec![("Z", mm.clone()), ("A", vec![1.0; 30])],
            text("millimetres"),
            Encoding::FAST_LOSSLESS,
        ),
        exr_file(
            "piz_no_unit.exr",
            (6, 5),
            vec![("depth", mm.clone())],
            None,
            Encoding::SMALL_FAST_LOSSLESS,
        ),
        exr_file(
            "unit_number.exr",
            (6, 5),
            vec![("Z", mm)],
            Some(AttributeValue::F32(1.0)),
            Encoding::UNCOMPRESSED,
        ),
    ]
}

fn msra() -> Vec<Seed> {
    vec![
        written("000000_depth.bin", |p| {
            io::write_msra_bin(p, &frame(9, 7, Intrinsics::MSRA)).unwrap()
        }),
        written("empty_depth.bin", |p| {
            io::write_msra_bin(p, &DepthFrame::empty(4, 3, Intrinsics::MSRA)).unwrap()
        }),
    ]
}

/// A line of `n` joints (3 numbers each), named if `name` is.
fn joint_line(name: Option<&str>, n: usize, seed: usize) -> String {
    let numbers: Vec<String> = (0..3 * n)
        .map(|i| format!("{:.3}", ((i * 37 + seed * 11) % 400) as f32 * 0.75 - 40.0))
        .collect();
    match name {
        Some(name) => format!("{name} {}", numbers.join(" ")),
        None => numbers.join(" "),
    }
}

fn joints(n: usize) -> Vec<Seed> {
    vec![
        (
            "named_crrlf.txt".into(),
            format!(
                "{}\r\r\n{}\r\r\n",
                joint_line(Some("test_seq_1/image_0000.png"), n, 1),
                joint_line(Some("test_seq_1/image_0001.png"), n, 2)
            )
            .into_bytes(),
        ),
        (
            "plain_lf.txt".into(),
            format!("{}\n{}\n", joint_line(None, n, 3), joint_line(None, n, 4)).into_bytes(),
        ),
        (
            "tabs.txt".into(),
            joint_line(None, n, 5).replace(' ', "\t").into_bytes(),
        ),
    ]
}

fn msra_joints() -> Vec<Seed> {
    vec![
        (
            "joint.txt".into(),
            format!(
                "2\r\n{}\r\n{}\r\n",
                joint_line(None, 21, 1),
                joint_line(None, 21, 2)
            )
            .into_bytes(),
        ),
        ("zero.txt".into(), b"0\n".to_vec()),
    ]
}

fn recordings() -> Vec<Seed> {
    let dir = tmp();
    let rec = dir.path().join("rec");
    let k = Intrinsics::SR305;
    let mut r = Recorder::create(&rec, k).unwrap();
    for i in 0..2 {
        r.write(&frame(5, 4, k).with_time(i, 33_333 * i)).unwrap();
    }
    let read = |name: &str| std::fs::read(rec.join(name)).unwrap();
    let join = |parts: [&[u8]; 3]| parts.join(RECORDING_SEPARATOR);
    let unfinished = join([
        &read("manifest.json"),
        &read("frames.jsonl"),
        &read("frames/000000.png"),
    ]);
    r.finish().unwrap();
    let finished = join([&read("manifest.json"), b"", &read("frames/000000.png")]);
    vec![
        ("unfinished.rec".into(), unfinished),
        ("finished.rec".into(), finished),
    ]
}

/// The dummy device's recording in `handpose-depth`'s tests, cut after its first frame (a
/// recording without its end record is read up to where it stops).
fn onis() -> Vec<Seed> {
    let bytes: &[u8] = include_bytes!("../../handpose-depth/tests/data/dummy_depth_5frames.oni");
    let info = io::parse_oni_info(bytes, Path::new("dummy.oni")).unwrap();
    let first = info.frames[0];
    let end = first.offset + first.len;
    vec![
        ("dummy_depth_1frame.oni".into(), bytes[..end].to_vec()),
        (
            "dummy_header.oni".into(),
            bytes[..first.offset - 40].to_vec(),
        ),
    ]
}

fn node(u: [f32; 2], v: [f32; 2], threshold: i32, next: u32) -> Node {
    Node {
        offsets: Offsets { u, v },
        threshold,
        next,
    }
}

fn leaf(index: u32) -> Node {
    node([0.0; 2], [0.0; 2], 0, (1 << 31) | index)
}

fn forest(classes: usize, background: Option<u8>, trees: Vec<Tree>) -> Forest {
    Forest {
        header: Header {
            num_classes: classes,
            background,
            class_names: (0..classes).map(|c| format!("c{c}")).collect(),
            params: ForestParams {
                classes: classes as u8,
                include_background: background.is_some(),
                ..ForestParams::ci()
            },
            data: DataDescription {
                description: "fuzz seed".into(),
                frames: 0,
                images: 0,
                samples_per_tree: vec![0; trees.len()],
            },
            background_mm: 10_000,
            focal_px: None,
        },
        trees,
    }
}

fn forests() -> Vec<Seed> {
    let two = forest(
        2,
        None,
        vec![Tree {
            nodes: vec![node([3.0, 0.0], [-3.0, 0.0], 0, 1), leaf(0), leaf(1)],
            leaves: vec![1.0, 0.0, 0.0, 1.0],
        }],
    );
    // Two trees of three levels over 4 classes, the last one the background.
    let deep = |s: f32| Tree {
        nodes: vec![
            node([40.0 * s, 0.0], [0.0, 0.0], 100, 1),
            node([0.0, 25.0], [-25.0, 3.0 * s], -50, 3),
            node([-60.0, 60.0 * s], [10.0, -10.0], 2000, 5),
            leaf(0),
            leaf(1),
            leaf(2),
            leaf(3),
        ],
        leaves: (0..16)
            .map(|i| if i % 5 == 0 { 0.7 } else { 0.1 })
            .collect(),
    };
    let four = forest(4, Some(3), vec![deep(1.0), deep(-0.5)]);
    [("two_classes.forest", two), ("four_classes.forest", four)]
        .into_iter()
        .map(|(n, f)| (n.to_owned(), f.to_bytes().unwrap()))
        .collect()
}

fn poses() -> Vec<Seed> {
    let line = |t: f32| {
        (0..17)
            .map(|b| format!("{} 0.{b} {t} 0 0 0 1", b as f32 * 0.01))
            .collect::<Vec<_>>()
            .join(" ")
    };
    vec![(
        "two.pose".into(),
        format!("{}\n{}\n", line(0.3), line(0.31)).into_bytes(),
    )]
}

/// The seeds `target` starts from that need no data: small files its format's writer makes.
pub fn generated_seeds(target: &str) -> Vec<Seed> {
    match target {
        "depth_png" | "label_png" | "nyu_png" => pngs(),
        "exr" => exrs(),
        "msra_bin" => msra(),
        "joints_icvl" => joints(16),
        "joints_nyu" => joints(14),
        "joints_msra" => msra_joints(),
        "recording" => recordings(),
        "oni" => onis(),
        "forest" => forests(),
        "model_json" => vec![("mean.json".into(), HandModel::mean().to_json().into_bytes())],
        "model_msgpack" => vec![("mean.msgpack".into(), HandModel::mean().to_msgpack())],
        "intel_pose" => poses(),
        _ => Vec::new(),
    }
}

/// The first `n` lines of the text file `data/rel` (line ends kept).
fn head(data: &Path, rel: &str, n: usize) -> Option<Vec<u8>> {
    let bytes = std::fs::read(data.join(rel)).ok()?;
    let end = bytes
        .iter()
        .enumerate()
        .filter(|&(_, &b)| b == b'\n')
        .nth(n - 1)
        .map_or(bytes.len(), |(i, _)| i + 1);
    Some(bytes[..end].to_vec())
}

/// A `w` x `h` crop at (`x`, `y`) of a frame, written back with `write`.
fn crop(
    name: &str,
    f: &DepthFrame,
    (x, y, w, h): (u32, u32, u32, u32),
    write: fn(&Path, &DepthFrame) -> handpose_depth::Result<()>,
) -> Seed {
    let depth = (0..h)
        .flat_map(|r| (0..w).map(move |c| (c, r)))
        .map(|(c, r)| f.depth()[((y + r) * f.width() + x + c) as usize])
        .collect();
    let small = DepthFrame::new(w, h, depth, f.intrinsics).unwrap();
    written(name, |p| write(p, &small).unwrap())
}

/// Seeds cut from the real data in `data` (`../shared/data`): small files whole, slices (the
/// first lines, the first bytes) or crops (re-encoded by our writers) of large ones. Missing
/// files give no seed.
pub fn shared_seeds(target: &str, data: &Path) -> Vec<Seed> {
    let named = |name: &str, bytes: Option<Vec<u8>>| bytes.map(|b| (name.to_owned(), b));
    let whole = |rel: &str| std::fs::read(data.join(rel)).ok();
    let first = |rel: &str, n: usize| whole(rel).map(|b| b[..n.min(b.len())].to_vec());
    let cropped = |name: &str, rel: &str, k: Intrinsics, at: (u32, u32, u32, u32)| {
        let p = data.join(rel);
        let read = if name.starts_with("nyu") {
            io::read_nyu_png(&p, &k)
        } else {
            io::read_depth_png(&p, &k)
        };
        let write: fn(&Path, &DepthFrame) -> handpose_depth::Result<()> = if name.starts_with("nyu")
        {
            |p, f| io::write_nyu_png(p, f)
        } else {
            |p, f| io::write_depth_png(p, f)
        };
        read.ok().map(|f| crop(name, &f, at, write))
    };
    let hands = "hands2017/image_D00000030.png";
    let sr305 = "sr305_ondris/20210326-231615/0.png";
    let nyu = "nyu/frames/depth_1_0000001.png";
    let seeds = match target {
        "depth_png" => vec![
            cropped(
                "hands2017_crop.png",
                hands,
                Intrinsics::BIGHAND,
                (280, 200, 24, 18),
            ),
            // The real file's header and first data, as its encoder wrote them.
            named("hands2017_first_2k.png", first(hands, 2048)),
            cropped(
                "sr305_crop.png",
                sr305,
                Intrinsics::SR305,
                (300, 220, 20, 16),
            ),
        ],
        "nyu_png" => vec![
            cropped("nyu_crop.png", nyu, Intrinsics::NYU, (300, 200, 20, 16)),
            named("nyu_first_2k.png", first(nyu, 2048)),
        ],
        "joints_icvl" => vec![
            named(
                "test_seq_1_head.txt",
                head(data, "icvl/groundtruth/test_seq_1.txt", 3),
            ),
            named(
                "icvl_test_head.txt",
                head(data, "icvl/groundtruth/icvl_test_groundtruth_label.txt", 3),
            ),
            named(
                "v2v_head.txt",
                head(data, "icvl/results/CVPR18_ICVL_V2V_PoseNet.txt", 2),
            ),
        ],
        "joints_nyu" => vec![named(
            "nyu_test_head.txt",
            head(data, "nyu/groundtruth/nyu_test_groundtruth_label.txt", 2),
        )],
        "oni" => vec![named("kinect_image_only.oni", whole("oni/recording.oni"))],
        "intel_json" => vec![named(
            "model_hand.json",
            whole("models/intel_hand_tracking_samples/model_hand.json"),
        )],
        "intel_pose" => vec![named(
            "hand_data_example_head.pose",
            head(
                data,
                "models/intel_hand_tracking_samples/hand_data_example.pose",
                2,
            ),
        )],
        _ => Vec::new(),
    };
    seeds.into_iter().flatten().collect()
}
