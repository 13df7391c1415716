//! Where shards live: a local folder, or a bucket of an object store (S3, Google Cloud
//! Storage, Azure with the `cloud` feature), through `object_store`.
//!
//! The trainer is blocking code on rayon or timely threads; object_store is async. A store
//! owns a current-thread tokio runtime and blocks on each call, which is all a trainer needs:
//! it reads its shards once, before the first level, and writes them once.

use crate::{Error, Result};
use bytes::Bytes;
use object_store::path::Path as ObjectPath;
use object_store::{ObjectStore, PutPayload, WriteMultipart};
use sha2::{Digest, Sha256};
use std::path::PathBuf;
use std::sync::Arc;

/// Bytes a writer buffers before it sends them as one part of a multipart upload (S3's
/// smallest part is 5 MiB).
const PART_BYTES: usize = 8 << 20;
/// Parts of one writer in flight at once.
const PARTS_IN_FLIGHT: usize = 2;

/// A folder of shards: a local directory or a prefix in an object store.
pub struct Store {
    store: Arc<dyn ObjectStore>,
    prefix: ObjectPath,
    /// How the user named it, for messages.
    location: String,
    runtime: tokio::runtime::Runtime,
}

impl std::fmt::Debug for Store {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Store")
            .field("location", &self.location)
            .finish_non_exhaustive()
    }
}

/// Whether `location` is a URL (`scheme://…`) rather than a local path.
pub fn is_url(location: &str) -> bool {
    location.split_once("://").is_some_and(|(scheme, _)| {
        !scheme.is_empty() && scheme.chars().all(|c| c.is_ascii_alphanumeric())
    })
}

impl Store {
    /// The folder at `location`: a local path, a `file://` URL, `memory://` (an empty store
    /// in memory), or with the `cloud` feature `s3://bucket/prefix`, `gs://bucket/prefix`,
    /// `az://container/prefix` (credentials and region from the environment, e.g.
    /// `AWS_ACCESS_KEY_ID`, `AWS_REGION`, `AWS_ENDPOINT`). A local folder must exist.
    pub fn open(location: &str) -> Result<Store> {
        let bad = |message: String| Error::Corrupt {
            path: PathBuf::from(location),
            message,
        };
        if !is_url(location) {
            let dir = std::path::Path::new(location);
            let store = object_store::local::LocalFileSystem::new_with_prefix(dir)
                .map_err(|e| bad(format!("not a folder that can be opened: {e}")))?;
            return Store::new(Arc::new(store), "", location);
        }
        let url = url::Url::parse(location).map_err(|e| bad(format!("not a URL: {e}")))?;
        // Every environment variable is offered as an option: object_store takes the ones
        // its backend knows (`aws_region`, `google_service_account`, …) and ignores the rest.
        let options = std::env::vars().map(|(k, v)| (k.to_ascii_lowercase(), v));
        let (store, prefix) = object_store::parse_url_opts(&url, options).map_err(|e| {
            bad(format!(
                "{e} (S3, GCS and Azure need handpose-shards' `cloud` feature, e.g. \
                 `cargo run --release -p xtask --features cloud -- train ...`)"
            ))
        })?;
        Store::new(Arc::from(store), prefix.as_ref(), location)
    }

    /// The folder [`Store::open`] gives, created first when it is a local path.
    pub fn create(location: &str) -> Result<Store> {
        if !is_url(location) {
            std::fs::create_dir_all(location).map_err(|source| Error::Io {
                path: PathBuf::from(location),
                source,
            })?;
        }
        Store::open(location)
    }

    /// A folder `prefix` of a store the caller built (any `object_store` backend, e.g. one
    /// with credentials of its own); `location` names it in messages.
    pub fn new(store: Arc<dyn ObjectStore>, prefix: &str, location: &str) -> Result<Store> {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|source| Error::Io {
                path: PathBuf::from(location),
                source,
            })?;
        Ok(Store {
            store,
            prefix: ObjectPath::from(prefix),
            location: location.trim_end_matches('/').to_owned(),
            runtime,
        })
    }

    /// The object `name` of the folder, as a message names it.
    pub fn display(&self, name: &str) -> PathBuf {
        PathBuf::from(format!("{}/{name}", self.location))
    }

    fn path(&self, name: &str) -> ObjectPath {
        self.prefix.child(name)
    }

    fn error(&self, name: &str) -> impl Fn(object_store::Error) -> Error + '_ {
        let path = self.display(name);
        move |source| Error::Store {
            path: path.clone(),
            source,
        }
    }

    /// The whole object `name`.
    pub fn get(&self, name: &str) -> Result<Bytes> {
        let path = self.path(name);
        self.runtime
            .block_on(async { self.store.get(&path).await?.bytes().await })
            .map_err(self.error(name))
    }

    /// Writes the object `name` at once (an object store's put is atomic: a reader sees the
    /// old object or the whole new one; locally, a temporary file renamed).
    pub fn put(&self, name: &str, bytes: Bytes) -> Result<()> {
        let path = self.path(name);
        self.runtime
            .block_on(self.store.put(&path, PutPayload::from(bytes)))
            .map(|_| ())
            .map_err(self.error(name))
    }

    /// A writer of the object `name` that sends it in parts as it fills; the object appears
    /// only when [`ObjectWriter::finish`] completes the upload (locally, a staging file
    /// renamed), so a crash leaves no partial shard under its name.
    pub fn writer(&self, name: &str) -> Result<ObjectWriter<'_>> {
        let path = self.path(name);
        let upload = self
            .runtime
            .block_on(self.store.put_multipart(&path))
            .map_err(self.error(name))?;
        Ok(ObjectWriter {
            store: self,
            name: name.to_owned(),
            upload: Some(WriteMultipart::new_with_chunk_size(upload, PART_BYTES)),
            sha: Sha256::new(),
            bytes: 0,
        })
    }
}

/// An object being written ([`Store::writer`]): `std::io::Write`, with the SHA-256 of what
/// passed through it.
pub struct ObjectWriter<'a> {
    store: &'a Store,
    name: String,
    upload: Option<WriteMultipart>,
    sha: Sha256,
    bytes: u64,
}

impl ObjectWriter<'_> {
    /// Completes the upload; returns the object's SHA-256 (lowercase hex) and size.
    pub fn finish(mut self) -> Result<(String, u64)> {
        let upload = self.upload.take().expect("finished once");
        self.store
            .runtime
            .block_on(upload.finish())
            .map_err(self.store.error(&self.name))?;
        let sha = std::mem::take(&mut self.sha);
        Ok((hex(&sha.finalize()), self.bytes))
    }
}

impl std::io::Write for ObjectWriter<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let Some(upload) = self.upload.as_mut() else {
            return Err(std::io::Error::other("write after finish"));
        };
        self.sha.update(buf);
        self.bytes += buf.len() as u64;
        // The parts the upload starts are tasks of this store's runtime: they run while it
        // blocks below, at most PARTS_IN_FLIGHT at once, so memory stays a few parts.
        let _inside = self.store.runtime.enter();
        upload.write(buf);
        self.store
            .runtime
            .block_on(upload.wait_for_capacity(PARTS_IN_FLIGHT))
            .map_err(std::io::Error::other)?;
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Drop for ObjectWriter<'_> {
    /// An upload never finished (an error on the way) is aborted: its parts are deleted and
    /// no object appears.
    fn drop(&mut self) {
        if let Some(upload) = self.upload.take() {
            let _ = self.store.runtime.block_on(upload.abort());
        }
    }
}

/// Lowercase hex of `bytes`.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn locations_are_told_apart() {
        assert!(is_url("s3://bucket/shards"));
        assert!(is_url("memory://"));
        assert!(is_url("file:///tmp/x"));
        assert!(!is_url("/tmp/shards"));
        assert!(!is_url("shards"));
        assert!(!is_url("C:\\shards"));
        assert!(!is_url("a/b://c"));
    }

    #[test]
    fn a_written_object_reads_back_with_its_checksum() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path().to_str().unwrap()).unwrap();
        // Three parts' worth, so that the multipart upload really has several parts.
        let data: Vec<u8> = (0..3 * PART_BYTES + 12345)
            .map(|i| (i * 31 % 251) as u8)
            .collect();
        let mut w = store.writer("big.bin").unwrap();
        for chunk in data.chunks(1 << 20) {
            w.write_all(chunk).unwrap();
        }
        let (sha, n) = w.finish().unwrap();
        assert_eq!(n, data.len() as u64);
        assert_eq!(sha, hex(&Sha256::digest(&data)));
        assert_eq!(store.get("big.bin").unwrap(), data);
        assert_eq!(std::fs::read(dir.path().join("big.bin")).unwrap(), data);
    }

    #[test]
    fn an_unfinished_writer_leaves_no_object() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(dir.path().to_str().unwrap()).unwrap();
        let mut w = store.writer("half.bin").unwrap();
        w.write_all(&vec![7u8; PART_BYTES + 10]).unwrap();
        drop(w);
        let e = store.get("half.bin").unwrap_err().to_string();
        assert!(e.contains("half.bin"), "{e}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn a_missing_folder_and_an_unknown_scheme_are_named() {
        let e = Store::open("/nonexistent/handpose/shards")
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/handpose/shards"), "{e}");
        let e = Store::open("ftp://host/shards").unwrap_err().to_string();
        assert!(e.contains("ftp://host/shards"), "{e}");
    }

    /// Without the backends, a bucket's URL says which feature brings them.
    #[cfg(not(feature = "cloud"))]
    #[test]
    fn a_bucket_without_the_cloud_feature_names_it() {
        let e = Store::open("s3://bucket/run").unwrap_err().to_string();
        assert!(
            e.contains("s3://bucket/run") && e.contains("`cloud` feature"),
            "{e}"
        );
    }
}
