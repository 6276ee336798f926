//! The marker of a folder geartol wrote: `.geartol-report.json`, and the checks that decide
//! whether a folder is ours to replace or remove (see the [`output`](super) module docs).

use std::collections::{BTreeSet, HashSet};
use std::fs;
use std::io::{Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::check_file_name;
use crate::report::error::ReportError;

/// File name of the marker every report folder geartol writes carries.
pub const REPORT_MANIFEST: &str = ".geartol-report.json";
/// The marker being rewritten (written here, synced, then renamed over [`REPORT_MANIFEST`]).
pub(crate) const MANIFEST_PART: &str = ".geartol-report.json.part";

const FORMAT: &str = "geartol-report";
const FORMAT_VERSION: u32 = 1;
/// A marker larger than this is not one of ours (ours list a few dozen files).
const MAX_MANIFEST_BYTES: u64 = 4 << 20;

/// The marker's content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Manifest {
    /// Always `"geartol-report"`.
    pub format: String,
    /// Format version (1).
    pub format_version: u32,
    /// The crate version that wrote the folder.
    pub geartol_version: String,
    /// `false` while the folder is being filled (names only), `true` once every file is
    /// written and listed with its size and hash.
    pub complete: bool,
    /// The files, in the order written.
    pub files: Vec<Entry>,
}

/// One file of the marker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Entry {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
}

impl Manifest {
    /// The marker written first into a temporary folder: the names it will hold.
    pub fn planned(names: &[String]) -> Self {
        Self::new(
            false,
            names
                .iter()
                .map(|n| Entry {
                    name: n.clone(),
                    size: None,
                    sha256: None,
                })
                .collect(),
        )
    }

    /// The final marker: every file with its size and SHA-256.
    pub fn finished(files: Vec<Entry>) -> Self {
        Self::new(true, files)
    }

    fn new(complete: bool, files: Vec<Entry>) -> Self {
        Manifest {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            geartol_version: env!("CARGO_PKG_VERSION").into(),
            complete,
            files,
        }
    }

    fn names(&self) -> HashSet<String> {
        self.files.iter().map(|e| e.name.clone()).collect()
    }
}

/// Size and lowercase-hex SHA-256 of `bytes`.
pub(crate) fn entry_for(name: &str, bytes: &[u8]) -> Entry {
    Entry {
        name: name.to_string(),
        size: Some(bytes.len() as u64),
        sha256: Some(sha256_hex(bytes)),
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of `bytes` as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Write the marker into `dir`: to [`MANIFEST_PART`], synced, then renamed over
/// [`REPORT_MANIFEST`], so the marker is at every instant absent, the previous one or the new
/// one, never half written.
pub(crate) fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), ReportError> {
    let mut bytes = serde_json::to_vec_pretty(m)?;
    bytes.push(b'\n');
    let part = dir.join(MANIFEST_PART);
    let mut f = fs::File::create(&part).map_err(|e| ReportError::io("creating", &part, e))?;
    f.write_all(&bytes)
        .map_err(|e| ReportError::io("writing", &part, e))?;
    f.sync_all()
        .map_err(|e| ReportError::io("syncing", &part, e))?;
    let path = dir.join(REPORT_MANIFEST);
    fs::rename(&part, &path).map_err(|e| ReportError::io("renaming into place", &path, e))
}

/// How strictly [`inspect`] judges a folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Expect {
    /// A report folder (the target, or a previous report moved aside): a complete marker, and
    /// every listed file still as written.
    Report,
    /// One of our own temporary folders (named `.NAME.tmp-…`/`.NAME.old-…`): either a complete
    /// report as above, or one still being filled (a planned marker, only listed names, which
    /// cannot be hash-checked yet), or one killed before its first marker landed (nothing but
    /// [`MANIFEST_PART`]).
    Leftover,
}

/// What [`inspect`] found ours: the names [`remove_ours`] may delete (besides the marker).
#[derive(Debug)]
pub(crate) struct Ours {
    names: HashSet<String>,
}

/// Decide whether the real folder `dir` is ours (see [`Expect`]); `Err` holds the reason it is
/// not, phrased to follow the folder's name ("… holds files geartol did not write (notes.txt)").
pub(crate) fn inspect(dir: &Path, expect: Expect) -> Result<Ours, String> {
    check_real_folder(dir)?;
    let manifest = read_manifest(dir)?;
    let listed = manifest.as_ref().map(Manifest::names).unwrap_or_default();
    let found = scan(dir, manifest.is_some(), &listed, expect)?;
    let Some(manifest) = manifest else {
        return without_marker(found, expect);
    };
    if !found.foreign.is_empty() {
        return Err(format!(
            "holds files geartol did not write ({})",
            name_list(&found.foreign)
        ));
    }
    if !found.not_regular.is_empty() {
        return Err(format!(
            "holds entries geartol wrote as files that are now something else ({})",
            name_list(&found.not_regular)
        ));
    }
    if !manifest.complete {
        return match expect {
            Expect::Leftover => Ok(Ours { names: listed }),
            Expect::Report => {
                Err("is an unfinished geartol write (its marker was never finalised)".into())
            }
        };
    }
    let changed = changed_files(dir, &manifest)?;
    if !changed.is_empty() {
        return Err(format!(
            "holds files changed since geartol wrote them ({})",
            name_list(&changed)
        ));
    }
    Ok(Ours { names: listed })
}

/// `Err` unless `dir` is a real folder (not a symbolic link, not a file).
fn check_real_folder(dir: &Path) -> Result<(), String> {
    let meta = fs::symlink_metadata(dir).map_err(|e| format!("cannot be inspected ({e})"))?;
    if meta.file_type().is_symlink() {
        return Err(
            "is a symbolic link (geartol writes only a real folder, never through a link)".into(),
        );
    }
    if !meta.is_dir() {
        return Err("exists and is not a folder".into());
    }
    Ok(())
}

/// The entries of a folder that are not as a marker of ours would have them.
struct Found {
    /// Entries the marker does not list (folders with a trailing `/`).
    foreign: BTreeSet<String>,
    /// Listed entries (or the marker) that are not regular files.
    not_regular: BTreeSet<String>,
}

/// List `dir`: every entry must be a regular file the marker lists (`listed`), or the marker
/// itself (if `has_marker`), or, in a leftover, the marker being rewritten.
fn scan(
    dir: &Path,
    has_marker: bool,
    listed: &HashSet<String>,
    expect: Expect,
) -> Result<Found, String> {
    let mut found = Found {
        foreign: BTreeSet::new(),
        not_regular: BTreeSet::new(),
    };
    let entries = fs::read_dir(dir).map_err(|e| format!("cannot be listed ({e})"))?;
    for entry in entries {
        let entry = entry.map_err(|e| format!("cannot be listed ({e})"))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let ty = entry
            .file_type()
            .map_err(|e| format!("cannot be listed ({e})"))?;
        let marker = (name == REPORT_MANIFEST && has_marker)
            || (name == MANIFEST_PART && expect == Expect::Leftover);
        if marker || listed.contains(&name) {
            if !ty.is_file() {
                found.not_regular.insert(name);
            }
        } else if ty.is_dir() {
            found.foreign.insert(format!("{name}/"));
        } else {
            found.foreign.insert(name);
        }
    }
    Ok(found)
}

/// The judgement of a folder without a marker: an empty leftover (killed before its first
/// marker landed) is ours with nothing to delete but the folder; anything else is not.
fn without_marker(found: Found, expect: Expect) -> Result<Ours, String> {
    if found.foreign.is_empty() && found.not_regular.is_empty() {
        return match expect {
            Expect::Leftover => Ok(Ours {
                names: HashSet::new(),
            }),
            Expect::Report => Err(format!(
                "is a folder without geartol's marker ({REPORT_MANIFEST}), so geartol did \
                 not create it"
            )),
        };
    }
    let all: BTreeSet<String> = found.foreign.into_iter().chain(found.not_regular).collect();
    Err(format!(
        "holds files geartol did not write ({}) and no geartol marker ({REPORT_MANIFEST})",
        name_list(&all)
    ))
}

/// The listed files of a complete marker that no longer have their recorded size and hash. A
/// listed file that is gone is fine: nothing of anyone's is lost by not having it.
fn changed_files(dir: &Path, manifest: &Manifest) -> Result<BTreeSet<String>, String> {
    let mut changed = BTreeSet::new();
    for e in &manifest.files {
        let path = dir.join(&e.name);
        match fs::symlink_metadata(&path) {
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => continue,
            Err(err) => return Err(format!("cannot be inspected ({}: {err})", e.name)),
            Ok(_) => {}
        }
        let (size, hash) = (e.size.unwrap_or(0), e.sha256.as_deref().unwrap_or(""));
        if !file_matches(&path, size, hash).map_err(|err| format!("cannot be read ({err})"))? {
            changed.insert(e.name.clone());
        }
    }
    Ok(changed)
}

/// The marker of `dir`, `None` if it has none; `Err` if there is something at its name that is
/// not a valid marker of ours.
fn read_manifest(dir: &Path) -> Result<Option<Manifest>, String> {
    let path = dir.join(REPORT_MANIFEST);
    let bad =
        |why: String| format!("holds a {REPORT_MANIFEST} that is not a geartol marker ({why})");
    let meta = match fs::symlink_metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(bad(e.to_string())),
    };
    if !meta.is_file() {
        return Err(bad("not a regular file".into()));
    }
    if meta.len() > MAX_MANIFEST_BYTES {
        return Err(bad("too large".into()));
    }
    let bytes = fs::read(&path).map_err(|e| bad(e.to_string()))?;
    let m: Manifest = serde_json::from_slice(&bytes).map_err(|e| bad(e.to_string()))?;
    if m.format != FORMAT || m.format_version != FORMAT_VERSION {
        return Err(bad(format!(
            "format '{}' version {}",
            m.format, m.format_version
        )));
    }
    let mut seen = HashSet::new();
    for e in &m.files {
        if check_file_name(&e.name).is_err() {
            return Err(bad(format!("invalid file name '{}'", e.name)));
        }
        if !seen.insert(e.name.as_str()) {
            return Err(bad(format!("'{}' listed twice", e.name)));
        }
        let hash_ok = e
            .sha256
            .as_deref()
            .is_some_and(|h| h.len() == 64 && h.bytes().all(|b| b.is_ascii_hexdigit()));
        if m.complete && (e.size.is_none() || !hash_ok) {
            return Err(bad(format!("'{}' has no size or hash", e.name)));
        }
    }
    Ok(Some(m))
}

/// Whether the regular file at `path` has `size` bytes hashing to `sha256`.
fn file_matches(path: &Path, size: u64, sha256: &str) -> std::io::Result<bool> {
    let mut f = fs::File::open(path)?;
    if f.metadata()?.len() != size {
        return Ok(false);
    }
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 64 * 1024];
    let mut total = 0u64;
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        total += n as u64;
        hasher.update(&buf[..n]);
    }
    Ok(total == size && hex(&hasher.finalize()).eq_ignore_ascii_case(sha256))
}

/// Up to five names, then "and N more".
fn name_list(names: &BTreeSet<String>) -> String {
    const SHOWN: usize = 5;
    let mut s: Vec<&str> = names.iter().take(SHOWN).map(String::as_str).collect();
    let more;
    if names.len() > SHOWN {
        more = format!("and {} more", names.len() - SHOWN);
        s.push(&more);
    }
    s.join(", ")
}

/// Delete the folder [`inspect`] found ours: its listed files, then the marker, then the folder
/// itself, so a run killed half-way leaves a folder that is still recognisably ours. Anything
/// else that appeared meanwhile is left, and then so is the folder (the error says so).
pub(crate) fn remove_ours(dir: &Path, ours: &Ours) -> std::io::Result<()> {
    remove_named(dir, &ours.names)
}

/// Like [`remove_ours`] for a folder this process is filling: `names` are the planned ones.
pub(crate) fn remove_named(dir: &Path, names: &HashSet<String>) -> std::io::Result<()> {
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if names.contains(&name) && entry.file_type()?.is_file() {
            fs::remove_file(entry.path())?;
        }
    }
    for marker in [MANIFEST_PART, REPORT_MANIFEST] {
        match fs::remove_file(dir.join(marker)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
    }
    fs::remove_dir(dir)
}
