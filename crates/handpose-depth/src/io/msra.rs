//! MSRA 2015 (Sun et al.) depth `.bin` files and `joint.txt` ground truth.

use super::limits::check_frame_size;
use crate::{DepthFrame, Error, Intrinsics, Result};
use nalgebra::Point3;
use std::path::Path;

const HEADER_BYTES: usize = 24;

/// Reads an MSRA 2015 `.bin` depth frame.
///
/// The file is six little-endian `u32` (`width height left top right bottom`), then
/// `(right - left) * (bottom - top)` little-endian `f32` millimetres, row-major over the box
/// `[left, right) x [top, bottom)`; pixels outside the box have no reading (0).
pub fn read_msra_bin(path: impl AsRef<Path>, intrinsics: &Intrinsics) -> Result<DepthFrame> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    msra_bin_from_bytes(&bytes, path, intrinsics)
}

/// Decodes the bytes of an MSRA 2015 `.bin`, as [`read_msra_bin`] reads a file; `path` only
/// names the source in errors.
pub fn msra_bin_from_bytes(
    bytes: &[u8],
    path: &Path,
    intrinsics: &Intrinsics,
) -> Result<DepthFrame> {
    if bytes.len() < HEADER_BYTES {
        return Err(Error::format(
            path,
            format!(
                "truncated MSRA .bin: {} bytes, the header alone is {HEADER_BYTES}",
                bytes.len()
            ),
        ));
    }
    let h: Vec<u32> = bytes[..HEADER_BYTES]
        .chunks_exact(4)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let (width, height, left, top, right, bottom) = (h[0], h[1], h[2], h[3], h[4], h[5]);
    check_frame_size(path, "the MSRA .bin header", width.into(), height.into())?;
    if left > right || right > width || top > bottom || bottom > height {
        return Err(Error::format(
            path,
            format!(
                "not an MSRA .bin header: image {width}x{height}, box left {left} top {top} right {right} bottom {bottom} (expected 0 <= left <= right <= width, 0 <= top <= bottom <= height)"
            ),
        ));
    }
    let (bw, bh) = ((right - left) as usize, (bottom - top) as usize);
    let expected = HEADER_BYTES + 4 * bw * bh;
    if bytes.len() != expected {
        return Err(Error::format(
            path,
            format!(
                "MSRA .bin with a {bw}x{bh} box should be {expected} bytes, found {}{}",
                bytes.len(),
                if bytes.len() < expected {
                    " (truncated)"
                } else {
                    ""
                }
            ),
        ));
    }
    let mut depth = vec![0u16; width as usize * height as usize];
    for (i, b) in bytes[HEADER_BYTES..].chunks_exact(4).enumerate() {
        let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        let (x, y) = (left + (i % bw) as u32, top + (i / bw) as u32);
        depth[y as usize * width as usize + x as usize] =
            crate::io::DepthUnit::MILLIMETRE.to_mm(f64::from(v), path, x, y)?;
    }
    DepthFrame::new(width, height, depth, *intrinsics)
}

/// Writes a frame as an MSRA 2015 `.bin`, boxing the pixels that have a reading (an empty
/// frame gets an empty box).
pub fn write_msra_bin(path: impl AsRef<Path>, frame: &DepthFrame) -> Result<()> {
    let path = path.as_ref();
    let (w, h) = (frame.width(), frame.height());
    let (mut left, mut top, mut right, mut bottom) = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if frame.depth()[(y * w + x) as usize] != 0 {
                left = left.min(x);
                right = right.max(x + 1);
                top = top.min(y);
                bottom = bottom.max(y + 1);
            }
        }
    }
    if right == 0 {
        (left, top) = (0, 0);
    }
    let mut out = Vec::with_capacity(HEADER_BYTES + 4 * ((right - left) * (bottom - top)) as usize);
    for v in [w, h, left, top, right, bottom] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for y in top..bottom {
        for x in left..right {
            let d = frame.depth()[(y * w + x) as usize];
            out.extend_from_slice(&f32::from(d).to_le_bytes());
        }
    }
    std::fs::write(path, out).map_err(|e| Error::io(path, e))
}

/// Reads an MSRA 2015 `joint.txt`: the frame count on the first line, then 21 joints x
/// (x, y, z) mm a line.
///
/// The file's z is negative in front of the camera; it is negated here so that every returned
/// point has z > 0 forward and y up, the frame [`Intrinsics::MSRA`] projects
/// (`Intrinsics::MSRA.xyz_to_uvd` gives pixel coordinates), as deep-prior-pp does.
pub fn read_msra_joints(path: impl AsRef<Path>) -> Result<Vec<Vec<Point3<f32>>>> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_msra_joints(&text, path)
}

/// Parses the text of an MSRA `joint.txt`; `path` only names the source in errors.
pub fn parse_msra_joints(text: &str, path: &Path) -> Result<Vec<Vec<Point3<f32>>>> {
    const JOINTS: usize = 21;
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let (first_no, first) = lines
        .next()
        .ok_or_else(|| Error::format(path, "empty MSRA joint file"))?;
    let count: usize = first.parse().map_err(|_| {
        Error::parse(
            path,
            first_no,
            format!("expected the frame count (one integer), found {first:?}"),
        )
    })?;
    // Not `with_capacity(count)`: the count is the file's claim, and a forged one must not
    // reserve memory; the check below compares it with the lines actually there.
    let mut frames = Vec::new();
    let mut last_no = first_no;
    for (no, line) in lines {
        last_no = no;
        let values = line
            .split_whitespace()
            .map(|t| {
                t.parse::<f32>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        Error::parse(path, no, format!("expected a number, found {t:?}"))
                    })
            })
            .collect::<Result<Vec<f32>>>()?;
        if values.len() != JOINTS * 3 {
            return Err(Error::parse(
                path,
                no,
                format!(
                    "expected {} numbers ({JOINTS} joints x 3), found {}",
                    JOINTS * 3,
                    values.len()
                ),
            ));
        }
        frames.push(
            values
                .chunks_exact(3)
                .map(|c| Point3::new(c[0], c[1], -c[2]))
                .collect(),
        );
    }
    if frames.len() != count {
        return Err(Error::parse(
            path,
            last_no,
            format!(
                "line 1 announces {count} frames, the file has {}",
                frames.len()
            ),
        ));
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::tmp;

    fn frame() -> DepthFrame {
        let mut f = DepthFrame::empty(320, 240, Intrinsics::MSRA);
        for y in 100..140 {
            for x in 150..175 {
                f.depth_mut()[y * 320 + x] = (300 + x + y) as u16;
            }
        }
        f
    }

    #[test]
    fn msra_bin_round_trip_is_exact_and_boxes_the_hand() {
        let dir = tmp();
        let p = dir.path().join("000000_depth.bin");
        let f = frame();
        write_msra_bin(&p, &f).unwrap();
        assert_eq!(std::fs::metadata(&p).unwrap().len(), 24 + 4 * 25 * 40);
        assert_eq!(read_msra_bin(&p, &Intrinsics::MSRA).unwrap(), f);
        let empty = DepthFrame::empty(320, 240, Intrinsics::MSRA);
        write_msra_bin(&p, &empty).unwrap();
        assert_eq!(read_msra_bin(&p, &Intrinsics::MSRA).unwrap(), empty);
    }

    #[test]
    fn truncated_oversized_and_bad_headers_are_errors() {
        let dir = tmp();
        let p = dir.path().join("a.bin");
        write_msra_bin(&p, &frame()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let mut bad_box = bytes.clone();
        bad_box[16..20].copy_from_slice(&400u32.to_le_bytes()); // right > width
        let mut nan = bytes.clone();
        nan[24..28].copy_from_slice(&f32::NAN.to_le_bytes());
        for (name, data, needle) in [
            ("short.bin", bytes[..10].to_vec(), "header alone"),
            ("cut.bin", bytes[..bytes.len() - 4].to_vec(), "(truncated)"),
            (
                "long.bin",
                [bytes.clone(), vec![0; 4]].concat(),
                "found 4028",
            ),
            ("box.bin", bad_box, "right 400"),
            ("nan.bin", nan, "pixel (150, 100)"),
        ] {
            let q = dir.path().join(name);
            std::fs::write(&q, data).unwrap();
            let e = read_msra_bin(&q, &Intrinsics::MSRA).unwrap_err();
            assert!(e.to_string().contains(needle), "{name}: {e}");
        }
    }

    #[test]
    fn joint_txt_parses_and_negates_z() {
        let line: Vec<String> = (0..63).map(|i| format!("{}", -(i as f32) - 0.5)).collect();
        let text = format!("2\r\n{l}\r\n{l}\r\n", l = line.join(" "));
        let frames = parse_msra_joints(&text, Path::new("joint.txt")).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[1][20], Point3::new(-60.5, -61.5, 62.5));
    }

    #[test]
    fn joint_txt_count_mismatches_are_errors() {
        let line: Vec<String> = (0..63).map(|i| i.to_string()).collect();
        let l = line.join(" ");
        let e = parse_msra_joints(&format!("3\n{l}\n{l}\n"), Path::new("j.txt")).unwrap_err();
        assert!(
            e.to_string().contains("announces 3 frames, the file has 2"),
            "{e}"
        );
        let e = parse_msra_joints(
            &format!("1\n{}\n", line[..60].join(" ")),
            Path::new("j.txt"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("j.txt:2") && e.to_string().contains("found 60"),
            "{e}"
        );
        let e = parse_msra_joints("two\n", Path::new("j.txt")).unwrap_err();
        assert!(e.to_string().contains("frame count"), "{e}");
    }
}
