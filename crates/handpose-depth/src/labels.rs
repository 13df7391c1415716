//! Joint-label and prediction files of the benchmarks.
//!
//! The published files come in several shapes: with or without a leading image name, separated
//! by spaces or tabs, ending lines in `\n`, `\r\n` or ICVL's `\r\r\n`. One reader takes them all
//! and checks the count of numbers on every line.

use crate::{Error, Result};
use nalgebra::Point3;
use std::io::Write;
use std::path::Path;

/// One line of a label or prediction file: an optional image name and the joints.
///
/// Joints are `(u, v, d)` (pixels, pixels, mm) in the benchmarks' uvd files, or `(x, y, z)` in mm
/// in the xyz files; the reader does not guess which, the caller knows.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFrame {
    /// The image the line names, if it names one (e.g. `test_seq_1/image_0000.png`).
    pub name: Option<String>,
    /// The joints, in the file's order.
    pub joints: Vec<Point3<f32>>,
}

/// Reads a file of `joints` joints a line (three numbers each), with or without image names.
pub fn read_joint_file(path: impl AsRef<Path>, joints: usize) -> Result<Vec<JointFrame>> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_joint_text(&text, path, joints)
}

/// Parses the text of a joint file; `path` only names the source in errors.
pub fn parse_joint_text(text: &str, path: &Path, joints: usize) -> Result<Vec<JointFrame>> {
    let mut frames = Vec::new();
    for (i, line) in text.split('\n').enumerate() {
        let line = line.trim_matches(|c: char| c.is_whitespace());
        if line.is_empty() {
            continue;
        }
        frames.push(parse_joint_line(line, path, i + 1, joints)?);
    }
    if frames.is_empty() {
        return Err(Error::format(path, "no joint lines in the file"));
    }
    Ok(frames)
}

fn parse_joint_line(line: &str, path: &Path, line_no: usize, joints: usize) -> Result<JointFrame> {
    let mut tokens = line.split_whitespace().peekable();
    let name = match tokens.peek() {
        Some(t) if t.parse::<f32>().is_err() => tokens.next().map(str::to_owned),
        _ => None,
    };
    let mut values = Vec::with_capacity(joints * 3);
    for t in tokens {
        let v: f32 = t
            .parse()
            .map_err(|_| Error::parse(path, line_no, format!("expected a number, found {t:?}")))?;
        if !v.is_finite() {
            return Err(Error::parse(
                path,
                line_no,
                format!("non-finite value {t:?}"),
            ));
        }
        values.push(v);
    }
    if values.len() != joints * 3 {
        return Err(Error::parse(
            path,
            line_no,
            format!(
                "expected {} numbers ({joints} joints x 3), found {}",
                joints * 3,
                values.len()
            ),
        ));
    }
    let joints = values
        .chunks_exact(3)
        .map(|c| Point3::new(c[0], c[1], c[2]))
        .collect();
    Ok(JointFrame { name, joints })
}

/// Writes frames in the benchmarks' plain format: the name (if any), then three numbers a joint,
/// space-separated, one frame a line, `\n` endings.
pub fn write_joint_file(path: impl AsRef<Path>, frames: &[JointFrame]) -> Result<()> {
    let path = path.as_ref();
    let mut out = String::new();
    for f in frames {
        if let Some(name) = &f.name {
            out.push_str(name);
            out.push(' ');
        }
        for (k, j) in f.joints.iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            out.push_str(&format!("{:.3} {:.3} {:.3}", j.x, j.y, j.z));
        }
        out.push('\n');
    }
    let mut file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    file.write_all(out.as_bytes())
        .map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn icvl_lines_with_double_carriage_returns_and_names_parse() {
        let nums: Vec<String> = (0..48).map(|i| format!("{}.5", i)).collect();
        let text = format!("test_seq_1/image_0000.png {} \r\r\n", nums.join(" "));
        let frames = parse_joint_text(&text, Path::new("t.txt"), 16).unwrap();
        assert_eq!(frames.len(), 1);
        assert_eq!(frames[0].name.as_deref(), Some("test_seq_1/image_0000.png"));
        assert_eq!(frames[0].joints[15], Point3::new(45.5, 46.5, 47.5));
    }

    #[test]
    fn wrong_count_names_the_line_and_the_counts() {
        let good: Vec<String> = (0..42).map(|i| i.to_string()).collect();
        let text = format!("{}\n{}\n", good.join(" "), good[..41].join(" "));
        let e = parse_joint_text(&text, Path::new("nyu.txt"), 14).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("nyu.txt:2") && msg.contains("expected 42") && msg.contains("41"),
            "{msg}"
        );
    }

    #[test]
    fn a_stray_word_among_numbers_is_an_error() {
        let text = "1 2 3 x 5 6\n";
        let e = parse_joint_text(text, Path::new("p.txt"), 2).unwrap_err();
        assert!(e.to_string().contains("\"x\""), "{e}");
    }

    #[test]
    fn write_then_read_round_trips_to_the_printed_precision() {
        let frames = vec![JointFrame {
            name: Some("a/b.png".into()),
            joints: vec![Point3::new(1.25, 2.5, 300.125), Point3::new(0.0, -1.0, 2.0)],
        }];
        let dir = std::env::temp_dir().join(format!("handpose-labels-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("j.txt");
        write_joint_file(&p, &frames).unwrap();
        assert_eq!(read_joint_file(&p, 2).unwrap(), frames);
        std::fs::remove_dir_all(&dir).ok();
    }
}
