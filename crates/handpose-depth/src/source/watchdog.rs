//! A live source under a timeout: a camera that stops delivering frames (unplugged, a hung
//! driver) ends the stream with [`Error::Stalled`] instead of blocking its reader for ever.
//!
//! The source is opened and read on a thread of its own and hands each frame over a channel;
//! the reader waits for each at most the timeout. A driver call that never returns cannot be
//! interrupted from outside, so after a stall that thread is left blocked (it ends, dropping the
//! source, if the call ever returns and finds the reader gone).

use super::DepthSource;
use crate::{DepthFrame, Error, Intrinsics, Result};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, sync_channel};
use std::time::Duration;

/// A [`DepthSource`] read through a timeout: opened and read on a thread of its own, each
/// frame awaited at most the timeout, after which the stream ends with [`Error::Stalled`]. A
/// driver call that never returns cannot be interrupted, so that thread is then left blocked.
#[derive(Debug)]
pub struct Watchdog {
    name: String,
    timeout: Duration,
    intrinsics: Intrinsics,
    frames: Receiver<Result<DepthFrame>>,
    delivered: u64,
    done: bool,
}

impl Watchdog {
    /// Opens a source with `open` on a thread of its own and reads it there; `name` is what
    /// errors call it (e.g. `v4l2:/dev/video0`). The opening, and then each frame, may take at
    /// most `timeout`. The source need not be `Send`: it lives on its thread from the start.
    pub fn open<S, F>(name: impl Into<String>, timeout: Duration, open: F) -> Result<Watchdog>
    where
        S: DepthSource,
        F: FnOnce() -> Result<S> + Send + 'static,
    {
        let name = name.into();
        // One frame in hand at most: a source faster than its reader waits, as it would
        // without the watchdog, rather than filling memory.
        let (tx, frames) = sync_channel::<Result<DepthFrame>>(1);
        let (opened_tx, opened) = sync_channel::<Result<Intrinsics>>(1);
        std::thread::Builder::new()
            .name(format!("source {name}"))
            .spawn(move || run(open, opened_tx, tx))
            .map_err(|e| Error::Camera {
                device: name.clone(),
                message: format!("cannot start the source's thread: {e}"),
            })?;
        let intrinsics = match opened.recv_timeout(timeout) {
            Ok(k) => k?,
            Err(RecvTimeoutError::Timeout) => {
                return Err(Error::Stalled {
                    device: name,
                    timeout,
                    frames: 0,
                    what: "opening",
                });
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(Error::Camera {
                    device: name,
                    message: "the source's thread ended while opening it (a panic?)".into(),
                });
            }
        };
        Ok(Watchdog {
            name,
            timeout,
            intrinsics,
            frames,
            delivered: 0,
            done: false,
        })
    }
}

/// The source's thread: opens it, says so, then sends its frames until it ends or the reader
/// is gone.
fn run<S: DepthSource>(
    open: impl FnOnce() -> Result<S>,
    opened: SyncSender<Result<Intrinsics>>,
    frames: SyncSender<Result<DepthFrame>>,
) {
    let source = match open() {
        Ok(s) => s,
        Err(e) => {
            let _ = opened.send(Err(e));
            return;
        }
    };
    if opened.send(Ok(source.intrinsics())).is_err() {
        return;
    }
    for frame in source {
        if frames.send(frame).is_err() {
            return;
        }
    }
}

impl Iterator for Watchdog {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.frames.recv_timeout(self.timeout) {
            Ok(frame) => {
                self.delivered += 1;
                Some(frame)
            }
            Err(RecvTimeoutError::Disconnected) => {
                self.done = true;
                None
            }
            Err(RecvTimeoutError::Timeout) => {
                self.done = true;
                Some(Err(Error::Stalled {
                    device: std::mem::take(&mut self.name),
                    timeout: self.timeout,
                    frames: self.delivered,
                    what: "frame",
                }))
            }
        }
    }
}

impl DepthSource for Watchdog {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}
