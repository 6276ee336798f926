//! Safe, atomic writing of a report folder.
//!
//! A study's `output_dir` can name any folder, so the writer replaces only a folder it can
//! prove it wrote itself, and keeps a complete report at the target path at every instant.
//!
//! # The marker
//!
//! Every folder geartol writes holds `.geartol-report.json` ([`REPORT_MANIFEST`]): the format
//! (`"geartol-report"`, version 1), the geartol version, `complete`, and each file written with
//! its size in bytes and SHA-256. It lists file names only (all plain names, see
//! [`check_file_name`]) and holds no time or host, so two runs with the same results write the
//! same marker. The marker is always written to `.geartol-report.json.part`, synced, and
//! renamed over the previous one.
//!
//! # When an existing target may be replaced ([`check_output_target`])
//!
//! Only if all of these hold; otherwise the write is refused with
//! [`ReportError::ForeignFolder`] naming the folder and the reason, before anything is
//! written, and nothing is touched:
//!
//! 1. it is a real folder (`symlink_metadata`): a symbolic link, to a folder or not, and a file
//!    or anything else at the target path are refused;
//! 2. it holds a valid, complete marker;
//! 3. every entry in it is a regular file the marker lists (or the marker itself): a user's
//!    `notes.txt`, a sub-folder, a symbolic link named like a report file all refuse it;
//! 4. each listed file still has its recorded size and SHA-256 (a `report.html` someone edited
//!    is theirs now). A listed file that was deleted is no obstacle: nothing is lost without it.
//!
//! A target that does not exist (or whose parent is not a folder, so it cannot exist) is fine.
//! An empty folder, or one written by a geartol older than the marker, is refused too: geartol
//! never writes beside foreign files (the alternative, adding our files into a folder shared
//! with the user's, would make a later replace impossible to judge), and never guesses. Remove
//! such a folder by hand once. The check is repeated just before the swap, and the previous
//! report is checked again (at its temporary name) before it is deleted; there remains only the
//! sub-millisecond gap between that last check and the deletion of its listed files.
//!
//! # The write
//!
//! With `T` the target and `H`, `P`, `N` this host's name (letters, digits, `-`, `_`), the
//! process id and a per-process counter:
//!
//! 1. the parent of `T` is created if missing; leftovers of killed runs are dealt with (below);
//!    `T` is checked as above;
//! 2. the temporary folder `.T.tmp-H-P-N` is created beside `T` (same file system) and the
//!    planned marker (`complete: false`, the names only) written into it *first*;
//! 3. each file is written and synced; a failure (a figure with NaN data, a full disk) removes
//!    the temporary folder and leaves `T` as it was;
//! 4. the final marker (sizes and hashes) replaces the planned one; the folder is synced;
//! 5. `T` is checked again, then
//!    * if `T` exists: `renameat2(.T.tmp-H-P-N, T, RENAME_EXCHANGE)` swaps the two folders in
//!      one step, so a reader of `T/results.json` finds the old file or the new one, never
//!      nothing. The previous report, now at `.T.tmp-H-P-N`, is checked once more (still a
//!      complete, unchanged report of ours) and deleted: its listed files, the marker, then the
//!      folder. If it is not ours any more, or cannot be deleted, it is left there and named in
//!      [`WrittenReport::stale_previous`];
//!    * if `T` does not exist: `renameat2(…, RENAME_NOREPLACE)`, which fails rather than
//!      clobber a folder that appeared meanwhile (that folder is then judged as in step 1).
//!
//! # The fallback
//!
//! Where `renameat2` is unavailable (not Linux, an old kernel: `ENOSYS`; a file system without
//! the flags: `EINVAL`/`EOPNOTSUPP`), step 5 is the older two renames: `T` is renamed aside to
//! `.T.old-H-P-N`, the temporary folder renamed to `T` (if that fails the previous report is
//! renamed back), and the old folder checked and deleted as above. Between the two renames
//! there is no folder at `T`, a window of microseconds; a reader there finds nothing, and a run
//! killed there leaves the previous report at `.T.old-H-P-N`. For a new target the rename is a
//! plain `rename`, which on Linux would replace an empty folder created in the instant since
//! the check.
//!
//! # Leftovers of killed runs
//!
//! SIGINT and SIGTERM leave none: every step on the temporary folder runs in a
//! [`crate::temp_files::Section`] and the folder is registered for removal until it is swapped
//! in, so the handler waits for the step in progress and removes the folder before the process
//! exits. SIGKILL, a crash or a power cut can leave one:
//!
//! Before it writes (step 1), a run looks at the siblings of `T` named exactly
//! `.T.tmp-H-P-N` or `.T.old-H-P-N` that are folders. One counts as abandoned if its writer is
//! gone — same host and that process does not exist (`kill(pid, 0)` fails with `ESRCH`; for
//! this very process, no live writer of it registered the name) — or if it is older than
//! [`STALE_SIBLING_AGE`] by its modification or change time (this covers other hosts of a
//! shared file system and reused process ids). Then, in this order:
//!
//! 1. if `T` is missing and an abandoned `.T.old-…` is a complete, unchanged report of ours
//!    (the fallback was killed between its renames), the newest such is renamed back to `T`
//!    (with `RENAME_NOREPLACE` where available), [`WrittenReport::restored_previous`];
//! 2. `T` is checked; if it is refused, nothing else is done;
//! 3. every abandoned sibling that holds our marker (planned or complete) and nothing the
//!    marker does not list, or nothing at all but a `.part` marker, is deleted as above
//!    ([`WrittenReport::leftovers_removed`]); a `.T.old-…` only if `T` holds a report, so a
//!    previous report is never deleted while there is no other.
//!
//! Nothing else is ever removed: not a sibling holding anything foreign, and not the
//! host-less `.T.tmp-P-N`/`.T.old-P-N` folders of geartol versions before the marker (they
//! hold no marker to prove what they are, so they are left for the user to delete).
//!
//! # Concurrent writers
//!
//! Two processes writing the same target at once each swap in their own report and delete
//! only their own previous one, so no report is lost and the last swap wins; but one of them
//! may be refused with [`ReportError::ForeignFolder`] ("changed since geartol wrote") if it
//! checks the target while the other swaps. Readers are never disturbed (with `renameat2`).

mod manifest;
mod sys;

use std::collections::HashSet;
use std::fs;
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, SystemTime};

use manifest::{entry_for, inspect, remove_named, remove_ours, write_manifest, Expect, Manifest};
pub use manifest::{sha256_hex, REPORT_MANIFEST};

use super::error::ReportError;
use super::figures::Figure;
use super::html::{render_html, FigureEmbed, Report};
use super::render::render;
use crate::temp_files;

/// The content of `results.json`.
#[derive(Debug, Clone, PartialEq)]
pub enum ResultsJson {
    /// A JSON value, written pretty-printed.
    Value(serde_json::Value),
    /// Bytes written as they are (already-serialised JSON).
    Bytes(Vec<u8>),
}

/// A CSV file of the report folder.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvFile {
    /// File stem (`.csv` is appended).
    pub name: String,
    /// The CSV text (e.g. from [`envelope_csv`](crate::report::envelope_csv)).
    pub contents: String,
}

/// Everything that goes into one report folder.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportBundle {
    /// `results.json`, if any.
    pub results_json: Option<ResultsJson>,
    /// Figures, each written as `<name>.svg` and `<name>.png`.
    pub figures: Vec<Figure>,
    /// The HTML page (`report.html`); the rendered figures are appended to its figures, in
    /// order, after any already there.
    pub report: Option<Report>,
    /// CSV files.
    pub csv_files: Vec<CsvFile>,
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenReport {
    /// The report folder.
    pub dir: PathBuf,
    /// File names written, in order (not counting the marker [`REPORT_MANIFEST`]).
    pub files: Vec<String>,
    /// The previous report, if it was swapped out but left in place (it was changed in the
    /// instant after the swap, or could not be deleted).
    pub stale_previous: Option<PathBuf>,
    /// A previous report found renamed aside by a killed run (fallback only) and renamed back
    /// before this write.
    pub restored_previous: Option<PathBuf>,
    /// Temporary folders of killed runs removed before this write.
    pub leftovers_removed: Vec<PathBuf>,
}

/// Accept only plain names: ASCII letters, digits, `_`, `-`, `.`; not starting with `.`.
pub fn check_file_name(name: &str) -> Result<(), ReportError> {
    let ok = !name.is_empty()
        && name.len() <= 200
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(ReportError::InvalidName(name.to_string()))
    }
}

/// A sibling `.T.tmp-…`/`.T.old-…` whose writer cannot be shown gone is left alone until it is
/// this old (a report write takes seconds; an hour leaves a wide margin for slow shared disks).
pub const STALE_SIBLING_AGE: Duration = Duration::from_secs(3600);

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Names of the temporary folders live writers of this process are using (so a folder named
/// with our own pid but absent here is a leftover, e.g. of a write that panicked).
static LIVE: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// Registers a temporary folder name in [`LIVE`] while it is in use.
struct LiveName(String);

impl LiveName {
    fn new(name: String) -> Self {
        LIVE.lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(name.clone());
        LiveName(name)
    }
}

impl Drop for LiveName {
    fn drop(&mut self) {
        let mut live = LIVE.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = live.iter().position(|n| *n == self.0) {
            live.swap_remove(i);
        }
    }
}

fn is_live_here(name: &str) -> bool {
    LIVE.lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .any(|n| n == name)
}

/// A step of [`write_report_folder_with_hook`], for fault-injection tests.
#[doc(hidden)]
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// The temporary folder exists (empty).
    TempCreated,
    /// The planned marker is in the temporary folder.
    PlannedManifest,
    /// A file was written into the temporary folder.
    FileWritten(String),
    /// The final marker replaced the planned one.
    ManifestFinalised,
    /// Just before the swap.
    BeforeSwap,
    /// Fallback only: the previous report was renamed aside, nothing is at the target.
    MovedAside,
    /// The new report is at the target.
    AfterSwap,
    /// Just before the previous report is checked and deleted.
    BeforeDeleteOld,
}

/// How the new folder is put in place.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwapMethod {
    /// `renameat2` where available, else the fallback.
    Auto,
    /// Always the fallback (rename aside, rename in), as on systems without `renameat2`.
    RenameAside,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Tmp,
    Old,
}

/// `target` without a trailing `/` or `.` components: `lstat("link/")` would follow the link.
fn normalised(target: &Path) -> PathBuf {
    target.components().collect()
}

fn target_name(target: &Path) -> Result<String, ReportError> {
    match target.file_name() {
        Some(n) => Ok(n.to_string_lossy().into_owned()),
        None => Err(ReportError::InvalidName(target.display().to_string())),
    }
}

fn parent_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A fresh sibling `.T.tmp-H-P-N` / `.T.old-H-P-N` of `target`, and its file name.
fn sibling(target: &Path, kind: Kind) -> Result<(PathBuf, String), ReportError> {
    let name = target_name(target)?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let kind = match kind {
        Kind::Tmp => "tmp",
        Kind::Old => "old",
    };
    let file = format!(
        ".{name}.{kind}-{}-{}-{n}",
        sys::host_name(),
        std::process::id()
    );
    let path = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join(&file),
        _ => PathBuf::from(&file),
    };
    Ok((path, file))
}

/// Parse a sibling name `.T.tmp-H-P-N` / `.T.old-H-P-N` of target name `t`.
fn parse_sibling(t: &str, file: &str) -> Option<(Kind, String, u32)> {
    let rest = file.strip_prefix('.')?.strip_prefix(t)?.strip_prefix('.')?;
    let (kind, rest) = if let Some(r) = rest.strip_prefix("tmp-") {
        (Kind::Tmp, r)
    } else {
        (Kind::Old, rest.strip_prefix("old-")?)
    };
    let mut parts = rest.rsplitn(3, '-');
    let n = parts.next()?;
    let pid = parts.next()?;
    let host = parts.next()?;
    let digits = |s: &str| !s.is_empty() && s.len() <= 20 && s.bytes().all(|b| b.is_ascii_digit());
    if !digits(n) || !digits(pid) || host.is_empty() || sys::sanitize_host(host) != host {
        return None;
    }
    Some((kind, host.to_string(), pid.parse().ok()?))
}

/// Modification or change time of `meta`, whichever is later (a rename changes the latter).
fn last_touched(meta: &fs::Metadata) -> Option<SystemTime> {
    let m = meta.modified().ok();
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let c = u64::try_from(meta.ctime())
            .ok()
            .map(|s| SystemTime::UNIX_EPOCH + Duration::new(s, meta.ctime_nsec() as u32));
        m.max(c)
    }
    #[cfg(not(unix))]
    {
        m
    }
}

/// Whether the writer of sibling `file` (host, pid) is certainly gone, or it is too old.
fn abandoned(file: &str, host: &str, pid: u32, meta: &fs::Metadata, now: SystemTime) -> bool {
    let old = last_touched(meta)
        .and_then(|t| now.duration_since(t).ok())
        .is_some_and(|age| age >= STALE_SIBLING_AGE);
    if old {
        return true;
    }
    if host != sys::host_name() {
        return false;
    }
    if pid == std::process::id() {
        return !is_live_here(file);
    }
    sys::process_alive(pid) == Some(false)
}

/// The siblings `.T.tmp-…`/`.T.old-…` of `target` that are folders whose writer is gone (see
/// [`abandoned`]), with their kind and last-touched time. Best effort: none if the parent
/// cannot be listed.
fn abandoned_siblings(target: &Path, now: SystemTime) -> Vec<(Kind, PathBuf, Option<SystemTime>)> {
    let mut found = Vec::new();
    let Ok(t) = target_name(target) else {
        return found;
    };
    let Ok(entries) = fs::read_dir(parent_of(target)) else {
        return found;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some((kind, host, pid)) = parse_sibling(&t, &file) else {
            continue;
        };
        let Ok(meta) = fs::symlink_metadata(entry.path()) else {
            continue;
        };
        if meta.is_dir() && abandoned(&file, &host, pid, &meta, now) {
            found.push((kind, entry.path(), last_touched(&meta)));
        }
    }
    found
}

/// If `target` is missing and a killed fallback write left the previous report renamed aside
/// (an abandoned `.T.old-…` that is a complete, unchanged report of ours), rename the newest
/// such back to `target`; returns where it was.
fn restore_previous(target: &Path, now: SystemTime) -> Option<PathBuf> {
    if !matches!(fs::symlink_metadata(target), Err(e) if e.kind() == ErrorKind::NotFound) {
        return None;
    }
    let (_, p, _) = abandoned_siblings(target, now)
        .into_iter()
        .filter(|(k, p, _)| *k == Kind::Old && inspect(p, Expect::Report).is_ok())
        .max_by_key(|(_, _, t)| *t)?;
    let moved = match sys::rename_noreplace(&p, target) {
        Ok(true) => true,
        Ok(false) => fs::symlink_metadata(target).is_err() && fs::rename(&p, target).is_ok(),
        Err(_) => false,
    };
    moved.then_some(p)
}

/// Remove the abandoned siblings of `target` that are ours (see the module docs); called only
/// once `target` passed [`check_output_target`]. A `.T.old-…` (a previous report) goes only when
/// `target` holds a report, so a previous report is never deleted while there is no other.
fn remove_leftovers(target: &Path, now: SystemTime) -> Vec<PathBuf> {
    let target_exists = fs::symlink_metadata(target).is_ok();
    let mut removed = Vec::new();
    for (kind, p, _) in abandoned_siblings(target, now) {
        if kind == Kind::Old && !target_exists {
            continue;
        }
        if let Ok(ours) = inspect(&p, Expect::Leftover) {
            if remove_ours(&p, &ours).is_ok() {
                removed.push(p);
            }
        }
    }
    removed
}

/// Check, without writing anything, that a report may be written to `target`: it does not
/// exist, or it is a report folder geartol wrote and nobody changed since (the rules are in the
/// module docs). Otherwise [`ReportError::ForeignFolder`] says why.
pub fn check_output_target(target: &Path) -> Result<(), ReportError> {
    let target = &normalised(target);
    target_name(target)?;
    check_creatable(&parent_of(target))?;
    match fs::symlink_metadata(target) {
        Err(e) if e.kind() == ErrorKind::NotFound || e.kind() == ErrorKind::NotADirectory => {
            return Ok(())
        }
        Err(e) => return Err(ReportError::io("inspecting", target, e)),
        Ok(_) => {}
    }
    inspect(target, Expect::Report)
        .map(|_| ())
        .map_err(|reason| ReportError::ForeignFolder {
            path: target.to_path_buf(),
            reason,
        })
}

/// The report is built in a sibling of the target, so its parent folder must exist or be creatable:
/// the nearest existing ancestor must be a folder this process may create entries in.
fn check_creatable(parent: &Path) -> Result<(), ReportError> {
    let mut dir = parent;
    loop {
        match fs::metadata(dir) {
            Ok(m) if m.is_dir() => {
                return if sys::may_create_in(dir) {
                    Ok(())
                } else {
                    Err(ReportError::io(
                        "creating the report folder in",
                        dir,
                        std::io::Error::from(ErrorKind::PermissionDenied),
                    ))
                };
            }
            Ok(_) => {
                return Err(ReportError::io(
                    "creating the report folder under",
                    dir,
                    std::io::Error::other("a file is in the way (not a folder)"),
                ))
            }
            Err(_) => match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => dir = p,
                _ if dir != Path::new(".") && dir.is_relative() => dir = Path::new("."),
                _ => return Ok(()),
            },
        }
    }
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), ReportError> {
    let path = dir.join(name);
    let mut f = fs::File::create(&path).map_err(|e| ReportError::io("creating", &path, e))?;
    f.write_all(bytes)
        .map_err(|e| ReportError::io("writing", &path, e))?;
    f.sync_all()
        .map_err(|e| ReportError::io("syncing", &path, e))
}

/// Best-effort `fsync` of a folder (its entries' creation and renames).
fn sync_dir(dir: &Path) {
    if let Ok(f) = fs::File::open(dir) {
        let _ = f.sync_all();
    }
}

/// Writes one file (name, bytes) into the temporary folder.
type Emit<'e> = dyn FnMut(&str, &[u8]) -> Result<(), ReportError> + 'e;

/// Files produced one at a time into the temporary folder.
type Producer<'a> = Box<dyn FnMut(&mut Emit<'_>) -> Result<(), ReportError> + 'a>;

/// Write `files` (name, bytes) into `target` atomically (see the module docs).
pub fn write_folder_atomically(
    target: &Path,
    files: &[(String, Vec<u8>)],
) -> Result<WrittenReport, ReportError> {
    let mut seen = std::collections::HashSet::new();
    for (name, _) in files {
        check_file_name(name)?;
        if !seen.insert(name.as_str()) {
            return Err(ReportError::DuplicateName(name.clone()));
        }
    }
    let names: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
    write_with(
        target,
        &names,
        Box::new(|emit| {
            for (name, bytes) in files {
                emit(name, bytes)?;
            }
            Ok(())
        }),
        SwapMethod::Auto,
        &mut |_| {},
    )
}

fn write_with(
    target: &Path,
    planned: &[String],
    mut produce: Producer<'_>,
    method: SwapMethod,
    hook: &mut dyn FnMut(Step),
) -> Result<WrittenReport, ReportError> {
    let target = &normalised(target);
    target_name(target)?;
    if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(|e| ReportError::io("creating", parent, e))?;
    }
    let now = SystemTime::now();
    let restored_previous = restore_previous(target, now);
    check_output_target(target)?;
    let leftovers_removed = remove_leftovers(target, now);

    let (tmp, tmp_name) = sibling(target, Kind::Tmp)?;
    let _live = LiveName::new(tmp_name);
    let planned_set: HashSet<String> = planned.iter().cloned().collect();
    let registered = create_registered(&tmp, &planned_set)?;
    let discard = |e: ReportError| {
        let _section = temp_files::section();
        let _ = remove_named(&tmp, &planned_set);
        e
    };
    hook(Step::TempCreated);
    in_section(|| write_manifest(&tmp, &Manifest::planned(planned))).map_err(discard)?;
    hook(Step::PlannedManifest);

    let (written, entries) =
        produce_files(&tmp, &planned_set, &mut produce, hook).map_err(discard)?;
    in_section(|| {
        write_manifest(&tmp, &Manifest::finished(entries))?;
        sync_dir(&tmp);
        Ok(())
    })
    .map_err(discard)?;
    hook(Step::ManifestFinalised);

    hook(Step::BeforeSwap);
    let mut registered = Some(registered);
    let stale_previous =
        swap_registered(target, &tmp, &mut registered, method, hook).map_err(discard)?;
    sync_dir(&parent_of(target));
    Ok(WrittenReport {
        dir: target.to_path_buf(),
        files: written,
        stale_previous,
        restored_previous,
        leftovers_removed,
    })
}

/// Runs `produce` into the temporary folder `tmp`: each file must be planned and written once. The
/// names written, in order, and their manifest entries.
fn produce_files(
    tmp: &Path,
    planned: &HashSet<String>,
    produce: &mut Producer<'_>,
    hook: &mut dyn FnMut(Step),
) -> Result<(Vec<String>, Vec<manifest::Entry>), ReportError> {
    let mut written: Vec<String> = Vec::new();
    let mut entries = Vec::new();
    produce(&mut |name: &str, bytes: &[u8]| {
        if !planned.contains(name) || written.iter().any(|w| w == name) {
            return Err(ReportError::DuplicateName(name.to_string()));
        }
        in_section(|| write_file(tmp, name, bytes))?;
        entries.push(entry_for(name, bytes));
        written.push(name.to_string());
        hook(Step::FileWritten(name.to_string()));
        Ok(())
    })?;
    Ok((written, entries))
}

/// Creates the temporary folder `tmp` and registers it for removal on SIGINT/SIGTERM until it is
/// swapped in or discarded (see `crate::temp_files`: each step on it is a section).
fn create_registered(
    tmp: &Path,
    planned: &HashSet<String>,
) -> Result<temp_files::Registered, ReportError> {
    let _section = temp_files::section();
    fs::create_dir(tmp).map_err(|e| ReportError::io("creating", tmp, e))?;
    let (tmp, names) = (tmp.to_path_buf(), planned.clone());
    Ok(temp_files::Registered::new(move || {
        let _ = remove_named(&tmp, &names);
    }))
}

/// [`swap_in`] in a section that also unregisters the temporary folder once it is in place (on
/// `Err` it stays registered until the caller has discarded it).
fn swap_registered(
    target: &Path,
    tmp: &Path,
    registered: &mut Option<temp_files::Registered>,
    method: SwapMethod,
    hook: &mut dyn FnMut(Step),
) -> Result<Option<PathBuf>, ReportError> {
    let _section = temp_files::section();
    let stale_previous = swap_in(target, tmp, method, hook)?;
    registered.take();
    Ok(stale_previous)
}

/// Runs one step on a temporary folder inside a [`temp_files::Section`].
fn in_section<T>(step: impl FnOnce() -> Result<T, ReportError>) -> Result<T, ReportError> {
    let _section = temp_files::section();
    step()
}

/// Put the complete folder `tmp` at `target` (step 5 of the module docs); returns the previous
/// report if it was left behind. On `Err`, `tmp` is still ours to remove and `target` is as it
/// was.
fn swap_in(
    target: &Path,
    tmp: &Path,
    method: SwapMethod,
    hook: &mut dyn FnMut(Step),
) -> Result<Option<PathBuf>, ReportError> {
    let renameat2 = method == SwapMethod::Auto;
    // A few rounds in case the target appears or vanishes between the check and the rename.
    for _ in 0..3 {
        check_output_target(target)?;
        let exists = fs::symlink_metadata(target).is_ok();
        if !exists {
            if renameat2 {
                match sys::rename_noreplace(tmp, target) {
                    Ok(true) => {
                        hook(Step::AfterSwap);
                        return Ok(None);
                    }
                    Ok(false) => {}
                    Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
                    Err(e) => return Err(ReportError::io("renaming into place", target, e)),
                }
            }
            fs::rename(tmp, target)
                .map_err(|e| ReportError::io("renaming into place", target, e))?;
            hook(Step::AfterSwap);
            return Ok(None);
        }
        if renameat2 {
            match sys::exchange(tmp, target) {
                Ok(true) => {
                    hook(Step::AfterSwap);
                    // The previous report is now at the temporary name.
                    return Ok(delete_previous(tmp, hook));
                }
                Ok(false) => {}
                Err(e) if e.kind() == ErrorKind::NotFound => continue,
                Err(e) => return Err(ReportError::io("swapping into place", target, e)),
            }
        }
        let (old, old_name) = sibling(target, Kind::Old)?;
        let _live = LiveName::new(old_name);
        fs::rename(target, &old).map_err(|e| ReportError::io("moving aside", target, e))?;
        hook(Step::MovedAside);
        if let Err(e) = fs::rename(tmp, target) {
            // Put the previous report back.
            let _ = fs::rename(&old, target);
            return Err(ReportError::io("renaming into place", target, e));
        }
        hook(Step::AfterSwap);
        return Ok(delete_previous(&old, hook));
    }
    Err(ReportError::io(
        "renaming into place",
        target,
        std::io::Error::other("the target kept appearing and vanishing"),
    ))
}

/// Delete the previous report at `old` if it is still a complete, unchanged report of ours;
/// else (or if deleting fails) leave it and return its path.
fn delete_previous(old: &Path, hook: &mut dyn FnMut(Step)) -> Option<PathBuf> {
    hook(Step::BeforeDeleteOld);
    match inspect(old, Expect::Report) {
        Ok(ours) if remove_ours(old, &ours).is_ok() => None,
        _ => Some(old.to_path_buf()),
    }
}

/// Render and write a whole report folder atomically: `results.json`, the CSV files, each
/// figure as `<name>.svg` and `<name>.png`, then `report.html` with the figures inline.
///
/// Figures are rendered while the temporary folder is being filled; a figure that fails
/// (e.g. NaN data) aborts the write with an error naming it, and the previous folder stays as
/// it was.
///
/// An existing `target` is replaced only if it is a report folder geartol wrote and nobody
/// changed since; otherwise the write fails with [`ReportError::ForeignFolder`] and touches
/// nothing (see the module docs, and [`check_output_target`] to check beforehand).
pub fn write_report_folder(
    target: &Path,
    bundle: &ReportBundle,
) -> Result<WrittenReport, ReportError> {
    write_report_folder_with_hook(target, bundle, &mut |_| {})
}

/// [`write_report_folder`], calling `hook` after each [`Step`] (fault-injection tests: a hook
/// that panics stops the write there, with no clean-up, like a kill).
#[doc(hidden)]
pub fn write_report_folder_with_hook(
    target: &Path,
    bundle: &ReportBundle,
    hook: &mut dyn FnMut(Step),
) -> Result<WrittenReport, ReportError> {
    write_report_folder_using(target, bundle, SwapMethod::Auto, hook)
}

/// [`write_report_folder_with_hook`] with a chosen [`SwapMethod`] (to test the fallback on
/// Linux).
#[doc(hidden)]
pub fn write_report_folder_using(
    target: &Path,
    bundle: &ReportBundle,
    method: SwapMethod,
    hook: &mut dyn FnMut(Step),
) -> Result<WrittenReport, ReportError> {
    let names = planned_names(bundle)?;
    write_with(
        target,
        &names,
        Box::new(|emit| produce_report(bundle, emit)),
        method,
        hook,
    )
}

/// The file names a bundle writes, in order, checked before the disk is touched: each a plain
/// name, none twice.
fn planned_names(bundle: &ReportBundle) -> Result<Vec<String>, ReportError> {
    let mut names = Vec::new();
    let mut claim = |n: String| -> Result<(), ReportError> {
        check_file_name(&n)?;
        if names.contains(&n) {
            Err(ReportError::DuplicateName(n))
        } else {
            names.push(n);
            Ok(())
        }
    };
    if bundle.results_json.is_some() {
        claim("results.json".into())?;
    }
    if bundle.report.is_some() {
        claim("report.html".into())?;
    }
    for c in &bundle.csv_files {
        check_file_name(&c.name)?;
        claim(format!("{}.csv", c.name))?;
    }
    for f in &bundle.figures {
        check_file_name(&f.name)?;
        claim(format!("{}.svg", f.name))?;
        claim(format!("{}.png", f.name))?;
    }
    Ok(names)
}

/// Produce a bundle's files through `emit`: `results.json`, the CSVs, each figure rendered
/// (SVG, PNG), then `report.html` with the figures inline.
fn produce_report(bundle: &ReportBundle, emit: &mut Emit<'_>) -> Result<(), ReportError> {
    if let Some(j) = &bundle.results_json {
        let bytes = match j {
            ResultsJson::Value(v) => {
                let mut b = serde_json::to_vec_pretty(v)?;
                b.push(b'\n');
                b
            }
            ResultsJson::Bytes(b) => b.clone(),
        };
        emit("results.json", &bytes)?;
    }
    for c in &bundle.csv_files {
        emit(&format!("{}.csv", c.name), c.contents.as_bytes())?;
    }
    let mut embeds = Vec::with_capacity(bundle.figures.len());
    for f in &bundle.figures {
        let r = render(f)?;
        emit(&format!("{}.svg", f.name), r.svg.as_bytes())?;
        emit(&format!("{}.png", f.name), &r.png)?;
        embeds.push(FigureEmbed {
            name: r.name,
            caption: r.caption,
            svg: r.svg,
        });
    }
    if let Some(rep) = &bundle.report {
        let mut rep = rep.clone();
        rep.figures.extend(embeds);
        emit("report.html", render_html(&rep).as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("geartol-output-unit-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn sibling_names_round_trip() {
        let (path, file) = sibling(Path::new("reports/demo"), Kind::Tmp).unwrap();
        assert_eq!(path, Path::new("reports").join(&file));
        let (kind, host, pid) = parse_sibling("demo", &file).unwrap();
        assert!(kind == Kind::Tmp);
        assert_eq!(host, sys::host_name());
        assert_eq!(pid, std::process::id());
        let p = |t: &str, f: &str| parse_sibling(t, f).map(|(k, h, p)| (k == Kind::Old, h, p));
        assert_eq!(
            p("demo", ".demo.old-node-01-42-7"),
            Some((true, "node-01".into(), 42))
        );
        assert_eq!(p("a.b", ".a.b.tmp-h-1-2"), Some((false, "h".into(), 1)));
        // Host-less names of earlier versions, other targets, junk: not ours.
        for f in [
            ".demo.tmp-42-7",
            ".demo.tmp--42-7",
            ".demo.tmp-h.x-42-7",
            ".demo.tmp-h-42-",
            ".demo.tmp-h-4a-7",
            ".demo.new-h-42-7",
            ".demox.tmp-h-42-7",
            "demo.tmp-h-42-7",
            ".demo.tmp-h-1-2.tmp-h-3-4",
        ] {
            assert_eq!(p("demo", f), None, "{f}");
        }
        assert_eq!(
            sys::sanitize_host("node1.cluster.example"),
            "node1_cluster_example"
        );
        assert_eq!(sys::sanitize_host(""), "unknown");
    }

    /// A complete report of ours renamed to `name` beside `target`.
    fn planted(target: &Path, name: &str) -> PathBuf {
        let src = target.with_file_name("src");
        write_folder_atomically(&src, &[("results.json".into(), b"{}".to_vec())]).unwrap();
        let p = target.with_file_name(name);
        fs::rename(&src, &p).unwrap();
        p
    }

    #[test]
    fn other_hosts_leftovers_wait_an_hour() {
        let root = scratch("age");
        let target = root.join("demo");
        let tmp = planted(&target, ".demo.tmp-elsewhere-1-1");
        let old = planted(&target, ".demo.old-elsewhere-1-2");
        let now = SystemTime::now();
        assert_eq!(restore_previous(&target, now), None);
        assert!(remove_leftovers(&target, now).is_empty());
        assert!(tmp.exists() && old.exists() && !target.exists());
        let later = now + STALE_SIBLING_AGE + Duration::from_secs(60);
        // The previous report comes back; the temporary folder goes.
        assert_eq!(
            restore_previous(&target, later).as_deref(),
            Some(old.as_path())
        );
        assert_eq!(remove_leftovers(&target, later), vec![tmp.clone()]);
        assert!(!tmp.exists() && !old.exists());
        assert!(check_output_target(&target).is_ok());
        assert!(target.join(REPORT_MANIFEST).is_file());
    }

    #[test]
    fn a_previous_report_is_kept_until_the_target_holds_one() {
        let root = scratch("norestore");
        let target = root.join("demo");
        let old = planted(&target, ".demo.old-elsewhere-1-2");
        let later = SystemTime::now() + STALE_SIBLING_AGE * 2;
        // Not restored over a folder that is there (even an empty one), nor removed while the
        // target holds no report.
        fs::create_dir(&target).unwrap();
        assert_eq!(restore_previous(&target, later), None);
        fs::remove_dir(&target).unwrap();
        assert!(remove_leftovers(&target, later).is_empty());
        assert!(old.is_dir());
        // Once the target holds a report of ours, it goes.
        write_folder_atomically(&target, &[("a.txt".into(), b"x".to_vec())]).unwrap();
        assert!(old.is_dir(), "young leftovers of another host are kept");
        assert_eq!(remove_leftovers(&target, later), vec![old.clone()]);
        assert!(!old.exists());
        let _ = fs::remove_dir_all(&root);
    }
}
