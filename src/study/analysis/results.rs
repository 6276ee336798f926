//! The results of the interval analyses: per speed, the bound series versus deviation rate, the
//! envelopes, the validation and sensitivity rows; over the speeds, the speed sweep and the Campbell
//! diagram. A leaf: it imports no other file of the stage.

use crate::interval::BoundStatus;
use crate::simulate::metrics::Metric;
use crate::study::evaluation::evaluate::BatchStats;
use serde::Serialize;

/// All analysis results of a study (empty when the study has no `[analyses]`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct AnalysisResults {
    /// Deviation rates (narrowest first) and, per uncertain parameter, its boxes.
    pub rates: Vec<f64>,
    /// The uncertain parameters: key, nominal, deviation rates and boxes, in study order.
    pub parameters: Vec<crate::study::spec::validate::Uncertain>,
    /// Polynomial order of the Chebyshev surrogates.
    pub order: u32,
    /// Basis kind of the surrogates (`"tensor"` or `"total-degree"`).
    pub basis: &'static str,
    /// How the surrogates were fitted: `Auto`, `Quadrature` or `LeastSquares` (the fit method's
    /// name).
    pub fit_method: String,
    /// The results at each analysed speed, in study order.
    pub speeds: Vec<SpeedResults>,
    /// The Campbell diagram over the operating range (results.json: top-level `campbell`).
    #[serde(skip)]
    pub campbell: Option<CampbellResults>,
    /// The speed sweep (results.json: top-level `speed_sweep`).
    #[serde(skip)]
    pub speed_sweep: Vec<SweepRow>,
}

/// Results at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedResults {
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// Bound series of each natural frequency f1, f2, … versus deviation rate, in Hz.
    pub natural_frequencies: Vec<BoundSeries>,
    /// Bound series of each steady-window metric (RMS, peak-to-peak, mean, …) versus deviation
    /// rate.
    pub mean_values: Vec<BoundSeries>,
    /// Pointwise envelopes of the study's output channels at the widest rate.
    pub envelopes: Vec<Envelope>,
    /// Surrogate bounds beside the true model at the validation points, per output and rate (empty
    /// without validation).
    pub validation: Vec<ValidationRow>,
    /// Sensitivity of each output at the widest rate: one-at-a-time ranges and Sobol effects.
    pub sensitivity: Vec<SensitivityRow>,
    /// The surrogate fits' quality warnings, as text.
    pub fit_warnings: Vec<String>,
    /// True-model failures excluded from the fits (`on_failure = "exclude"`), each named by its
    /// point.
    pub excluded_points: Vec<String>,
    /// Counts of each batch of true-model evaluations at this speed (cache hits, computed, failed).
    pub evaluations: Vec<BatchStats>,
    /// Numerical resolution of each scalar output (f1…f5, then the metrics): |y(rtol) − y(rtol/100)|
    /// at the nominal point, at least 1e-9 of |y|.
    pub resolution: Vec<f64>,
    /// True-model evaluations made for refits and subdivisions.
    pub refinement_evaluations: usize,
}

/// Lower/nominal/upper of one output versus deviation rate.
#[derive(Debug, Clone, Serialize)]
pub struct BoundSeries {
    /// The output's name with its unit (`f1_hz` … or a metric, e.g. `dte_rms_um`).
    pub name: String,
    /// The output's unit.
    pub unit: String,
    /// True-model value at the nominal point.
    pub nominal: f64,
    /// Scan bounds of the surrogate per rate (narrowest first).
    pub lower: Vec<f64>,
    /// Scan upper bounds of the surrogate per rate (see `lower`).
    pub upper: Vec<f64>,
    /// Inclusion bounds (eqs 24–25) of the wide fit re-expanded on each sub-box, per rate.
    pub inclusion_lower: Vec<f64>,
    /// Inclusion upper bounds per rate (see `inclusion_lower`).
    pub inclusion_upper: Vec<f64>,
    /// Per rate: the estimate widened by its validated error bound.
    pub outer_lower: Vec<f64>,
    /// Per rate: the upper end of the outer enclosure (see `outer_lower`).
    pub outer_upper: Vec<f64>,
    /// Per rate: the error bound used for the outer enclosure (in the output's unit).
    pub error_bound: Vec<f64>,
    /// Per rate: how far the row can be trusted.
    pub status: Vec<BoundStatus>,
    /// Per rate: the sub-boxes behind the estimate (1: one fit) and whether it was refitted on the
    /// row's own box.
    pub pieces: Vec<usize>,
    /// Per rate: whether the row's fit was replaced by refits or subdivisions on its own box.
    pub refitted: Vec<bool>,
}

/// A pointwise envelope of one channel at the widest rate.
#[derive(Debug, Clone, Serialize)]
pub struct Envelope {
    /// The channel's name with its unit (e.g. `dte_um`).
    pub channel: String,
    /// The channel's unit.
    pub unit: String,
    /// The deviation rate of the box the envelope is over (the widest).
    pub rate: f64,
    /// Sample times of the steady window, in s.
    pub t_s: Vec<f64>,
    /// The channel at the nominal point, per sample.
    pub nominal: Vec<f64>,
    /// Per sample: the surrogate's lower bound over the box.
    pub lower: Vec<f64>,
    /// Per sample: the surrogate's upper bound over the box.
    pub upper: Vec<f64>,
    /// Per sample: the band widened by the validated pointwise error bound.
    pub outer_lower: Vec<f64>,
    /// Per sample: the upper end of the outer band (see `outer_lower`).
    pub outer_upper: Vec<f64>,
    /// Per sample: the validated pointwise error bound, in the channel's unit.
    pub error_bound: Vec<f64>,
    /// Per sample: `verified` where the validated error is within the tolerance of the channel's
    /// range over the window, else `inflated` (`unverified` without validation).
    pub status: Vec<BoundStatus>,
}

/// Surrogate bound vs the true model at the validation points of one row (output, rate).
#[derive(Debug, Clone, Serialize)]
pub struct ValidationRow {
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// The row's deviation rate.
    pub rate: f64,
    /// The output's name.
    pub output: String,
    /// The output's unit.
    pub unit: String,
    /// The row's estimate.
    pub surrogate_lower: f64,
    /// Upper end of the row's estimate (see `surrogate_lower`), in the output's unit.
    pub surrogate_upper: f64,
    /// Range of the true values at the row's validation points.
    pub true_lower: f64,
    /// Largest true value at the row's validation points (see `true_lower`), in the output's unit.
    pub true_upper: f64,
    /// Largest |surrogate − true model| at the validation points of the final fit(s).
    pub max_abs_error: f64,
    /// `max_abs_error` / the row's width.
    pub error_fraction_of_width: f64,
    /// Same as `error_fraction_of_width` (kept for readers of earlier results).
    pub relative_error: f64,
    /// Whether the row is `verified` (or `below_resolution`).
    pub ok: bool,
    /// How far the row's bounds can be trusted.
    pub status: BoundStatus,
    /// Why the refinement stopped: tolerance, budget, resolution, fit_failed, no_validation.
    pub stop: crate::interval::StopReason,
    /// Error bound of the outer enclosure, in the output's unit.
    pub error_bound: f64,
    /// Lower end of the outer enclosure (estimate widened by `error_bound`), in the output's unit.
    pub outer_lower: f64,
    /// Upper end of the outer enclosure, in the output's unit.
    pub outer_upper: f64,
    /// Sub-boxes behind the estimate (1: one fit).
    pub pieces: usize,
    /// Validation points behind the row.
    pub points: usize,
    /// A verified row's evidence: its distinct points and the rule-of-three statement.
    pub evidence: Option<crate::interval::Evidence>,
    /// The brute-force points' true values and the surrogate's predictions there (for the plot).
    pub true_values: Vec<f64>,
    /// The surrogate's predictions at the same points (same order as `true_values`).
    pub surrogate_values: Vec<f64>,
}

/// Sensitivity of an output at the widest rate.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityRow {
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// The output's name.
    pub output: String,
    /// The output's unit.
    pub unit: String,
    /// True-model value at the nominal point, in the output's unit.
    pub nominal: f64,
    /// Width of the output's bound relative to |nominal| at the widest rate.
    pub relative_width: f64,
    /// Per parameter: range with only that parameter varying (others nominal).
    pub one_at_a_time: Vec<(String, f64, f64)>,
    /// Sobol main and total effects (uniform measure), per parameter.
    pub main_effect: Vec<f64>,
    /// Sobol total effects (uniform measure), per parameter (0–1; see `main_effect`).
    pub total_effect: Vec<f64>,
}

/// The Campbell diagram of a study.
#[derive(Debug, Clone, Serialize)]
pub struct CampbellResults {
    /// Pinion tooth count z_p: the mesh frequency of harmonic k is k z_p n / 60 Hz at n rpm.
    pub pinion_teeth: f64,
    /// The operating range (lowest, highest speed), in rpm.
    pub range_rpm: [f64; 2],
    /// The speeds of the range the bands are given at, in rpm.
    pub speeds_rpm: Vec<f64>,
    /// The mesh harmonics k drawn (1 = the mesh frequency).
    pub harmonics: Vec<u32>,
    /// The deviation rate of the box the bands are over (the widest).
    pub rate: f64,
    /// Whether the natural frequencies were computed at each speed of the range (they are when the
    /// study simulates responses there) rather than once.
    pub computed_per_speed: bool,
    /// Whether any band changes over the range (beyond 1e-9 of its value).
    pub speed_dependent: bool,
    /// Each mode's band over the speeds of the range.
    pub bands: Vec<ModeBand>,
    /// Each speed interval where a mode's band meets a mesh harmonic.
    pub crossings: Vec<Crossing>,
    /// How the crossing speeds are found, and their resolution, in words.
    pub method_note: String,
}

/// One mode's band over the speeds of the range (widest box).
#[derive(Debug, Clone, Serialize)]
pub struct ModeBand {
    /// Mode number (1 = f1).
    pub mode: u32,
    /// Nominal natural frequency at each speed of `speeds_rpm`, in Hz.
    pub nominal: Vec<f64>,
    /// Lower bound of the band (estimate) at each speed, in Hz.
    pub lower: Vec<f64>,
    /// Upper bound of the band (estimate) at each speed, in Hz.
    pub upper: Vec<f64>,
    /// Lower end of the validated outer enclosure at each speed, in Hz.
    pub outer_lower: Vec<f64>,
    /// Upper end of the validated outer enclosure at each speed, in Hz.
    pub outer_upper: Vec<f64>,
    /// How far the band can be trusted at each speed.
    pub status: Vec<BoundStatus>,
}

/// The speeds at which one mode's band meets one mesh harmonic.
#[derive(Debug, Clone, Serialize)]
pub struct Crossing {
    /// Mode number (1 = f1).
    pub mode: u32,
    /// Mesh harmonic k.
    pub harmonic: u32,
    /// Where the harmonic line is inside the band (the estimate) \[rpm\].
    pub speed_lower_rpm: f64,
    /// Upper end of the speed interval where the harmonic line is inside the band, in rpm.
    pub speed_upper_rpm: f64,
    /// Where it meets the nominal natural frequency (`None`: not inside the range) \[rpm\].
    pub nominal_rpm: Option<f64>,
    /// The same from the validated outer enclosure of the band \[rpm\].
    pub outer_speed_lower_rpm: f64,
    /// Upper end of the outer-enclosure speed interval, in rpm.
    pub outer_speed_upper_rpm: f64,
    /// The band's status at the speeds it spans (the worst).
    pub status: BoundStatus,
    /// `closed_form` (speed-independent band) or `interpolated` (between the range's speeds).
    pub method: &'static str,
    /// Whether the whole interval lies inside the operating range (else it is clipped to it, or,
    /// in closed form, reaches beyond it).
    pub inside_range: bool,
}

/// One (speed, metric) interval of the speed sweep (widest box).
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// The deviation rate of the box (the widest; of the first uncertain parameter).
    pub rate: f64,
    /// The steady-window metric.
    pub metric: Metric,
    /// The metric's unit.
    pub unit: String,
    /// True-model value at the nominal point, in the metric's unit.
    pub nominal: f64,
    /// Lower bound over the box (estimate), in the metric's unit.
    pub lower: f64,
    /// Upper bound over the box (estimate), in the metric's unit.
    pub upper: f64,
    /// Lower end of the validated outer enclosure, in the metric's unit.
    pub outer_lower: f64,
    /// Upper end of the validated outer enclosure, in the metric's unit.
    pub outer_upper: f64,
    /// How far the interval can be trusted.
    pub status: BoundStatus,
    /// Sub-boxes behind the estimate (1: one fit).
    pub pieces: usize,
}
