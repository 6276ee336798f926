//! The study runner: analyses → results → report folder, written atomically.

use super::analysis::{run_analyses, AnalysisError, Progress};
use super::cache::Cache;
use super::paper;
use super::report_build;
use super::validate::Study;
use crate::report::{write_report_folder, ReportError, WrittenReport};
use thiserror::Error;

/// Why a run failed (the previous report folder, if any, is left as it was).
#[derive(Debug, Error)]
pub enum RunError {
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    #[error("writing the report failed (previous report left intact): {0}")]
    Report(#[from] ReportError),
}

/// What a run produced.
#[derive(Debug)]
pub struct RunSummary {
    pub written: WrittenReport,
    pub results: super::analysis::AnalysisResults,
    pub flags: usize,
}

/// Runs the analyses of `study` and writes its report folder.
pub fn run_study(
    study: &Study,
    cache: Option<&Cache>,
    progress: Progress,
) -> Result<RunSummary, RunError> {
    let results = run_analyses(study, cache, progress)?;
    let rows = paper::compare(study, &results);
    let bundle = report_build::bundle(study, &results, &rows, serde_json::Value::Null);
    let flags = report_build::flags(&results).len();
    let written = write_report_folder(&study.output_dir, &bundle)?;
    Ok(RunSummary {
        written,
        results,
        flags,
    })
}
