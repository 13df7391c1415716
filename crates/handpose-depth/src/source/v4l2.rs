//! V4L2 capture (feature `v4l2`) of 16-bit depth (`Z16 `), as RealSense and other depth
//! cameras stream it through `uvcvideo`. Pure Rust (`linuxvideo`), no system libraries.
//!
//! V4L2 carries no camera model, so the intrinsics are given when opening; the depth unit is
//! 1 mm unless set (RealSense D400: 1 mm by default; SR300/SR305: 0.125 mm,
//! [`DepthUnit::SR305`]).

use super::{DepthSource, SizeCheck};
use crate::io::DepthUnit;
use crate::{DepthFrame, Error, Intrinsics, Result};
use linuxvideo::format::{PixFormat, PixelFormat};
use linuxvideo::stream::ReadStream;
use linuxvideo::{BufType, Device};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The V4L2 fourcc of 16-bit little-endian depth.
pub const Z16: [u8; 4] = *b"Z16 ";

/// The fourccs as text, for messages.
fn fourcc_list(formats: &[[u8; 4]]) -> String {
    if formats.is_empty() {
        return "none".into();
    }
    formats
        .iter()
        .map(|f| format!("{:?}", String::from_utf8_lossy(f)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Chooses the depth format among a device's formats (only `Z16 ` is depth); errors, listing
/// what the device offers, if there is none.
pub fn choose_depth_format(device: &str, formats: &[[u8; 4]]) -> Result<[u8; 4]> {
    if formats.contains(&Z16) {
        Ok(Z16)
    } else {
        Err(Error::Camera {
            device: device.into(),
            message: format!(
                "offers no depth format (expected \"Z16 \"); it offers {}",
                fourcc_list(formats)
            ),
        })
    }
}

/// Decodes one `Z16 ` buffer (little-endian `u16` a pixel in `unit`, rows `bytes_per_line`
/// bytes apart) into millimetres in `out` (`width * height` values).
pub fn decode_z16(
    buf: &[u8],
    width: u32,
    height: u32,
    bytes_per_line: u32,
    unit: DepthUnit,
    out: &mut [u16],
) -> Result<()> {
    let (w, h, stride) = (width as usize, height as usize, bytes_per_line as usize);
    let bad = |message: String| Error::Camera {
        device: "Z16 buffer".into(),
        message,
    };
    if stride < 2 * w {
        return Err(bad(format!(
            "row stride {stride} bytes is less than {width} pixels x 2 bytes"
        )));
    }
    if out.len() != w * h {
        return Err(Error::BufferSize {
            width,
            height,
            expected: w * h,
            found: out.len(),
        });
    }
    // The last row needs only its pixels, not the padding after them.
    let needed = if h == 0 { 0 } else { (h - 1) * stride + 2 * w };
    if buf.len() < needed {
        return Err(bad(format!(
            "buffer of {} bytes is short of the {needed} a {width}x{height} frame needs (truncated frame)",
            buf.len()
        )));
    }
    let scale = unit.mm_per_unit();
    for y in 0..h {
        let row = &buf[y * stride..y * stride + 2 * w];
        let dst = &mut out[y * w..(y + 1) * w];
        if unit.is_millimetre() {
            for (d, b) in dst.iter_mut().zip(row.chunks_exact(2)) {
                *d = u16::from_le_bytes([b[0], b[1]]);
            }
        } else {
            for (d, b) in dst.iter_mut().zip(row.chunks_exact(2)) {
                // Scales below 1 mm/unit cannot overflow; larger ones saturate at u16::MAX.
                let mm = (f64::from(u16::from_le_bytes([b[0], b[1]])) * scale).round();
                *d = mm.min(f64::from(u16::MAX)) as u16;
            }
        }
    }
    Ok(())
}

/// A `Z16 ` depth stream from a V4L2 device such as `/dev/video0`.
pub struct V4l2Camera {
    stream: ReadStream,
    device: PathBuf,
    width: u32,
    height: u32,
    bytes_per_line: u32,
    unit: DepthUnit,
    intrinsics: Intrinsics,
    timeout: Duration,
    start: Instant,
    index: u64,
    size: SizeCheck,
}

impl std::fmt::Debug for V4l2Camera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("V4l2Camera")
            .field("device", &self.device)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("unit", &self.unit)
            .finish_non_exhaustive()
    }
}

impl V4l2Camera {
    /// Opens `path` and starts its `Z16 ` stream at the largest size the driver offers;
    /// errors clearly if the device is missing, is not V4L2, or offers no depth format.
    pub fn open(path: impl AsRef<Path>, intrinsics: Intrinsics) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let cam_err = |message: String| Error::Camera {
            device: name.clone(),
            message,
        };
        if !path.exists() {
            return Err(cam_err(
                "no such device (is the camera plugged in? `ls /dev/video*` lists the nodes)"
                    .into(),
            ));
        }
        let device = Device::open(path)
            .map_err(|e| cam_err(format!("cannot open it as a V4L2 device: {e}")))?;
        let formats = device
            .formats(BufType::VIDEO_CAPTURE)
            .map(|f| f.map(|f| f.pixel_format().as_fourcc()))
            .collect::<std::io::Result<Vec<_>>>()
            .map_err(|e| cam_err(format!("cannot list its capture formats: {e}")))?;
        let fourcc = choose_depth_format(&name, &formats)?;
        let capture = device
            .video_capture(PixFormat::new(
                u32::MAX,
                u32::MAX,
                PixelFormat::from_fourcc(fourcc),
            ))
            .map_err(|e| cam_err(format!("cannot set the Z16 format: {e}")))?;
        let format = capture.format();
        if format.pixel_format().as_fourcc() != Z16 {
            return Err(cam_err(format!(
                "the driver replaced Z16 with {:?}",
                String::from_utf8_lossy(&format.pixel_format().as_fourcc())
            )));
        }
        let (width, height, bytes_per_line) =
            (format.width(), format.height(), format.bytes_per_line());
        let stream = capture
            .into_stream()
            .map_err(|e| cam_err(format!("cannot start streaming: {e}")))?;
        Ok(V4l2Camera {
            stream,
            device: path.to_path_buf(),
            width,
            height,
            bytes_per_line,
            unit: DepthUnit::MILLIMETRE,
            intrinsics,
            timeout: Duration::from_secs(2),
            start: Instant::now(),
            index: 0,
            size: SizeCheck::default(),
        })
    }

    /// Sets the unit of the camera's depth values (1 mm unless set).
    pub fn with_unit(mut self, unit: DepthUnit) -> Self {
        self.unit = unit;
        self
    }

    /// How long to wait for a frame before reporting an error (2 s unless set).
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }

    /// The negotiated frame size (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn read(&mut self) -> Result<DepthFrame> {
        let name = self.device.display().to_string();
        let waited = Instant::now();
        // linuxvideo's dequeue blocks without a timeout, so poll for a filled buffer first.
        while self.stream.will_block().map_err(|e| Error::Camera {
            device: name.clone(),
            message: format!("cannot poll the stream: {e}"),
        })? {
            if waited.elapsed() > self.timeout {
                return Err(Error::Camera {
                    device: name,
                    message: format!("no depth frame within {:?}", self.timeout),
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let (w, h, stride, unit) = (self.width, self.height, self.bytes_per_line, self.unit);
        let mut depth = vec![0u16; w as usize * h as usize];
        let decoded = self
            .stream
            .dequeue(|buf| Ok(decode_z16(&buf, w, h, stride, unit, &mut depth)))
            .map_err(|e| Error::Camera {
                device: name.clone(),
                message: format!("cannot dequeue a frame: {e}"),
            })?;
        decoded?;
        self.size.check(&self.device, w, h)?;
        let t = self.start.elapsed().as_micros() as u64;
        let frame = DepthFrame::new(w, h, depth, self.intrinsics)?.with_time(self.index, t);
        self.index += 1;
        Ok(frame)
    }
}

impl Iterator for V4l2Camera {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        Some(self.read())
    }
}

impl DepthSource for V4l2Camera {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z16_decodes_little_endian_rows_with_padding() {
        // 3x2 frame, rows padded to 8 bytes (2 bytes of padding, filled with 0xEE).
        let buf = [
            0x01, 0x00, 0x00, 0x01, 0xff, 0xff, 0xee, 0xee, //
            0xe8, 0x03, 0x00, 0x00, 0x34, 0x12,
        ];
        let mut out = [0u16; 6];
        decode_z16(&buf, 3, 2, 8, DepthUnit::MILLIMETRE, &mut out).unwrap();
        assert_eq!(out, [1, 256, 65535, 1000, 0, 0x1234]);
        decode_z16(&buf, 3, 2, 8, DepthUnit::SR305, &mut out).unwrap();
        // 65535 / 8 = 8191.875 and 0x1234 / 8 = 582.5 round to 8192 and 583.
        assert_eq!(out, [0, 32, 8192, 125, 0, 583]);
    }

    #[test]
    fn short_buffers_bad_strides_and_wrong_outputs_are_errors() {
        let mut out = [0u16; 6];
        let e = decode_z16(&[0; 13], 3, 2, 8, DepthUnit::MILLIMETRE, &mut out).unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        let e = decode_z16(&[0; 32], 3, 2, 4, DepthUnit::MILLIMETRE, &mut out).unwrap_err();
        assert!(e.to_string().contains("stride 4"), "{e}");
        let e = decode_z16(&[0; 32], 3, 3, 6, DepthUnit::MILLIMETRE, &mut out).unwrap_err();
        assert!(matches!(e, Error::BufferSize { expected: 9, .. }), "{e}");
    }

    #[test]
    fn a_device_without_z16_is_refused_naming_its_formats() {
        assert_eq!(
            choose_depth_format("/dev/video0", &[*b"YUYV", Z16]).unwrap(),
            Z16
        );
        let e = choose_depth_format("/dev/video2", &[*b"YUYV", *b"MJPG"]).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("/dev/video2") && msg.contains("no depth format"),
            "{msg}"
        );
        assert!(msg.contains("\"YUYV\", \"MJPG\""), "{msg}");
    }

    #[test]
    fn missing_and_non_video_devices_are_clear_errors() {
        let e = V4l2Camera::open("/dev/video99", Intrinsics::SR305).unwrap_err();
        assert!(matches!(e, Error::Camera { .. }), "{e:?}");
        assert!(
            e.to_string().contains("/dev/video99: no such device"),
            "{e}"
        );
        let e = V4l2Camera::open("/dev/null", Intrinsics::SR305).unwrap_err();
        assert!(
            e.to_string().contains("cannot open it as a V4L2 device"),
            "{e}"
        );
    }
}
