//! A live source that stops delivering frames ends the stream with a typed error after the
//! timeout instead of blocking its reader: fake cameras that hang, end, or are slow but alive.

use handpose_depth::{DepthFrame, DepthSource, Error, Intrinsics, Result, Watchdog};
use std::time::{Duration, Instant};

/// A fake camera: `left` frames `period` apart, then (with `hang`) a read that never returns,
/// as a hung driver's, else the end of the stream.
struct FakeCamera {
    left: usize,
    period: Duration,
    hang: bool,
}

impl Iterator for FakeCamera {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.left == 0 {
            if self.hang {
                loop {
                    std::thread::park();
                }
            }
            return None;
        }
        self.left -= 1;
        std::thread::sleep(self.period);
        Some(Ok(DepthFrame::empty(8, 6, Intrinsics::ICVL)))
    }
}

impl DepthSource for FakeCamera {
    fn intrinsics(&self) -> Intrinsics {
        Intrinsics::ICVL
    }
}

fn camera(frames: usize, period_ms: u64, hang: bool) -> Watchdog {
    Watchdog::open("fake:0", Duration::from_millis(300), move || {
        Ok(FakeCamera {
            left: frames,
            period: Duration::from_millis(period_ms),
            hang,
        })
    })
    .unwrap()
}

#[test]
fn a_camera_that_hangs_ends_the_stream_with_a_stalled_error() {
    let started = Instant::now();
    let mut source = camera(3, 1, true);
    assert_eq!(source.intrinsics(), Intrinsics::ICVL);
    for _ in 0..3 {
        source.next().unwrap().unwrap();
    }
    let e = source.next().unwrap().unwrap_err();
    let waited = started.elapsed();
    eprintln!("{e} (after {waited:?})");
    assert!(
        matches!(
            &e,
            Error::Stalled { device, frames: 3, what: "frame", timeout }
                if device == "fake:0" && *timeout == Duration::from_millis(300)
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "fake:0: no frame within 0.3 s (after 3 frames): the source stopped delivering"
    );
    // The timeout, not much more and not less.
    assert!(waited >= Duration::from_millis(300), "{waited:?}");
    assert!(waited < Duration::from_secs(5), "{waited:?}");
    // Then the stream is over.
    assert!(source.next().is_none());
}

#[test]
fn a_camera_that_ends_or_is_slow_but_alive_is_not_an_error() {
    // 40 ms between frames, under the 300 ms timeout.
    let frames: Vec<_> = camera(5, 40, false).collect();
    assert_eq!(frames.len(), 5);
    assert!(frames.iter().all(|f| f.is_ok()));
}

#[test]
fn a_camera_that_hangs_while_opening_or_fails_to_open_is_an_error() {
    let e = Watchdog::open(
        "fake:1",
        Duration::from_millis(200),
        || -> Result<FakeCamera> {
            loop {
                std::thread::park();
            }
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Stalled {
                what: "opening",
                frames: 0,
                ..
            }
        ),
        "{e:?}"
    );
    let e = Watchdog::open(
        "fake:2",
        Duration::from_millis(200),
        || -> Result<FakeCamera> {
            Err(Error::Camera {
                device: "fake:2".into(),
                message: "no such device".into(),
            })
        },
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "camera fake:2: no such device");
}
