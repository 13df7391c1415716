//! The benchmarks' sequences: frames and their ground-truth joints together.

use super::{LabelledFrame, LabelledSource, SizeCheck, natural_cmp, period_us};
use crate::io;
use crate::labels::{JointFrame, read_joint_file};
use crate::{DepthFrame, Error, Intrinsics, Result};
use nalgebra::Point3;
use std::path::{Path, PathBuf};

/// ICVL marks pixels without a reading with 32001 mm; anything at or beyond this becomes 0.
pub const ICVL_NO_READING: u16 = 32001;

fn set_far_to_zero(frame: &mut DepthFrame, limit: Option<u16>) {
    if let Some(limit) = limit {
        for d in frame.depth_mut() {
            if *d >= limit {
                *d = 0;
            }
        }
    }
}

/// The first of `candidates` that is a file, or a [`Error::MissingFrame`].
fn first_existing(
    candidates: Vec<PathBuf>,
    list: &Path,
    index: usize,
    name: &str,
) -> Result<PathBuf> {
    match candidates.iter().find(|p| p.is_file()) {
        Some(p) => Ok(p.clone()),
        None => Err(Error::MissingFrame {
            list: list.to_path_buf(),
            index,
            name: name.to_owned(),
            tried: candidates,
        }),
    }
}

/// An ICVL sequence: a labels file (`name u v d x16` a line) and the frames it names.
///
/// Names resolve against the labels file's folder and, failing that, its `Depth/` subfolder
/// (the dataset's layout: `Testing/test_seq_1.txt` names `test_seq_1/image_0000.png` under
/// `Testing/Depth/`). If `Labels/<name>` exists beside them, the frame's per-pixel bone labels
/// are loaded from it (our synthetic sets are written so). Depth at or beyond
/// [`ICVL_NO_READING`] becomes 0.
#[derive(Clone, Debug)]
pub struct IcvlSequence {
    list: PathBuf,
    root: PathBuf,
    entries: Vec<JointFrame>,
    next: usize,
    intrinsics: Intrinsics,
    no_reading_from: Option<u16>,
    period_us: u64,
    size: SizeCheck,
}

impl IcvlSequence {
    /// Reads the labels file (16 joints a line, each line naming its frame).
    pub fn open(labels_file: impl AsRef<Path>) -> Result<Self> {
        let list = labels_file.as_ref().to_path_buf();
        let entries = read_joint_file(&list, 16)?;
        if let Some(i) = entries.iter().position(|e| e.name.is_none()) {
            return Err(Error::format(
                &list,
                format!(
                    "entry {i} names no frame: an ICVL labels file gives `name u v d x16` a line"
                ),
            ));
        }
        let root = list.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(IcvlSequence {
            list,
            root,
            entries,
            next: 0,
            intrinsics: Intrinsics::ICVL,
            no_reading_from: Some(ICVL_NO_READING),
            period_us: period_us(30.0),
            size: SizeCheck::default(),
        })
    }

    /// Uses other intrinsics than [`Intrinsics::ICVL`] (e.g. a synthetic set's camera).
    pub fn with_intrinsics(mut self, intrinsics: Intrinsics) -> Self {
        self.intrinsics = intrinsics;
        self
    }

    /// Depth at or beyond `limit` mm becomes "no reading" (`None` keeps every value).
    pub fn with_no_reading_from(mut self, limit: Option<u16>) -> Self {
        self.no_reading_from = limit;
        self
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if the labels file lists no frame (never, for a file that opened).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The labels file's entries: frame names and uvd joints.
    pub fn entries(&self) -> &[JointFrame] {
        &self.entries
    }

    /// Where frame `i`'s depth PNG is, and its label PNG if there is one.
    pub fn resolve(&self, i: usize) -> Result<(PathBuf, Option<PathBuf>)> {
        let name = self.entries[i].name.as_deref().unwrap_or_default();
        let depth = first_existing(
            vec![self.root.join(name), self.root.join("Depth").join(name)],
            &self.list,
            i,
            name,
        )?;
        let labels = self.root.join("Labels").join(name);
        Ok((depth, labels.is_file().then_some(labels)))
    }

    /// Loads frame `i` (random access; the iterator also checks that sizes do not change).
    pub fn load(&self, i: usize) -> Result<LabelledFrame> {
        let (depth_path, label_path) = self.resolve(i)?;
        let mut frame = io::read_depth_png(&depth_path, &self.intrinsics)?
            .with_time(i as u64, i as u64 * self.period_us);
        set_far_to_zero(&mut frame, self.no_reading_from);
        let labels = match label_path {
            Some(p) => {
                let l = io::read_label_png(&p)?;
                if (l.width(), l.height()) != (frame.width(), frame.height()) {
                    return Err(Error::SizeChanged {
                        path: p,
                        width: frame.width(),
                        height: frame.height(),
                        found_width: l.width(),
                        found_height: l.height(),
                    });
                }
                Some(l)
            }
            None => None,
        };
        Ok(LabelledFrame {
            frame,
            joints: self.entries[i].joints.clone(),
            labels,
        })
    }
}

impl Iterator for IcvlSequence {
    type Item = Result<LabelledFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.entries.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some(self.load(i).and_then(|l| {
            let path = self.resolve(i)?.0;
            self.size.check(&path, l.frame.width(), l.frame.height())?;
            Ok(l)
        }))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.entries.len() - self.next;
        (n, Some(n))
    }
}

impl LabelledSource for IcvlSequence {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}

/// An NYU test sequence as the public benchmark ships it: a labels file of 14 joints x
/// (u, v, d) a line, a list file naming the frames (`test/depth_1_0000001.png`), and the
/// folder of NYU's packed-RGB depth PNGs.
///
/// A name resolves against the frames folder, then by its file name alone inside it.
#[derive(Clone, Debug)]
pub struct NyuSequence {
    list: PathBuf,
    frames_dir: PathBuf,
    names: Vec<String>,
    joints: Vec<Vec<Point3<f32>>>,
    next: usize,
    intrinsics: Intrinsics,
    period_us: u64,
    size: SizeCheck,
}

impl NyuSequence {
    /// Reads the labels and list files; errors if their line counts differ.
    pub fn open(
        labels_file: impl AsRef<Path>,
        list_file: impl AsRef<Path>,
        frames_dir: impl AsRef<Path>,
    ) -> Result<Self> {
        let labels = read_joint_file(labels_file.as_ref(), 14)?;
        let list = list_file.as_ref().to_path_buf();
        let text = std::fs::read_to_string(&list).map_err(|e| Error::io(&list, e))?;
        let names: Vec<String> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(str::to_owned)
            .collect();
        if names.len() != labels.len() {
            return Err(Error::format(
                &list,
                format!(
                    "lists {} frames but {} has {} label lines",
                    names.len(),
                    labels_file.as_ref().display(),
                    labels.len()
                ),
            ));
        }
        Ok(NyuSequence {
            list,
            frames_dir: frames_dir.as_ref().to_path_buf(),
            names,
            joints: labels.into_iter().map(|f| f.joints).collect(),
            next: 0,
            intrinsics: Intrinsics::NYU,
            period_us: period_us(30.0),
            size: SizeCheck::default(),
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True if the list is empty.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The frame names, as the list gives them.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Where frame `i` is.
    pub fn resolve(&self, i: usize) -> Result<PathBuf> {
        let name = &self.names[i];
        let mut tried = vec![self.frames_dir.join(name)];
        if let Some(file) = Path::new(name).file_name() {
            tried.push(self.frames_dir.join(file));
        }
        first_existing(tried, &self.list, i, name)
    }

    /// Loads frame `i`.
    pub fn load(&self, i: usize) -> Result<LabelledFrame> {
        let frame = io::read_nyu_png(self.resolve(i)?, &self.intrinsics)?
            .with_time(i as u64, i as u64 * self.period_us);
        Ok(LabelledFrame {
            frame,
            joints: self.joints[i].clone(),
            labels: None,
        })
    }
}

impl Iterator for NyuSequence {
    type Item = Result<LabelledFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.names.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some(self.load(i).and_then(|l| {
            let path = self.resolve(i)?;
            self.size.check(&path, l.frame.width(), l.frame.height())?;
            Ok(l)
        }))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.names.len() - self.next;
        (n, Some(n))
    }
}

impl LabelledSource for NyuSequence {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}

/// One MSRA 2015 gesture folder (e.g. `P0/1/`): `joint.txt` and `000000_depth.bin` ...
///
/// Joints come as (u, v, d), projected from the file's xyz with [`Intrinsics::MSRA`] (see
/// [`read_msra_joints`](crate::io::read_msra_joints) for the axes).
#[derive(Clone, Debug)]
pub struct MsraSequence {
    bins: Vec<PathBuf>,
    joints: Vec<Vec<Point3<f32>>>,
    next: usize,
    intrinsics: Intrinsics,
    period_us: u64,
    size: SizeCheck,
}

impl MsraSequence {
    /// Reads `dir/joint.txt` and lists `dir/*_depth.bin`; errors if the counts differ.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self> {
        let dir = dir.as_ref();
        let joint_file = dir.join("joint.txt");
        let xyz = io::read_msra_joints(&joint_file)?;
        let mut bins = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
            let path = entry.map_err(|e| Error::io(dir, e))?.path();
            let is_bin = path
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with("_depth.bin"));
            if is_bin {
                bins.push(path);
            }
        }
        bins.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
        if bins.len() != xyz.len() {
            return Err(Error::format(
                &joint_file,
                format!(
                    "has {} frames but the folder has {} *_depth.bin files",
                    xyz.len(),
                    bins.len()
                ),
            ));
        }
        let k = Intrinsics::MSRA;
        let joints = xyz
            .iter()
            .map(|f| f.iter().map(|p| k.xyz_to_uvd(p)).collect())
            .collect();
        Ok(MsraSequence {
            bins,
            joints,
            next: 0,
            intrinsics: k,
            period_us: period_us(30.0),
            size: SizeCheck::default(),
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// True if the folder has no frame.
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// Loads frame `i`.
    pub fn load(&self, i: usize) -> Result<LabelledFrame> {
        let frame = io::read_msra_bin(&self.bins[i], &self.intrinsics)?
            .with_time(i as u64, i as u64 * self.period_us);
        Ok(LabelledFrame {
            frame,
            joints: self.joints[i].clone(),
            labels: None,
        })
    }
}

impl Iterator for MsraSequence {
    type Item = Result<LabelledFrame>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.bins.len() {
            return None;
        }
        let i = self.next;
        self.next += 1;
        Some(self.load(i).and_then(|l| {
            self.size
                .check(&self.bins[i], l.frame.width(), l.frame.height())?;
            Ok(l)
        }))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.bins.len() - self.next;
        (n, Some(n))
    }
}

impl LabelledSource for MsraSequence {
    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LabelImage;
    use crate::io::test_util::tmp;
    use crate::labels::write_joint_file;

    fn joints(n: usize, k: f32) -> Vec<Point3<f32>> {
        (0..n)
            .map(|j| Point3::new(100.0 + j as f32, 80.0 + k, 400.0))
            .collect()
    }

    fn frame(w: u32, h: u32, v: u16) -> DepthFrame {
        DepthFrame::new(w, h, vec![v; (w * h) as usize], Intrinsics::ICVL).unwrap()
    }

    /// The layout the synthetic generator writes: `DIR/seq.txt`, `DIR/Depth/seq/...`,
    /// `DIR/Labels/seq/...` (labels only for some frames here).
    #[test]
    fn icvl_layout_resolves_depth_and_labels() {
        let dir = tmp();
        let root = dir.path();
        std::fs::create_dir_all(root.join("Depth/seq")).unwrap();
        std::fs::create_dir_all(root.join("Labels/seq")).unwrap();
        std::fs::create_dir_all(root.join("direct")).unwrap();
        let mut entries = Vec::new();
        for i in 0..3 {
            let name = format!("seq/image_{i:04}.png");
            let mut f = frame(6, 4, 300 + i as u16);
            f.depth_mut()[0] = 32001; // ICVL's "no reading"
            io::write_depth_png(root.join("Depth").join(&name), &f).unwrap();
            if i != 1 {
                let l = LabelImage::filled(6, 4, i as u8);
                io::write_label_png(root.join("Labels").join(&name), &l).unwrap();
            }
            entries.push(JointFrame {
                name: Some(name),
                joints: joints(16, i as f32),
            });
        }
        // A name that resolves directly against the labels file's folder.
        io::write_depth_png(root.join("direct/x.png"), &frame(6, 4, 999)).unwrap();
        entries.push(JointFrame {
            name: Some("direct/x.png".into()),
            joints: joints(16, 9.0),
        });
        write_joint_file(root.join("seq.txt"), &entries).unwrap();

        let seq = IcvlSequence::open(root.join("seq.txt")).unwrap();
        assert_eq!(seq.len(), 4);
        let frames: Vec<LabelledFrame> = seq.map(Result::unwrap).collect();
        assert_eq!(frames[2].frame.depth()[1], 302);
        assert_eq!(frames[2].frame.depth()[0], 0);
        assert_eq!(frames[2].frame.index, 2);
        assert_eq!(frames[2].joints, joints(16, 2.0));
        assert_eq!(frames[0].labels, Some(LabelImage::filled(6, 4, 0)));
        assert_eq!(frames[1].labels, None);
        assert_eq!(frames[3].frame.depth()[0], 999);
        let keep = IcvlSequence::open(root.join("seq.txt"))
            .unwrap()
            .with_no_reading_from(None);
        assert_eq!(keep.load(0).unwrap().frame.depth()[0], 32001);
    }

    #[test]
    fn icvl_missing_frames_wrong_label_sizes_and_size_changes_are_errors() {
        let dir = tmp();
        let root = dir.path();
        std::fs::create_dir_all(root.join("Depth/s")).unwrap();
        std::fs::create_dir_all(root.join("Labels/s")).unwrap();
        io::write_depth_png(root.join("Depth/s/0.png"), &frame(6, 4, 1)).unwrap();
        io::write_depth_png(root.join("Depth/s/1.png"), &frame(7, 4, 1)).unwrap();
        io::write_depth_png(root.join("Depth/s/2.png"), &frame(6, 4, 1)).unwrap();
        io::write_label_png(root.join("Labels/s/2.png"), &LabelImage::filled(3, 3, 0)).unwrap();
        let entries: Vec<JointFrame> = ["s/0.png", "s/1.png", "s/2.png", "s/3.png"]
            .iter()
            .map(|n| JointFrame {
                name: Some(n.to_string()),
                joints: joints(16, 0.0),
            })
            .collect();
        write_joint_file(root.join("s.txt"), &entries).unwrap();
        let mut seq = IcvlSequence::open(root.join("s.txt")).unwrap();
        assert!(seq.next().unwrap().is_ok());
        let e = seq.next().unwrap().unwrap_err();
        assert!(
            matches!(e, Error::SizeChanged { found_width: 7, .. }),
            "{e}"
        );
        let e = seq.next().unwrap().unwrap_err();
        assert!(
            e.to_string().contains("Labels/s/2.png: frame is 3x3"),
            "{e}"
        );
        let e = seq.next().unwrap().unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::MissingFrame { index: 3, .. }), "{msg}");
        assert!(
            msg.contains("s/3.png") && msg.contains("Depth/s/3.png"),
            "{msg}"
        );
        // A labels file without names is not an ICVL sequence.
        let nameless = vec![JointFrame {
            name: None,
            joints: joints(16, 0.0),
        }];
        write_joint_file(root.join("n.txt"), &nameless).unwrap();
        assert!(IcvlSequence::open(root.join("n.txt")).is_err());
    }

    #[test]
    fn msra_folder_yields_projected_joints() {
        let dir = tmp();
        let mut f = DepthFrame::empty(320, 240, Intrinsics::MSRA);
        f.depth_mut()[120 * 320 + 160] = 350;
        let mut text = String::from("2\n");
        for i in 0..2 {
            io::write_msra_bin(dir.path().join(format!("{i:06}_depth.bin")), &f).unwrap();
            // A point 350 mm straight ahead (z negative in the file) and one up and right.
            let mut nums = vec!["0 0 -350".to_string(); 20];
            nums.push("10 20 -400".into());
            text.push_str(&nums.join(" "));
            text.push('\n');
        }
        std::fs::write(dir.path().join("joint.txt"), text).unwrap();
        let seq = MsraSequence::open(dir.path()).unwrap();
        assert_eq!(seq.len(), 2);
        let l = seq.load(1).unwrap();
        assert_eq!(l.frame.depth()[120 * 320 + 160], 350);
        assert!((l.joints[0] - Point3::new(160.0, 120.0, 350.0)).norm() < 1e-3);
        // y up: a point above the axis has a smaller row.
        assert!(
            l.joints[20].x > 160.0 && l.joints[20].y < 120.0,
            "{:?}",
            l.joints[20]
        );
        std::fs::remove_file(dir.path().join("000001_depth.bin")).unwrap();
        let e = MsraSequence::open(dir.path()).unwrap_err();
        assert!(
            e.to_string().contains("has 2 frames but the folder has 1"),
            "{e}"
        );
    }
}
