//! The study runner: analyses → results → report folder, written atomically.

use crate::error_kind::ErrorKind;
use crate::report::{check_output_target, write_report_folder, ReportError, WrittenReport};
use crate::study::allocation::{run_allocation, AllocationOutcome};
use crate::study::analysis::run_analyses;
use crate::study::error::{AllocationError, AnalysisError, JobError};
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::presentation::allocation_report;
use crate::study::presentation::paper;
use crate::study::presentation::report_build;
use crate::study::spec::validate::Study;
use thiserror::Error;

/// Why a run failed (the previous report folder, if any, is left as it was).
#[derive(Debug, Error)]
pub enum RunError {
    /// An analysis could not be completed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The allocation could not be completed.
    #[error(transparent)]
    Allocation(#[from] AllocationError),
    /// The job could not be sized or timed before the run (`crate::study::job`).
    #[error(transparent)]
    Job(#[from] JobError),
    /// The report folder could not be written.
    #[error("writing the report failed (previous report left intact): {0}")]
    Report(#[from] ReportError),
}

impl RunError {
    /// The class of the failure (bad input, infeasible or numerical), which decides the exit code.
    pub fn kind(&self) -> ErrorKind {
        match self {
            RunError::Analysis(e) => e.kind(),
            RunError::Allocation(e) => e.kind(),
            RunError::Job(e) => e.kind(),
            // The report folder cannot be written (a file in the way, no permission) or may not be
            // replaced: the output path the study names is wrong, like a bad input. Other report
            // errors are internal.
            RunError::Report(
                ReportError::Io { .. }
                | ReportError::ForeignFolder { .. }
                | ReportError::InvalidName(_),
            ) => ErrorKind::BadInput,
            RunError::Report(_) => ErrorKind::Numerical,
        }
    }
}

/// What a run produced.
#[derive(Debug)]
pub struct RunSummary {
    /// What was written to the report folder.
    pub written: WrittenReport,
    /// The analyses' results (`None` without `[analyses]`).
    pub analyses: Option<crate::study::analysis::AnalysisResults>,
    /// The allocation's outcome (`None` without `[allocation]`).
    pub allocation: Option<AllocationOutcome>,
    /// Number of flags (warnings and notes) in the report.
    pub flags: usize,
}

impl RunSummary {
    /// Whether the study asked for an allocation and it produced no verified design.
    pub fn allocation_failed(&self) -> bool {
        self.allocation
            .as_ref()
            .is_some_and(|o| !allocation_report::feasible(o))
    }
}

/// Runs the analyses and the allocation of `study` and writes its report folder.
///
/// An infeasible or unverified allocation still writes a complete report that says so; the caller
/// maps it to exit code 3. An `output_dir` that is not a replaceable geartol report
/// ([`check_output_target`]) is refused before anything is computed.
pub fn run_study(study: &Study, evaluator: &Evaluator) -> Result<RunSummary, RunError> {
    check_output_target(&study.output_dir)?;
    let analyses = if study.analyses.is_none() {
        None
    } else {
        Some(run_analyses(study, evaluator)?)
    };
    let allocation = match &study.allocation {
        Some(a) => Some(run_allocation(study, a, evaluator)?),
        None => None,
    };
    let rows = study
        .analysis_view()
        .zip(analyses.as_ref())
        .map(|(view, r)| paper::compare(view, r))
        .unwrap_or_default();
    let bundle = report_build::bundle(study, analyses.as_ref(), &rows, allocation.as_ref());
    let flags = bundle.report.as_ref().map_or(0, |r| r.flags.len());
    let written = write_report_folder(&study.output_dir, &bundle)?;
    Ok(RunSummary {
        written,
        analyses,
        allocation,
        flags,
    })
}
