//! Inputs the fuzzing of `handpose-depth`'s readers found (or its oracles exposed), kept in
//! `fixtures/fuzz/<target>/` and read here through the readers' file entry points: each must be
//! refused with the typed error and message given, and never panic. Needs no data.

use handpose_depth::Error;
use handpose_depth::io;
use std::path::PathBuf;

fn fixture(target: &str, name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/fuzz"))
        .join(target)
        .join(name)
}

/// The streamed reader (`read_oni_info`, which `OniFile` uses) parsed the records' fields with
/// the payloads cut out, so that an error past a frame named a byte short by the payloads
/// before it (here 785 = 3450 - 2665, the first frame's size); both readers now share one
/// record parser and name the file's byte.
#[test]
fn an_oni_error_past_a_frame_names_the_files_byte() {
    let p = fixture("oni", "node_after_frame_malformed.oni");
    let expected = "corrupt OpenNI recording: node record at byte 3450 is malformed";
    let streamed = io::read_oni_info(&p).unwrap_err();
    assert!(matches!(streamed, Error::Format { .. }), "{streamed:?}");
    assert!(streamed.to_string().ends_with(expected), "{streamed}");
    let bytes = std::fs::read(&p).unwrap();
    let parsed = io::parse_oni_info(&bytes, &p).unwrap_err();
    assert_eq!(parsed.to_string(), streamed.to_string());
}

/// Without the magic, the streamed reader went on to the records and said "no record (NIR)";
/// both readers now check the file header first.
#[test]
fn an_oni_file_without_its_magic_is_refused_as_such_by_both_readers() {
    let p = fixture("oni", "no_magic.oni");
    let expected = "not an OpenNI recording: expected the magic NI10 and a 24-byte header";
    let streamed = io::read_oni_info(&p).unwrap_err();
    assert!(streamed.to_string().ends_with(expected), "{streamed}");
    let parsed = io::parse_oni_info(&std::fs::read(&p).unwrap(), &p).unwrap_err();
    assert_eq!(parsed.to_string(), streamed.to_string());
}

/// AFL++ found (exr target, after 1.86 M executions) a file on which the `exr` crate's own
/// debug assertion fails inside its decoder (`line should have been filtered`, exr 1.74.3
/// `image/read/samples.rs:113`): a panic out of `read_depth_exr_with` in any build with debug
/// assertions (`cargo test`'s default profile, the fuzzer's build). The reader now catches it as
/// the file's format error. Without debug assertions the decoder goes on and the file, which
/// states no unit, reads with the fallback unit; without one it is refused either way.
#[test]
fn an_exr_file_that_trips_the_decoders_assertion_is_a_format_error() {
    let p = fixture("exr", "level_assertion.exr");
    let k = handpose_depth::Intrinsics::ICVL;
    let strict = io::read_depth_exr(&p, &k).unwrap_err();
    assert!(matches!(strict, Error::Format { .. }), "{strict:?}");
    assert!(
        strict.to_string().contains("level_assertion.exr: "),
        "{strict}"
    );
    let lenient = io::read_depth_exr_with(&p, &k, io::DepthUnit::MILLIMETRE);
    if cfg!(debug_assertions) {
        let e = lenient.unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, Error::Format { .. }), "{e:?}");
        assert!(
            m.contains("level_assertion.exr: not a readable OpenEXR depth file: the decoder failed on it (assertion `left == right` failed: line should have been filtered"),
            "{m}"
        );
    }
}
