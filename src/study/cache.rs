//! Content-addressed store of true-model evaluations (resume, reruns, cluster shards).
//!
//! Every evaluation is stored under the SHA-256 of a canonical JSON *key* that holds everything the
//! result depends on: the cache format version, the crate version, a fingerprint of the model and
//! simulation source code (computed by build.rs), the full model parameters after the
//! point was applied, the speed, the simulation settings and what was computed. Changing a limit, a cost
//! or a report setting changes none of these, so reruns simulate nothing.
//!
//! Layout: `<dir>/<hh>/<hash>.json` (hh = first two hex digits). Each file holds the key itself and the
//! payload, plus a SHA-256 checksum of the payload text. Writes are atomic (a temporary file in the same
//! folder, then a rename), so an interrupted run leaves either the complete entry or none. On read, an
//! entry whose checksum or key does not match is reported as corrupt and recomputed, never trusted.
//!
//! Leftovers: a writer killed between creating its temporary file (`.{hash}.{pid}.{thread}.tmp`)
//! and the rename (SIGKILL, a Slurm time limit) leaves that file behind. Opening a cache
//! ([`Cache::new`], [`Cache::locate`]) removes, once per process and folder, the temporary files
//! older than [`STALE_TMP_AGE`]; younger ones are left alone because they may belong to a writer
//! that is still running (several shards share one cache, possibly across machines whose clocks
//! differ a little). Cleaning never fails the run: a file another process removed first, or one we
//! may not delete, is skipped. [`Cache::stale_tmp_removed`] says how many were removed.
//!
//! Location: `--cache-dir DIR`, else `$GEARTOL_CACHE_DIR`, else `.geartol-cache/` in the working directory.

use serde::{de::DeserializeOwned, Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// Version of the entry format and of the meaning of the stored numbers. Bump it when the model's
/// physics or the stored fields change, so old entries are not reused.
pub const CACHE_FORMAT: u32 = 2;

/// Age after which a temporary file in an entry folder is taken for the leftover of a killed writer
/// and removed. A write takes milliseconds, so an hour leaves a wide margin for slow shared
/// filesystems and clock differences between cluster nodes.
pub const STALE_TMP_AGE: Duration = Duration::from_secs(3600);

/// What happened on a lookup.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lookup<T> {
    Hit(T),
    Miss,
    /// The entry exists but failed its checks (it will be overwritten).
    Corrupt(String),
}

/// A folder of cached evaluations.
#[derive(Debug, Clone)]
pub struct Cache {
    dir: PathBuf,
    /// Stale temporary files removed when this cache was opened.
    stale_tmp_removed: usize,
}

#[derive(Serialize, Deserialize)]
struct Entry {
    format: u32,
    key: serde_json::Value,
    payload_sha256: String,
    payload: String,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn sha256(text: &str) -> String {
    hex(&Sha256::digest(text.as_bytes()))
}

impl Cache {
    /// Resolves the cache folder from an explicit path, the environment, or the default.
    pub fn locate(explicit: Option<&Path>) -> Self {
        let dir = explicit
            .map(Path::to_path_buf)
            .or_else(|| std::env::var_os("GEARTOL_CACHE_DIR").map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from(".geartol-cache"));
        Self::new(dir)
    }

    /// Opens the cache folder `dir` (created on the first write). The first time a process opens a
    /// given folder, stale temporary files are removed from its entry folders (see the module docs).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        let dir = dir.into();
        let stale_tmp_removed = if first_open(&dir) {
            remove_stale_tmp(&dir, SystemTime::now())
        } else {
            0
        };
        Self {
            dir,
            stale_tmp_removed,
        }
    }

    /// How many stale temporary files opening this cache removed (0 if this process had already
    /// opened the folder).
    pub fn stale_tmp_removed(&self) -> usize {
        self.stale_tmp_removed
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The content hash of a key (canonical JSON: serde_json sorts object keys).
    pub fn hash_key(key: &serde_json::Value) -> String {
        sha256(&serde_json::to_string(key).expect("JSON value serialises"))
    }

    fn path_of(&self, hash: &str) -> PathBuf {
        self.dir.join(&hash[..2]).join(format!("{hash}.json"))
    }

    /// Looks an evaluation up.
    pub fn get<T: DeserializeOwned>(&self, key: &serde_json::Value) -> Lookup<T> {
        let hash = Self::hash_key(key);
        let path = self.path_of(&hash);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Miss,
            Err(e) => return Lookup::Corrupt(format!("{}: {e}", path.display())),
        };
        let entry: Entry = match serde_json::from_str(&text) {
            Ok(e) => e,
            Err(e) => return Lookup::Corrupt(format!("{}: {e}", path.display())),
        };
        if entry.format != CACHE_FORMAT || &entry.key != key {
            return Lookup::Corrupt(format!("{}: key mismatch", path.display()));
        }
        if sha256(&entry.payload) != entry.payload_sha256 {
            return Lookup::Corrupt(format!("{}: checksum mismatch", path.display()));
        }
        match serde_json::from_str(&entry.payload) {
            Ok(v) => Lookup::Hit(v),
            Err(e) => Lookup::Corrupt(format!("{}: {e}", path.display())),
        }
    }

    /// Stores an evaluation atomically.
    pub fn put<T: Serialize>(&self, key: &serde_json::Value, value: &T) -> std::io::Result<()> {
        let hash = Self::hash_key(key);
        let path = self.path_of(&hash);
        let folder = path.parent().expect("entry has a folder");
        std::fs::create_dir_all(folder)?;
        let payload = serde_json::to_string(value).map_err(std::io::Error::other)?;
        let entry = Entry {
            format: CACHE_FORMAT,
            key: key.clone(),
            payload_sha256: sha256(&payload),
            payload,
        };
        let text = serde_json::to_string(&entry).map_err(std::io::Error::other)?;
        let tmp = folder.join(format!(
            ".{hash}.{}.{:?}.tmp",
            std::process::id(),
            std::thread::current().id()
        ));
        {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(text.as_bytes())?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, &path)
    }

    /// Number of stored entries (for reports and tests).
    pub fn len(&self) -> usize {
        let Ok(rd) = std::fs::read_dir(&self.dir) else {
            return 0;
        };
        rd.filter_map(Result::ok)
            .filter_map(|d| std::fs::read_dir(d.path()).ok())
            .flat_map(|r| r.filter_map(Result::ok))
            .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
            .count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether an entry for `key` exists (not read or verified: for estimates only).
    pub fn contains(&self, key: &serde_json::Value) -> bool {
        self.path_of(&Self::hash_key(key)).is_file()
    }
}

/// Whether this process opens the folder `dir` for the first time (and records that it has).
fn first_open(dir: &Path) -> bool {
    static OPENED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    let id = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    // A poisoned lock only means another thread panicked while pushing: the list is still usable.
    let mut opened = OPENED.lock().unwrap_or_else(|e| e.into_inner());
    if opened.contains(&id) {
        return false;
    }
    opened.push(id);
    true
}

/// Removes `<dir>/<hh>/.*.tmp` files last modified more than [`STALE_TMP_AGE`] before `now`;
/// returns how many were removed. Only names and metadata are read; every error is skipped.
fn remove_stale_tmp(dir: &Path, now: SystemTime) -> usize {
    let Ok(folders) = std::fs::read_dir(dir) else {
        return 0;
    };
    let is_entry_folder =
        |name: &str| name.len() == 2 && name.bytes().all(|b| b.is_ascii_hexdigit());
    let mut removed = 0;
    for folder in folders.flatten() {
        if !folder.file_name().to_str().is_some_and(is_entry_folder) {
            continue;
        }
        let Ok(files) = std::fs::read_dir(folder.path()) else {
            continue;
        };
        for file in files.flatten() {
            let name = file.file_name();
            if !name
                .to_str()
                .is_some_and(|n| n.starts_with('.') && n.ends_with(".tmp"))
            {
                continue;
            }
            // A modification time in the future (clock skew) counts as young.
            let stale = file
                .metadata()
                .and_then(|m| m.modified())
                .is_ok_and(|t| now.duration_since(t).is_ok_and(|age| age > STALE_TMP_AGE));
            if stale && std::fs::remove_file(file.path()).is_ok() {
                removed += 1;
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn temp_cache(tag: &str) -> Cache {
        let dir = std::env::temp_dir().join(format!("geartol-cache-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        Cache::new(dir)
    }

    #[test]
    fn round_trip_and_corruption_is_detected() {
        let c = temp_cache("rt");
        let key = json!({"a": 1, "b": [1.5, 2.5]});
        assert_eq!(c.get::<Vec<f64>>(&key), Lookup::Miss);
        c.put(&key, &vec![1.0, 2.0]).unwrap();
        assert_eq!(c.get::<Vec<f64>>(&key), Lookup::Hit(vec![1.0, 2.0]));
        // Flip a digit inside the payload: the checksum must catch it.
        let path = c.path_of(&Cache::hash_key(&key));
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replacen("2.0", "3.0", 1)).unwrap();
        assert!(matches!(c.get::<Vec<f64>>(&key), Lookup::Corrupt(_)));
        // Truncated file.
        std::fs::write(&path, &text[..text.len() / 2]).unwrap();
        assert!(matches!(c.get::<Vec<f64>>(&key), Lookup::Corrupt(_)));
        c.put(&key, &vec![1.0, 2.0]).unwrap();
        assert_eq!(c.len(), 1);
    }

    #[test]
    fn key_order_does_not_matter() {
        let a = json!({"x": 1, "y": 2});
        let b: serde_json::Value = serde_json::from_str(r#"{"y": 2, "x": 1}"#).unwrap();
        assert_eq!(Cache::hash_key(&a), Cache::hash_key(&b));
    }
}
