//! Training frames as Parquet shards with a JSON manifest, for sharded forest training.
//!
//! One row per frame: its global number `id` (the frame's number in the training set, which
//! seeds its sampled pixels), `sequence`, `width`, `height`, `intrinsics` (JSON), `depth`
//! (little-endian u16 per pixel, already masked to the hand as training reads it) and `labels`
//! (one byte per pixel). Frame `id` goes to shard `id mod shards`. The manifest
//! (`manifest.json`) lists every shard's file, rows and SHA-256, the total, the sampling seed
//! and the description training records in the forest, so that training from the shards writes
//! the forest training from the folders writes.

#![warn(missing_docs)]

use arrow_array::{
    Array, ArrayRef, BinaryArray, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use handpose_depth::{DepthFrame, Intrinsics, LabelImage};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The manifest's format version.
pub const MANIFEST_VERSION: u32 = 1;
/// Rows buffered per Parquet record batch.
const BATCH_ROWS: usize = 64;

/// Everything reading or writing shards can meet.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// Parquet could not encode or decode a shard.
    #[error("{path}: parquet")]
    Parquet {
        /// The shard.
        path: PathBuf,
        /// The decoder's error.
        #[source]
        source: parquet::errors::ParquetError,
    },
    /// A shard or the manifest does not hold what it should.
    #[error("{path}: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A frame from the depth layer is invalid.
    #[error(transparent)]
    Depth(#[from] handpose_depth::Error),
}

/// This crate's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// One shard in the manifest.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardEntry {
    /// The file, relative to the manifest's folder.
    pub file: String,
    /// Frames in it.
    pub rows: u64,
    /// SHA-256 of the file, lowercase hex.
    pub sha256: String,
}

/// The manifest of a sharded training set.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_VERSION`].
    pub version: u32,
    /// Frames over all shards (ids `0..frames`).
    pub frames: u64,
    /// The seed the frames were chosen (held out) with and training samples with.
    pub seed: u64,
    /// The description training stores in the forest's header.
    pub description: String,
    /// Whether the frames keep the background's depth (trained with the background label).
    pub background: bool,
    /// The shards.
    pub shards: Vec<ShardEntry>,
}

/// One training frame of a shard.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The frame's number in the whole set.
    pub id: u64,
    /// Its sequence's name.
    pub sequence: String,
    /// Depth (mm, masked as training reads it).
    pub depth: DepthFrame,
    /// Labels.
    pub labels: LabelImage,
}

fn schema() -> Arc<Schema> {
    Arc::new(Schema::new(vec![
        Field::new("id", DataType::UInt64, false),
        Field::new("sequence", DataType::Utf8, false),
        Field::new("width", DataType::UInt32, false),
        Field::new("height", DataType::UInt32, false),
        Field::new("intrinsics", DataType::Utf8, false),
        Field::new("depth", DataType::Binary, false),
        Field::new("labels", DataType::Binary, false),
    ]))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_owned(),
        source,
    }
}

fn pq(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> Error + '_ {
    move |source| Error::Parquet {
        path: path.to_owned(),
        source,
    }
}

/// Writes `shards` Parquet files and `manifest.json` into `out` (created); frame `k` of
/// `frames` (in order, ids `0..`) goes to shard `k mod shards`. Each file is written under a
/// temporary name and renamed when complete.
pub fn write_shards(
    out: &Path,
    shards: usize,
    seed: u64,
    description: &str,
    background: bool,
    frames: impl Iterator<Item = Result<Row>>,
) -> Result<Manifest> {
    let shards = shards.max(1);
    std::fs::create_dir_all(out).map_err(io(out))?;
    let names: Vec<String> = (0..shards)
        .map(|i| format!("shard-{i:05}.parquet"))
        .collect();
    let tmp: Vec<PathBuf> = names.iter().map(|n| out.join(format!("{n}.tmp"))).collect();
    let mut writers = Vec::with_capacity(shards);
    for t in &tmp {
        let f = std::fs::File::create(t).map_err(io(t))?;
        writers.push(ArrowWriter::try_new(f, schema(), None).map_err(pq(t))?);
    }
    let mut pending: Vec<Vec<Row>> = vec![Vec::new(); shards];
    let mut rows = vec![0u64; shards];
    let mut total = 0u64;
    for row in frames {
        let mut row = row?;
        row.id = total;
        let s = (total % shards as u64) as usize;
        pending[s].push(row);
        rows[s] += 1;
        total += 1;
        if pending[s].len() >= BATCH_ROWS {
            let batch = to_batch(&std::mem::take(&mut pending[s]), &tmp[s])?;
            writers[s].write(&batch).map_err(pq(&tmp[s]))?;
        }
    }
    let mut entries = Vec::with_capacity(shards);
    for (s, mut w) in writers.into_iter().enumerate() {
        if !pending[s].is_empty() {
            let batch = to_batch(&pending[s], &tmp[s])?;
            w.write(&batch).map_err(pq(&tmp[s]))?;
        }
        w.close().map_err(pq(&tmp[s]))?;
        let path = out.join(&names[s]);
        std::fs::rename(&tmp[s], &path).map_err(io(&path))?;
        entries.push(ShardEntry {
            file: names[s].clone(),
            rows: rows[s],
            sha256: sha256_file(&path)?,
        });
    }
    let manifest = Manifest {
        version: MANIFEST_VERSION,
        frames: total,
        seed,
        description: description.to_owned(),
        background,
        shards: entries,
    };
    let path = out.join("manifest.json");
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| Error::Corrupt {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let tmp = out.join("manifest.json.tmp");
    std::fs::write(&tmp, text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io(&path))?;
    Ok(manifest)
}

fn to_batch(rows: &[Row], path: &Path) -> Result<RecordBatch> {
    let intr: Vec<String> = rows
        .iter()
        .map(|r| serde_json::to_string(&r.depth.intrinsics).unwrap_or_default())
        .collect();
    let depth: Vec<Vec<u8>> = rows
        .iter()
        .map(|r| {
            r.depth
                .depth()
                .iter()
                .flat_map(|d| d.to_le_bytes())
                .collect()
        })
        .collect();
    let columns: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(rows.iter().map(|r| r.id))),
        Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.sequence.as_str()),
        )),
        Arc::new(UInt32Array::from_iter_values(
            rows.iter().map(|r| r.depth.width()),
        )),
        Arc::new(UInt32Array::from_iter_values(
            rows.iter().map(|r| r.depth.height()),
        )),
        Arc::new(StringArray::from_iter_values(
            intr.iter().map(String::as_str),
        )),
        Arc::new(BinaryArray::from_iter_values(
            depth.iter().map(Vec::as_slice),
        )),
        Arc::new(BinaryArray::from_iter_values(
            rows.iter().map(|r| r.labels.labels()),
        )),
    ];
    RecordBatch::try_new(schema(), columns).map_err(|e| Error::Corrupt {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

/// SHA-256 of a file, lowercase hex.
pub fn sha256_file(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(io(path))?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

impl Manifest {
    /// Reads a manifest.
    pub fn load(path: &Path) -> Result<Manifest> {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| Error::Corrupt {
            path: path.to_owned(),
            message: format!("not a shard manifest: {e}"),
        })?;
        if m.version != MANIFEST_VERSION {
            return Err(Error::Corrupt {
                path: path.to_owned(),
                message: format!(
                    "manifest version {}, this build reads {MANIFEST_VERSION}",
                    m.version
                ),
            });
        }
        let rows: u64 = m.shards.iter().map(|s| s.rows).sum();
        if rows != m.frames {
            return Err(Error::Corrupt {
                path: path.to_owned(),
                message: format!("shards hold {rows} rows, the manifest says {}", m.frames),
            });
        }
        Ok(m)
    }

    /// Reads every frame whose id `keep` accepts from the shards next to the manifest at
    /// `path`, in id order, checking each shard's SHA-256 and row count first.
    pub fn read(&self, path: &Path, keep: &dyn Fn(u64) -> bool) -> Result<Vec<Row>> {
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut out = Vec::new();
        for s in &self.shards {
            let file = dir.join(&s.file);
            let sum = sha256_file(&file)?;
            if sum != s.sha256 {
                return Err(Error::Corrupt {
                    path: file,
                    message: format!("SHA-256 {sum}, the manifest says {}", s.sha256),
                });
            }
            let n = read_shard(&file, keep, &mut out)?;
            if n != s.rows {
                return Err(Error::Corrupt {
                    path: file,
                    message: format!("{n} rows, the manifest says {}", s.rows),
                });
            }
        }
        out.sort_by_key(|r| r.id);
        Ok(out)
    }
}

/// Appends the rows of one shard that `keep` accepts to `out`; returns the shard's rows.
fn read_shard(file: &Path, keep: &dyn Fn(u64) -> bool, out: &mut Vec<Row>) -> Result<u64> {
    let corrupt = |message: String| Error::Corrupt {
        path: file.to_owned(),
        message,
    };
    let f = std::fs::File::open(file).map_err(io(file))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(pq(file))?
        .build()
        .map_err(pq(file))?;
    let mut n = 0u64;
    for batch in reader {
        let batch = batch.map_err(|e| corrupt(e.to_string()))?;
        let col = |name: &str| {
            batch
                .column_by_name(name)
                .ok_or_else(|| corrupt(format!("no column {name:?}")))
        };
        fn cast<'a, T: 'static>(a: &'a ArrayRef, name: &str, file: &Path) -> Result<&'a T> {
            a.as_any()
                .downcast_ref::<T>()
                .ok_or_else(|| Error::Corrupt {
                    path: file.to_owned(),
                    message: format!("column {name:?} has type {}", a.data_type()),
                })
        }
        let (ids, seqs, ws, hs, intr, depth, labels) = (
            col("id")?,
            col("sequence")?,
            col("width")?,
            col("height")?,
            col("intrinsics")?,
            col("depth")?,
            col("labels")?,
        );
        let ids = cast::<UInt64Array>(ids, "id", file)?;
        let seqs = cast::<StringArray>(seqs, "sequence", file)?;
        let ws = cast::<UInt32Array>(ws, "width", file)?;
        let hs = cast::<UInt32Array>(hs, "height", file)?;
        let intr = cast::<StringArray>(intr, "intrinsics", file)?;
        let depth = cast::<BinaryArray>(depth, "depth", file)?;
        let labels = cast::<BinaryArray>(labels, "labels", file)?;
        for i in 0..batch.num_rows() {
            n += 1;
            let id = ids.value(i);
            if !keep(id) {
                continue;
            }
            let intrinsics: Intrinsics = serde_json::from_str(intr.value(i))
                .map_err(|e| corrupt(format!("row {id}: intrinsics: {e}")))?;
            let d = depth.value(i);
            if d.len() % 2 != 0 {
                return Err(corrupt(format!(
                    "row {id}: odd depth byte count {}",
                    d.len()
                )));
            }
            let d: Vec<u16> = d
                .chunks_exact(2)
                .map(|b| u16::from_le_bytes([b[0], b[1]]))
                .collect();
            let (w, h) = (ws.value(i), hs.value(i));
            out.push(Row {
                id,
                sequence: seqs.value(i).to_owned(),
                depth: DepthFrame::new(w, h, d, intrinsics)?,
                labels: LabelImage::new(w, h, labels.value(i).to_vec())?,
            });
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(k: u64) -> Row {
        let (w, h) = (7u32, 5u32);
        let depth: Vec<u16> = (0..w * h)
            .map(|i| (300 + i as u64 * 3 + k) as u16)
            .collect();
        let labels: Vec<u8> = (0..w * h).map(|i| ((i as u64 + k) % 18) as u8).collect();
        Row {
            id: k,
            sequence: format!("seq{}", k / 3),
            depth: DepthFrame::new(w, h, depth, Intrinsics::ICVL).unwrap(),
            labels: LabelImage::new(w, h, labels).unwrap(),
        }
    }

    #[test]
    fn shards_round_trip_and_damage_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<Row> = (0..10).map(row).collect();
        let m = write_shards(
            dir.path(),
            3,
            7,
            "ten frames",
            false,
            rows.clone().into_iter().map(Ok),
        )
        .unwrap();
        assert_eq!(m.frames, 10);
        assert_eq!(
            m.shards.iter().map(|s| s.rows).collect::<Vec<_>>(),
            vec![4, 3, 3]
        );
        let path = dir.path().join("manifest.json");
        let back = Manifest::load(&path).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.read(&path, &|_| true).unwrap(), rows);
        let odd: Vec<Row> = rows.iter().filter(|r| r.id % 2 == 1).cloned().collect();
        assert_eq!(back.read(&path, &|id| id % 2 == 1).unwrap(), odd);

        // A changed byte fails the shard's checksum, naming the file.
        let shard = dir.path().join(&m.shards[1].file);
        let mut bytes = std::fs::read(&shard).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 1;
        std::fs::write(&shard, bytes).unwrap();
        let e = back.read(&path, &|_| true).unwrap_err().to_string();
        assert!(e.contains("shard-00001.parquet: SHA-256"), "{e}");
        std::fs::write(&path, "{}").unwrap();
        assert!(matches!(Manifest::load(&path), Err(Error::Corrupt { .. })));
    }
}
