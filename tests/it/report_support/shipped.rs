//! Every shipped study (`studies/*.toml`) but the slow ones of [`NOT_SCANNED`] run once per test
//! process, in process as `geartol run`
//! runs it (`run_study`: analyses, allocation, report folder), all in one fresh folder sharing one
//! evaluation cache: [`shipped_reports`] hands the same reports to every test that reads them
//! ([`report_shipped`](crate::report_shipped)).

use geartol::interval::NoProgress;
use geartol::report::Figure;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::presentation::{paper, report_build};
use geartol::study::run::run_study;
use geartol::study::Study;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// One shipped study's report as written, with the figures' data it was drawn from.
pub struct ShippedReport {
    /// The study file's stem (`default`, `run-up`, …).
    pub file: String,
    /// The study as loaded (its report folder moved into the test's folder).
    pub study: Study,
    /// The report folder's text files (`.html`, `.csv`, `.svg`, `.json`): (file name, contents).
    pub files: Vec<(String, String)>,
    /// `results.json`.
    pub results: Value,
    /// The figures of the report, with their data.
    pub figures: Vec<Figure>,
}

/// The studies' folder of the repository.
fn studies_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("studies")
}

/// Shipped studies not run by the scan, each with the reason: they are too slow for the test
/// suite's time (their allocations are tested in their own modules; their reports are not scanned).
pub const NOT_SCANNED: [(&str, &str); 4] = [
    (
        "ten-tolerances.toml",
        "ten tolerances: the surrogate design alone is 4004 true-model evaluations",
    ),
    (
        "search-dte-3000-4500.toml",
        "the true-feasible search (tests/it/allocation_search.rs runs it)",
    ),
    (
        "search-dte-three-speeds.toml",
        "the true-feasible search (tests/it/allocation_search.rs runs it)",
    ),
    (
        "search-infeasible.toml",
        "the true-feasible search (tests/it/allocation_search.rs and cli_unresolved.rs run it)",
    ),
];

/// Every `.toml` of `studies/`, sorted by file name.
pub fn shipped_study_files() -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(studies_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    paths
}

/// Is this study file in [`NOT_SCANNED`]?
pub fn not_scanned(path: &Path) -> bool {
    let name = path.file_name().unwrap().to_string_lossy();
    NOT_SCANNED.iter().any(|(n, _)| *n == name)
}

/// Every study of `studies/` but [`NOT_SCANNED`], by file name, run on the first call (later
/// calls, from any test thread, wait for it and share it).
pub fn shipped_reports() -> &'static [ShippedReport] {
    static R: OnceLock<Vec<ShippedReport>> = OnceLock::new();
    R.get_or_init(|| {
        let root = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("report-shipped-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let cache = Cache::new(root.join("cache"));
        let out = shipped_study_files()
            .iter()
            .filter(|p| !not_scanned(p))
            .map(|p| run_one(p, &root, &cache))
            .collect();
        let _ = std::fs::remove_dir_all(&root);
        out
    })
}

/// Runs one study file into `root/reports/<name>` and reads what it wrote.
fn run_one(path: &Path, root: &Path, cache: &Cache) -> ShippedReport {
    let file = path.file_stem().unwrap().to_string_lossy().into_owned();
    let mut study = Study::load(path).unwrap_or_else(|e| panic!("{file}: {e}"));
    study.output_dir = root.join("reports").join(&file);
    let evaluator = Evaluator::new(Some(cache), &NoProgress);
    let summary = run_study(&study, &evaluator).unwrap_or_else(|e| panic!("{file}: {e}"));
    let rows = study
        .analysis_view()
        .zip(summary.analyses.as_ref())
        .map(|(view, r)| paper::compare(view, r))
        .unwrap_or_default();
    let bundle = report_build::bundle(
        &study,
        summary.analyses.as_ref(),
        &rows,
        summary.allocation.as_ref(),
    );
    let mut files: Vec<(String, String)> = std::fs::read_dir(&study.output_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension()
                .is_some_and(|x| ["html", "csv", "svg", "json"].contains(&&*x.to_string_lossy()))
        })
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    files.sort();
    let results = files
        .iter()
        .find(|(n, _)| n == "results.json")
        .map(|(_, t)| serde_json::from_str(t).unwrap())
        .unwrap_or_else(|| panic!("{file}: no results.json"));
    ShippedReport {
        file,
        study,
        files,
        results,
        figures: bundle.figures,
    }
}
