//! Bad input to every reader: each case is a typed [`Error`] whose message names the file (and
//! the line, pixel or byte where it applies) and what was expected; none panics, none allocates
//! what a forged header asks for. Each test prints its message as a row of the table in
//! `docs/reliability.md` (`cargo test --release -p handpose-depth --test bad_input --
//! --nocapture --test-threads 1 | grep '^| '`).

use handpose_depth::io::{
    self, DepthUnit, read_depth_exr, read_depth_png, read_label_png, read_msra_bin, read_nyu_png,
    read_oni_info,
};
use handpose_depth::labels::parse_joint_text;
use handpose_depth::{
    DepthFrame, Error, Intrinsics, LabelImage, OniFile, Recorder, Recording, YAxis,
};
use handpose_testdata::bad_input::report;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};

/// Records the largest single allocation a thread asks for while it is watched.
struct Peak;

thread_local! {
    // `const` thread-locals need no allocation of their own.
    static WATCHING: Cell<bool> = const { Cell::new(false) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn note(size: usize) {
    if WATCHING.with(Cell::get) {
        LARGEST.with(|l| l.set(l.get().max(size)));
    }
}

// SAFETY: every call goes on unchanged to `System`, which keeps `GlobalAlloc`'s contract; the
// bookkeeping around it neither allocates nor unwinds (`const` thread-locals without
// destructors).
unsafe impl GlobalAlloc for Peak {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: our caller's guarantee for `alloc` (a layout of non-zero size) is `System`'s.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by this allocator with `layout`, so by `System`.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        // SAFETY: as for `dealloc`, and our caller guarantees `new_size` fits `realloc`'s terms.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Peak = Peak;

/// Runs `f`, failing if any single allocation it makes exceeds 16 MiB (a forged header's
/// size must not be reserved: 60000 x 60000 u16 would be 7.2 GB).
fn small_allocations<T>(f: impl FnOnce() -> T) -> T {
    LARGEST.with(|l| l.set(0));
    WATCHING.with(|w| w.set(true));
    let out = f();
    WATCHING.with(|w| w.set(false));
    let largest = LARGEST.with(Cell::get);
    assert!(largest <= 16 << 20, "an allocation of {largest} bytes");
    out
}

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("bad-input-")
        .tempdir()
        .unwrap()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn ramp(w: u32, h: u32) -> DepthFrame {
    let d = (0..w * h).map(|i| (300 + i % 700) as u16).collect();
    DepthFrame::new(w, h, d, Intrinsics::ICVL).unwrap()
}

fn png_bytes(dir: &Path) -> Vec<u8> {
    let p = dir.join("good.png");
    io::write_depth_png(&p, &ramp(64, 48)).unwrap();
    std::fs::read(p).unwrap()
}

/// CRC-32 (ISO-HDLC), as PNG chunks carry it.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG whose header (IHDR) announces `w` x `h` pixels of `depth` bits and `colour`, followed
/// by a few bytes of pixel data (the start of an empty zlib stream) and the end.
fn png_header_only(w: u32, h: u32, depth: u8, colour: u8) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let body = [kind, data].concat();
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[depth, colour, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x9C, 0x03, 0x00]);
    chunk(b"IEND", &[]);
    out
}

#[test]
fn a_truncated_depth_png() {
    let dir = tmp();
    let b = png_bytes(dir.path());
    let p = write(dir.path(), "cut.png", &b[..b.len() / 2]);
    let e = read_depth_png(&p, &Intrinsics::ICVL).unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report("depth PNG cut in half", &e, &["cut.png", "truncated"]);
}

#[test]
fn a_corrupt_depth_png() {
    let dir = tmp();
    let mut b = png_bytes(dir.path());
    let n = b.len();
    b[n / 2] ^= 0xFF;
    let p = write(dir.path(), "flipped.png", &b);
    let e = read_depth_png(&p, &Intrinsics::ICVL).unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report("depth PNG with one byte flipped", &e, &["flipped.png"]);
}

#[test]
fn an_eight_bit_png_as_depth() {
    let dir = tmp();
    let p = dir.path().join("labels.png");
    io::write_label_png(&p, &LabelImage::filled(4, 4, 3)).unwrap();
    let e = read_depth_png(&p, &Intrinsics::ICVL).unwrap_err();
    report(
        "8-bit grayscale PNG read as depth",
        &e,
        &["labels.png", "expected a 16-bit grayscale", "found 8-bit"],
    );
}

#[test]
fn an_rgb_png_as_depth() {
    let dir = tmp();
    let p = dir.path().join("rgb.png");
    io::write_nyu_png(&p, &ramp(4, 4)).unwrap();
    let e = read_depth_png(&p, &Intrinsics::ICVL).unwrap_err();
    report(
        "8-bit RGB PNG read as depth",
        &e,
        &["rgb.png", "found 8-bit RGB", "NYU reader"],
    );
}

#[test]
fn a_60000_by_60000_depth_png_header_allocates_nothing() {
    let dir = tmp();
    let p = write(
        dir.path(),
        "huge.png",
        &png_header_only(60_000, 60_000, 16, 0),
    );
    let e = small_allocations(|| read_depth_png(&p, &Intrinsics::ICVL)).unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report(
        "depth PNG header of 60000 x 60000 (4 bytes of pixel data)",
        &e,
        &["huge.png", "60000x60000", "at most 16384"],
    );
}

#[test]
fn a_sixteen_bit_png_as_labels() {
    let dir = tmp();
    let p = dir.path().join("depth.png");
    io::write_depth_png(&p, &ramp(4, 4)).unwrap();
    let e = read_label_png(&p).unwrap_err();
    report(
        "16-bit PNG read as labels",
        &e,
        &["depth.png", "expected an 8-bit grayscale label PNG"],
    );
}

#[test]
fn a_label_out_of_range() {
    let dir = tmp();
    let p = dir.path().join("l.png");
    let mut l = LabelImage::filled(5, 3, 2);
    l.labels_mut()[7] = 40;
    io::write_label_png(&p, &l).unwrap();
    let e = read_label_png(&p).unwrap_err();
    report(
        "label PNG with label 40 at pixel (2, 1)",
        &e,
        &["l.png", "pixel (2, 1)", "label 40", "0..=17"],
    );
}

#[test]
fn a_60000_by_60000_label_png_header_allocates_nothing() {
    let dir = tmp();
    let p = write(
        dir.path(),
        "huge.png",
        &png_header_only(60_000, 60_000, 8, 0),
    );
    let e = small_allocations(|| read_label_png(&p)).unwrap_err();
    report(
        "label PNG header of 60000 x 60000",
        &e,
        &["huge.png", "60000x60000"],
    );
}

#[test]
fn an_nyu_colour_image_as_depth() {
    let dir = tmp();
    let p = dir.path().join("rgb_1_0000001.png");
    // Red = 9 at pixel (2, 0): a colour image, not packed depth.
    let img = image::RgbImage::from_raw(3, 1, vec![0, 1, 2, 0, 1, 2, 9, 1, 2]).unwrap();
    img.save(&p).unwrap();
    let e = read_nyu_png(&p, &Intrinsics::NYU).unwrap_err();
    report(
        "NYU PNG whose red channel is not 0",
        &e,
        &["rgb_1_0000001.png", "pixel (2, 0) has red = 9"],
    );
}

#[test]
fn a_sixteen_bit_png_as_nyu() {
    let dir = tmp();
    let p = dir.path().join("gray.png");
    io::write_depth_png(&p, &ramp(4, 4)).unwrap();
    let e = read_nyu_png(&p, &Intrinsics::NYU).unwrap_err();
    report(
        "16-bit grayscale PNG read as NYU",
        &e,
        &["gray.png", "expected an NYU depth PNG", "found L16"],
    );
}

/// An uncompressed one-channel (`Z`) EXR in metres.
fn exr(dir: &Path, name: &str, w: usize, h: usize, values: Vec<f32>) -> PathBuf {
    use exr::prelude::*;
    let p = dir.join(name);
    let mut attributes = LayerAttributes::named("depth");
    attributes.other.insert(
        Text::from(io::EXR_UNIT_ATTRIBUTE),
        AttributeValue::Text(Text::from("m")),
    );
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    list.push(AnyChannel::new("Z", FlatSamples::F32(values)));
    let layer = Layer::new(
        (w, h),
        attributes,
        Encoding::UNCOMPRESSED,
        AnyChannels::sort(list),
    );
    Image::from_layer(layer).write().to_file(&p).unwrap();
    p
}

fn exr_with(value: f32, name: &str) -> Error {
    let dir = tmp();
    let p = exr(dir.path(), name, 3, 2, vec![0.5, 0.5, 0.5, 0.5, value, 0.5]);
    read_depth_exr(&p, &Intrinsics::ICVL).unwrap_err()
}

#[test]
fn nan_depth_in_exr() {
    let e = exr_with(f32::NAN, "nan.exr");
    report(
        "EXR with NaN at pixel (1, 1)",
        &e,
        &["nan.exr", "pixel (1, 1)", "finite number >= 0"],
    );
}

#[test]
fn infinite_depth_in_exr() {
    let e = exr_with(f32::INFINITY, "inf.exr");
    report(
        "EXR with +inf at pixel (1, 1)",
        &e,
        &["inf.exr", "pixel (1, 1)"],
    );
}

#[test]
fn negative_depth_in_exr() {
    let e = exr_with(-0.25, "neg.exr");
    report(
        "EXR with -0.25 m at pixel (1, 1)",
        &e,
        &["neg.exr", "pixel (1, 1)"],
    );
}

#[test]
fn a_truncated_exr() {
    let dir = tmp();
    let p = exr(dir.path(), "d.exr", 64, 32, vec![0.7; 64 * 32]);
    let b = std::fs::read(&p).unwrap();
    let q = write(dir.path(), "cut.exr", &b[..b.len() - 40]);
    let e = read_depth_exr(&q, &Intrinsics::ICVL).unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report("EXR cut 40 bytes short", &e, &["cut.exr"]);
}

#[test]
fn an_exr_without_a_unit() {
    use exr::prelude::*;
    let dir = tmp();
    let p = dir.path().join("nounit.exr");
    write_rgba_file(&p, 2, 2, |_, _| (0.5f32, 0.5f32, 0.5f32, 1.0f32)).unwrap();
    let e = read_depth_exr(&p, &Intrinsics::ICVL).unwrap_err();
    report(
        "EXR (RGBA) that states no depth unit",
        &e,
        &["nounit.exr", "metres or millimetres"],
    );
}

#[test]
fn a_60000_by_60000_exr_header_allocates_nothing() {
    let dir = tmp();
    let p = exr(dir.path(), "d.exr", 4, 4, vec![0.7; 16]);
    let mut b = std::fs::read(&p).unwrap();
    // The data window (box2i: x min, y min, x max, y max) moved to 60000 x 60000.
    let key = b"dataWindow\0box2i\0";
    let at = b.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    b[at + 8..at + 12].copy_from_slice(&59_999i32.to_le_bytes());
    b[at + 12..at + 16].copy_from_slice(&59_999i32.to_le_bytes());
    // And the chunk count that goes with one scan line a chunk, so that the header is
    // consistent and only its size is wrong.
    let key = b"chunkCount\0int\0";
    if let Some(at) = b.windows(key.len()).position(|w| w == key) {
        let at = at + key.len() + 4;
        b[at..at + 4].copy_from_slice(&60_000i32.to_le_bytes());
    }
    let q = write(dir.path(), "huge.exr", &b);
    let e = small_allocations(|| read_depth_exr(&q, &Intrinsics::ICVL)).unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report(
        "EXR header whose data window is 60000 x 60000",
        &e,
        &["huge.exr", "60000x60000"],
    );
}

fn msra_bytes(dir: &Path) -> Vec<u8> {
    let p = dir.join("good.bin");
    io::write_msra_bin(&p, &ramp(32, 24)).unwrap();
    std::fs::read(p).unwrap()
}

#[test]
fn a_truncated_msra_bin() {
    let dir = tmp();
    let b = msra_bytes(dir.path());
    let p = write(dir.path(), "000001_depth.bin", &b[..b.len() - 4]);
    let e = read_msra_bin(&p, &Intrinsics::MSRA).unwrap_err();
    report(
        "MSRA .bin 4 bytes short",
        &e,
        &["000001_depth.bin", "(truncated)"],
    );
}

#[test]
fn a_60000_by_60000_msra_header_allocates_nothing() {
    let dir = tmp();
    let mut b = msra_bytes(dir.path());
    b[0..4].copy_from_slice(&60_000u32.to_le_bytes());
    b[4..8].copy_from_slice(&60_000u32.to_le_bytes());
    let p = write(dir.path(), "huge.bin", &b);
    let e = small_allocations(|| read_msra_bin(&p, &Intrinsics::MSRA)).unwrap_err();
    report(
        "MSRA .bin header of 60000 x 60000",
        &e,
        &["huge.bin", "60000x60000"],
    );
}

#[test]
fn nan_depth_in_msra_bin() {
    let dir = tmp();
    let mut b = msra_bytes(dir.path());
    b[24..28].copy_from_slice(&f32::NAN.to_le_bytes());
    let p = write(dir.path(), "nan.bin", &b);
    let e = read_msra_bin(&p, &Intrinsics::MSRA).unwrap_err();
    report(
        "MSRA .bin with NaN in its first box pixel",
        &e,
        &["nan.bin", "pixel (0, 0)"],
    );
}

fn numbers(n: usize) -> String {
    (0..n)
        .map(|i| format!("{}.5", i + 1))
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn a_joint_line_with_missing_numbers() {
    let text = format!("a.png {}\nb.png {}\n", numbers(48), numbers(45));
    let e = parse_joint_text(&text, Path::new("test_seq_1.txt"), 16).unwrap_err();
    report(
        "ICVL joint line with 45 of 48 numbers",
        &e,
        &["test_seq_1.txt:2", "expected 48 numbers", "found 45"],
    );
}

#[test]
fn a_joint_line_with_an_extra_column() {
    let text = format!("{}\n{}\n{}\n", numbers(42), numbers(42), numbers(43));
    let e = parse_joint_text(&text, Path::new("nyu.txt"), 14).unwrap_err();
    report(
        "NYU joint line with a 43rd number",
        &e,
        &["nyu.txt:3", "expected 42", "found 43"],
    );
}

#[test]
fn double_carriage_returns_are_line_ends_not_errors() {
    // ICVL's own files end every line in \r\r\n: they parse, and a bad line is still named by
    // its line number.
    let text = format!("a.png {} \r\r\nb.png {} x\r\r\n", numbers(48), numbers(48));
    let e = parse_joint_text(&text, Path::new("test_seq_2.txt"), 16).unwrap_err();
    report(
        "ICVL `\\r\\r\\n` lines, the second with a stray word",
        &e,
        &["test_seq_2.txt:2", "\"x\""],
    );
    let ok = parse_joint_text(&text.replace(" x", ""), Path::new("t.txt"), 16).unwrap();
    assert_eq!(ok.len(), 2);
}

#[test]
fn nan_in_a_joint_file() {
    let text = format!("{} NaN 1 2\n", numbers(45));
    let e = parse_joint_text(&text, Path::new("pred.txt"), 16).unwrap_err();
    report(
        "prediction line with NaN",
        &e,
        &["pred.txt:1", "non-finite value \"NaN\""],
    );
}

#[test]
fn an_empty_joint_file() {
    let e = parse_joint_text("\r\n\n", Path::new("empty.txt"), 16).unwrap_err();
    report("empty joint file", &e, &["empty.txt", "no joint lines"]);
}

#[test]
fn an_msra_joint_file_with_a_forged_frame_count_allocates_nothing() {
    // The count used to size the frame vector before any frame was read.
    let text = format!("99999999999999999\n{}\n", numbers(63));
    let e = small_allocations(|| io::parse_msra_joints(&text, Path::new("joint.txt"))).unwrap_err();
    report(
        "MSRA joint.txt announcing 99999999999999999 frames, holding 1",
        &e,
        &[
            "joint.txt:2",
            "announces 99999999999999999 frames, the file has 1",
        ],
    );
}

#[test]
fn an_msra_joint_line_with_nan() {
    let text = format!("1\n{} nan\n", numbers(62));
    let e = io::parse_msra_joints(&text, Path::new("joint.txt")).unwrap_err();
    report(
        "MSRA joint.txt line with nan",
        &e,
        &["joint.txt:2", "expected a number, found \"nan\""],
    );
}

fn recording(dir: &Path) -> PathBuf {
    let out = dir.join("rec");
    let mut rec = Recorder::create(&out, Intrinsics::ICVL).unwrap();
    rec.write(&ramp(8, 6)).unwrap();
    rec.finish().unwrap()
}

fn edit_manifest(dir: &Path, from: &str, to: &str) {
    let m = dir.join("manifest.json");
    let text = std::fs::read_to_string(&m).unwrap();
    assert!(text.contains(from), "{text}");
    std::fs::write(&m, text.replacen(from, to, 1)).unwrap();
}

#[test]
fn a_recording_without_a_manifest() {
    let dir = tmp();
    let e = Recording::open(dir.path()).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    report(
        "recording folder without manifest.json",
        &e,
        &["manifest.json"],
    );
}

#[test]
fn a_truncated_manifest() {
    let dir = tmp();
    let rec = recording(dir.path());
    let m = rec.join("manifest.json");
    let text = std::fs::read_to_string(&m).unwrap();
    std::fs::write(&m, &text[..text.len() / 2]).unwrap();
    let e = Recording::open(&rec).unwrap_err();
    assert!(matches!(e, Error::Parse { .. }));
    report(
        "recording manifest cut in half",
        &e,
        &["manifest.json:", "not a recording manifest"],
    );
}

#[test]
fn a_manifest_of_another_version() {
    let dir = tmp();
    let rec = recording(dir.path());
    edit_manifest(&rec, "\"version\": 1", "\"version\": 2");
    let e = Recording::open(&rec).unwrap_err();
    report(
        "recording manifest of version 2",
        &e,
        &[
            "manifest.json",
            "version 2",
            "expected \"handpose-recording\" version 1",
        ],
    );
}

#[test]
fn zero_intrinsics_in_a_manifest() {
    let dir = tmp();
    let rec = recording(dir.path());
    edit_manifest(&rec, "\"fx\": 240.99", "\"fx\": 0.0");
    let e = Recording::open(&rec).unwrap_err();
    report(
        "recording manifest with fx = 0",
        &e,
        &["manifest.json", "intrinsics", "fx = 0"],
    );
}

#[test]
fn nan_intrinsics_in_a_manifest() {
    // JSON has no NaN; serde_json writes it as null, which is refused with its line.
    let dir = tmp();
    let rec = recording(dir.path());
    edit_manifest(&rec, "\"fy\": 240.96", "\"fy\": null");
    let e = Recording::open(&rec).unwrap_err();
    assert!(matches!(e, Error::Parse { .. }));
    report(
        "recording manifest with fy = null (NaN)",
        &e,
        &["manifest.json:"],
    );
}

#[test]
fn a_truncated_recording_frame() {
    let dir = tmp();
    let rec = recording(dir.path());
    let f = rec.join("frames/000000.png");
    let b = std::fs::read(&f).unwrap();
    std::fs::write(&f, &b[..b.len() / 2]).unwrap();
    let e = Recording::open(&rec).unwrap().next().unwrap().unwrap_err();
    report(
        "recording frame PNG cut in half",
        &e,
        &["000000.png", "truncated"],
    );
}

#[test]
fn zero_and_nan_intrinsics_make_no_frame() {
    for (k, needle) in [
        (
            Intrinsics {
                fx: 0.0,
                ..Intrinsics::ICVL
            },
            "fx = 0",
        ),
        (
            Intrinsics {
                cy: f32::NAN,
                y_axis: YAxis::Up,
                ..Intrinsics::ICVL
            },
            "cy = NaN",
        ),
    ] {
        let e = DepthFrame::new(2, 1, vec![500, 600], k).unwrap_err();
        assert!(matches!(e, Error::InvalidParameter { .. }));
        report(
            &format!("a frame built with intrinsics {needle}"),
            &e,
            &[needle],
        );
    }
    let dir = tmp();
    let p = dir.path().join("d.png");
    io::write_depth_png(&p, &ramp(4, 4)).unwrap();
    let k = Intrinsics {
        fy: -1.0,
        ..Intrinsics::ICVL
    };
    assert!(read_depth_png(&p, &k).is_err());
}

#[test]
fn an_empty_frame_is_refused_by_the_recorder() {
    let dir = tmp();
    let mut rec = Recorder::create(dir.path().join("rec"), Intrinsics::ICVL).unwrap();
    let e = rec
        .write(&DepthFrame::empty(0, 0, Intrinsics::ICVL))
        .unwrap_err();
    assert!(matches!(e, Error::Format { .. }));
    report(
        "a 0 x 0 frame given to the recorder",
        &e,
        &["000000.png", "0x0", "at least 1x1"],
    );
}

#[test]
fn an_all_zero_frame_reads_back_as_a_frame_without_readings() {
    // Not an error at this layer: "no reading anywhere" is a valid frame; the tracker reports
    // it as no hand.
    let dir = tmp();
    let p = dir.path().join("zero.png");
    io::write_depth_png(&p, &DepthFrame::empty(16, 8, Intrinsics::ICVL)).unwrap();
    let f = read_depth_png(&p, &Intrinsics::ICVL).unwrap();
    assert_eq!((f.valid_count(), f.depth_range()), (0, None));
    let p = dir.path().join("zero.bin");
    io::write_msra_bin(&p, &DepthFrame::empty(16, 8, Intrinsics::MSRA)).unwrap();
    assert_eq!(
        read_msra_bin(&p, &Intrinsics::MSRA).unwrap().valid_count(),
        0
    );
}

fn oni_fixture() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/dummy_depth_5frames.oni"
    ))
}

#[test]
fn a_foreign_file_as_oni() {
    let dir = tmp();
    let p = write(dir.path(), "x.oni", b"\x89PNG\r\n\x1a\n0000000000000000");
    let e = read_oni_info(&p).unwrap_err();
    report("PNG bytes read as .oni", &e, &["x.oni", "NI10"]);
}

#[test]
fn a_truncated_oni() {
    let dir = tmp();
    let b = std::fs::read(oni_fixture()).unwrap();
    let last = read_oni_info(oni_fixture()).unwrap().frames[4];
    let p = write(dir.path(), "cut.oni", &b[..last.offset + 10]);
    let e = read_oni_info(&p).unwrap_err();
    report(
        ".oni cut inside its last frame",
        &e,
        &["cut.oni", "truncated", "at byte"],
    );
}

#[test]
fn a_corrupt_oni_record() {
    let dir = tmp();
    let mut b = std::fs::read(oni_fixture()).unwrap();
    let first = read_oni_info(oni_fixture()).unwrap().frames[0];
    // The magic of the record after the first frame.
    let at = first.offset + first.len;
    b[at] = b'X';
    let p = write(dir.path(), "bad.oni", &b);
    let e = read_oni_info(&p).unwrap_err();
    report(
        ".oni with a record's NIR magic overwritten",
        &e,
        &["bad.oni", &format!("no record (NIR) at byte {at}")],
    );
}

#[test]
fn a_corrupt_oni_frame() {
    let dir = tmp();
    let mut b = std::fs::read(oni_fixture()).unwrap();
    let first = read_oni_info(oni_fixture()).unwrap().frames[0];
    for x in &mut b[first.offset + 50..first.offset + first.len] {
        *x = 0xFF;
    }
    let p = write(dir.path(), "frame.oni", &b);
    let e = OniFile::open(&p).unwrap().next().unwrap().unwrap_err();
    report(
        ".oni whose first 16zT frame is overwritten",
        &e,
        &["frame.oni", "frame 1", &format!("byte {}", first.offset)],
    );
}

#[test]
fn a_60000_by_60000_oni_stream_allocates_nothing() {
    let dir = tmp();
    let mut b = std::fs::read(oni_fixture()).unwrap();
    let key = b"xnMapOutputMode\0";
    let at = b.windows(key.len()).position(|w| w == key).unwrap() + key.len();
    // The value: u32 size, then x resolution, y resolution, fps.
    b[at + 4..at + 8].copy_from_slice(&60_000u32.to_le_bytes());
    b[at + 8..at + 12].copy_from_slice(&60_000u32.to_le_bytes());
    let p = write(dir.path(), "huge.oni", &b);
    let e = small_allocations(|| OniFile::open(&p)).unwrap_err();
    report(
        ".oni depth stream announcing 60000 x 60000",
        &e,
        &["huge.oni", "60000x60000"],
    );
}

#[test]
fn a_depth_unit_of_zero_or_nan() {
    for v in [0.0, f64::NAN] {
        let e = DepthUnit::new(v).unwrap_err();
        report(&format!("depth unit of {v} mm"), &e, &["mm_per_unit"]);
    }
}
