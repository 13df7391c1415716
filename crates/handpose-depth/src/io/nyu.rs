//! NYU's depth PNGs: 8-bit RGB with the millimetres packed into green (high byte) and blue.

use super::png::{decode_png, open_png, read_file};
use crate::{DepthFrame, Error, Intrinsics, Result};
use image::{ColorType, ImageDecoder};
use std::path::Path;

/// Reads an NYU depth frame: an 8-bit RGB PNG holding `depth = (G << 8) | B` millimetres.
///
/// NYU leaves red at 0 in every depth file; a non-zero red value means the file is something
/// else (the matching `rgb_*.png` colour image, say) and is reported as an error rather than
/// decoded into nonsense depth.
pub fn read_nyu_png(path: impl AsRef<Path>, intrinsics: &Intrinsics) -> Result<DepthFrame> {
    let path = path.as_ref();
    nyu_png_from_bytes(&read_file(path)?, path, intrinsics)
}

/// Decodes the bytes of an NYU depth PNG, as [`read_nyu_png`] reads a file; `path` only names
/// the source in errors.
pub fn nyu_png_from_bytes(
    bytes: &[u8],
    path: &Path,
    intrinsics: &Intrinsics,
) -> Result<DepthFrame> {
    let decoder = open_png(bytes, path)?;
    let (width, height) = decoder.dimensions();
    let color = decoder.color_type();
    if color != ColorType::Rgb8 {
        return Err(Error::format(
            path,
            format!(
                "expected an NYU depth PNG (8-bit RGB, depth in green and blue), found {color:?}"
            ),
        ));
    }
    let bytes = decode_png(path, decoder)?;
    let mut depth = Vec::with_capacity(width as usize * height as usize);
    for (i, px) in bytes.chunks_exact(3).enumerate() {
        if px[0] != 0 {
            let (x, y) = (i % width as usize, i / width as usize);
            return Err(Error::format(
                path,
                format!(
                    "pixel ({x}, {y}) has red = {}: NYU depth files keep red at 0, so this looks like a colour image",
                    px[0]
                ),
            ));
        }
        depth.push(u16::from(px[1]) << 8 | u16::from(px[2]));
    }
    DepthFrame::new(width, height, depth, *intrinsics)
}

/// Writes a frame in NYU's packed-RGB layout (R = 0, G = high byte, B = low byte).
pub fn write_nyu_png(path: impl AsRef<Path>, frame: &DepthFrame) -> Result<()> {
    let bytes: Vec<u8> = frame
        .depth()
        .iter()
        .flat_map(|&d| [0, (d >> 8) as u8, d as u8])
        .collect();
    super::png::write_png(
        path.as_ref(),
        &bytes,
        frame.width(),
        frame.height(),
        image::ExtendedColorType::Rgb8,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::tmp;

    #[test]
    fn nyu_round_trip_is_exact() {
        let dir = tmp();
        let p = dir.path().join("depth_1_0000001.png");
        let d = (0..48u32).map(|i| (i * 1361 % 65536) as u16).collect();
        let f = DepthFrame::new(8, 6, d, Intrinsics::NYU).unwrap();
        write_nyu_png(&p, &f).unwrap();
        assert_eq!(read_nyu_png(&p, &Intrinsics::NYU).unwrap(), f);
    }

    #[test]
    fn gray_and_red_images_are_refused() {
        let dir = tmp();
        let p = dir.path().join("gray.png");
        let f = DepthFrame::new(2, 2, vec![1, 2, 3, 4], Intrinsics::NYU).unwrap();
        crate::io::write_depth_png(&p, &f).unwrap();
        let e = read_nyu_png(&p, &Intrinsics::NYU).unwrap_err();
        assert!(e.to_string().contains("found L16"), "{e}");
        let q = dir.path().join("rgb.png");
        super::super::png::write_png(
            &q,
            &[0, 1, 2, 0, 1, 2, 9, 1, 2],
            3,
            1,
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
        let e = read_nyu_png(&q, &Intrinsics::NYU).unwrap_err();
        assert!(e.to_string().contains("pixel (2, 0) has red = 9"), "{e}");
    }
}
