//! 16-bit grayscale depth PNGs and 8-bit grayscale label PNGs.

use super::DepthUnit;
use super::limits::check_frame_size;
use crate::{DepthFrame, Error, Intrinsics, LabelImage, Result};
use image::codecs::png::{CompressionType, FilterType, PngDecoder, PngEncoder};
use image::{ColorType, ExtendedColorType, ImageDecoder, ImageEncoder, ImageError};
use std::fs::File;
use std::io::{BufWriter, Cursor, Write};
use std::path::Path;

/// The bytes of the file at `path`, a missing or unreadable file as [`Error::Io`].
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// A PNG decoder over a file's bytes, reporting anything the PNG decoder rejects (bad
/// signature, truncation, CRC) as [`Error::Format`] naming `path`.
pub(crate) fn open_png<'a>(bytes: &'a [u8], path: &Path) -> Result<PngDecoder<Cursor<&'a [u8]>>> {
    PngDecoder::new(Cursor::new(bytes)).map_err(|e| image_error(path, e))
}

/// Decodes the whole image into native-endian bytes, once its header's size is one a frame
/// may have (a forged header must not make this allocate gigabytes).
pub(crate) fn decode_png(path: &Path, decoder: PngDecoder<Cursor<&[u8]>>) -> Result<Vec<u8>> {
    let (width, height) = decoder.dimensions();
    check_frame_size(path, "the PNG header", width.into(), height.into())?;
    let mut bytes = vec![0u8; decoder.total_bytes() as usize];
    decoder
        .read_image(&mut bytes)
        .map_err(|e| image_error(path, e))?;
    Ok(bytes)
}

pub(crate) fn image_error(path: &Path, e: ImageError) -> Error {
    match e {
        ImageError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            Error::format(path, "truncated PNG (the file ends before the image does)")
        }
        ImageError::IoError(io) => Error::io(path, io),
        other => Error::format(path, format!("not a readable PNG: {other}")),
    }
}

fn describe(c: ColorType) -> &'static str {
    match c {
        ColorType::L8 => "8-bit grayscale",
        ColorType::La8 => "8-bit grayscale with alpha",
        ColorType::Rgb8 => "8-bit RGB",
        ColorType::Rgba8 => "8-bit RGBA",
        ColorType::L16 => "16-bit grayscale",
        ColorType::La16 => "16-bit grayscale with alpha",
        ColorType::Rgb16 => "16-bit RGB",
        ColorType::Rgba16 => "16-bit RGBA",
        _ => "floating-point colour",
    }
}

/// Reads a 16-bit single-channel depth PNG whose values are millimetres.
///
/// Errors on anything else: an 8-bit PNG (a visualisation, or depth quantised to an unknown
/// scale: its meaning is not certain, so it is not converted), RGB (NYU's packed depth has its
/// own reader, [`read_nyu_png`](crate::io::read_nyu_png)), truncated or corrupt files.
pub fn read_depth_png(path: impl AsRef<Path>, intrinsics: &Intrinsics) -> Result<DepthFrame> {
    read_depth_png_with(path, intrinsics, DepthUnit::MILLIMETRE)
}

/// Reads a 16-bit single-channel depth PNG whose values are in `unit` (e.g.
/// [`DepthUnit::SR305`]), converting them to whole millimetres.
pub fn read_depth_png_with(
    path: impl AsRef<Path>,
    intrinsics: &Intrinsics,
    unit: DepthUnit,
) -> Result<DepthFrame> {
    let path = path.as_ref();
    depth_png_from_bytes(&read_file(path)?, path, intrinsics, unit)
}

/// Decodes the bytes of a 16-bit depth PNG whose values are in `unit`, as
/// [`read_depth_png_with`] reads a file; `path` only names the source in errors.
pub fn depth_png_from_bytes(
    bytes: &[u8],
    path: &Path,
    intrinsics: &Intrinsics,
    unit: DepthUnit,
) -> Result<DepthFrame> {
    let decoder = open_png(bytes, path)?;
    let (width, height) = decoder.dimensions();
    let color = decoder.color_type();
    if color != ColorType::L16 {
        let hint = match color {
            ColorType::L8 => {
                ": 8-bit values cannot hold millimetre depth and their scale is unknown, so they are not converted"
            }
            ColorType::Rgb8 | ColorType::Rgba8 => {
                ": if this is an NYU frame (depth packed into green and blue), read it with the NYU reader"
            }
            _ => "",
        };
        return Err(Error::format(
            path,
            format!(
                "expected a 16-bit grayscale depth PNG, found {}{hint}",
                describe(color)
            ),
        ));
    }
    let bytes = decode_png(path, decoder)?;
    let raw = bytes
        .chunks_exact(2)
        .map(|b| u16::from_ne_bytes([b[0], b[1]]));
    let depth: Vec<u16> = if unit.is_millimetre() {
        raw.collect()
    } else {
        raw.enumerate()
            .map(|(i, v)| {
                let (x, y) = ((i % width as usize) as u32, (i / width as usize) as u32);
                unit.to_mm(f64::from(v), path, x, y)
            })
            .collect::<Result<_>>()?
    };
    DepthFrame::new(width, height, depth, *intrinsics)
}

/// Writes a frame as a 16-bit grayscale PNG in millimetres (lossless; reads back exactly).
pub fn write_depth_png(path: impl AsRef<Path>, frame: &DepthFrame) -> Result<()> {
    let path = path.as_ref();
    let bytes: Vec<u8> = frame.depth().iter().flat_map(|d| d.to_ne_bytes()).collect();
    write_png(
        path,
        &bytes,
        frame.width(),
        frame.height(),
        ExtendedColorType::L16,
    )
}

/// The largest class a label PNG holds besides [`LabelImage::NONE`]: the hand's 17 bones are
/// 0..=16 and the background is 17 (`docs/formats.md`).
pub const MAX_LABEL: u8 = 17;

/// Reads an 8-bit grayscale label PNG: one class a pixel, bones 0..=16, 17 background,
/// [`LabelImage::NONE`] for none. Any other value is an error naming the pixel (a picture of
/// the labels, or a file of another label set, rather than labels).
pub fn read_label_png(path: impl AsRef<Path>) -> Result<LabelImage> {
    let path = path.as_ref();
    label_png_from_bytes(&read_file(path)?, path)
}

/// Decodes the bytes of a label PNG, as [`read_label_png`] reads a file; `path` only names the
/// source in errors.
pub fn label_png_from_bytes(bytes: &[u8], path: &Path) -> Result<LabelImage> {
    let decoder = open_png(bytes, path)?;
    let (width, height) = decoder.dimensions();
    let color = decoder.color_type();
    if color != ColorType::L8 {
        return Err(Error::format(
            path,
            format!(
                "expected an 8-bit grayscale label PNG, found {}",
                describe(color)
            ),
        ));
    }
    let bytes = decode_png(path, decoder)?;
    if let Some(i) = bytes
        .iter()
        .position(|&l| l > MAX_LABEL && l != LabelImage::NONE)
    {
        let (x, y) = (i % width as usize, i / width as usize);
        return Err(Error::format(
            path,
            format!(
                "pixel ({x}, {y}) has label {}: expected 0..={MAX_LABEL} (bones, background) or {} (none)",
                bytes[i],
                LabelImage::NONE
            ),
        ));
    }
    LabelImage::new(width, height, bytes)
}

/// Writes a label image as an 8-bit grayscale PNG.
pub fn write_label_png(path: impl AsRef<Path>, labels: &LabelImage) -> Result<()> {
    write_png(
        path.as_ref(),
        labels.labels(),
        labels.width(),
        labels.height(),
        ExtendedColorType::L8,
    )
}

pub(crate) fn write_png(
    path: &Path,
    bytes: &[u8],
    width: u32,
    height: u32,
    color: ExtendedColorType,
) -> Result<()> {
    let file = File::create(path).map_err(|e| Error::io(path, e))?;
    let mut out = BufWriter::new(file);
    // Fast compression: frames are written in bulk by the dataset generator and recorder.
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(bytes, width, height, color)
        .map_err(|e| match e {
            ImageError::IoError(io) => Error::io(path, io),
            other => Error::format(path, format!("cannot encode PNG: {other}")),
        })?;
    out.flush().map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::tmp;

    fn ramp(w: u32, h: u32) -> DepthFrame {
        let d = (0..w * h).map(|i| (i * 977 % 65536) as u16).collect();
        DepthFrame::new(w, h, d, Intrinsics::ICVL).unwrap()
    }

    #[test]
    fn depth_png_round_trip_is_exact() {
        let dir = tmp();
        let p = dir.path().join("d.png");
        let f = ramp(37, 11);
        write_depth_png(&p, &f).unwrap();
        assert_eq!(read_depth_png(&p, &Intrinsics::ICVL).unwrap(), f);
    }

    #[test]
    fn label_png_round_trip_is_exact() {
        let dir = tmp();
        let p = dir.path().join("l.png");
        let l = LabelImage::new(5, 3, (0..15).map(|i| [0, 16, 17, 255][i % 4]).collect()).unwrap();
        write_label_png(&p, &l).unwrap();
        assert_eq!(read_label_png(&p).unwrap(), l);
    }

    #[test]
    fn eight_bit_png_is_refused_as_depth_and_sixteen_bit_as_labels() {
        let dir = tmp();
        let p8 = dir.path().join("l.png");
        write_label_png(&p8, &LabelImage::filled(4, 4, 3)).unwrap();
        let e = read_depth_png(&p8, &Intrinsics::ICVL).unwrap_err();
        assert!(e.to_string().contains("found 8-bit grayscale"), "{e}");
        let p16 = dir.path().join("d.png");
        write_depth_png(&p16, &ramp(4, 4)).unwrap();
        let e = read_label_png(&p16).unwrap_err();
        assert!(e.to_string().contains("found 16-bit grayscale"), "{e}");
    }

    #[test]
    fn truncated_and_corrupt_pngs_are_format_errors() {
        let dir = tmp();
        let p = dir.path().join("d.png");
        write_depth_png(&p, &ramp(64, 64)).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        for (name, data) in [
            ("cut.png", bytes[..bytes.len() / 2].to_vec()),
            ("header.png", bytes[..20].to_vec()),
            ("text.png", b"this is not a png".to_vec()),
            ("flipped.png", {
                let mut b = bytes.clone();
                let n = b.len();
                b[n / 2] ^= 0xff; // breaks the data chunk's CRC / deflate stream
                b
            }),
        ] {
            let q = dir.path().join(name);
            std::fs::write(&q, data).unwrap();
            let e = read_depth_png(&q, &Intrinsics::ICVL).unwrap_err();
            assert!(matches!(e, Error::Format { .. }), "{name}: {e:?}");
            assert!(e.to_string().contains(name), "{name}: {e}");
        }
        let e = read_depth_png(dir.path().join("missing.png"), &Intrinsics::ICVL).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
    }

    #[test]
    fn a_depth_unit_scales_to_whole_millimetres() {
        let dir = tmp();
        let p = dir.path().join("d.png");
        let f = DepthFrame::new(4, 1, vec![0, 8, 4004, 65535], Intrinsics::SR305).unwrap();
        write_depth_png(&p, &f).unwrap();
        let g = read_depth_png_with(&p, &Intrinsics::SR305, DepthUnit::SR305).unwrap();
        // 65535 / 8 = 8191.875 rounds to 8192.
        assert_eq!(g.depth(), &[0, 1, 501, 8192]);
        let e =
            read_depth_png_with(&p, &Intrinsics::SR305, DepthUnit::new(2.0).unwrap()).unwrap_err();
        assert!(e.to_string().contains("(3, 0)"), "{e}");
    }
}
