//! Why a stage of a study could not be completed, with its [`ErrorKind`] (bad input or numerical):
//! [`AnalysisError`] for the analyses and the evaluations and surrogate fits both stages share,
//! [`AllocationError`] for the allocation, which keeps the allocator's [`AllocError`] whole so that
//! the kind is the one of the error that started it (a bad input met inside a verification round is
//! a bad input, not a solver failure); [`JobError`] for sizing and timing a job before it runs
//! (`crate::study::job`), with [`SurrogateSizeError`] for a surrogate design that cannot be built.

use crate::allocate::{AllocError, SpecError};
use crate::error_kind::ErrorKind;
use crate::interval::enclosure::EncloseError;
use crate::model::ModelError;
use crate::study::evaluation::evaluate::PointError;
use crate::study::spec::output::Output;
use crate::study::truth::record::EvalError;
use thiserror::Error;

/// Why a surrogate design cannot be built for a study's settings (bad input), found by counting its
/// points (`crate::study::fitting::design_point_count`).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SurrogateSizeError {
    /// The basis has more terms than the fits accept.
    #[error("a {basis} basis of order {order} in {parameters} parameters has {terms} terms: at most {max} (lower the order, or use basis = \"total-degree\" with fit = \"least-squares\")")]
    TooManyTerms {
        /// Basis kind (`"tensor"` or `"total-degree"`).
        basis: &'static str,
        /// Polynomial order asked for.
        order: usize,
        /// Number of uncertain (or toleranced) parameters.
        parameters: usize,
        /// Number of basis terms.
        terms: u128,
        /// Most terms the fits accept.
        max: usize,
    },
    /// Collocation asked for with a basis it cannot use.
    #[error("{}", COLLOCATION_NEEDS_TENSOR)]
    CollocationNeedsTensor,
}

/// Why a job could not be sized or timed before it runs (`crate::study::job`).
#[derive(Debug, Error)]
pub enum JobError {
    /// The model cannot be built at a speed (bad input; validation already refuses such a study).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The surrogate design of a stage cannot be built (bad input).
    #[error(transparent)]
    SurrogateSize(#[from] SurrogateSizeError),
    /// The nominal point failed when it was timed.
    #[error("the nominal point failed: {0}")]
    Nominal(#[source] EvalError),
    /// A command model, which is never started before the run.
    #[error("a command model is not started before the run")]
    CommandModel,
}

impl JobError {
    /// The class of the failure: the study's settings are wrong (bad input), or its nominal point
    /// failed (numerical).
    pub fn kind(&self) -> ErrorKind {
        match self {
            JobError::Model(_) | JobError::SurrogateSize(_) => ErrorKind::BadInput,
            JobError::Nominal(_) | JobError::CommandModel => ErrorKind::Numerical,
        }
    }
}

/// Why an analysis could not be completed.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// A true-model evaluation failed at a named point.
    #[error(transparent)]
    Point(#[from] PointError),
    /// The interval engine rejected a box, design or fit.
    #[error("surrogate: {0}")]
    Interval(#[from] crate::interval::IntervalError),
    /// An output (a constraint's, or an analysed metric) the model does not define at a point (bad
    /// input).
    #[error("output {output} is not defined for this model at {at}")]
    OutputUndefined {
        /// The output asked for.
        output: Output,
        /// The point, in words.
        at: String,
    },
    /// An envelope channel missing from a point's record (bad input).
    #[error("channel {channel} missing at {at}")]
    ChannelMissing {
        /// The channel's name.
        channel: &'static str,
        /// The point, in words.
        at: String,
    },
    /// Collocation asked for with a basis it cannot use (bad input).
    #[error("{}", COLLOCATION_NEEDS_TENSOR)]
    CollocationNeedsTensor,
    /// The analyses asked of a study that has no `[analyses]` (no `[[uncertain]]` parameters).
    #[error("the study has no [analyses] ([[uncertain]] parameters) to run")]
    NoAnalyses,
}

impl AnalysisError {
    /// The class of the failure (bad input or numerical), which decides the exit code.
    pub fn kind(&self) -> ErrorKind {
        match self {
            AnalysisError::OutputUndefined { .. }
            | AnalysisError::ChannelMissing { .. }
            | AnalysisError::CollocationNeedsTensor
            | AnalysisError::NoAnalyses => ErrorKind::BadInput,
            AnalysisError::Point(_) | AnalysisError::Interval(_) => ErrorKind::Numerical,
        }
    }
}

pub(crate) const COLLOCATION_NEEDS_TENSOR: &str =
    "collocation (eq 18) needs the tensor basis; use fit = \"least-squares\" with total-degree";

impl From<EncloseError<AnalysisError>> for AnalysisError {
    fn from(e: EncloseError<AnalysisError>) -> Self {
        match e {
            EncloseError::Model(e) => e,
            EncloseError::Interval(e) => e.into(),
        }
    }
}

/// Why the allocation could not be completed.
#[derive(Debug, Error)]
pub enum AllocationError {
    /// A true-model evaluation or a surrogate fit failed outside the allocator.
    #[error(transparent)]
    Stage(#[from] AnalysisError),
    /// The allocator stopped `during` one of its solves (the first solve with its verification, a
    /// local refit step, a Pareto sweep): bad settings, a solver error, or a verification round whose
    /// own error is the allocator's source.
    #[error("{during}: {source}")]
    Allocator {
        /// Which solve: the first solve, a local refit step, a Pareto sweep, ...
        during: &'static str,
        /// The allocator's own error.
        #[source]
        source: AllocError,
    },
    /// The trust-region problem of a local refit step is not a valid problem.
    #[error("local refit: {0}")]
    TrustProblem(#[source] SpecError),
}

impl From<crate::interval::IntervalError> for AllocationError {
    fn from(e: crate::interval::IntervalError) -> Self {
        AllocationError::Stage(e.into())
    }
}

impl AllocationError {
    /// The kind of the error that started it: an [`AnalysisError`] anywhere in the allocator's
    /// chain of sources (a verifier's or bound model's error) gives its own kind; anything else the
    /// allocator raises is numerical.
    pub fn kind(&self) -> ErrorKind {
        match self {
            AllocationError::Stage(e) => e.kind(),
            AllocationError::Allocator { source, .. } => origin_kind(source),
            AllocationError::TrustProblem(_) => ErrorKind::Numerical,
        }
    }
}

/// The kind of the first [`AnalysisError`] in `e`'s chain of sources, else numerical.
fn origin_kind(e: &AllocError) -> ErrorKind {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = std::error::Error::source(e);
    while let Some(c) = cause {
        if let Some(a) = c.downcast_ref::<AnalysisError>() {
            return a.kind();
        }
        cause = c.source();
    }
    ErrorKind::Numerical
}

#[cfg(test)]
mod tests {
    use super::*;

    fn output_undefined() -> AnalysisError {
        AnalysisError::OutputUndefined {
            output: Output::NaturalFrequency(1),
            at: "[0.0]".into(),
        }
    }

    #[test]
    fn a_bad_input_inside_a_verification_round_is_a_bad_input() {
        let e = AllocationError::Allocator {
            during: "allocation",
            source: AllocError::Verifier {
                round: 2,
                source: Box::new(output_undefined()),
            },
        };
        assert_eq!(e.kind(), ErrorKind::BadInput);
        assert_eq!(e.kind().exit_code(), 2);
        assert!(e
            .to_string()
            .starts_with("allocation: verifier failed in round 2: output f1_hz is not defined"));
    }

    #[test]
    fn a_failing_simulation_inside_a_verification_round_is_numerical() {
        let point = PointError {
            index: 0,
            point: vec![("backlash".into(), 1e-5)],
            speed_rpm: 1000.0,
            message: "integrator diverged".into(),
        };
        let e = AllocationError::Allocator {
            during: "allocation",
            source: AllocError::Verifier {
                round: 1,
                source: Box::new(AnalysisError::Point(point)),
            },
        };
        assert_eq!(e.kind(), ErrorKind::Numerical);
    }

    #[test]
    fn an_allocator_error_without_a_stage_cause_is_numerical() {
        let e = AllocationError::Allocator {
            during: "Pareto front",
            source: AllocError::ConstraintCount {
                expected: 2,
                got: 1,
            },
        };
        assert_eq!(e.kind(), ErrorKind::Numerical);
        let stage = AllocationError::from(output_undefined());
        assert_eq!(stage.kind(), ErrorKind::BadInput);
    }
}
