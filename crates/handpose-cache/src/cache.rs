//! The cache folder of trained forests: `<root>/forests/<name>-<key>.forest`, its record
//! `<name>-<key>.json` and the lock `<name>-<key>.lock` that one process holds while it looks
//! the forest up or trains it.

use crate::recipe::{Recipe, Versions};
use crate::record::{RECORD_FORMAT, Record};
use crate::{CACHE_ENV, Error, Event, Result};
use handpose_depth::seed::hash_bytes;
use handpose_forest::Forest;
use std::fs::{File, TryLockError};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// Whether a missing forest may be trained.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Training {
    /// Load the cached forest; train it if it is missing or damaged (the default).
    #[default]
    IfMissing,
    /// Load the cached forest; a missing one is [`Error::NotCached`], a damaged one
    /// [`Error::Damaged`]. Never takes longer than reading the file.
    Never,
    /// Train it again even if it is cached, replacing the cached one.
    Always,
}

/// A forest from the cache.
#[derive(Clone, Debug)]
pub struct Cached {
    /// The forest.
    pub forest: Forest,
    /// Its file.
    pub path: PathBuf,
    /// What it was trained on.
    pub record: Record,
    /// Whether this call trained it (rather than loading it).
    pub trained: bool,
}

/// The files of one recipe's entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EntryPaths {
    /// The forest (`.forest`).
    pub forest: PathBuf,
    /// Its record (`.json`).
    pub record: PathBuf,
    /// The lock held while it is looked up or trained (`.lock`).
    pub lock: PathBuf,
}

impl EntryPaths {
    fn of(stem: PathBuf) -> EntryPaths {
        EntryPaths {
            forest: stem.with_extension("forest"),
            record: stem.with_extension("json"),
            lock: stem.with_extension("lock"),
        }
    }
}

/// What a cached entry is worth.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// Readable, its bytes match its record, and this program would train the same forest.
    Current,
    /// Readable and whole, but trained by other code than this program's (another trainer,
    /// generator or training-set version): no longer used, since its key no longer matches.
    Stale {
        /// The key this program gives the same recipe.
        current_key: String,
    },
    /// Not usable: the forest or its record is missing, unreadable, or they disagree.
    Damaged(String),
}

/// One entry of the cache, as [`ForestCache::entries`] lists it.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Its files.
    pub paths: EntryPaths,
    /// Its record, if it could be read.
    pub record: Option<Record>,
    /// What it is worth.
    pub status: Status,
}

/// A cache folder of trained forests.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ForestCache {
    root: PathBuf,
}

impl ForestCache {
    /// The user's cache: `$HANDPOSE_CACHE` if set (tests point it at a temporary
    /// folder), else the platform's cache folder with `handpose` in it: on Linux
    /// `$XDG_CACHE_HOME/handpose`, else `~/.cache/handpose`.
    pub fn user() -> Result<ForestCache> {
        match std::env::var_os(CACHE_ENV) {
            Some(dir) if !dir.is_empty() => Ok(ForestCache::at(dir)),
            _ => dirs::cache_dir()
                .map(|d| ForestCache::at(d.join("handpose")))
                .ok_or(Error::NoCacheFolder),
        }
    }

    /// A cache rooted at `root` (created when something is first written).
    pub fn at(root: impl Into<PathBuf>) -> ForestCache {
        ForestCache { root: root.into() }
    }

    /// The cache's root.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The folder of the forests.
    pub fn forests(&self) -> PathBuf {
        self.root.join("forests")
    }

    /// The files `recipe` is cached in by this program's code.
    pub fn paths(&self, recipe: &Recipe) -> EntryPaths {
        EntryPaths::of(self.forests().join(format!(
            "{}-{}",
            file_name_part(&recipe.name),
            recipe.key()
        )))
    }

    /// The forest of `recipe`: loaded if cached and whole, else (as `training` allows) trained,
    /// written and returned. Training can take minutes; `report` hears of it
    /// ([`Event::Training`], then progress, then [`Event::Trained`]), of a wait for another
    /// process training the same recipe ([`Event::Waiting`]) and of a damaged entry trained
    /// again ([`Event::Damaged`]).
    ///
    /// Safe against interruption and concurrency: files are written beside their targets and
    /// renamed over them when complete, so a killed training leaves the old state (at most a
    /// temporary file starting with `.`); one process at a time holds the entry's lock, so a
    /// second one waits and then loads what the first wrote.
    pub fn get(
        &self,
        recipe: &Recipe,
        training: Training,
        report: &(dyn Fn(&Event) + Sync),
    ) -> Result<Cached> {
        let paths = self.paths(recipe);
        let lock = match open_lock(&self.forests(), &paths.lock) {
            Ok(lock) => lock,
            // A cache we may not write (one prepared read-only for others) can still be read;
            // only training needs the lock.
            Err(e) => {
                if training != Training::Always
                    && let Ok(Some((forest, record))) = read_entry(&paths)
                {
                    return Ok(Cached {
                        forest,
                        path: paths.forest,
                        record,
                        trained: false,
                    });
                }
                return Err(e);
            }
        };
        match lock.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                report(&Event::Waiting {
                    lock: paths.lock.clone(),
                });
                lock.lock().map_err(Error::io(&paths.lock))?;
            }
            Err(TryLockError::Error(e)) => return Err(Error::io(&paths.lock)(e)),
        }
        // The lock is released when `lock` is dropped, on every return below.
        if training != Training::Always {
            match read_entry(&paths) {
                Ok(Some((forest, record))) => {
                    report(&Event::Loaded {
                        path: paths.forest.clone(),
                    });
                    return Ok(Cached {
                        forest,
                        path: paths.forest,
                        record,
                        trained: false,
                    });
                }
                Ok(None) if training == Training::Never => {
                    return Err(Error::NotCached {
                        recipe: recipe.name.clone(),
                        path: paths.forest,
                    });
                }
                Ok(None) => {}
                Err(reason) if training == Training::Never => {
                    return Err(Error::Damaged {
                        path: paths.forest,
                        reason,
                    });
                }
                Err(reason) => report(&Event::Damaged {
                    path: paths.forest.clone(),
                    reason,
                }),
            }
        }
        report(&Event::Training {
            recipe: recipe.name.clone(),
            summary: recipe.summary(),
            measured_seconds: recipe.measured_seconds,
            trees: recipe.forest.trees,
            max_depth: recipe.forest.max_depth,
            path: paths.forest.clone(),
        });
        let trained = recipe.train(report)?;
        let bytes = trained.forest.to_bytes()?;
        let versions = Versions::current();
        let record = Record {
            format: RECORD_FORMAT,
            key: recipe.key_with(&versions),
            recipe: recipe.clone(),
            versions,
            frames: trained.frames,
            nodes: trained.stats.nodes.clone(),
            samples: trained.stats.samples.clone(),
            training_seconds: trained.seconds,
            threads: rayon::current_num_threads(),
            trained_at: SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            forest_bytes: bytes.len() as u64,
            forest_hash: format!("{:016x}", hash_bytes(&bytes)),
        };
        let json = serde_json::to_vec_pretty(&record).map_err(|source| Error::Record {
            path: paths.record.clone(),
            source,
        })?;
        // The record first: a forest is only used beside a record whose hash it matches, so
        // a stop between the two renames leaves an entry that is trained again, never a
        // forest taken for another.
        write_atomically(&paths.record, &json)?;
        write_atomically(&paths.forest, &bytes)?;
        report(&Event::Trained {
            path: paths.forest.clone(),
            seconds: trained.seconds,
        });
        Ok(Cached {
            forest: trained.forest,
            path: paths.forest,
            record,
            trained: true,
        })
    }

    /// Every entry of the cache, sorted by file name, each checked (this reads every forest).
    pub fn entries(&self) -> Result<Vec<Entry>> {
        let dir = self.forests();
        let listing = match std::fs::read_dir(&dir) {
            Ok(l) => l,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(Error::io(&dir)(e)),
        };
        let mut stems = std::collections::BTreeSet::new();
        for item in listing {
            let path = item.map_err(Error::io(&dir))?.path();
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            // Temporary files of writes in progress (or of killed ones) start with a dot.
            if name.starts_with('.') {
                continue;
            }
            if path
                .extension()
                .is_some_and(|e| e == "forest" || e == "json")
            {
                stems.insert(path.with_extension(""));
            }
        }
        Ok(stems
            .into_iter()
            .map(|stem| {
                let paths = EntryPaths::of(stem);
                let record = read_record(&paths.record).ok();
                let status = match read_entry(&paths) {
                    Ok(Some((_, r))) if r.is_current() => Status::Current,
                    Ok(Some((_, r))) => Status::Stale {
                        current_key: r.recipe.key(),
                    },
                    Ok(None) => Status::Damaged("neither the forest nor its record".into()),
                    Err(reason) => Status::Damaged(reason),
                };
                Entry {
                    paths,
                    record,
                    status,
                }
            })
            .collect())
    }

    /// Deletes an entry's files (those that exist).
    pub fn remove(&self, entry: &Entry) -> Result<()> {
        let p = &entry.paths;
        for path in [&p.forest, &p.record, &p.lock] {
            match std::fs::remove_file(path) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(Error::io(path)(e)),
            }
        }
        Ok(())
    }
}

fn open_lock(dir: &Path, lock: &Path) -> Result<File> {
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(lock)
        .map_err(Error::io(lock))
}

/// A recipe's name as a file name's part: letters, digits, `-` and `_` kept, the rest `_`.
fn file_name_part(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "forest".into() } else { s }
}

fn read_record(path: &Path) -> std::result::Result<Record, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("reading its record: {e}"))?;
    let record: Record =
        serde_json::from_slice(&bytes).map_err(|e| format!("its record does not parse: {e}"))?;
    if record.format != RECORD_FORMAT {
        return Err(format!(
            "its record is of format {}, this program reads {RECORD_FORMAT}",
            record.format
        ));
    }
    Ok(record)
}

/// The entry's forest and record if both are there and agree; `Ok(None)` if neither is
/// there; otherwise what is wrong.
fn read_entry(paths: &EntryPaths) -> std::result::Result<Option<(Forest, Record)>, String> {
    let (has_forest, has_record) = (paths.forest.exists(), paths.record.exists());
    match (has_forest, has_record) {
        (false, false) => return Ok(None),
        (false, true) => return Err("its record is there but not the forest".into()),
        (true, false) => return Err("the forest has no record".into()),
        (true, true) => {}
    }
    let record = read_record(&paths.record)?;
    let bytes = std::fs::read(&paths.forest).map_err(|e| format!("reading it: {e}"))?;
    let hash = format!("{:016x}", hash_bytes(&bytes));
    if bytes.len() as u64 != record.forest_bytes || hash != record.forest_hash {
        return Err(format!(
            "{} bytes of hash {hash}, its record says {} bytes of hash {}",
            bytes.len(),
            record.forest_bytes,
            record.forest_hash
        ));
    }
    let forest = Forest::from_bytes(&bytes, &paths.forest).map_err(|e| e.to_string())?;
    Ok(Some((forest, record)))
}

/// Writes `bytes` to a temporary file beside `path`, flushes it to the disk and renames it
/// over `path`: readers see the old file or the new one, never a part.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(".")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(Error::io(dir))?;
    tmp.write_all(bytes).map_err(Error::io(tmp.path()))?;
    tmp.as_file().sync_all().map_err(Error::io(tmp.path()))?;
    tmp.persist(path).map_err(|e| Error::io(path)(e.error))?;
    Ok(())
}
