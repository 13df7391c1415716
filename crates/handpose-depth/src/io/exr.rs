//! OpenEXR depth: one float channel, its unit stated in the `depthUnit` attribute.

use super::DepthUnit;
use super::limits::check_frame_size;
use crate::{DepthFrame, Error, Intrinsics, Result};
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image, Layer, LayerAttributes,
    ReadChannels, ReadLayers, SmallVec, Text, WritableImage,
};
use std::io::Cursor;
use std::path::Path;

/// The header attribute (on the layer or the image) that states the unit of the depth channel:
/// `"mm"`, `"m"`, or `"<number> mm"` for any other unit.
pub const EXR_UNIT_ATTRIBUTE: &str = "depthUnit";

/// Channel names taken as depth when a file has more than one channel, in order of preference.
const DEPTH_CHANNELS: [&str; 3] = ["Z", "depth", "Depth"];

fn unit_text(unit: DepthUnit) -> String {
    if unit == DepthUnit::MILLIMETRE {
        "mm".into()
    } else if unit == DepthUnit::METRE {
        "m".into()
    } else {
        format!("{} mm", unit.mm_per_unit())
    }
}

fn parse_unit(text: &str) -> Option<DepthUnit> {
    let t = text.trim().to_ascii_lowercase();
    match t.as_str() {
        "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => {
            Some(DepthUnit::MILLIMETRE)
        }
        "m" | "metre" | "metres" | "meter" | "meters" => Some(DepthUnit::METRE),
        _ => {
            let n = t.strip_suffix("mm")?.trim().parse::<f64>().ok()?;
            DepthUnit::new(n).ok()
        }
    }
}

fn exr_error(path: &Path, e: exr::error::Error) -> Error {
    match e {
        exr::error::Error::Io(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => {
            Error::io(path, io)
        }
        other => Error::format(path, format!("not a readable OpenEXR depth file: {other}")),
    }
}

/// Runs the `exr` crate's decoder, its errors and its panics alike an error naming the file.
///
/// exr 1.74 does not refuse every corrupt file: on some (a block naming another resolution level
/// than the one read, `fixtures/fuzz/exr/`) a debug assertion inside it fails (`line should have
/// been filtered`), which panics in any build with debug assertions. Fuzzing found it; the
/// panic is caught here and reported as the file's format error (the panic hook still prints
/// it).
fn guarded<T>(path: &Path, decode: impl FnOnce() -> exr::error::Result<T>) -> Result<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(decode)) {
        Ok(r) => r.map_err(|e| exr_error(path, e)),
        Err(panic) => {
            let why = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".into());
            Err(Error::format(
                path,
                format!("not a readable OpenEXR depth file: the decoder failed on it ({why})"),
            ))
        }
    }
}

/// Reads a single-channel OpenEXR depth image, honouring the unit its `depthUnit` attribute
/// states; a file without one is an error (use [`read_depth_exr_with`] to supply the unit).
///
/// The channel is the only one, or else the one named `Z` (or `depth`). 0 means no reading;
/// NaN, infinite or negative values are errors, as is depth beyond 65535 mm.
pub fn read_depth_exr(path: impl AsRef<Path>, intrinsics: &Intrinsics) -> Result<DepthFrame> {
    read_exr(path.as_ref(), intrinsics, None)
}

/// As [`read_depth_exr`], but a file that states no unit is taken to be in `fallback`. A stated
/// unit still wins.
pub fn read_depth_exr_with(
    path: impl AsRef<Path>,
    intrinsics: &Intrinsics,
    fallback: DepthUnit,
) -> Result<DepthFrame> {
    read_exr(path.as_ref(), intrinsics, Some(fallback))
}

fn read_exr(
    path: &Path,
    intrinsics: &Intrinsics,
    fallback: Option<DepthUnit>,
) -> Result<DepthFrame> {
    let bytes = super::png::read_file(path)?;
    depth_exr_from_bytes(&bytes, path, intrinsics, fallback)
}

/// Decodes the bytes of an OpenEXR depth file, as [`read_depth_exr`] (`fallback` = `None`) or
/// [`read_depth_exr_with`] read a file; `path` only names the source in errors.
pub fn depth_exr_from_bytes(
    bytes: &[u8],
    path: &Path,
    intrinsics: &Intrinsics,
    fallback: Option<DepthUnit>,
) -> Result<DepthFrame> {
    // The headers first: the image reader allocates every layer's samples from the header's
    // data window before it reads a pixel.
    let meta = guarded(path, || {
        exr::meta::MetaData::read_from_buffered(Cursor::new(bytes), true)
    })?;
    for header in &meta.headers {
        let size = header.layer_size;
        check_frame_size(
            path,
            "the OpenEXR header",
            size.width() as u64,
            size.height() as u64,
        )?;
    }
    let image = guarded(path, || {
        exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .pedantic()
            .from_buffered(Cursor::new(bytes))
    })?;
    let layer = &image.layer_data;
    let stated = layer
        .attributes
        .other
        .get(&Text::from(EXR_UNIT_ATTRIBUTE))
        .or_else(|| image.attributes.other.get(&Text::from(EXR_UNIT_ATTRIBUTE)));
    let unit = match stated {
        Some(AttributeValue::Text(t)) => parse_unit(&t.to_string()).ok_or_else(|| {
            Error::format(
                path,
                format!("attribute {EXR_UNIT_ATTRIBUTE} is {t:?}: expected \"mm\", \"m\" or \"<number> mm\""),
            )
        })?,
        Some(other) => {
            return Err(Error::format(
                path,
                format!("attribute {EXR_UNIT_ATTRIBUTE} is {other:?}: expected text such as \"mm\" or \"m\""),
            ));
        }
        None => fallback.ok_or_else(|| {
            Error::format(
                path,
                format!("no {EXR_UNIT_ATTRIBUTE} attribute says whether depth is in metres or millimetres"),
            )
        })?,
    };
    let channels = &layer.channel_data.list;
    let channel = if channels.len() == 1 {
        &channels[0]
    } else {
        DEPTH_CHANNELS
            .iter()
            .find_map(|name| channels.iter().find(|c| c.name == **name))
            .ok_or_else(|| {
                let names: Vec<String> = channels.iter().map(|c| c.name.to_string()).collect();
                Error::format(
                    path,
                    format!(
                        "expected one depth channel (or one named Z), found channels {names:?}"
                    ),
                )
            })?
    };
    let (width, height) = (layer.size.width() as u32, layer.size.height() as u32);
    let depth = channel
        .sample_data
        .values_as_f32()
        .enumerate()
        .map(|(i, v)| {
            let (x, y) = ((i % width as usize) as u32, (i / width as usize) as u32);
            unit.to_mm(f64::from(v), path, x, y)
        })
        .collect::<Result<Vec<u16>>>()?;
    DepthFrame::new(width, height, depth, *intrinsics)
}

/// Writes a frame as a one-channel (`Z`, f32) OpenEXR file in millimetres, losslessly.
pub fn write_depth_exr(path: impl AsRef<Path>, frame: &DepthFrame) -> Result<()> {
    write_depth_exr_with(path, frame, DepthUnit::MILLIMETRE)
}

/// Writes a frame as a one-channel (`Z`, f32) OpenEXR file in `unit`, stating the unit in the
/// `depthUnit` attribute so that readers honour it.
pub fn write_depth_exr_with(
    path: impl AsRef<Path>,
    frame: &DepthFrame,
    unit: DepthUnit,
) -> Result<()> {
    let path = path.as_ref();
    let scale = unit.mm_per_unit();
    let samples: Vec<f32> = frame
        .depth()
        .iter()
        .map(|&d| (f64::from(d) / scale) as f32)
        .collect();
    let mut attributes = LayerAttributes::named("depth");
    attributes.other.insert(
        Text::from(EXR_UNIT_ATTRIBUTE),
        AttributeValue::Text(Text::from(unit_text(unit).as_str())),
    );
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    list.push(AnyChannel::new("Z", FlatSamples::F32(samples)));
    let layer = Layer::new(
        (frame.width() as usize, frame.height() as usize),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    Image::from_layer(layer)
        .write()
        .to_file(path)
        .map_err(|e| match e {
            exr::error::Error::Io(io) => Error::io(path, io),
            other => Error::format(path, format!("cannot write OpenEXR: {other}")),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::tmp;

    fn write_raw(path: &Path, w: usize, h: usize, values: Vec<f32>, unit: Option<&str>) {
        let mut attributes = LayerAttributes::named("depth");
        if let Some(u) = unit {
            attributes.other.insert(
                Text::from(EXR_UNIT_ATTRIBUTE),
                AttributeValue::Text(Text::from(u)),
            );
        }
        let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
        list.push(AnyChannel::new("Z", FlatSamples::F32(values)));
        let layer = Layer::new(
            (w, h),
            attributes,
            Encoding::UNCOMPRESSED,
            AnyChannels::sort(list),
        );
        Image::from_layer(layer).write().to_file(path).unwrap();
    }

    #[test]
    fn exr_round_trip_is_exact_in_both_units() {
        let dir = tmp();
        let d: Vec<u16> = (0..60u32).map(|i| (i * 1097 % 65536) as u16).collect();
        let f = DepthFrame::new(10, 6, d, Intrinsics::NYU).unwrap();
        for unit in [DepthUnit::MILLIMETRE, DepthUnit::METRE, DepthUnit::SR305] {
            let p = dir.path().join("d.exr");
            write_depth_exr_with(&p, &f, unit).unwrap();
            assert_eq!(read_depth_exr(&p, &Intrinsics::NYU).unwrap(), f, "{unit:?}");
        }
    }

    #[test]
    fn the_stated_unit_is_honoured() {
        let dir = tmp();
        let p = dir.path().join("m.exr");
        write_raw(&p, 3, 1, vec![0.0, 0.5, 1.2345], Some("m"));
        assert_eq!(
            read_depth_exr(&p, &Intrinsics::ICVL).unwrap().depth(),
            &[0, 500, 1235]
        );
        // A stated unit beats the caller's fallback.
        let g = read_depth_exr_with(&p, &Intrinsics::ICVL, DepthUnit::MILLIMETRE).unwrap();
        assert_eq!(g.depth(), &[0, 500, 1235]);
        let q = dir.path().join("mm.exr");
        write_raw(&q, 3, 1, vec![0.0, 0.5, 1.2345], Some("millimetres"));
        assert_eq!(
            read_depth_exr(&q, &Intrinsics::ICVL).unwrap().depth(),
            &[0, 1, 1]
        );
    }

    #[test]
    fn a_missing_or_unknown_unit_is_an_error_unless_a_fallback_is_given() {
        let dir = tmp();
        let p = dir.path().join("none.exr");
        write_raw(&p, 2, 1, vec![0.25, 0.5], None);
        let e = read_depth_exr(&p, &Intrinsics::ICVL).unwrap_err();
        assert!(e.to_string().contains("metres or millimetres"), "{e}");
        let f = read_depth_exr_with(&p, &Intrinsics::ICVL, DepthUnit::METRE).unwrap();
        assert_eq!(f.depth(), &[250, 500]);
        let q = dir.path().join("inch.exr");
        write_raw(&q, 2, 1, vec![0.25, 0.5], Some("inch"));
        let e = read_depth_exr(&q, &Intrinsics::ICVL).unwrap_err();
        assert!(e.to_string().contains("\"inch\""), "{e}");
    }

    #[test]
    fn nan_negative_infinite_and_huge_depths_are_errors_naming_the_pixel() {
        let dir = tmp();
        for (k, bad) in [f32::NAN, -1.0, f32::INFINITY, 70.0]
            .into_iter()
            .enumerate()
        {
            let p = dir.path().join(format!("bad{k}.exr"));
            write_raw(&p, 3, 2, vec![0.5, 0.5, 0.5, 0.5, bad, 0.5], Some("m"));
            let e = read_depth_exr(&p, &Intrinsics::ICVL).unwrap_err();
            assert!(matches!(e, Error::Format { .. }), "{e:?}");
            assert!(e.to_string().contains("pixel (1, 1)"), "{bad}: {e}");
        }
    }

    #[test]
    fn truncated_and_foreign_files_are_format_errors() {
        let dir = tmp();
        let p = dir.path().join("d.exr");
        let f = DepthFrame::new(64, 32, vec![700; 64 * 32], Intrinsics::ICVL).unwrap();
        write_depth_exr(&p, &f).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        for (name, data) in [
            ("cut.exr", bytes[..bytes.len() - 40].to_vec()),
            ("head.exr", bytes[..10].to_vec()),
            ("png.exr", b"\x89PNG\r\n\x1a\n0000".to_vec()),
        ] {
            let q = dir.path().join(name);
            std::fs::write(&q, data).unwrap();
            let e = read_depth_exr(&q, &Intrinsics::ICVL).unwrap_err();
            assert!(matches!(e, Error::Format { .. }), "{name}: {e:?}");
        }
        let e = read_depth_exr(dir.path().join("missing.exr"), &Intrinsics::ICVL).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
    }
}
