//! Paths, locks and atomic writes of the cache folder.

use super::instance_file_name;
use super::manifest::{Manifest, Record};
use crate::digest::StageKey;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// An open cache folder.
#[derive(Debug, Clone)]
pub struct Cache {
    root: PathBuf,
}

/// A held lock; released on drop (or when the process dies: `flock` locks die with it).
#[derive(Debug)]
pub struct CacheLock {
    _file: File,
}

static STAGING_COUNTER: AtomicU64 = AtomicU64::new(0);

const CACHEDIR_TAG: &str = "Signature: 8a477f597d28d172789f06886806bc55\n# This folder is a mefi artifact cache (see `mefi gc`, `mefi verify`).\n";

impl Cache {
    /// Opens (creating if needed) the cache at `root`.
    pub fn open(root: &Path) -> io::Result<Cache> {
        for sub in [
            "objects",
            "instances",
            "staging",
            "failed",
            "locks",
            "quarantine",
        ] {
            fs::create_dir_all(root.join(sub))?;
        }
        let tag = root.join("CACHEDIR.TAG");
        if !tag.exists() {
            write_atomic(&tag, CACHEDIR_TAG.as_bytes())?;
        }
        Ok(Cache {
            root: root.to_path_buf(),
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    fn lock_file(&self, path: &Path) -> io::Result<File> {
        OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(path)
    }

    /// The cache-wide lock: shared for runs, exclusive for `gc` and `verify`. Blocks.
    pub fn lock_cache(&self, exclusive: bool) -> io::Result<CacheLock> {
        let file = self.lock_file(&self.root.join(".lock"))?;
        if exclusive {
            file.lock()?;
        } else {
            file.lock_shared()?;
        }
        Ok(CacheLock { _file: file })
    }

    /// Tries the cache-wide lock without blocking.
    pub fn try_lock_cache(&self, exclusive: bool) -> io::Result<Option<CacheLock>> {
        let file = self.lock_file(&self.root.join(".lock"))?;
        let got = if exclusive {
            file.try_lock()
        } else {
            file.try_lock_shared()
        };
        match got {
            Ok(()) => Ok(Some(CacheLock { _file: file })),
            Err(fs::TryLockError::WouldBlock) => Ok(None),
            Err(fs::TryLockError::Error(e)) => Err(e),
        }
    }

    /// Tries the lock of one key without blocking.
    pub fn try_lock_key(&self, key: &StageKey) -> io::Result<Option<CacheLock>> {
        let file = self.lock_file(&self.root.join("locks").join(format!("{key}.lock")))?;
        match file.try_lock() {
            Ok(()) => Ok(Some(CacheLock { _file: file })),
            Err(fs::TryLockError::WouldBlock) => Ok(None),
            Err(fs::TryLockError::Error(e)) => Err(e),
        }
    }

    pub fn objects_dir(&self) -> PathBuf {
        self.root.join("objects")
    }

    pub fn object_dir(&self, kind: &str, key: &StageKey) -> PathBuf {
        self.root.join("objects").join(kind).join(key.to_hex())
    }

    /// The manifest of a complete artifact, if there is one.
    pub fn manifest(&self, kind: &str, key: &StageKey) -> Option<Manifest> {
        read_json(&self.object_dir(kind, key).join("manifest.json"))
    }

    /// Whether a complete artifact exists (cheaper than reading its manifest).
    pub fn has_object(&self, kind: &str, key: &StageKey) -> bool {
        self.object_dir(kind, key).join("manifest.json").is_file()
    }

    pub fn record_path(&self, instance: &str) -> PathBuf {
        self.root
            .join("instances")
            .join(format!("{}.json", instance_file_name(instance)))
    }

    pub fn record(&self, instance: &str) -> Option<Record> {
        read_json(&self.record_path(instance))
    }

    pub fn write_record(&self, record: &Record) -> io::Result<()> {
        let bytes = serde_json::to_vec_pretty(record).map_err(io::Error::other)?;
        write_atomic(&self.record_path(&record.instance), &bytes)
    }

    /// A fresh, empty staging folder for `key`, unique to this process and call.
    pub fn new_staging_dir(&self, key: &StageKey) -> io::Result<PathBuf> {
        let n = STAGING_COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir =
            self.root
                .join("staging")
                .join(format!("{}.{}.{n}", key.to_hex(), std::process::id()));
        fs::create_dir_all(&dir)?;
        Ok(dir)
    }

    pub fn failed_dir(&self, instance: &str) -> PathBuf {
        self.root.join("failed").join(instance_file_name(instance))
    }

    pub fn quarantine_dir(&self) -> PathBuf {
        self.root.join("quarantine")
    }

    /// Removes staging folders left by killed processes (their key lock is free).
    pub fn clean_staging(&self) -> io::Result<usize> {
        let mut removed = 0;
        for entry in fs::read_dir(self.root.join("staging"))? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let Some(key) = name.split('.').next().and_then(StageKey::from_hex) else {
                continue;
            };
            if let Some(_lock) = self.try_lock_key(&key)? {
                fs::remove_dir_all(entry.path())?;
                removed += 1;
            }
        }
        Ok(removed)
    }
}

/// Reads a JSON file; `None` if it is missing or unreadable (a corrupt record is as good as none).
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    let bytes = fs::read(path).ok()?;
    serde_json::from_slice(&bytes).ok()
}

/// Writes a file by writing a sibling temporary file, syncing it and renaming it over the target.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let n = STAGING_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = path.with_extension(format!("tmp.{}.{n}", std::process::id()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Syncs a directory, so that a rename into it survives a power cut.
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    File::open(dir)?.sync_all()
}
