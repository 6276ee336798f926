//! Everything the allocation stage produces, as values: [`AllocationOutcome`] and the records it is
//! made of (verification samples, cross-checks, diagnostics, probabilities, yields, judged grades,
//! the local refit). A leaf: it imports no other file of the stage, so every step can build its part
//! of the outcome and the presentation can read it without knowing how it was made.

use crate::allocate::{
    BoundSide, GradientCheck, MethodComparison, ParetoFront, Verification, VerifiedAllocation,
};
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::spec::output::Output;
use serde::Serialize;

/// Everything an allocation run produces.
#[derive(Debug, Serialize)]
pub struct AllocationOutcome {
    /// The allocator's design with its true-model verification (results.json
    /// `allocation.tolerances`, `constraints`, `verification`).
    pub verified: VerifiedAllocation,
    /// The surrogate Pareto front of the study's `pareto` constraint (cost against the limit), when
    /// asked for.
    pub pareto: Option<ParetoFront>,
    /// The allocator's optimum compared with other optimisers on the surrogate, when asked for.
    pub comparison: Option<MethodComparison>,
    /// The grid search over tolerance combinations, when `grid_points` > 0.
    pub grid: Option<GridSearch>,
    /// The tightest uniform design: every tolerance at its tightest choice, priced and judged on
    /// the surrogate.
    pub tightest_uniform: UniformDesign,
    /// A surrogate refitted on the final verification samples, with its bound per constraint (a
    /// second opinion).
    pub refit: Vec<RefitCheck>,
    /// Every true-model verification sample of every round.
    pub samples: Vec<VerificationSample>,
    /// Each labelled batch of true-model evaluations with its counts (cache hits, computed,
    /// failed).
    pub evaluations: Vec<(String, BatchStats)>,
    /// Per stage, the evaluations it spent and what they bought ([`super::spending`]).
    pub spending: Vec<StageSpend>,
    /// The surrogate fits' quality warnings, as text.
    pub fit_warnings: Vec<String>,
    /// The re-solve on surrogates refitted around the verified design.
    pub local_refit: LocalRefit,
    /// The cost of each binding limit made 1 % stricter, by re-solving (`prices.rs`).
    pub stricter_limits: Vec<StricterLimit>,
    /// The search from true-feasible designs when the first solve found no verified design.
    pub search: Search,
    /// Outputs the surrogates cannot fit, whose bounds the allocator sees widened.
    pub conservative_bounds: Vec<ConservativeBound>,
    /// True-model points each speed's surrogates were fitted on.
    pub surrogate_points_per_speed: usize,
    /// Per speed, the surrogate's outputs (the order of `VerificationSample` values).
    pub speed_outputs: Vec<(f64, Vec<Output>)>,
    /// One-at-a-time sensitivity of the constraint bounds to the tolerances, about the optimum.
    pub sensitivity: Vec<ToleranceSensitivity>,
    /// Sobol indices of each constrained output over the allocated box.
    pub variance_shares: Vec<VarianceShare>,
    /// Surrogate Pareto fronts of every active limit (over ±5 % of the limit) other than the study's.
    pub active_fronts: Vec<ParetoFront>,
    /// When no verified design was found: the easiest design (every tolerance at t_min, catalogues
    /// at their reported grade) judged on the true model — the true-model side of "infeasible".
    pub easiest_design: Option<Judgement>,
    /// Finite-difference checks of the surrogate bounds' gradients, at the start (every continuous
    /// tolerance at t_max) and at the reported design.
    pub gradient_checks: Vec<(String, GradientCheck)>,
    /// Yield, Cpk and reliability index of every constraint with uniform parts, at the reported
    /// design (with the true-model yield at its verification samples) and at the loosest design.
    pub yields: Vec<ConstraintYield>,
    /// Every catalogue grade judged on the true model (see [`super::alternatives`]).
    pub alternatives: Vec<GradeAlternative>,
    /// The Monte Carlo on the true model of every probability constraint, every round.
    pub monte_carlo: Vec<TrueProbability>,
    /// Per constraint (problem order), the surrogate's probability of meeting the limit at the
    /// reported design with the declared distributions (`None` for a worst-case constraint).
    pub surrogate_probabilities: Vec<Option<ProbabilityEstimate>>,
    /// Per constraint (problem order), its output over the parts of the reported design (the
    /// report's histograms; not in results.json).
    #[serde(skip)]
    pub output_samples: Vec<OutputSample>,
    /// The design in drawing terms (rounded call-outs re-verified) and the current drawing.
    pub drawing: DrawingOutcome,
    /// Every catalogue grade and process priced by its cheapest design verified on the true model.
    pub alternative_prices: Vec<PricedChoice>,
    /// The worst-case design beside a statistical one (`None` without probability limits or with
    /// `worst_case_companion = false`).
    pub worst_case_companion: Option<WorstCaseCompanion>,
}

/// One true-model verification sample.
#[derive(Debug, Clone, Serialize)]
pub struct VerificationSample {
    /// The verification round the sample belongs to (1 = the first).
    pub round: usize,
    /// Operating speed of the sample, in rpm.
    pub speed_rpm: f64,
    /// Values of the toleranced parameters, one per tolerance, in each key's unit.
    pub point: Vec<f64>,
    /// Values of the speed's outputs (surrogate output order).
    pub true_values: Vec<f64>,
    /// The surrogate's values of the speed's outputs at the same point (same order as
    /// `true_values`).
    pub surrogate_values: Vec<f64>,
    /// A Monte Carlo part drawn from the declared distributions (probability constraints), not a
    /// vertex or Sobol point of the box.
    pub monte_carlo_part: bool,
}

/// A conservative bound: an output the surrogate of one speed and cell cannot fit, whose scan bound
/// the allocator sees moved by `widened_by` towards the unsafe side (above an upper limit's bound,
/// below a lower one's).
#[derive(Debug, Clone, Serialize)]
pub struct ConservativeBound {
    /// Operating speed of the surrogate, in rpm.
    pub speed_rpm: f64,
    /// The cell's catalogue grades (empty without catalogues).
    pub grades: String,
    /// The output's name.
    pub output: String,
    /// Estimated error / the output's range over the cell.
    pub relative_error: f64,
    /// Estimated error (output unit).
    pub estimated_error: f64,
    /// `fallback_factor` ([`super::settings`]) × the estimated error (output unit).
    pub widened_by: f64,
}

/// A surrogate refitted on the final verification samples, and its bound per constraint.
#[derive(Debug, Clone, Serialize)]
pub struct RefitCheck {
    /// The constraint's name.
    pub constraint: String,
    /// The refitted surrogate's bound of the constraint's output over the final box, in the
    /// output's unit.
    pub refit_bound: f64,
    /// The constraint's limit, in the output's unit.
    pub limit: f64,
    /// σ(limit − refit bound): ≥ 0 when the refitted surrogate also meets the limit.
    pub margin: f64,
}

/// Result of a grid search over tolerance combinations, judged on the surrogate.
#[derive(Debug, Clone, Serialize)]
pub struct GridSearch {
    /// Options per tolerance (`grid_points`).
    pub points_per_parameter: u32,
    /// Combinations in the grid (saturating at `usize::MAX`).
    pub combinations: usize,
    /// Combinations judged: all of them, or `grid_budget` of them when the grid is larger.
    pub evaluated: usize,
    /// Whether the judged combinations are a quasi-random sample of the grid, not all of it.
    pub sampled: bool,
    /// Feasible combinations among those judged.
    pub feasible: usize,
    /// Cost of the cheapest feasible combination (cost units); `None` when none is feasible.
    pub best_cost: Option<f64>,
    /// Half-widths of that combination, per tolerance in each key's unit.
    pub best_half_widths: Option<Vec<f64>>,
}

/// The tightest uniform design: every tolerance at t_min (every catalogue at its most expensive grade,
/// a tolerance with processes at the smallest t_min of its processes).
#[derive(Debug, Clone, Serialize)]
pub struct UniformDesign {
    /// Total cost of the design (cost units).
    pub cost: f64,
    /// Half-width of each tolerance, in its key's unit.
    pub half_widths: Vec<f64>,
    /// Whether every limit holds on the surrogate bounds at this design.
    pub feasible_on_surrogate: bool,
}

/// How one constraint's bound moves when one tolerance alone spans its range (others at the optimum).
#[derive(Debug, Clone, Serialize)]
pub struct ToleranceSensitivity {
    /// The constraint's name.
    pub constraint: String,
    /// The tolerance's parameter key.
    pub parameter: String,
    /// Bound at the optimum, and with this tolerance at its tightest and loosest choice.
    pub at_optimum: f64,
    /// Bound with this tolerance at its smallest half-width (t_min, or the narrowest grade), in
    /// the output's unit.
    pub at_tightest: f64,
    /// Bound with this tolerance at its largest half-width (t_max, or the widest grade), in the
    /// output's unit.
    pub at_loosest: f64,
}

/// One constraint's output over parts drawn from the declared distributions at the reported design.
#[derive(Debug, Clone)]
pub struct OutputSample {
    /// The surrogate at the allocator's parts (probability constraints) or at 4096 yield parts.
    pub surrogate: Vec<f64>,
    /// The true model at the Monte Carlo parts of the reported round, or — every distribution
    /// uniform — at its Sobol verification points; empty otherwise.
    pub truth: Vec<f64>,
}

/// Sobol indices (uniform parts) of one constraint's output over the allocated box, per tolerance.
#[derive(Debug, Clone, Serialize)]
pub struct VarianceShare {
    /// The constraint's name.
    pub constraint: String,
    /// First-order (main-effect) Sobol index of each tolerance, in tolerance order (shares of the
    /// variance, 0–1).
    pub main: Vec<f64>,
    /// Total-effect Sobol index of each tolerance, in tolerance order (0–1).
    pub total: Vec<f64>,
}

/// A probability `p` of meeting a limit estimated from `n` samples, with its uncertainty.
#[derive(Debug, Clone, Serialize)]
pub struct ProbabilityEstimate {
    /// The estimated probability `p` (0–1).
    pub value: f64,
    /// `√(p(1 − p)/n)` (surrogate, quasi-random: an upper bound) — `None` on the true model.
    pub standard_error: Option<f64>,
    /// Wilson 95 % interval (true model) — `None` on the surrogate.
    pub ci95: Option<(f64, f64)>,
    /// Number of samples `n` behind the estimate.
    pub samples: usize,
}

/// One probability constraint's Monte Carlo on the true model at one design.
#[derive(Debug, Clone, Serialize)]
pub struct TrueProbability {
    /// The constraint's name.
    pub constraint: String,
    /// The verification round of the design (1 = the first).
    pub round: usize,
    /// The share of the parts meeting the limit on the true model, with its Wilson interval.
    pub probability: ProbabilityEstimate,
    /// The level's quantile of the output over the parts, on the true model and on the surrogate
    /// (same parts, same estimator); their difference is the surrogate's error.
    pub true_quantile: f64,
    /// The same quantile on the surrogate, in the output's unit.
    pub surrogate_quantile: f64,
}

/// Yield and capability of one constraint at one design.
#[derive(Debug, Clone, Serialize)]
pub struct ConstraintYield {
    /// The constraint's name.
    pub constraint: String,
    /// `"allocated"` or `"loosest"` (every continuous tolerance at t_max).
    pub design: String,
    /// Surrogate estimate of the yield (= safe-volume ratio), uniform parts.
    pub yield_surrogate: f64,
    /// Standard error of `yield_surrogate` (a fraction, like the yield).
    pub standard_error: f64,
    /// Surrogate samples behind `yield_surrogate`.
    pub samples: usize,
    /// One-sided process capability against the limit.
    pub cpk: f64,
    /// Non-probabilistic reliability index of the margin interval.
    pub reliability_index: f64,
    /// Yield on the true model at the verification samples inside the box (allocated design only).
    pub yield_true: Option<f64>,
    /// Wilson 95 % interval of `yield_true` (fractions).
    pub yield_true_ci95: Option<(f64, f64)>,
    /// True-model samples behind `yield_true`.
    pub true_samples: Option<usize>,
}

/// One grade of one catalogue parameter, judged on the true model.
#[derive(Debug, Clone, Serialize)]
pub struct GradeAlternative {
    /// The catalogue parameter's key.
    pub parameter: String,
    /// The grade's name in its catalogue.
    pub grade: String,
    /// The grade's price (cost unit).
    pub cost: f64,
    /// The grade the allocation chose.
    pub chosen: bool,
    /// Every limit holds at the samples of the easiest design with this grade.
    pub feasible: bool,
    /// The most violated limit there (`None` when feasible).
    pub ruling_limit: Option<String>,
    /// Its true worst value there (output unit).
    pub ruling_true_worst: Option<f64>,
    /// True-model samples per constrained speed.
    pub samples: usize,
}

/// A design judged on the true model at its box's samples.
#[derive(Debug, Clone, Serialize)]
pub struct Judgement {
    /// Every limit holds at every sample.
    pub feasible: bool,
    /// The most violated limit (normalised by its scale), `None` when feasible.
    pub ruling_limit: Option<String>,
    /// Its true worst value (output unit).
    pub ruling_true_worst: Option<f64>,
    /// True-model samples per constrained speed.
    pub samples: usize,
}

/// One local step.
#[derive(Debug, Clone, Serialize)]
pub struct LocalStep {
    /// The step's number (1 = the first local step).
    pub step: usize,
    /// The half-widths the trust box is centred on (the previous design).
    pub centre_half_widths: Vec<f64>,
    /// The trust box's half-width range per tolerance (a catalogue's is its grade's half-width).
    pub t_lower: Vec<f64>,
    /// Upper ends of the trust box's half-width range per tolerance (see `t_lower`), in each key's
    /// unit.
    pub t_upper: Vec<f64>,
    /// True-model points the step's surrogates were fitted on, per speed.
    pub surrogate_points_per_speed: usize,
    /// The step's verified total cost (`None` when its verification did not pass).
    pub total_cost: Option<f64>,
    /// The step's half-widths.
    pub half_widths: Vec<f64>,
    /// Tolerances whose half-width ended on a trust bound that is not the study's own bound.
    pub at_trust_bound: Vec<String>,
    /// The surrogate fit's warnings.
    pub fit_warnings: Vec<String>,
}

/// What the local refit did.
#[derive(Debug, Clone, Serialize)]
pub struct LocalRefit {
    /// Every local step taken, in order.
    pub steps: Vec<LocalStep>,
    /// The first solve's verified cost.
    pub global_cost: Option<f64>,
    /// The first solve's verification record (results.json `verification` is the reported run's).
    pub first_solve: Verification,
    /// True-model samples of the first solve's verification.
    pub first_solve_samples: usize,
    /// Whether a local step's design is reported instead of the first solve's.
    pub accepted: bool,
    /// The reported step (0: the first solve's design).
    pub reported_step: usize,
    /// What the local refit did, in words, for the report.
    pub message: String,
}

/// The search from true-feasible designs ([`super::search`]).
/// One screened design: the easiest or the loosest of one grade cell, judged on the true model.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// The cell's catalogue grades (empty without catalogues).
    pub grades: String,
    /// `"easiest"` (every continuous tolerance at t_min) or `"loosest"` (at t_max).
    pub design: &'static str,
    /// Half-width of each tolerance at this design, in its key's unit.
    pub half_widths: Vec<f64>,
    /// Total cost of the design (cost units).
    pub cost: f64,
    /// Every limit holds at its true-model samples.
    pub feasible: bool,
    /// The most violated limit (normalised by its scale), `None` when feasible.
    pub ruling_limit: Option<String>,
    /// Its true worst value (output unit).
    pub ruling_true_worst: Option<f64>,
    /// True-model samples per constrained speed.
    pub samples: usize,
}

/// One trust-region step of the search.
#[derive(Debug, Clone, Serialize)]
pub struct SearchStep {
    /// The cell's catalogue grades.
    pub grades: String,
    /// The trust ratio ρ of the step's box.
    pub trust_factor: f64,
    /// What the step decided (`"shrink"`, `"recentre"`, `"stop: ..."`).
    pub verdict: String,
    /// The step's trust box, fit and result (flattened into the step's object in results.json).
    #[serde(flatten)]
    pub step: LocalStep,
}

/// What the search did (results.json `allocation.search`).
#[derive(Debug, Clone, Serialize)]
pub struct Search {
    /// Whether it ran (only when the first solve gave no verified design).
    pub ran: bool,
    /// Every screened design (easiest and loosest of each grade cell), judged on the true model.
    pub candidates: Vec<Candidate>,
    /// Every trust-region step of the search, in order.
    pub steps: Vec<SearchStep>,
    /// Every grade cell's easiest design violates a limit on the true model.
    pub proven_infeasible: bool,
    /// The reported design's verified cost (`None` when the search found none).
    pub reported_cost: Option<f64>,
    /// What the search did, in words, for the report.
    pub message: String,
}

impl Search {
    /// A search that did not run.
    pub fn skipped(message: &str) -> Self {
        Search {
            ran: false,
            candidates: Vec::new(),
            steps: Vec::new(),
            proven_infeasible: false,
            reported_cost: None,
            message: message.to_string(),
        }
    }

    /// Whether the search found the reported design.
    pub fn found(&self) -> bool {
        self.reported_cost.is_some()
    }
}

// ---- the evaluations as the budget (spending.rs) ----

/// One stage of the allocation: the true-model evaluations it spent and what they bought
/// (results.json `allocation.spending[]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageSpend {
    /// The stage's name, as the report's evaluation table labels it.
    pub stage: String,
    /// True-model evaluations computed in this run (cache hits and points seen before cost none;
    /// named like the batches' `computed`, so a warm rerun's zero is not a change of the model).
    pub computed: usize,
    /// Points the stage's batches asked for (cache hits included).
    pub points: usize,
    /// What the stage bought, in words from its own result.
    pub bought: String,
}

// ---- the cost of a stricter limit (prices.rs) ----

/// What the re-solve says about a stricter limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StricterVerdict {
    /// The stricter surrogate problem has an optimum: `price` is the surrogate's estimate.
    Priced,
    /// No design meets the stricter limit: the easiest design violates it on the true model.
    Unreachable,
    /// The surrogate finds no design meeting it, and the true model does not show that none exists.
    NotFoundOnSurrogate,
    /// No price: the widest-box surrogate problem has no optimum even at the verified limits (the
    /// verified design came from surrogates fitted over a trust box, `search`).
    NotPriced,
}

/// The cost of one binding limit made stricter (results.json `allocation.stricter_limits[]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StricterLimit {
    /// The constraint's name.
    pub constraint: String,
    /// The unit of the constraint's output.
    pub unit: String,
    /// Whether the limit is an upper or a lower one.
    pub bound: BoundSide,
    /// The user's limit.
    pub limit: f64,
    /// The user's limit made `stricter_share` of its magnitude stricter.
    pub stricter_limit: f64,
    /// `stricter_share` (0.01: 1 %).
    pub stricter_share: f64,
    /// What the re-solve says: priced, unreachable, not found on the surrogate or not priced.
    pub verdict: StricterVerdict,
    /// The surrogate optimum at the verified solve's limits (cost units).
    pub base_cost: Option<f64>,
    /// The surrogate optimum with this limit made stricter (`None` without an optimum).
    pub stricter_cost: Option<f64>,
    /// `stricter_cost − base_cost` (cost units; the surrogate's estimate).
    pub price: Option<f64>,
    /// The surrogate error the verification observed at this limit (output unit): the price is a
    /// difference of two surrogate optima whose error is of this order.
    pub surrogate_error: Option<f64>,
    /// The easiest design's true worst value of this output (output unit; a quantile for a
    /// probability limit), when it was judged: the best any design achieves on its samples.
    pub easiest_true_worst: Option<f64>,
    /// The easiest design's samples evaluated for this limit when its check stopped at the first
    /// past the stricter limit (`None`: judged on every sample, or not judged): `easiest_true_worst`
    /// is then the worst over those samples, a value every design reaches or passes.
    pub easiest_samples: Option<usize>,
    /// The verdict in words, for the report.
    pub statement: String,
}

impl StricterLimit {
    /// Sort key of "most expensive first": an unreachable limit first, then by price.
    pub fn expense(&self) -> f64 {
        match self.verdict {
            StricterVerdict::Unreachable => f64::INFINITY,
            StricterVerdict::NotFoundOnSurrogate => f64::MAX,
            StricterVerdict::Priced => self.price.unwrap_or(0.0),
            StricterVerdict::NotPriced => f64::NEG_INFINITY,
        }
    }
}

/// The allocated design in drawing terms and the current drawing (results.json
/// `allocation.drawing`; built by [`super::drawing`]).
#[derive(Debug, Clone, Default, Serialize)]
pub struct DrawingOutcome {
    /// Per tolerance, the allocated design rounded to the drawing precision on the tighter side.
    pub callouts: Vec<Callout>,
    /// Whether rounding moved any half-width (otherwise the rounded design is the verified one).
    pub rounding_changed: bool,
    /// Cost of the rounded design (cost units); `None` without a verified design.
    pub rounded_cost: Option<f64>,
    /// Rounded cost − allocated cost (≥ 0: tighter tolerances cost more).
    pub cost_of_rounding: Option<f64>,
    /// The rounded design on the true model (`None` without a verified design or when rounding
    /// changed nothing: then the allocated design's own verification holds).
    pub rounded_check: Option<DesignCheck>,
    /// The current drawing (`None` unless some tolerance has `current`).
    pub current: Option<CurrentDrawing>,
}

/// One tolerance of the rounded design.
#[derive(Debug, Clone, Serialize)]
pub struct Callout {
    /// The tolerance's parameter key.
    pub parameter: String,
    /// The drawing's `label`, else a readable name made from the key.
    pub label: String,
    /// The allocated half-width [key unit].
    pub allocated_half_width: f64,
    /// The drawing precision [key unit] (`None` for a catalogue grade: nothing to round).
    pub step: Option<f64>,
    /// Where the precision comes from: `"round_to"`, `"two significant digits"` or `"grade"`.
    pub precision_from: &'static str,
    /// The rounded half-width [key unit] (≤ the allocated one).
    pub half_width: f64,
    /// The call-out as drawn, with its name: `Pinion mass 6.57 ± 0.17 kg`.
    pub callout: String,
    /// The call-out without the name: `6.57 ± 0.17 kg`.
    pub drawn: String,
    /// Cost of this tolerance at the rounded half-width (cost units).
    pub cost: f64,
}

/// A design judged on the true model by one verification round against the study's limits.
#[derive(Debug, Clone, Serialize)]
pub struct DesignCheck {
    /// Every limit holds at every sample (worst case) or by its quantile (probability).
    pub holds: bool,
    /// Every limit of the study at this design, in constraint order.
    pub limits: Vec<LimitCheck>,
    /// True-model samples (all speeds, Monte Carlo parts included).
    pub samples: usize,
    /// Whether its full sample set was evaluated: a check stops at the first batch that shows a
    /// violation, so a broken limit's `excess` is then a lower bound (the true worst is at least as
    /// far past).
    pub complete: bool,
}

/// One limit at a checked design.
#[derive(Debug, Clone, Serialize)]
pub struct LimitCheck {
    /// The constraint's name.
    pub constraint: String,
    /// The constraint's limit, in the output's unit.
    pub limit: f64,
    /// The true worst value (or the quantile of a probability limit); `None` if not sampled.
    pub true_worst: Option<f64>,
    /// Whether the limit holds at this design.
    pub holds: bool,
    /// By how much the true worst is past the limit [output unit] (0 when it holds).
    pub excess: f64,
}

/// The current drawing priced and judged on the true model.
#[derive(Debug, Clone, Serialize)]
pub struct CurrentDrawing {
    /// Every tolerance of the current drawing, in tolerance order.
    pub tolerances: Vec<CurrentTolerance>,
    /// Total cost of the current design (cost units).
    pub cost: f64,
    /// The current design judged on the true model against the study's limits.
    pub check: DesignCheck,
    /// Current cost − allocated (verified) cost; `None` without a verified design.
    pub saving: Option<f64>,
}

/// One tolerance of the current drawing.
#[derive(Debug, Clone, Serialize)]
pub struct CurrentTolerance {
    /// The tolerance's parameter key.
    pub parameter: String,
    /// The drawing's `label`, else a readable name made from the key.
    pub label: String,
    /// `false`: no `current` key, the allocated value stands in.
    pub from_drawing: bool,
    /// The call-out as drawn, with its name (e.g. `Pinion mass 6.57 ± 0.17 kg`).
    pub callout: String,
    /// The current half-width, in the key's unit.
    pub half_width: f64,
    /// Cost of this tolerance at the current half-width (cost units).
    pub cost: f64,
}

/// One catalogue grade or process priced: the cheapest design holding it, checked on the true
/// model (results.json `allocation.alternative_prices`; built by [`super::alternative_prices`]).
#[derive(Debug, Clone, Serialize)]
pub struct PricedChoice {
    /// The parameter's key.
    pub parameter: String,
    /// `"grade"` or `"process"`.
    pub kind: &'static str,
    /// The grade's or process's name.
    pub choice: String,
    /// Whether the allocation chose it.
    pub chosen: bool,
    /// The surrogate optimum's cost with this choice (`None`: not solved, or no optimum).
    pub surrogate_cost: Option<f64>,
    /// Its cost when that optimum holds on the true model (the chosen one: the verified cost).
    pub verified_cost: Option<f64>,
    /// The limit the surrogate optimum breaks on the true model, if any.
    pub breaks: Option<String>,
    /// Why the chosen one wins over this one, in words.
    pub why: String,
}

/// The worst-case design of a statistical study beside the statistical one
/// ([`super::worst_case_companion`]): every probability limit asked of every part in the box, solved
/// on the same surrogates and verified by the staged verification.
#[derive(Debug, Serialize)]
pub struct WorstCaseCompanion {
    /// The allocator's design and its staged verification (`feasible`: its full sample set holds
    /// every limit on the true model).
    pub verified: VerifiedAllocation,
    /// Its half-widths rounded to the tighter side (their box lies inside the verified one).
    pub callouts: Vec<Callout>,
    /// The rounded call-outs' design checked on the true model against the worst-case limits
    /// (`None` without a verified companion or when rounding moved no half-width).
    pub rounded_check: Option<DesignCheck>,
    /// The statistical design's cost (cost units); `None` without a verified statistical design.
    pub statistical_cost: Option<f64>,
    /// `(C_wc − C_stat)/C_wc`: the share of the worst-case cost the probability targets save
    /// (dimensionless); `None` unless both designs are verified.
    pub saving_share: Option<f64>,
    /// Its verification samples on the true model (every round's; the reported round's full set).
    #[serde(skip)]
    pub samples: Vec<VerificationSample>,
    /// Its true-model batches (also in [`AllocationOutcome::evaluations`]).
    pub evaluations: Vec<(String, BatchStats)>,
}
