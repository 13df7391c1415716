//! Replay of a folder, a glob or a list of frame files.

use super::{DepthSource, SizeCheck, natural_cmp, period_us};
use crate::io::{self, DepthUnit};
use crate::{DepthFrame, Error, Intrinsics, Result};
use std::path::{Path, PathBuf};

/// How to decode a frame file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameFormat {
    /// 16-bit grayscale PNG in the given unit.
    Png(DepthUnit),
    /// One-channel OpenEXR; the file's `depthUnit` attribute wins, else the given unit.
    Exr(Option<DepthUnit>),
    /// NYU's packed-RGB PNG.
    Nyu,
    /// MSRA 2015 `.bin`.
    MsraBin,
}

impl FrameFormat {
    /// The format a file's extension implies (`png`, `exr`, `bin`), with millimetres for PNG
    /// and no fallback unit for EXR.
    pub fn from_path(path: &Path) -> Option<FrameFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(FrameFormat::Png(DepthUnit::MILLIMETRE)),
            "exr" => Some(FrameFormat::Exr(None)),
            "bin" => Some(FrameFormat::MsraBin),
            _ => None,
        }
    }

    /// Decodes `path` in this format.
    pub fn read(self, path: &Path, intrinsics: &Intrinsics) -> Result<DepthFrame> {
        match self {
            FrameFormat::Png(unit) => io::read_depth_png_with(path, intrinsics, unit),
            FrameFormat::Exr(None) => io::read_depth_exr(path, intrinsics),
            FrameFormat::Exr(Some(unit)) => io::read_depth_exr_with(path, intrinsics, unit),
            FrameFormat::Nyu => io::read_nyu_png(path, intrinsics),
            FrameFormat::MsraBin => io::read_msra_bin(path, intrinsics),
        }
    }
}

/// Replays frame files in order: a folder's PNG/EXR/`.bin` files (natural order, so
/// `image_2` comes before `image_10`), the matches of a glob, or an explicit list.
///
/// Frame `i` gets index `i` and timestamp `i` frame periods (30 frames a second unless
/// [`FrameFiles::with_frame_rate`] says otherwise).
#[derive(Clone, Debug)]
pub struct FrameFiles {
    paths: Vec<PathBuf>,
    next: usize,
    intrinsics: Intrinsics,
    format: Option<FrameFormat>,
    period_us: u64,
    size: SizeCheck,
}

impl FrameFiles {
    /// The frame files directly inside `dir`; errors if the folder cannot be read or holds
    /// none.
    pub fn folder(dir: impl AsRef<Path>, intrinsics: Intrinsics) -> Result<Self> {
        let dir = dir.as_ref();
        let mut paths = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
            let path = entry.map_err(|e| Error::io(dir, e))?.path();
            if path.is_file() && FrameFormat::from_path(&path).is_some() {
                paths.push(path);
            }
        }
        if paths.is_empty() {
            return Err(Error::format(
                dir,
                "no frame files (.png, .exr or .bin) in this folder",
            ));
        }
        Ok(Self::from_paths(paths, intrinsics))
    }

    /// The files matching a glob pattern such as `rec/*.png`; errors on a bad pattern, an
    /// unreadable match or no match at all.
    pub fn glob(pattern: &str, intrinsics: Intrinsics) -> Result<Self> {
        let matches = glob::glob(pattern).map_err(|e| Error::InvalidParameter {
            name: "glob pattern",
            message: format!("{pattern:?}: {e}"),
        })?;
        let mut paths = Vec::new();
        for m in matches {
            let path = m.map_err(|e| {
                let path = e.path().to_path_buf();
                Error::io(path, e.into())
            })?;
            if path.is_file() {
                paths.push(path);
            }
        }
        if paths.is_empty() {
            return Err(Error::format(pattern, "the glob matches no files"));
        }
        Ok(Self::from_paths(paths, intrinsics))
    }

    /// These files, sorted in natural order of their paths.
    pub fn from_paths(mut paths: Vec<PathBuf>, intrinsics: Intrinsics) -> Self {
        paths.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
        FrameFiles {
            paths,
            next: 0,
            intrinsics,
            format: None,
            period_us: period_us(30.0),
            size: SizeCheck::default(),
        }
    }

    /// Decodes every file in `format` instead of by its extension (e.g. NYU PNGs, or PNGs in
    /// [`DepthUnit::SR305`]).
    pub fn with_format(mut self, format: FrameFormat) -> Self {
        self.format = Some(format);
        self
    }

    /// Sets the frame rate the timestamps assume.
    pub fn with_frame_rate(mut self, fps: f64) -> Self {
        self.period_us = period_us(fps);
        self
    }

    /// The files, in replay order.
    pub fn paths(&self) -> &[PathBuf] {
        &self.paths
    }

    /// Number of files.
    pub fn len(&self) -> usize {
        self.paths.len()
    }

    /// True if there are no files.
    pub fn is_empty(&self) -> bool {
        self.paths.is_empty()
    }

    fn load(&mut self, i: usize) -> Result<DepthFrame> {
        let path = &self.paths[i];
        let format = match self.format.or_else(|| FrameFormat::from_path(path)) {
            Some(f) => f,
            None => {
                return Err(Error::format(
                    path,
                    "unknown frame file extension: expected .png, .exr or .bin (or give a format)",
                ));
            }
        };
        let frame = format.read(path, &self.intrinsics)?;
        self.size.check(path, frame.width(), frame.height())?;
        Ok(frame.with_time(i as u64, i as u64 * self.period_us))
    }
}

impl Iterator for FrameFiles {
    type Item = Result<DepthFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.paths.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some(self.load(i))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.paths.len() - self.next;
        (n, Some(n))
    }
}

impl DepthSource for FrameFiles {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::test_util::tmp;

    fn frame(w: u32, h: u32, v: u16) -> DepthFrame {
        DepthFrame::new(w, h, vec![v; (w * h) as usize], Intrinsics::ICVL).unwrap()
    }

    #[test]
    fn a_folder_replays_in_natural_order_with_times() {
        let dir = tmp();
        for (name, v) in [("f_10.png", 10), ("f_2.exr", 2), ("f_1.png", 1)] {
            let p = dir.path().join(name);
            if name.ends_with("exr") {
                io::write_depth_exr(&p, &frame(4, 3, v)).unwrap();
            } else {
                io::write_depth_png(&p, &frame(4, 3, v)).unwrap();
            }
        }
        std::fs::write(dir.path().join("notes.txt"), "not a frame").unwrap();
        let src = FrameFiles::folder(dir.path(), Intrinsics::ICVL)
            .unwrap()
            .with_frame_rate(10.0);
        assert_eq!(src.len(), 3);
        let frames: Vec<DepthFrame> = src.map(Result::unwrap).collect();
        let firsts: Vec<u16> = frames.iter().map(|f| f.depth()[0]).collect();
        assert_eq!(firsts, [1, 2, 10]);
        assert_eq!(frames[2].index, 2);
        assert_eq!(frames[2].timestamp_us, 200_000);
    }

    #[test]
    fn a_glob_selects_and_a_size_change_is_an_error() {
        let dir = tmp();
        io::write_depth_png(dir.path().join("a_0.png"), &frame(4, 3, 1)).unwrap();
        io::write_depth_png(dir.path().join("a_1.png"), &frame(5, 3, 1)).unwrap();
        io::write_depth_png(dir.path().join("b_0.png"), &frame(4, 3, 1)).unwrap();
        let pattern = format!("{}/a_*.png", dir.path().display());
        let mut src = FrameFiles::glob(&pattern, Intrinsics::ICVL).unwrap();
        assert_eq!(src.len(), 2);
        assert!(src.next().unwrap().is_ok());
        let e = src.next().unwrap().unwrap_err();
        assert!(
            matches!(e, Error::SizeChanged { found_width: 5, .. }),
            "{e}"
        );
        assert!(src.next().is_none());
        let none = format!("{}/zzz*.png", dir.path().display());
        assert!(FrameFiles::glob(&none, Intrinsics::ICVL).is_err());
        assert!(FrameFiles::glob("[", Intrinsics::ICVL).is_err());
    }

    #[test]
    fn unreadable_or_empty_folders_are_errors() {
        let dir = tmp();
        let e = FrameFiles::folder(dir.path(), Intrinsics::ICVL).unwrap_err();
        assert!(e.to_string().contains("no frame files"), "{e}");
        let e = FrameFiles::folder(dir.path().join("missing"), Intrinsics::ICVL).unwrap_err();
        assert!(matches!(e, Error::Io { .. }), "{e}");
    }
}
