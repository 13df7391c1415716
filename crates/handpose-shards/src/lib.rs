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

mod store;

pub use store::{ObjectWriter, Store, is_url};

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
    /// The object store could not read or write an object.
    #[error("{path}")]
    Store {
        /// The object (its store's location and name).
        path: PathBuf,
        /// The store's error.
        #[source]
        source: object_store::Error,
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

fn pq(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> Error + '_ {
    move |source| Error::Parquet {
        path: path.to_owned(),
        source,
    }
}

/// The manifest's name in its folder.
pub const MANIFEST_NAME: &str = "manifest.json";

/// Writes `shards` Parquet files and [`MANIFEST_NAME`] into `out`; frame `k` of `frames` (in
/// order, ids `0..`) goes to shard `k mod shards`. Each shard is uploaded in parts as it fills
/// and appears under its name only when complete; the manifest is written last, at once.
pub fn write_shards(
    out: &Store,
    shards: usize,
    seed: u64,
    description: &str,
    background: bool,
    frames: impl Iterator<Item = Result<Row>>,
) -> Result<Manifest> {
    let shards = shards.max(1);
    let names: Vec<String> = (0..shards)
        .map(|i| format!("shard-{i:05}.parquet"))
        .collect();
    let paths: Vec<PathBuf> = names.iter().map(|n| out.display(n)).collect();
    let mut writers = Vec::with_capacity(shards);
    for (n, p) in names.iter().zip(&paths) {
        writers.push(ArrowWriter::try_new(out.writer(n)?, schema(), None).map_err(pq(p))?);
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
            let batch = to_batch(&std::mem::take(&mut pending[s]), &paths[s])?;
            writers[s].write(&batch).map_err(pq(&paths[s]))?;
        }
    }
    let mut entries = Vec::with_capacity(shards);
    for (s, mut w) in writers.into_iter().enumerate() {
        if !pending[s].is_empty() {
            let batch = to_batch(&pending[s], &paths[s])?;
            w.write(&batch).map_err(pq(&paths[s]))?;
        }
        let (sha256, _) = w.into_inner().map_err(pq(&paths[s]))?.finish()?;
        entries.push(ShardEntry {
            file: names[s].clone(),
            rows: rows[s],
            sha256,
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
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| Error::Corrupt {
        path: out.display(MANIFEST_NAME),
        message: e.to_string(),
    })?;
    out.put(MANIFEST_NAME, text.into())?;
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

/// The folder and the file name of a manifest's location (a path or a URL): the store its
/// shards are in, and the manifest's name there.
pub fn split_location(location: &str) -> (&str, &str) {
    match location.rfind('/') {
        None => (".", location),
        Some(0) => ("/", &location[1..]),
        Some(i) => (&location[..i], &location[i + 1..]),
    }
}

impl Manifest {
    /// Reads the manifest `name` of `store`.
    pub fn load(store: &Store, name: &str) -> Result<Manifest> {
        let path = store.display(name);
        let bytes = store.get(name)?;
        let m: Manifest = serde_json::from_slice(&bytes).map_err(|e| Error::Corrupt {
            path: path.clone(),
            message: format!("not a shard manifest: {e}"),
        })?;
        if m.version != MANIFEST_VERSION {
            return Err(Error::Corrupt {
                path,
                message: format!(
                    "manifest version {}, this build reads {MANIFEST_VERSION}",
                    m.version
                ),
            });
        }
        let rows: u64 = m.shards.iter().map(|s| s.rows).sum();
        if rows != m.frames {
            return Err(Error::Corrupt {
                path,
                message: format!("shards hold {rows} rows, the manifest says {}", m.frames),
            });
        }
        Ok(m)
    }

    /// Part `part` of `parts` of the frames (those whose id is `part` mod `parts`: a worker's
    /// share), in id order, from the shards of `store`, each shard's SHA-256 and row count
    /// checked first. When `parts` divides the number of shards, only the shards that hold
    /// the part are read (frame `k` is in shard `k mod shards`); otherwise every shard is.
    pub fn read(&self, store: &Store, part: usize, parts: usize) -> Result<Vec<Row>> {
        let parts = parts.max(1) as u64;
        let part = part as u64;
        let n = self.shards.len() as u64;
        let mut out = Vec::new();
        for (i, s) in self.shards.iter().enumerate() {
            if n.is_multiple_of(parts) && i as u64 % parts != part {
                continue;
            }
            let path = store.display(&s.file);
            let bytes = store.get(&s.file)?;
            let sum = store::hex(&Sha256::digest(&bytes));
            if sum != s.sha256 {
                return Err(Error::Corrupt {
                    path,
                    message: format!("SHA-256 {sum}, the manifest says {}", s.sha256),
                });
            }
            let keep = |id: u64| id % parts == part;
            let rows = read_shard(bytes, &path, &keep, &mut out)?;
            if rows != s.rows {
                return Err(Error::Corrupt {
                    path,
                    message: format!("{rows} rows, the manifest says {}", s.rows),
                });
            }
        }
        out.sort_by_key(|r| r.id);
        Ok(out)
    }
}

/// Appends the rows of one shard that `keep` accepts to `out`; returns the shard's rows.
fn read_shard(
    bytes: bytes::Bytes,
    file: &Path,
    keep: &dyn Fn(u64) -> bool,
    out: &mut Vec<Row>,
) -> Result<u64> {
    let corrupt = |message: String| Error::Corrupt {
        path: file.to_owned(),
        message,
    };
    let reader = ParquetRecordBatchReaderBuilder::try_new(bytes)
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

    /// Frames `0..n` written as `shards` shards into `store`.
    fn written(store: &Store, n: u64, shards: usize) -> (Vec<Row>, Manifest) {
        let rows: Vec<Row> = (0..n).map(row).collect();
        let frames = rows.clone().into_iter().map(Ok);
        let m = write_shards(store, shards, 7, "test frames", false, frames).unwrap();
        (rows, m)
    }

    #[test]
    fn shards_round_trip_and_damage_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path().to_str().unwrap()).unwrap();
        let (rows, m) = written(&store, 10, 3);
        assert_eq!(m.frames, 10);
        assert_eq!(
            m.shards.iter().map(|s| s.rows).collect::<Vec<_>>(),
            vec![4, 3, 3]
        );
        let back = Manifest::load(&store, MANIFEST_NAME).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.read(&store, 0, 1).unwrap(), rows);
        let odd: Vec<Row> = rows.iter().filter(|r| r.id % 2 == 1).cloned().collect();
        assert_eq!(back.read(&store, 1, 2).unwrap(), odd);

        // A changed byte fails the shard's checksum, naming the file.
        let shard = dir.path().join(&m.shards[1].file);
        let mut bytes = std::fs::read(&shard).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 1;
        std::fs::write(&shard, bytes).unwrap();
        let e = back.read(&store, 0, 1).unwrap_err().to_string();
        assert!(e.contains("shard-00001.parquet: SHA-256"), "{e}");
        let path = dir.path().join(MANIFEST_NAME);
        std::fs::write(&path, "{}").unwrap();
        assert!(matches!(
            Manifest::load(&store, MANIFEST_NAME),
            Err(Error::Corrupt { .. })
        ));
    }

    /// A worker's share reads only the shards that hold it when the workers divide the
    /// shards: the other shards may even be missing.
    #[test]
    fn a_share_reads_only_its_shards() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path().to_str().unwrap()).unwrap();
        let (rows, m) = written(&store, 12, 4);
        for gone in [&m.shards[0].file, &m.shards[2].file] {
            std::fs::remove_file(dir.path().join(gone)).unwrap();
        }
        let odd: Vec<Row> = rows.iter().filter(|r| r.id % 2 == 1).cloned().collect();
        assert_eq!(m.read(&store, 1, 2).unwrap(), odd);
        // Three workers do not divide four shards: every shard is read, and one is missing.
        let e = m.read(&store, 1, 3).unwrap_err().to_string();
        assert!(e.contains("shard-00000.parquet"), "{e}");
    }

    /// The same shards through an object store in memory, as a bucket would hold them.
    #[test]
    fn shards_in_an_object_store_round_trip() {
        let store = Store::new(
            std::sync::Arc::new(object_store::memory::InMemory::new()),
            "runs/a",
            "memory://runs/a",
        )
        .unwrap();
        let (rows, m) = written(&store, 5, 2);
        let back = Manifest::load(&store, MANIFEST_NAME).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.read(&store, 0, 1).unwrap(), rows);
        let e = Manifest::load(&store, "other.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("memory://runs/a/other.json"), "{e}");
    }

    #[test]
    fn a_manifest_location_splits_into_folder_and_name() {
        assert_eq!(split_location("d/manifest.json"), ("d", "manifest.json"));
        assert_eq!(split_location("manifest.json"), (".", "manifest.json"));
        assert_eq!(split_location("/manifest.json"), ("/", "manifest.json"));
        assert_eq!(
            split_location("s3://bucket/run/manifest.json"),
            ("s3://bucket/run", "manifest.json")
        );
    }
}
