//! OpenNI2 capture (feature `openni2`): live depth from any OpenNI2 device, and `.oni` playback.
//!
//! Built on the `openni2` crate against the system's OpenNI 2.2 (Debian `libopenni2-dev`;
//! the build needs `OPENNI2_REDIST64`, e.g. `/usr/lib/x86_64-linux-gnu`). Debian's OpenNI also
//! ships a dummy device (URI `"Dummy"`, 320x240 depth at 30 fps) that the tests use.

use super::{DepthSource, SizeCheck};
use crate::io::read_oni_info;
use crate::{DepthFrame, Error, Intrinsics, Result, YAxis};
use openni2::{Device, OniDepthPixel, PixelFormat, SensorType, Status, Stream};
use std::mem::ManuallyDrop;
use std::path::Path;
use std::sync::OnceLock;

// The `openni2` crate has no call that waits with a timeout, so this one comes straight from
// libOpenNI2, which `openni2-sys` already links.
// SAFETY: the declaration is OniCAPI.h's `OniStatus oniWaitForAnyStream(OniStreamHandle*
// pStreams, int numStreams, int* pStreamIndex, int timeout)`: the handle is an opaque pointer
// and `OniStatus` a C enum, an `int` in the C ABI.
unsafe extern "C" {
    fn oniWaitForAnyStream(
        streams: *mut *mut std::ffi::c_void,
        count: std::ffi::c_int,
        ready_index: *mut std::ffi::c_int,
        timeout_ms: std::ffi::c_int,
    ) -> std::ffi::c_int;
}
const ONI_STATUS_OK: std::ffi::c_int = 0;
const ONI_STATUS_TIME_OUT: std::ffi::c_int = 102;

/// OpenNI2 crashes when devices are opened, listed or closed from several threads at once
/// (seen as SIGSEGV with parallel tests), so those calls take this lock.
static OPENNI_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn openni_lock() -> std::sync::MutexGuard<'static, ()> {
    OPENNI_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The URI of the dummy device in Debian's OpenNI2 package.
pub const OPENNI_DUMMY_URI: &str = "Dummy";

/// Initialises OpenNI2 once per process (later calls return the first outcome); returns the
/// library's version as `major.minor.maintenance.build`.
pub fn initialize() -> Result<String> {
    static INIT: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    INIT.get_or_init(|| openni2::init().map_err(|s| s.to_string()))
        .clone()
        .map_err(|message| Error::Camera {
            device: "OpenNI2".into(),
            message: format!("cannot initialise OpenNI2: {message}"),
        })?;
    let v = openni2::get_version();
    Ok(format!(
        "{}.{}.{}.{}",
        v.major, v.minor, v.maintenance, v.build
    ))
}

/// A device OpenNI2 can open.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OpenNiDeviceInfo {
    /// What [`OpenNiCamera::open_uri`] takes.
    pub uri: String,
    /// The vendor's name.
    pub vendor: String,
    /// The product's name.
    pub name: String,
    /// USB vendor id (0 for virtual devices).
    pub usb_vendor_id: u16,
    /// USB product id (0 for virtual devices).
    pub usb_product_id: u16,
}

/// The devices OpenNI2 finds connected (the dummy device is not listed: open it by URI).
pub fn devices() -> Result<Vec<OpenNiDeviceInfo>> {
    initialize()?;
    let _lock = openni_lock();
    Ok(openni2::get_device_list()
        .into_iter()
        .map(|d| OpenNiDeviceInfo {
            uri: d.uri,
            vendor: d.vendor,
            name: d.name,
            usb_vendor_id: d.usb_vendor_id,
            usb_product_id: d.usb_product_id,
        })
        .collect())
}

fn camera_error(device: &str, what: &str, status: Status) -> Error {
    Error::Camera {
        device: device.into(),
        message: format!("{what}: {status}"),
    }
}

/// A depth stream from an OpenNI2 device or `.oni` file.
///
/// Frames carry the device's frame index and timestamp (µs). Depth in 100 µm units is
/// converted to mm. The intrinsics come from the stream's field of view, or, for devices that
/// report none (the dummy device), from a Kinect 1 scaled to the resolution; override them
/// with [`OpenNiCamera::with_intrinsics`].
pub struct OpenNiCamera {
    // The recorder and the stream borrow the device; `Drop` closes them in this order.
    recorder: Option<openni2::Recorder>,
    stream: ManuallyDrop<Stream<'static>>,
    device: ManuallyDrop<Box<Device>>,
    label: String,
    width: u32,
    height: u32,
    tenth_mm: bool,
    intrinsics: Intrinsics,
    timeout_ms: i32,
    remaining: Option<u64>,
    started: bool,
    size: SizeCheck,
}

impl std::fmt::Debug for OpenNiCamera {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpenNiCamera")
            .field("device", &self.label)
            .field("width", &self.width)
            .field("height", &self.height)
            .field("intrinsics", &self.intrinsics)
            .finish_non_exhaustive()
    }
}

impl OpenNiCamera {
    /// Opens the first connected device; errors clearly if there is none.
    pub fn open_default() -> Result<Self> {
        let label = "first OpenNI2 device";
        initialize()?;
        let _lock = openni_lock();
        if openni2::get_device_list().is_empty() {
            return Err(Error::Camera {
                device: label.into(),
                message: "no OpenNI2 device is connected (OpenNI2 lists none); connect a camera, or replay an .oni file".into(),
            });
        }
        let device =
            Device::open_default().map_err(|s| camera_error(label, "cannot open it", s))?;
        Self::open_device(device, label.into(), None)
    }

    /// Opens a device by URI (see [`devices`]), e.g. [`OPENNI_DUMMY_URI`].
    pub fn open_uri(uri: &str) -> Result<Self> {
        initialize()?;
        let _lock = openni_lock();
        let device = Device::open_uri(uri).map_err(|s| match s {
            Status::NoDevice => Error::Camera {
                device: uri.into(),
                message: "no such OpenNI2 device (is it connected? `devices()` lists the URIs)"
                    .into(),
            },
            other => camera_error(uri, "cannot open it", other),
        })?;
        Self::open_device(device, uri.into(), None)
    }

    /// Replays an `.oni` recording; a file without a depth stream is an error that says so.
    pub fn open_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let info = read_oni_info(path)?;
        let Some(node) = info.depth_node() else {
            return Err(Error::format(
                path,
                format!(
                    "the recording has no depth stream; its streams: {}",
                    info.describe_nodes()
                ),
            ));
        };
        let frames = node.frames;
        initialize()?;
        let _lock = openni_lock();
        let uri = path.to_string_lossy().into_owned();
        let device =
            Device::open_uri(&uri).map_err(|s| camera_error(&uri, "OpenNI2 cannot play it", s))?;
        Self::open_device(device, uri, frames.map(u64::from))
    }

    fn open_device(device: Device, label: String, frames: Option<u64>) -> Result<Self> {
        if device.get_sensor_info(SensorType::DEPTH).is_none() {
            return Err(Error::Camera {
                device: label,
                message: "the device has no depth sensor".into(),
            });
        }
        let device = Box::new(device);
        // SAFETY: the stream borrows the boxed device, whose address never changes; `Drop`
        // destroys the stream before the box, and neither escapes with this lifetime.
        let device_ref: &'static Device = unsafe { &*(device.as_ref() as *const Device) };
        let stream = device_ref
            .create_stream(SensorType::DEPTH)
            .map_err(|s| camera_error(&label, "cannot create its depth stream", s))?;
        let mode = stream
            .get_video_mode()
            .map_err(|s| camera_error(&label, "cannot read the depth video mode", s))?;
        let tenth_mm = match mode.pixel_format {
            PixelFormat::DEPTH_1_MM => false,
            PixelFormat::DEPTH_100_UM => true,
            other => {
                return Err(Error::Camera {
                    device: label,
                    message: format!(
                        "depth pixel format {other:?} is not metric depth (expected DEPTH_1_MM or DEPTH_100_UM)"
                    ),
                });
            }
        };
        let (width, height) = (mode.resolution_x as u32, mode.resolution_y as u32);
        let intrinsics = match (stream.get_horizontal_fov(), stream.get_vertical_fov()) {
            (Ok(h), Ok(v)) if h > 0.0 && v > 0.0 => intrinsics_from_fov(width, height, h, v),
            _ => Intrinsics {
                y_axis: YAxis::Down,
                ..Intrinsics::NYU.scaled(width as f32 / 640.0)
            },
        };
        Ok(OpenNiCamera {
            recorder: None,
            stream: ManuallyDrop::new(stream),
            device: ManuallyDrop::new(device),
            label,
            width,
            height,
            tenth_mm,
            intrinsics,
            timeout_ms: 2000,
            remaining: frames,
            started: false,
            size: SizeCheck::default(),
        })
    }

    /// Uses these intrinsics instead of the device's.
    pub fn with_intrinsics(mut self, intrinsics: Intrinsics) -> Self {
        self.intrinsics = intrinsics;
        self
    }

    /// How long to wait for a frame before reporting an error (2 s unless set).
    pub fn with_timeout_ms(mut self, ms: u32) -> Self {
        self.timeout_ms = ms.min(i32::MAX as u32) as i32;
        self
    }

    /// The depth stream's size (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Frames a recording holds (`None` for a live device).
    pub fn frame_count(&self) -> Option<u64> {
        self.remaining
    }

    /// Records the depth stream into an `.oni` file with OpenNI's recorder, from the next
    /// frame read on.
    pub fn record_oni(&mut self, path: impl AsRef<Path>, lossy: bool) -> Result<()> {
        let path = path.as_ref();
        let name = path.to_string_lossy();
        let err = |s: Status| Error::Camera {
            device: self.label.clone(),
            message: format!("cannot record to {name}: {s}"),
        };
        let recorder = openni2::Recorder::create(&name).map_err(err)?;
        recorder.attach_stream(&self.stream, lossy).map_err(err)?;
        recorder.start().map_err(err)?;
        self.recorder = Some(recorder);
        Ok(())
    }

    /// Stops and closes the `.oni` recording, if one is running.
    pub fn stop_recording(&mut self) {
        if let Some(r) = self.recorder.take() {
            r.stop();
        }
    }

    fn read(&mut self) -> Result<DepthFrame> {
        if !self.started {
            self.stream
                .start()
                .map_err(|s| camera_error(&self.label, "cannot start the depth stream", s))?;
            self.started = true;
        }
        let mut handle = self.stream.handle() as *mut std::ffi::c_void;
        let mut ready = -1;
        // SAFETY: `handle` is an array of one valid stream handle (count 1), kept alive by
        // `self.stream` for the whole call; `handle` and `ready` are locals that outlive it, and
        // the library reads the one and writes the other.
        let rc = unsafe { oniWaitForAnyStream(&mut handle, 1, &mut ready, self.timeout_ms) };
        match rc {
            ONI_STATUS_OK => {}
            ONI_STATUS_TIME_OUT => {
                return Err(Error::Camera {
                    device: self.label.clone(),
                    message: format!("no depth frame within {} ms", self.timeout_ms),
                });
            }
            other => {
                return Err(Error::Camera {
                    device: self.label.clone(),
                    message: format!("waiting for a depth frame failed (OpenNI status {other})"),
                });
            }
        }
        let frame = self
            .stream
            .read_frame::<OniDepthPixel>()
            .map_err(|s| camera_error(&self.label, "cannot read a depth frame", s))?;
        let (w, h) = (u32::from(frame.width()), u32::from(frame.height()));
        self.size.check(Path::new(&self.label), w, h)?;
        let px = frame.pixels();
        let depth: Vec<u16> = if self.tenth_mm {
            px.iter()
                .map(|&d| ((u32::from(d) + 5) / 10) as u16)
                .collect()
        } else {
            px.to_vec()
        };
        Ok(DepthFrame::new(w, h, depth, self.intrinsics)?
            .with_time(frame.index() as u64, frame.timestamp()))
    }
}

impl Drop for OpenNiCamera {
    fn drop(&mut self) {
        let _lock = openni_lock();
        self.recorder.take();
        // SAFETY: each field is dropped exactly once, here, stream before the device it
        // borrows; nothing touches them afterwards.
        unsafe {
            ManuallyDrop::drop(&mut self.stream);
            ManuallyDrop::drop(&mut self.device);
        }
    }
}

/// Pinhole intrinsics from fields of view in radians, as OpenNI's own depth-to-world uses them.
pub fn intrinsics_from_fov(width: u32, height: u32, hfov: f32, vfov: f32) -> Intrinsics {
    Intrinsics {
        fx: width as f32 / (2.0 * (hfov / 2.0).tan()),
        fy: height as f32 / (2.0 * (vfov / 2.0).tan()),
        cx: width as f32 / 2.0,
        cy: height as f32 / 2.0,
        y_axis: YAxis::Down,
    }
}

impl Iterator for OpenNiCamera {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        match self.remaining {
            Some(0) => return None,
            Some(ref mut n) => *n -= 1,
            None => {}
        }
        Some(self.read())
    }
}

impl DepthSource for OpenNiCamera {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::tmp;

    #[test]
    fn initialises_and_lists_devices() {
        let v = initialize().unwrap();
        assert!(v.starts_with("2."), "{v}");
        // No camera here or in CI: the list is empty, but listing must work.
        let list = devices().unwrap();
        assert!(list.iter().all(|d| !d.uri.is_empty()), "{list:?}");
    }

    #[test]
    fn a_missing_device_is_a_clear_error() {
        let e = OpenNiCamera::open_uri("no-such-device/0").unwrap_err();
        assert!(matches!(e, Error::Camera { .. }), "{e:?}");
        assert!(e.to_string().contains("no-such-device/0"), "{e}");
        if devices().unwrap().is_empty() {
            let e = OpenNiCamera::open_default().unwrap_err();
            assert!(
                e.to_string().contains("no OpenNI2 device is connected"),
                "{e}"
            );
        }
    }

    #[test]
    fn a_recording_without_depth_is_refused_clearly() {
        let oni = handpose_testdata::require_data!("oni/recording.oni");
        let e = OpenNiCamera::open_file(oni).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("recording.oni") && msg.contains("no depth stream"),
            "{msg}"
        );
        assert!(msg.contains("Image1 (image, codec JPEG"), "{msg}");
        let e =
            OpenNiCamera::open_file(handpose_testdata::default_data_dir().join("oni/missing.oni"))
                .unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e:?}");
    }

    #[test]
    fn the_dummy_device_streams_and_records_to_oni() {
        let mut cam = OpenNiCamera::open_uri(OPENNI_DUMMY_URI).unwrap();
        assert_eq!(cam.size(), (320, 240));
        let dir = tmp();
        let oni = dir.path().join("dummy.oni");
        cam.record_oni(&oni, false).unwrap();
        let mut last = None;
        let mut live = Vec::new();
        for _ in 0..4 {
            let f = cam.next().unwrap().unwrap();
            live.push(f.clone());
            assert_eq!((f.width(), f.height()), (320, 240));
            // The dummy device draws a 2000 mm pattern on an empty background.
            let (_, hi) = f.depth_range().unwrap();
            assert_eq!(hi, 2000);
            if let Some((i, t)) = last {
                assert!(
                    f.index > i && f.timestamp_us > t,
                    "{} {}",
                    f.index,
                    f.timestamp_us
                );
            }
            last = Some((f.index, f.timestamp_us));
        }
        cam.stop_recording();
        // Closing the dummy device while its generator thread runs crashes that thread
        // (SIGSEGV inside libDummyDevice, seen in about half of the parallel test runs), so
        // the test leaves it open for the rest of the process.
        std::mem::forget(cam);
        // The recorder wrote a depth stream: our header reader sees it, and OpenNI reopens it.
        let info = read_oni_info(&oni).unwrap();
        let node = info.depth_node().unwrap();
        assert!(node.frames.unwrap_or(0) >= 3, "{info:?}");
        let replay = OpenNiCamera::open_file(&oni).unwrap();
        assert_eq!(replay.size(), (320, 240));
        assert_eq!(replay.frame_count(), node.frames.map(u64::from));
        drop(replay);
        // OpenNI 2.2.0.33's own player delivers no frame from this file (its seek table is
        // all zeros), so the round trip is checked with our decoder: every frame read live
        // is in the file, pixel for pixel (lossless 16zT).
        let recorded: Vec<DepthFrame> = crate::source::OniFile::open(&oni)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        // The recorder numbers frames and rebases time from its own first frame, and it
        // sometimes misses the stream's first frame (seen in about 1 run in 6), so align on
        // the first live frame it holds, then follow the device's frame indices.
        let (first, start) = live
            .iter()
            .enumerate()
            .find_map(|(i, f)| {
                let pos = recorded.iter().position(|r| r.depth() == f.depth());
                pos.map(|p| (i, p))
            })
            .expect("a live frame is in the recording");
        assert!(first <= 1, "the recording starts at live frame {first}");
        let mut matched = 0;
        for f in &live[first..] {
            let k = start + (f.index - live[first].index) as usize;
            let Some(r) = recorded.get(k) else { break };
            let differing = r
                .depth()
                .iter()
                .zip(f.depth())
                .filter(|(a, b)| a != b)
                .count();
            assert_eq!(
                differing, 0,
                "live frame {} vs recorded {}",
                f.index, r.index
            );
            let dt_live = f.timestamp_us - live[first].timestamp_us;
            assert_eq!(r.timestamp_us - recorded[start].timestamp_us, dt_live);
            matched += 1;
        }
        assert!(
            matched >= 3,
            "{matched} live frames matched in the recording"
        );
    }

    #[test]
    fn fov_intrinsics_put_the_image_edges_on_the_field_of_view() {
        let (h, v) = (58.5f32.to_radians(), 45.6f32.to_radians());
        let k = intrinsics_from_fov(640, 480, h, v);
        let left = k.back_project(0.0, 240.0, 1000.0);
        let top = k.back_project(320.0, 0.0, 1000.0);
        assert!((left.x + 1000.0 * (h / 2.0).tan()).abs() < 1e-2, "{left:?}");
        assert!((top.y + 1000.0 * (v / 2.0).tan()).abs() < 1e-2, "{top:?}");
    }
}
