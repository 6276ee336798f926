//! results.json as types: what a run writes, one struct per object, each field named as its key and
//! in the order the keys are documented (the file itself lists keys alphabetically: it is written
//! through a `serde_json::Value`, whose map is sorted).
//!
//! The key set is a public contract (keys are added, never renamed or removed; the snapshot test
//! `tests/it/results_keys.rs` guards it) and [`SCHEMA_VERSION`] says which contract a file follows.
//! The structs borrow the run's results; the builders are in `report_build` (top level) and
//! `allocation_report` (`"allocation"`).

use super::allocation_review::ConstraintReview;
use super::paper::PaperRow;
use super::physical_clip::RangeClip;
use crate::allocate::{
    MethodComparison, MonotoneViolation, OneSidedShadowPrice, ParetoPoint, ToleranceResult,
    VerificationRound, VerifiedConstraint,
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
    /// The results.json contract this file follows ([`SCHEMA_VERSION`]).
    pub schema_version: u32,
    /// The geartol version that wrote the file (the crate version).
    pub geartol_version: &'static str,
    /// SHA-256 of the study text (hex): which input produced these results.
    pub input_sha256: &'a str,
    /// The command that reproduces the report, and what to know about the input.
    pub reproduce: String,
    /// The validated study as run (model, parameters, analyses, allocation).
    pub study: &'a Study,
    /// Every analysis's results (`None` for an allocation-only study).
    pub analyses: Option<&'a AnalysisResults>,
    /// The allocation's results (`None` without an `[allocation]` table).
    pub allocation: Option<AllocationJson<'a>>,
    /// The Campbell diagram's speeds, harmonics and crossings (when the study asks for it).
    pub campbell: Option<&'a CampbellResults>,
    /// The speed sweep's rows: nominal value and bounds of each metric per speed (empty without a
    /// sweep).
    pub speed_sweep: &'a [SweepRow],
    /// Our numbers beside the paper's (Song et al. 2025), row by row, with why they differ (empty
    /// when the paper reports nothing comparable).
    pub paper_comparison: &'a [PaperRow],
    /// Every flag of the report (warnings and notes), as text.
    pub flags: Vec<String>,
    /// Every bound moved to the edge of its output's physical range, with the value before
    /// clipping.
    pub physical_range_clips: &'a [RangeClip],
}

/// results.json `"allocation"` (the required keys first).
#[derive(Debug, Serialize)]
pub struct AllocationJson<'a> {
    /// The allocation's status: `optimal`, `unverified`, `infeasible`, `numerical_failure`,
    /// `iteration_limit`, `verified_local` or `unresolved`.
    pub status: &'static str,
    /// The verified design's cost; null when no verified design was found.
    pub total_cost: Option<f64>,
    /// Cost of the reported design whatever the status (for an infeasible problem: the tightest
    /// design), in cost units.
    pub design_cost: f64,
    /// The allocator's detail (binding constraint values, solver status, ...).
    pub message: &'a str,
    /// The limits that decide the design: the active constraints, or the culprits (most violated
    /// first) when infeasible.
    pub binding_constraints: Vec<String>,
    /// Per tolerance, the allocated half-width and cost, its part distribution and the review's
    /// call-out.
    pub tolerances: Vec<ToleranceJson<'a>>,
    /// Per constraint, its limit, the surrogate bound, the true worst value and the shadow price.
    pub constraints: Vec<ConstraintJson<'a>>,
    /// The true-model Monte Carlo of every probability constraint, every verification round.
    pub monte_carlo: &'a [TrueProbability],
    /// The true-model verification of the reported design: samples, rounds, per-constraint record
    /// and history.
    pub verification: VerificationJson<'a>,
    /// The surrogate Pareto front of the study's `pareto` constraint (empty when not asked for).
    pub pareto: &'a [ParetoPoint],
    /// The constraint of that front (`None` when not asked for).
    pub pareto_constraint: Option<&'a str>,
    /// Pairs of front points where the cost does not fall as the limit loosens (`None` without a
    /// front).
    pub pareto_monotone_violations: Option<&'a [MonotoneViolation]>,
    /// The surrogate Pareto front of every other active limit, over ±5 % of its limit.
    pub pareto_fronts: Vec<ParetoFrontJson<'a>>,
    /// The SCP optimum beside Nelder–Mead on the surrogate (`None` when not asked for).
    pub method_comparison: Option<&'a MethodComparison>,
    /// The grid search over tolerance combinations on the surrogate (`None` when `grid_points` =
    /// 0).
    pub grid_search: Option<&'a GridSearch>,
    /// Every tolerance at its tightest choice: its cost and whether it holds on the surrogate.
    pub tightest_uniform: &'a UniformDesign,
    /// The solver's iteration and solve counts and times.
    pub solver: SolverJson<'a>,
    /// One-at-a-time sensitivity of each constraint's bound to each tolerance, about the optimum.
    pub sensitivity: &'a [ToleranceSensitivity],
    /// True-model points each speed's surrogates were fitted on.
    pub surrogate_points_per_speed: usize,
    /// Every labelled batch of true-model evaluations with its counts (cache hits, computed,
    /// failed).
    pub evaluations: Vec<BatchJson<'a>>,
    /// Per stage, the true-model evaluations it spent and what they bought (`allocation/spending.rs`).
    pub spending: &'a [crate::study::allocation::outcome::StageSpend],
    /// The surrogate fits' quality warnings, as text.
    pub fit_warnings: &'a [String],
    /// Outputs the surrogates cannot fit, whose bounds the allocator saw widened.
    pub conservative_bounds: &'a [ConservativeBound],
    /// The re-solve on surrogates refitted around the verified design.
    pub local_refit: &'a LocalRefit,
    /// The search from true-feasible designs (run only when the first solve found no verified
    /// design).
    pub search: &'a Search,
    /// Sobol main and total indices of each constrained output over the allocated box.
    pub variance_shares: &'a [VarianceShare],
    /// Every catalogue grade judged on the true model.
    pub alternatives: &'a [GradeAlternative],
    /// The easiest design judged on the true model, when no verified design was found.
    pub easiest_design: Option<&'a Judgement>,
    /// Yield, Cpk and reliability index of each constraint, at the allocated and the loosest
    /// design.
    #[serde(rename = "yield")]
    pub yields: &'a [ConstraintYield],
    /// The true-model out-of-limit rate of every yield row, in parts per million, with its 95 %
    /// interval.
    pub out_of_limit_ppm: Vec<OutOfLimitJson<'a>>,
    /// Each probability limit's true-model share against its target, with the verdict in words.
    pub probability_verdicts: Vec<ProbabilityVerdictJson<'a>>,
    /// The tolerances ordered by their largest total Sobol effect on an active constraint: which to
    /// control first.
    pub priority_ranking: Vec<PriorityJson>,
    /// The finite-difference check of the surrogate bounds' gradients, at the start and at the
    /// solution.
    pub gradient_check: Vec<GradientCheckJson<'a>>,
    /// The cost of each binding limit made stricter, by re-solving (`allocation/prices.rs`).
    pub stricter_limits: &'a [crate::study::allocation::StricterLimit],
    /// Each gear's ISO 1328 class of the verified design, as a drawing calls it up.
    pub gear_classes: Vec<crate::study::spec::gear_class::ChosenClass>,
    /// The design in drawing terms and the current drawing.
    pub drawing: DrawingJson<'a>,
    /// Every grade and process priced by its cheapest verified design.
    pub alternative_prices: &'a [crate::study::allocation::outcome::PricedChoice],
    /// The worst-case design beside a statistical one; null without probability limits.
    pub worst_case_companion: Option<WorstCaseCompanionJson<'a>>,
}

/// `allocation.tolerances[]`: the allocator's result, the declared part distribution and the
/// review's call-out and costs.
#[derive(Debug, Serialize)]
pub struct ToleranceJson<'a> {
    /// The allocator's result of the tolerance (its keys flattened into this object).
    #[serde(flatten)]
    pub allocated: &'a ToleranceResult,
    /// The tolerance's declared part distribution (uniform, or normal with its Cp and mean shift).
    pub distribution: &'a PartDistribution,
    /// The drawing call-out, e.g. `6.57 ± 0.1765 kg` or `CN (5 … 20 µm)`.
    pub callout: &'a str,
    /// Cost above the loosest choice (cost units).
    pub variable_cost: f64,
    /// `variable_cost / Σ variable_cost` (0 when nothing is variable).
    pub variable_cost_share: f64,
    /// `−dC/dt` at the design: cost saved per key unit of loosening (continuous tolerances).
    pub marginal_cost_per_unit: Option<f64>,
    /// The cost model as a formula with units, or the catalogue's prices.
    pub cost_formula: &'a str,
    /// No constraint's bound moves when this tolerance alone spans its range: it buys nothing.
    pub no_effect: bool,
}

/// `allocation.constraints[]`: the review's fields (name, unit, speed label, bound, limits, margins,
/// true worst, activity, tightening cost, probability target: defined once, in
/// [`ConstraintReview`]) and the allocator's and the study's.
#[derive(Debug, Serialize)]
pub struct ConstraintJson<'a> {
    /// The review's fields, written at this level (not nested).
    #[serde(flatten)]
    pub review: &'a ConstraintReview,
    /// The constrained output's key (`null` when the constraint is not in the study).
    pub output: Option<Output>,
    /// The shaft speed the constraint is evaluated at, in rpm (`null` for modal outputs).
    pub speed_rpm: Option<f64>,
    /// The limit's shadow price: cost per unit of the limit's key, from the surrogate problem's
    /// multiplier (`null` when the constraint is inactive or the price is undefined).
    pub shadow_price: Option<f64>,
    /// The multiplier is not unique: the shadow price is one valid dual, not `∂C*/∂L`, and the
    /// one-sided derivatives are in `shadow_price_one_sided`.
    pub shadow_price_degenerate: bool,
    /// One-sided derivatives of the optimal cost with respect to the limit (degenerate
    /// constraints only).
    pub shadow_price_one_sided: Option<OneSidedShadowPrice>,
    /// Why the shadow price is missing, in words (`null` when there is one).
    pub reason: Option<&'a str>,
    /// The probability of meeting the limit estimated on the surrogate (probability constraints).
    pub probability_surrogate: Option<ProbabilityEstimate>,
    /// The probability measured on true-model parts, with its confidence interval.
    pub probability_true: Option<&'a TrueProbability>,
}

/// `allocation.verification`.
#[derive(Debug, Serialize)]
pub struct VerificationJson<'a> {
    /// True-model samples over all rounds.
    pub samples: usize,
    /// True-model samples of the first round.
    pub samples_per_round: usize,
    /// Final `max_j σ_j (v_j − L_j)/scale_j` (≤ 0: every limit holds); `None` if no design was
    /// verified.
    pub max_violation: Option<f64>,
    /// Whether the reported design meets every limit on the true model.
    pub passed: bool,
    /// Verification rounds run.
    pub rounds: usize,
    /// The round whose design is reported (1-based; 0 if none held).
    pub reported_round: usize,
    /// Every active constraint of the reported design meets its limit within the tightness (no
    /// margin left unused).
    pub converged: bool,
    /// Why verification did not pass, if it did not.
    pub message: &'a str,
    /// Per-constraint record of the reported round: limits, surrogate and true values, margins.
    pub constraints: &'a [VerifiedConstraint],
    /// Every round's summary.
    pub history: &'a [VerificationRound],
    /// The second opinion: a surrogate refitted on the final samples and its bound per constraint.
    pub refit_check: &'a [RefitCheck],
}

/// `allocation.pareto_fronts[]`: a surrogate-only front of one active constraint.
#[derive(Debug, Serialize)]
pub struct ParetoFrontJson<'a> {
    /// The active constraint whose limit the front varies.
    pub constraint: &'a str,
    /// The front's points (cost against the limit), judged on the surrogate only.
    pub points: &'a [ParetoPoint],
    /// Whether the points were checked on the true model (always `false`: surrogate-only).
    pub verified: bool,
}

/// `allocation.solver`.
#[derive(Debug, Serialize)]
pub struct SolverJson<'a> {
    /// SCP iterations (summed over catalogue combinations).
    pub iterations: usize,
    /// Bound-model evaluations.
    pub bound_evaluations: usize,
    /// Clarabel (conic subproblem) solves.
    pub clarabel_solves: usize,
    /// Clarabel interior-point iterations.
    pub clarabel_iterations: u64,
    /// Time inside clarabel, in s (not deterministic).
    pub clarabel_time_s: f64,
    /// Wall time of the whole allocation, in s (not deterministic).
    pub wall_time_s: f64,
    /// Constraints whose bound is non-smooth, linearised by a bundle of gradients.
    pub nonsmooth_constraints: &'a [String],
}

/// `allocation.evaluations[]`: one labelled batch of true-model evaluations.
#[derive(Debug, Serialize)]
pub struct BatchJson<'a> {
    /// The batch's label (which step of the allocation evaluated it).
    pub batch: &'a str,
    /// How the batch was answered: points, cache hits, computed, duplicates, failures.
    pub stats: &'a BatchStats,
}

/// `allocation.out_of_limit_ppm[]`.
#[derive(Debug, Serialize)]
pub struct OutOfLimitJson<'a> {
    /// The constraint's name.
    pub constraint: &'a str,
    /// `"allocated"` or `"loosest"`.
    pub design: &'a str,
    /// Expected out-of-limit rate on the true model, in parts per million.
    pub ppm: f64,
    /// Its 95 % interval, in ppm.
    pub ppm_ci95: (f64, f64),
    /// True-model samples behind the rate.
    pub true_samples: Option<usize>,
}

/// `allocation.probability_verdicts[]`.
#[derive(Debug, Serialize)]
pub struct ProbabilityVerdictJson<'a> {
    /// The constraint's name.
    pub constraint: &'a str,
    /// The target probability of meeting the limit (0–1).
    pub target: f64,
    /// The share of the true-model parts meeting the limit (0–1).
    pub probability_true: f64,
    /// Wilson 95 % interval of `probability_true`.
    pub ci95: (f64, f64),
    /// True-model parts evaluated.
    pub parts: usize,
    /// `"meets the target"`, `"consistent with the target"` or `"below the target"` (from the
    /// interval).
    pub verdict: &'static str,
    /// The target level's quantile of the output over the parts on the true model, in the output's
    /// unit.
    pub true_quantile: f64,
}

/// `allocation.priority_ranking[]`.
#[derive(Debug, Serialize)]
pub struct PriorityJson {
    /// Place in the ranking (1 = control first).
    pub rank: usize,
    /// The tolerance's parameter key.
    pub parameter: String,
    /// Its largest total Sobol index (0–1) over the active constraints (every constraint when none
    /// is active).
    pub total_effect: f64,
    /// The constraint on which that effect is largest.
    pub on_constraint: String,
}

/// `allocation.gradient_check[]`.
#[derive(Debug, Serialize)]
pub struct GradientCheckJson<'a> {
    /// Where the gradients were checked: `"start"` (every tolerance at t_max) or `"solution"`.
    pub at: &'a str,
    /// Relative finite-difference step `h_i / t_i`.
    pub step: f64,
    /// Gradient entries compared.
    pub entries: usize,
    /// Entries where the gradient jumps across the difference interval (kinks of the bound).
    pub non_smooth: usize,
    /// The worst entry where the bound is smooth (`None` when none was checked).
    pub worst_smooth: Option<WorstGradientJson<'a>>,
}

/// `allocation.gradient_check[].worst_smooth`.
#[derive(Debug, Serialize)]
pub struct WorstGradientJson<'a> {
    /// The constraint of the worst entry.
    pub constraint: Option<&'a str>,
    /// The tolerance's parameter key of the worst entry.
    pub parameter: Option<&'a str>,
    /// The bound's derivative from the surrogate (mean of the two sides), in output unit per key
    /// unit.
    pub analytic: f64,
    /// The central-difference derivative, in the same unit.
    pub finite_difference: f64,
    /// Relative error `e_ji` of the two (`allocate::gradient_check` module docs): 0 when they agree
    /// up to the difference's round-off.
    pub relative_error: f64,
}

/// `allocation.drawing`: the rounded call-outs, their cost and re-verification, and the current
/// drawing's cost, verdict and saving.
#[derive(Debug, Serialize)]
pub struct DrawingJson<'a> {
    /// Per tolerance, the allocated half-width rounded to the drawing precision, and its call-out.
    pub callouts: &'a [crate::study::allocation::outcome::Callout],
    /// Whether rounding moved any half-width.
    pub rounding_changed: bool,
    /// Cost of the rounded design (cost units); `None` without a verified design.
    pub rounded_cost: Option<f64>,
    /// Rounded cost − allocated cost, in cost units (≥ 0).
    pub cost_of_rounding: Option<f64>,
    /// The rounded design checked on the true model (`None` when rounding changed nothing or no
    /// design was verified).
    pub rounded_check: Option<&'a crate::study::allocation::outcome::DesignCheck>,
    /// The rounded design holds on the true model (its own check, or the allocated design's when
    /// rounding changed nothing).
    pub rounded_verified: bool,
    /// The current drawing priced and judged on the true model (`None` unless a tolerance has
    /// `current`).
    pub current: Option<&'a crate::study::allocation::outcome::CurrentDrawing>,
}

/// `allocation.worst_case_companion`: the worst-case design of a statistical study beside the
/// statistical one (`crate::study::allocation::worst_case_companion`).
#[derive(Debug, Serialize)]
pub struct WorstCaseCompanionJson<'a> {
    /// Its full sample set holds every limit on the true model.
    pub verified: bool,
    /// Its design cost (cost units).
    pub design_cost: f64,
    /// The statistical design's cost (cost units); null without a verified statistical design.
    pub statistical_cost: Option<f64>,
    /// `(worst-case − statistical)/worst-case cost` (dimensionless); null unless both verified.
    pub saving_share: Option<f64>,
    /// Its tolerances (key units).
    pub tolerances: &'a [ToleranceResult],
    /// Its half-widths rounded to the tighter side (re-verified: `rounded_check`).
    pub callouts: &'a [crate::study::allocation::outcome::Callout],
    /// The rounded call-outs' design checked on the true model against the worst-case limits
    /// (null without a verified companion or when rounding moved no half-width).
    pub rounded_check: Option<&'a crate::study::allocation::outcome::DesignCheck>,
    /// The rounded call-outs hold on the true model (their own check, or the companion's
    /// verification when rounding moved no half-width).
    pub rounded_verified: bool,
    /// Per limit, its staged verification's final record (output units).
    pub constraints: &'a [VerifiedConstraint],
    /// Verification rounds run.
    pub verification_rounds: usize,
    /// True-model samples of the reported round's full set.
    pub verification_samples: usize,
    /// True-model evaluations computed for the companion (cache hits not counted).
    pub evaluations_computed: usize,
    /// Why the verification did not pass, if it did not.
    pub message: &'a str,
}
