//! results.json as types: what a run writes, one struct per object, each field named as its key and
//! in the order the keys are documented (the file itself lists keys alphabetically: it is written
//! through a `serde_json::Value`, whose map is sorted).
//!
//! The key set is a public contract (keys are added, never renamed or removed; the snapshot test
//! `tests/it/results_keys.rs` guards it) and [`SCHEMA_VERSION`] says which contract a file follows.
//! The structs borrow the run's results; the builders are in `report_build` (top level) and
//! `allocation_report` (`"allocation"`).

use super::paper::PaperRow;
use super::physical_clip::RangeClip;
use crate::allocate::{
    BoundSide, MethodComparison, MonotoneViolation, OneSidedShadowPrice, ParetoPoint,
    ToleranceResult, VerificationRound, VerifiedConstraint,
};
use crate::study::allocation::outcome::{
    ConservativeBound, ConstraintYield, GradeAlternative, GridSearch, Judgement, LocalRefit,
    ProbabilityEstimate, RefitCheck, Search, ToleranceSensitivity, TrueProbability, UniformDesign,
    VarianceShare,
};
use crate::study::analysis::{AnalysisResults, CampbellResults, SweepRow};
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::spec::output::Output;
use crate::study::spec::part_distribution::PartDistribution;
use crate::study::spec::validate::Study;
use serde::Serialize;

/// The version of the results.json contract; raised when a key's meaning changes (adding a key
/// does not raise it).
pub const SCHEMA_VERSION: u32 = 1;

/// The whole of results.json.
#[derive(Debug, Serialize)]
pub struct ResultsFile<'a> {
    pub schema_version: u32,
    pub geartol_version: &'static str,
    pub input_sha256: &'a str,
    pub reproduce: String,
    pub study: &'a Study,
    pub analyses: Option<&'a AnalysisResults>,
    pub allocation: Option<AllocationJson<'a>>,
    pub campbell: Option<&'a CampbellResults>,
    pub speed_sweep: &'a [SweepRow],
    pub paper_comparison: &'a [PaperRow],
    pub flags: Vec<String>,
    pub physical_range_clips: &'a [RangeClip],
}

/// results.json `"allocation"` (the required keys first).
#[derive(Debug, Serialize)]
pub struct AllocationJson<'a> {
    pub status: &'static str,
    /// The verified design's cost; null when no verified design was found.
    pub total_cost: Option<f64>,
    pub design_cost: f64,
    pub message: &'a str,
    pub binding_constraints: Vec<String>,
    pub tolerances: Vec<ToleranceJson<'a>>,
    pub constraints: Vec<ConstraintJson<'a>>,
    pub monte_carlo: &'a [TrueProbability],
    pub verification: VerificationJson<'a>,
    pub pareto: &'a [ParetoPoint],
    pub pareto_constraint: Option<&'a str>,
    pub pareto_monotone_violations: Option<&'a [MonotoneViolation]>,
    pub pareto_fronts: Vec<ParetoFrontJson<'a>>,
    pub method_comparison: Option<&'a MethodComparison>,
    pub grid_search: Option<&'a GridSearch>,
    pub tightest_uniform: &'a UniformDesign,
    pub solver: SolverJson<'a>,
    pub sensitivity: &'a [ToleranceSensitivity],
    pub surrogate_points_per_speed: usize,
    pub evaluations: Vec<BatchJson<'a>>,
    /// Per stage, the true-model evaluations it spent and what they bought (`allocation/spending.rs`).
    pub spending: &'a [crate::study::allocation::outcome::StageSpend],
    pub fit_warnings: &'a [String],
    pub conservative_bounds: &'a [ConservativeBound],
    pub local_refit: &'a LocalRefit,
    pub search: &'a Search,
    pub variance_shares: &'a [VarianceShare],
    pub alternatives: &'a [GradeAlternative],
    pub easiest_design: Option<&'a Judgement>,
    #[serde(rename = "yield")]
    pub yields: &'a [ConstraintYield],
    pub out_of_limit_ppm: Vec<OutOfLimitJson<'a>>,
    pub probability_verdicts: Vec<ProbabilityVerdictJson<'a>>,
    pub priority_ranking: Vec<PriorityJson>,
    pub gradient_check: Vec<GradientCheckJson<'a>>,
    /// The cost of each binding limit made stricter, by re-solving (`allocation/prices.rs`).
    pub stricter_limits: &'a [crate::study::allocation::StricterLimit],
    /// Each gear's ISO 1328 class of the verified design, as a drawing calls it up.
    pub gear_classes: Vec<crate::study::spec::gear_class::ChosenClass>,
    /// The design in drawing terms and the current drawing.
    pub drawing: DrawingJson<'a>,
    /// Every grade and process priced by its cheapest verified design.
    pub alternative_prices: &'a [crate::study::allocation::outcome::PricedChoice],
}

/// `allocation.tolerances[]`: the allocator's result, the declared part distribution and the
/// review's call-out and costs.
#[derive(Debug, Serialize)]
pub struct ToleranceJson<'a> {
    #[serde(flatten)]
    pub allocated: &'a ToleranceResult,
    pub distribution: &'a PartDistribution,
    pub callout: &'a str,
    pub variable_cost: f64,
    pub variable_cost_share: f64,
    pub marginal_cost_per_unit: Option<f64>,
    pub cost_formula: &'a str,
    pub no_effect: bool,
}

/// `allocation.constraints[]`.
#[derive(Debug, Serialize)]
pub struct ConstraintJson<'a> {
    pub name: &'a str,
    pub output: Option<Output>,
    pub unit: &'a str,
    pub speed_rpm: Option<f64>,
    pub speed_label: &'a str,
    pub bound: BoundSide,
    pub limit: f64,
    pub surrogate_limit: f64,
    pub surrogate_shift: f64,
    pub margin_paid: f64,
    pub surrogate_bound: f64,
    pub true_worst: Option<f64>,
    pub true_margin: Option<f64>,
    pub active: bool,
    pub shadow_price: Option<f64>,
    pub shadow_price_degenerate: bool,
    pub shadow_price_one_sided: Option<OneSidedShadowPrice>,
    pub tightening_cost_per_unit: Option<f64>,
    pub reason: Option<&'a str>,
    pub probability_target: Option<f64>,
    pub probability_surrogate: Option<ProbabilityEstimate>,
    pub probability_true: Option<&'a TrueProbability>,
}

/// `allocation.verification`.
#[derive(Debug, Serialize)]
pub struct VerificationJson<'a> {
    pub samples: usize,
    pub samples_per_round: usize,
    pub max_violation: Option<f64>,
    pub passed: bool,
    pub rounds: usize,
    pub reported_round: usize,
    pub converged: bool,
    pub message: &'a str,
    pub constraints: &'a [VerifiedConstraint],
    pub history: &'a [VerificationRound],
    pub refit_check: &'a [RefitCheck],
}

/// `allocation.pareto_fronts[]`: a surrogate-only front of one active constraint.
#[derive(Debug, Serialize)]
pub struct ParetoFrontJson<'a> {
    pub constraint: &'a str,
    pub points: &'a [ParetoPoint],
    pub verified: bool,
}

/// `allocation.solver`.
#[derive(Debug, Serialize)]
pub struct SolverJson<'a> {
    pub iterations: usize,
    pub bound_evaluations: usize,
    pub clarabel_solves: usize,
    pub clarabel_iterations: u64,
    pub clarabel_time_s: f64,
    pub wall_time_s: f64,
    pub nonsmooth_constraints: &'a [String],
}

/// `allocation.evaluations[]`: one labelled batch of true-model evaluations.
#[derive(Debug, Serialize)]
pub struct BatchJson<'a> {
    pub batch: &'a str,
    pub stats: &'a BatchStats,
}

/// `allocation.out_of_limit_ppm[]`.
#[derive(Debug, Serialize)]
pub struct OutOfLimitJson<'a> {
    pub constraint: &'a str,
    pub design: &'a str,
    pub ppm: f64,
    pub ppm_ci95: (f64, f64),
    pub true_samples: Option<usize>,
}

/// `allocation.probability_verdicts[]`.
#[derive(Debug, Serialize)]
pub struct ProbabilityVerdictJson<'a> {
    pub constraint: &'a str,
    pub target: f64,
    pub probability_true: f64,
    pub ci95: (f64, f64),
    pub parts: usize,
    pub verdict: &'static str,
    pub true_quantile: f64,
}

/// `allocation.priority_ranking[]`.
#[derive(Debug, Serialize)]
pub struct PriorityJson {
    pub rank: usize,
    pub parameter: String,
    pub total_effect: f64,
    pub on_constraint: String,
}

/// `allocation.gradient_check[]`.
#[derive(Debug, Serialize)]
pub struct GradientCheckJson<'a> {
    pub at: &'a str,
    pub step: f64,
    pub entries: usize,
    pub non_smooth: usize,
    pub worst_smooth: Option<WorstGradientJson<'a>>,
}

/// `allocation.gradient_check[].worst_smooth`.
#[derive(Debug, Serialize)]
pub struct WorstGradientJson<'a> {
    pub constraint: Option<&'a str>,
    pub parameter: Option<&'a str>,
    pub analytic: f64,
    pub finite_difference: f64,
    pub relative_error: f64,
}

/// `allocation.drawing`: the rounded call-outs, their cost and re-verification, and the current
/// drawing's cost, verdict and saving.
#[derive(Debug, Serialize)]
pub struct DrawingJson<'a> {
    pub callouts: &'a [crate::study::allocation::outcome::Callout],
    pub rounding_changed: bool,
    pub rounded_cost: Option<f64>,
    pub cost_of_rounding: Option<f64>,
    pub rounded_check: Option<&'a crate::study::allocation::outcome::DesignCheck>,
    /// The rounded design holds on the true model (its own check, or the allocated design's when
    /// rounding changed nothing).
    pub rounded_verified: bool,
    pub current: Option<&'a crate::study::allocation::outcome::CurrentDrawing>,
}
