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
//! Leftovers: a temporary file (`.{hash}.{pid}.{thread}.tmp`) lives from its creation to its
//! rename inside a [`crate::temp_files::Section`], so SIGINT and SIGTERM wait for it (and a write
//! that fails removes it). A writer killed in between (SIGKILL, a node failure) leaves it behind.
//! Opening a cache ([`Cache::new`], [`Cache::locate`]) removes, once per process and folder, the
//! temporary files older than [`STALE_TMP_AGE`]; younger ones are left alone because they may
//! belong to a writer that is still running (several shards share one cache, possibly across
//! machines whose clocks differ a little). Cleaning never fails the run: a file another process
//! removed first, or one we may not delete, is skipped. [`Cache::stale_tmp_removed`] says how many
//! were removed.
//!
//! Hostile or broken entries: an entry path that is not a regular file (a symlink, even to a valid
//! entry, a folder, a FIFO, a device such as `/dev/zero`) is [`Lookup::Corrupt`] without being
//! opened, and so is a file over [`MAX_ENTRY_BYTES`] (never read past the cap, even if it grows
//! while being read). [`Cache::put`] then replaces the entry path itself: the rename replaces a
//! symlink, not its target; an empty folder there is removed first, and a folder holding anything
//! is renamed aside (`.{hash}.json.displaced-{pid}-{n}`, its contents left alone). `put` refuses
//! to write an entry over the cap (the evaluation is then simply not cached). What remains: a FIFO swapped in between that check and the open (by
//! someone who can write to the cache folder, at that instant) could still block the open; the
//! file opened is checked again (same inode, regular) before anything is read.
//!
//! Location: `--cache-dir DIR`, else `$GEARTOL_CACHE_DIR`, else `.geartol-cache/` in the working
//! directory. An empty (or blank) `--cache-dir` or `GEARTOL_CACHE_DIR` is an error
//! ([`CacheDirError`]), not the working directory; so is a path starting with `~` (no shell
//! expanded it), one with a control character, a path where a file, a device (`/dev/null`) or
//! anything but a folder is (or is in the way), and a path on `/proc`, `/sys` or `/dev`: in each
//! of them nothing could be cached, and the run would warn once per evaluation.

use serde::{de::DeserializeOwned, Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::ffi::OsString;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};
use thiserror::Error;

/// Version of the entry format and of the meaning of the stored numbers: the record format
/// ([`RECORD_FORMAT`](crate::study::truth::record::RECORD_FORMAT)), bumped when the stored fields
/// change so old entries are not reused (new physics changes the gear model's source fingerprint).
pub const CACHE_FORMAT: u32 = crate::study::truth::record::RECORD_FORMAT;

/// Age after which a temporary file in an entry folder is taken for the leftover of a killed writer
/// and removed. A write takes milliseconds, so an hour leaves a wide margin for slow shared
/// filesystems and clock differences between cluster nodes.
pub const STALE_TMP_AGE: Duration = Duration::from_secs(3600);

/// The largest entry file [`Cache::get`] reads and [`Cache::put`] writes \[bytes\]: 16 MiB.
///
/// Measured (entry = key + natural frequencies + metrics + the kept envelope channels, as JSON):
/// the largest entry of the shipped studies is 63 KB (`studies/paper-fig5-6-backlash.toml`, five
/// channels at 32 samples per mesh period); the largest a study can ask for with the default
/// window (all 18 channels at the full 256 samples per mesh period, song2025, one revolution) is
/// 1.6 MB. The cap is 10× that and 260× the shipped studies. An entry grows linearly with
/// `window_revolutions`, so only a study keeping every channel at full resolution over more than
/// about ten revolutions exceeds it: its evaluations are computed as usual but not cached (a
/// warning says so).
pub const MAX_ENTRY_BYTES: u64 = 16 << 20;

/// Why a cache folder cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CacheDirError {
    /// `--cache-dir ""` (or only blanks).
    #[error("--cache-dir is empty: give a folder (or leave the option out: then $GEARTOL_CACHE_DIR, else .geartol-cache)")]
    EmptyOption,
    /// `GEARTOL_CACHE_DIR` is set but empty (or only blanks).
    #[error("GEARTOL_CACHE_DIR is set but empty: set it to a folder, or unset it to use .geartol-cache in the working directory")]
    EmptyEnv,
    /// The path starts with `~`, which only a shell expands.
    #[error("cache folder {0:?} starts with '~': geartol does not expand it (only a shell does, and not inside quotes); give the full path, e.g. $HOME/…")]
    Tilde(PathBuf),
    /// The path holds a control character (a newline, a NUL…).
    #[error("cache folder {0:?} contains a control character (a newline, a tab or a NUL): give a plain path")]
    ControlCharacter(PathBuf),
    /// Something other than a folder is at the path, or in the way of creating it.
    #[error("cache folder {dir:?}: {at:?} is {kind}, not a folder: nothing could be cached there (give a folder, or --no-cache)")]
    NotAFolder {
        /// The cache folder as given.
        dir: PathBuf,
        /// The path in the way (the folder itself or one of its ancestors).
        at: PathBuf,
        /// What is there instead (e.g. `a regular file`).
        kind: &'static str,
    },
    /// The path is on a kernel pseudo-file system (`/proc`, `/sys`, `/dev`).
    #[error("cache folder {dir:?} is under {root} (a kernel pseudo-file system, resolved: {resolved:?}): nothing could be cached there (give a folder on disk, or --no-cache)")]
    PseudoFileSystem {
        /// The cache folder as given.
        dir: PathBuf,
        /// The folder with its links resolved.
        resolved: PathBuf,
        /// The pseudo-file system's root (`/proc`, `/sys` or `/dev`).
        root: &'static str,
    },
}

/// Kernel pseudo-file systems a cache folder may not be on.
const PSEUDO_ROOTS: [&str; 3] = ["/proc", "/sys", "/dev"];

/// `path` made absolute without touching the disk beyond `canonicalize` of its deepest existing
/// ancestor (symbolic links there are resolved); the missing rest is appended with `.` dropped and
/// `..` applied lexically.
pub fn resolved(path: &Path) -> PathBuf {
    use std::path::Component;
    let absolute = std::env::current_dir()
        .map(|cwd| cwd.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let mut lexical = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                lexical.pop();
            }
            other => lexical.push(other),
        }
    }
    let mut existing = lexical.as_path();
    let mut rest = Vec::new();
    loop {
        if let Ok(real) = existing.canonicalize() {
            return rest.iter().rev().fold(real, |p, c| p.join(c));
        }
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                existing = parent;
            }
            _ => return lexical,
        }
    }
}

/// Whether the folders `a` and `b` are the same or one holds the other (after [`resolved`]).
pub fn nested(a: &Path, b: &Path) -> bool {
    let (a, b) = (resolved(a), resolved(b));
    a.starts_with(&b) || b.starts_with(&a)
}

/// Whether `dir` can hold a cache: no `~` or control character in it, a folder (or nothing yet)
/// at it and at its deepest existing ancestor, and not on a kernel pseudo-file system.
fn check_usable(dir: &Path) -> Result<(), CacheDirError> {
    let text = dir.to_string_lossy();
    if text.starts_with('~') {
        return Err(CacheDirError::Tilde(dir.to_path_buf()));
    }
    if text.chars().any(char::is_control) {
        return Err(CacheDirError::ControlCharacter(dir.to_path_buf()));
    }
    let mut at = dir;
    loop {
        match std::fs::metadata(at) {
            Ok(m) if m.is_dir() => break,
            Ok(m) => {
                return Err(CacheDirError::NotAFolder {
                    dir: dir.to_path_buf(),
                    at: at.to_path_buf(),
                    kind: crate::study::spec::input_file::kind_of(m.file_type()),
                })
            }
            Err(_) => match at.parent() {
                Some(p) if !p.as_os_str().is_empty() => at = p,
                _ => break,
            },
        }
    }
    let real = resolved(dir);
    // /dev/shm is ordinary shared memory (tmpfs), a fine place for a scratch cache.
    let pseudo = PSEUDO_ROOTS
        .iter()
        .find(|r| real.starts_with(r) && !real.starts_with("/dev/shm"));
    match pseudo {
        Some(root) => Err(CacheDirError::PseudoFileSystem {
            dir: dir.to_path_buf(),
            resolved: real,
            root,
        }),
        None => Ok(()),
    }
}

/// The cache folder from an explicit path, the value of `GEARTOL_CACHE_DIR`, or the default.
fn resolve_dir(explicit: Option<&Path>, env: Option<OsString>) -> Result<PathBuf, CacheDirError> {
    let blank = |p: &std::ffi::OsStr| p.to_string_lossy().trim().is_empty();
    if let Some(p) = explicit {
        if blank(p.as_os_str()) {
            return Err(CacheDirError::EmptyOption);
        }
        return Ok(p.to_path_buf());
    }
    match env {
        Some(v) if blank(&v) => Err(CacheDirError::EmptyEnv),
        Some(v) => Ok(PathBuf::from(v)),
        None => Ok(PathBuf::from(".geartol-cache")),
    }
}

/// Reads an entry file: `Ok(None)` if there is none, `Err(reason)` if the path is not a regular
/// file or holds more than [`MAX_ENTRY_BYTES`] (neither is read), or cannot be read as text.
fn read_entry(path: &Path) -> Result<Option<String>, String> {
    // lstat: a symlink is reported as such, never followed (to /dev/zero, a FIFO, a huge file…).
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e.to_string()),
    };
    if !meta.file_type().is_file() {
        return Err(format!(
            "{}, not a regular file: not read",
            crate::study::spec::input_file::kind_of(meta.file_type())
        ));
    }
    let over =
        |n: u64| format!("{n} bytes, over the {MAX_ENTRY_BYTES}-byte cap of an entry: not read");
    if meta.len() > MAX_ENTRY_BYTES {
        return Err(over(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    // The file opened must be the regular file just checked (not swapped for something else).
    let opened = file.metadata().map_err(|e| e.to_string())?;
    #[cfg(unix)]
    let same = {
        use std::os::unix::fs::MetadataExt;
        opened.dev() == meta.dev() && opened.ino() == meta.ino()
    };
    #[cfg(not(unix))]
    let same = true;
    if !(opened.file_type().is_file() && same) {
        return Err("replaced while being opened: not read".into());
    }
    // At most cap + 1 bytes, whatever the file grows to meanwhile.
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_ENTRY_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_ENTRY_BYTES {
        return Err(over(bytes.len() as u64));
    }
    String::from_utf8(bytes)
        .map(Some)
        .map_err(|_| "not UTF-8 text".into())
}

/// What happened on a lookup.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lookup<T> {
    /// The stored value, checks passed.
    Hit(T),
    /// No entry for the key.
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
    /// Opens the cache folder given explicitly (`--cache-dir`), else by `$GEARTOL_CACHE_DIR`, else
    /// `.geartol-cache`. An empty or blank explicit path or variable is an error, never the
    /// working directory.
    /// The folder must be usable: see [`CacheDirError`] for what is refused.
    pub fn locate(explicit: Option<&Path>) -> Result<Self, CacheDirError> {
        let dir = resolve_dir(explicit, std::env::var_os("GEARTOL_CACHE_DIR"))?;
        check_usable(&dir)?;
        Ok(Self::new(dir))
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

    /// The cache folder.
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
        let text = match read_entry(&path) {
            Ok(Some(t)) => t,
            Ok(None) => return Lookup::Miss,
            Err(reason) => return Lookup::Corrupt(format!("{}: {reason}", path.display())),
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

    /// Stores an evaluation atomically: a temporary file, then a rename onto the entry path (which
    /// replaces whatever is there, a symlink included, never writing through it). An entry over
    /// [`MAX_ENTRY_BYTES`] is refused (an error; nothing is written).
    pub fn put<T: Serialize>(&self, key: &serde_json::Value, value: &T) -> std::io::Result<()> {
        let hash = Self::hash_key(key);
        let path = self.path_of(&hash);
        let folder = path.parent().expect("entry has a folder");
        let payload = serde_json::to_string(value).map_err(std::io::Error::other)?;
        let entry = Entry {
            format: CACHE_FORMAT,
            key: key.clone(),
            payload_sha256: sha256(&payload),
            payload,
        };
        let text = serde_json::to_string(&entry).map_err(std::io::Error::other)?;
        if text.len() as u64 > MAX_ENTRY_BYTES {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "entry {hash} is {} bytes, over the {MAX_ENTRY_BYTES}-byte cap: not cached \
                     (fewer envelope channels, samples or revolutions make it smaller)",
                    text.len()
                ),
            ));
        }
        // From the temporary's creation to its rename (or removal), a signal waits: an
        // interrupted run leaves no temporary file (see `crate::temp_files`).
        let _section = crate::temp_files::section();
        std::fs::create_dir_all(folder)?;
        let tmp = folder.join(format!(
            ".{hash}.{}.{:?}.tmp",
            std::process::id(),
            std::thread::current().id()
        ));
        let written = std::fs::File::create(&tmp).and_then(|mut f| {
            f.write_all(text.as_bytes())?;
            f.sync_all()
        });
        let placed = written
            .and_then(|()| clear_folder_entry(&path))
            .and_then(|()| std::fs::rename(&tmp, &path));
        if placed.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        placed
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

    /// Whether the cache holds no entry.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether an entry for `key` exists (not read or verified: for estimates only).
    pub fn contains(&self, key: &serde_json::Value) -> bool {
        self.path_of(&Self::hash_key(key)).is_file()
    }
}

/// Clears a folder out of an entry's path, so the rename can put the entry there: an empty folder
/// is removed; a folder holding anything is renamed aside to `.{entry}.displaced-{pid}-{n}` beside
/// it (its contents are not geartol's to delete). Anything else at the path is left for the
/// rename to replace.
fn clear_folder_entry(path: &Path) -> std::io::Result<()> {
    static DISPLACED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let is_dir = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_dir());
    if !is_dir || std::fs::remove_dir(path).is_ok() {
        return Ok(());
    }
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let n = DISPLACED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let aside = path.with_file_name(format!(".{name}.displaced-{}-{n}", std::process::id()));
    std::fs::rename(path, aside)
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

    #[test]
    fn empty_cache_dirs_are_refused() {
        let none: Option<OsString> = None;
        assert_eq!(
            resolve_dir(None, none.clone()).unwrap(),
            PathBuf::from(".geartol-cache")
        );
        assert_eq!(
            resolve_dir(None, Some("/x/c".into())).unwrap(),
            PathBuf::from("/x/c")
        );
        assert_eq!(
            resolve_dir(Some(Path::new("d")), Some("".into())).unwrap(),
            PathBuf::from("d")
        );
        for blank in ["", " ", "\t \n"] {
            assert_eq!(
                resolve_dir(None, Some(blank.into())),
                Err(CacheDirError::EmptyEnv)
            );
            assert_eq!(
                resolve_dir(Some(Path::new(blank)), none.clone()),
                Err(CacheDirError::EmptyOption)
            );
        }
        assert!(CacheDirError::EmptyEnv
            .to_string()
            .contains("GEARTOL_CACHE_DIR"));
        assert!(CacheDirError::EmptyOption
            .to_string()
            .contains("--cache-dir"));
    }

    /// `get` on another thread, failing (not hanging) if it blocks, e.g. on opening a FIFO.
    fn get_within(c: &Cache, key: &serde_json::Value) -> Lookup<Vec<f64>> {
        let (c, key) = (c.clone(), key.clone());
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(c.get::<Vec<f64>>(&key));
        });
        rx.recv_timeout(Duration::from_secs(20))
            .expect("Cache::get blocked (it opened a FIFO or read a device)")
    }

    #[cfg(unix)]
    #[test]
    fn non_regular_entries_are_corrupt_unread_and_replaced_by_put() {
        use std::os::unix::fs::symlink;
        let c = temp_cache("nonreg");
        let key = json!({"nonregular": 1});
        c.put(&key, &vec![1.0]).unwrap();
        let path = c.path_of(&Cache::hash_key(&key));
        let valid = std::fs::read(&path).unwrap();
        let target = c.dir().join("target.json");
        // A symlink, even to a byte-identical valid entry: corrupt (not followed).
        std::fs::write(&target, &valid).unwrap();
        std::fs::remove_file(&path).unwrap();
        symlink(&target, &path).unwrap();
        match get_within(&c, &key) {
            Lookup::Corrupt(why) => assert!(why.contains("symbolic link"), "{why}"),
            other => panic!("a symlinked entry was {other:?}"),
        }
        // put replaces the symlink itself; its target is untouched.
        c.put(&key, &vec![2.0]).unwrap();
        assert!(std::fs::symlink_metadata(&path)
            .unwrap()
            .file_type()
            .is_file());
        assert_eq!(
            std::fs::read(&target).unwrap(),
            valid,
            "put wrote through the symlink"
        );
        assert_eq!(get_within(&c, &key), Lookup::Hit(vec![2.0]));
        // To /dev/zero (an endless device): corrupt at once.
        std::fs::remove_file(&path).unwrap();
        symlink("/dev/zero", &path).unwrap();
        assert!(matches!(get_within(&c, &key), Lookup::Corrupt(_)));
        // A folder in the entry's place.
        std::fs::remove_file(&path).unwrap();
        std::fs::create_dir(&path).unwrap();
        match get_within(&c, &key) {
            Lookup::Corrupt(why) => assert!(why.contains("folder"), "{why}"),
            other => panic!("a folder entry was {other:?}"),
        }
        std::fs::remove_dir(&path).unwrap();
        // A FIFO (opening it for reading would block until a writer comes).
        let made = std::process::Command::new("mkfifo")
            .arg(&path)
            .status()
            .is_ok_and(|s| s.success());
        if made {
            match get_within(&c, &key) {
                Lookup::Corrupt(why) => assert!(why.contains("FIFO"), "{why}"),
                other => panic!("a FIFO entry was {other:?}"),
            }
            c.put(&key, &vec![3.0]).unwrap();
            assert_eq!(get_within(&c, &key), Lookup::Hit(vec![3.0]));
        }
    }

    #[test]
    fn oversized_entries_are_corrupt_unread_and_not_written() {
        let c = temp_cache("big");
        let key = json!({"big": 1});
        c.put(&key, &vec![1.0]).unwrap();
        let path = c.path_of(&Cache::hash_key(&key));
        // One byte over the cap (sparse: nothing is really written or read).
        let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        f.set_len(MAX_ENTRY_BYTES + 1).unwrap();
        drop(f);
        match c.get::<Vec<f64>>(&key) {
            Lookup::Corrupt(why) => assert!(why.contains("cap"), "{why}"),
            other => panic!("an oversized entry was {other:?}"),
        }
        // Exactly at the cap is read (and here fails its parse: trailing zero bytes).
        let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
        f.set_len(MAX_ENTRY_BYTES).unwrap();
        drop(f);
        match c.get::<Vec<f64>>(&key) {
            Lookup::Corrupt(why) => assert!(!why.contains("cap"), "{why}"),
            other => panic!("{other:?}"),
        }
        c.put(&key, &vec![2.0]).unwrap();
        assert_eq!(c.get::<Vec<f64>>(&key), Lookup::Hit(vec![2.0]));
        // An entry over the cap is refused by put, leaving no file behind.
        let huge = "x".repeat(MAX_ENTRY_BYTES as usize);
        let key2 = json!({"huge": 1});
        let e = c.put(&key2, &huge).unwrap_err();
        assert!(e.to_string().contains("cap"), "{e}");
        assert_eq!(c.get::<String>(&key2), Lookup::Miss);
        let hash2 = Cache::hash_key(&key2);
        let folder = c.path_of(&hash2);
        let leftovers = std::fs::read_dir(folder.parent().unwrap())
            .map(|d| {
                d.flatten()
                    .filter(|f| f.file_name().to_string_lossy().contains(&hash2))
                    .count()
            })
            .unwrap_or(0);
        assert_eq!(leftovers, 0, "put left a file for a refused entry");
    }
}
