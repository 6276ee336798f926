//! Atomic writing of a report folder.
//!
//! All files are written into a temporary sibling folder (`.<name>.tmp-<pid>-<n>`, same
//! parent, so the final `rename` stays on one file system). Only when every file is written
//! and synced is it renamed into place: an existing folder is first moved aside to
//! `.<name>.old-<pid>-<n>`, the new one renamed in, then the old one deleted. If anything fails
//! before the swap, the previous folder is untouched and the temporary folder removed; if the
//! final rename fails, the previous folder is moved back.
//!
//! Not protected against two processes writing the same target at once.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::error::ReportError;
use super::figures::Figure;
use super::html::{render_html, FigureEmbed, Report};
use super::render::render;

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
    /// File names written, in order.
    pub files: Vec<String>,
    /// The previous folder, if it was moved aside but could not be deleted.
    pub stale_previous: Option<PathBuf>,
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

static COUNTER: AtomicU64 = AtomicU64::new(0);

fn sibling(target: &Path, kind: &str) -> Result<PathBuf, ReportError> {
    let name = target
        .file_name()
        .ok_or_else(|| ReportError::InvalidName(target.display().to_string()))?
        .to_string_lossy()
        .into_owned();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let file = format!(".{name}.{kind}-{}-{n}", std::process::id());
    Ok(match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.join(file),
        _ => PathBuf::from(file),
    })
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> Result<(), ReportError> {
    let path = dir.join(name);
    let mut f = fs::File::create(&path).map_err(|e| ReportError::io("creating", &path, e))?;
    f.write_all(bytes)
        .map_err(|e| ReportError::io("writing", &path, e))?;
    f.sync_all()
        .map_err(|e| ReportError::io("syncing", &path, e))
}

/// Files produced one at a time into the temporary folder.
type Producer<'a> = Box<
    dyn FnMut(&mut dyn FnMut(&str, &[u8]) -> Result<(), ReportError>) -> Result<(), ReportError>
        + 'a,
>;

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
    write_with(
        target,
        Box::new(|emit| {
            for (name, bytes) in files {
                emit(name, bytes)?;
            }
            Ok(())
        }),
    )
}

fn write_with(target: &Path, mut produce: Producer<'_>) -> Result<WrittenReport, ReportError> {
    if target.exists() && !target.is_dir() {
        return Err(ReportError::io(
            "replacing",
            target,
            std::io::Error::other("target exists and is not a folder"),
        ));
    }
    if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(|e| ReportError::io("creating", parent, e))?;
    }
    let tmp = sibling(target, "tmp")?;
    fs::create_dir(&tmp).map_err(|e| ReportError::io("creating", &tmp, e))?;

    let mut written = Vec::new();
    let result = produce(&mut |name: &str, bytes: &[u8]| {
        write_file(&tmp, name, bytes)?;
        written.push(name.to_string());
        Ok(())
    });
    if let Err(e) = result {
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
    }

    let mut stale_previous = None;
    if target.exists() {
        let old = sibling(target, "old")?;
        if let Err(e) = fs::rename(target, &old) {
            let _ = fs::remove_dir_all(&tmp);
            return Err(ReportError::io("moving aside", target, e));
        }
        if let Err(e) = fs::rename(&tmp, target) {
            // Put the previous report back.
            let _ = fs::rename(&old, target);
            let _ = fs::remove_dir_all(&tmp);
            return Err(ReportError::io("renaming into place", target, e));
        }
        if fs::remove_dir_all(&old).is_err() {
            stale_previous = Some(old);
        }
    } else if let Err(e) = fs::rename(&tmp, target) {
        let _ = fs::remove_dir_all(&tmp);
        return Err(ReportError::io("renaming into place", target, e));
    }
    Ok(WrittenReport {
        dir: target.to_path_buf(),
        files: written,
        stale_previous,
    })
}

/// Render and write a whole report folder atomically: `results.json`, the CSV files, each
/// figure as `<name>.svg` and `<name>.png`, then `report.html` with the figures inline.
///
/// Figures are rendered while the temporary folder is being filled; a figure that fails
/// (e.g. NaN data) aborts the write with an error naming it, and the previous folder stays as
/// it was.
pub fn write_report_folder(
    target: &Path,
    bundle: &ReportBundle,
) -> Result<WrittenReport, ReportError> {
    // Check all names before touching the disk.
    let mut names = std::collections::HashSet::new();
    let mut claim = |n: String| -> Result<(), ReportError> {
        check_file_name(&n)?;
        if names.insert(n.clone()) {
            Ok(())
        } else {
            Err(ReportError::DuplicateName(n))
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

    write_with(
        target,
        Box::new(|emit| {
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
        }),
    )
}
