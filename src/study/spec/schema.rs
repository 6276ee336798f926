//! The study file (TOML): wire types with `deny_unknown_fields`, and the errors that name the file, the
//! line and the key.
//!
//! ```toml
//! schema_version = 1
//! name = "paper-fig5-6-backlash"
//! [model]
//! preset = "song2025"
//! set = { bearing_clearance_um = 30 }        # any `geartol presets` key, in its unit, or a switch
//! [operating]
//! speeds_rpm = [1000]                        # and/or speed_range_rpm = { from = 500, to = 5000, points = 10 }
//! [[uncertain]]
//! parameter = "half_backlash_um"
//! deviation_rates = [0.01, 0.02, 0.05, 0.08, 0.10, 0.15, 0.20]   # or interval = [lo, hi] / half_width
//! [surrogate]
//! order = 4
//! [analyses.response_envelopes]
//! channels = ["centre_distance_mm", "half_backlash_um"]
//! [analyses.mean_value_intervals]
//! metrics = ["half_backlash_mean_um"]
//! ```

use crate::simulate::SimSettings;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use toml::Spanned;

use super::source::{error_key, plain_serde_message};
pub use super::source::{key_path_at, line_of, Source, StudyError};

impl Source<'_> {
    /// Parses the wire form, turning TOML and serde errors into [`StudyError`]s with line and key.
    pub fn parse(&self) -> Result<StudyFile, StudyError> {
        toml::from_str::<StudyFile>(self.text).map_err(|e| {
            let line = e.span().map(|s| line_of(self.text, &s));
            let message = plain_serde_message(e.message().trim());
            let key = error_key(self.text, e.span(), &message, line);
            StudyError {
                file: self.path.to_path_buf(),
                line,
                key,
                message,
            }
        })
    }
}

/// The schema version this build reads.
pub const SCHEMA_VERSION: u32 = 1;

/// A parameter override value: a number in the key's unit, or a switch's text.
#[derive(Debug, Clone, PartialEq)]
pub enum SetValue {
    /// A number, in the key's unit (e.g. `half_backlash_um = 60`).
    Number(f64),
    /// A switch's text (e.g. `support = "linear"`).
    Text(String),
}

impl<'de> Deserialize<'de> for SetValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = SetValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number in the key's unit (e.g. half_backlash_um = 60) or a switch's text (e.g. support = \"linear\")")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<SetValue, E> {
                Ok(SetValue::Number(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<SetValue, E> {
                Ok(SetValue::Number(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<SetValue, E> {
                Ok(SetValue::Number(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<SetValue, E> {
                Ok(SetValue::Text(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

/// The study file as written: every top-level key and table, before validation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The schema version the file follows (must be [`SCHEMA_VERSION`]).
    pub schema_version: Spanned<u32>,
    /// The study's name: letters, digits, `-` and `_`; it names the report folder.
    pub name: Spanned<String>,
    /// A title for the report (default: the name).
    #[serde(default)]
    pub title: Option<String>,
    /// A description of the study (kept in results.json `study.description`).
    #[serde(default)]
    pub description: Option<String>,
    /// Report folder; default `reports/<name>`.
    #[serde(default)]
    pub output_dir: Option<Spanned<String>>,
    /// `[model]`: the gear model with its overrides, or a command model.
    pub model: ModelSection,
    /// `[operating]`: the speeds.
    pub operating: OperatingSection,
    /// `[simulation]`: integrator and window settings (default: the built-in ones).
    #[serde(default)]
    pub simulation: Option<Spanned<SimSettings>>,
    /// `[[uncertain]]`: the parameters of the interval analyses and their boxes.
    #[serde(default)]
    pub uncertain: Vec<UncertainSpec>,
    /// `[surrogate]`: order, basis, fit and validation of the Chebyshev surrogates.
    #[serde(default)]
    pub surrogate: SurrogateSpec,
    /// `[analyses]`: which interval analyses run.
    #[serde(default)]
    pub analyses: AnalysesSpec,
    /// What to do when a point's simulation fails: stop (default) or exclude and report it.
    #[serde(default)]
    pub on_failure: OnFailure,
    /// Tolerance allocation: the cheapest tolerances whose interval bounds meet the limits.
    #[serde(default)]
    pub allocation: Option<AllocationSpec>,
}

/// `[allocation]`: toleranced parameters with costs, constraints on interval bounds, and the sweeps.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AllocationSpec {
    /// `[[allocation.tolerances]]`: the toleranced parameters with their costs.
    pub tolerances: Vec<ToleranceSpec>,
    /// `[[allocation.constraints]]`: the limits on the outputs' bounds.
    pub constraints: Vec<ConstraintSpec>,
    /// Cost against one constraint's limit (≥ 10 points).
    #[serde(default)]
    pub pareto: Option<ParetoSpec>,
    /// Low-discrepancy true-model points per speed in each verification round (plus the box vertices).
    #[serde(default = "default_verification_points")]
    pub verification_points: Spanned<u32>,
    /// Maximum solve-and-verify rounds.
    #[serde(default = "default_rounds")]
    pub verification_rounds: Spanned<u32>,
    /// Run the derivative-free cross-check (Nelder–Mead from several starts) and report it.
    #[serde(default = "yes")]
    pub compare_methods: bool,
    /// Re-solve on surrogates refitted around the verified design (trust-region steps).
    #[serde(default = "yes")]
    pub local_refit: bool,
    /// Solve and verify the worst-case design beside a statistical one (default
    /// [`crate::study::allocation::SETTINGS`]`.worst_case_companion`; needs a probability limit).
    #[serde(default)]
    pub worst_case_companion: Option<Spanned<bool>>,
    /// Points per parameter of the grid search reported beside the optimum (0: off).
    #[serde(default = "default_grid")]
    pub grid_points: Spanned<u32>,
    /// Most grid combinations judged: a larger grid is judged on a quasi-random sample this size.
    #[serde(default = "default_grid_budget")]
    pub grid_budget: Spanned<u32>,
}

fn default_verification_points() -> Spanned<u32> {
    Spanned::new(0..0, 200)
}
fn default_rounds() -> Spanned<u32> {
    Spanned::new(0..0, 4)
}
fn yes() -> bool {
    true
}
fn default_grid() -> Spanned<u32> {
    Spanned::new(0..0, 5)
}
fn default_grid_budget() -> Spanned<u32> {
    Spanned::new(0..0, 10_000)
}

/// One toleranced parameter: a half-width range and its cost, a catalogue of grades, or a choice of
/// manufacturing processes.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToleranceSpec {
    /// Parameter key (its unit is in the name).
    pub parameter: Spanned<String>,
    /// Nominal in the key's unit (default: the model's value).
    #[serde(default)]
    pub nominal: Option<f64>,
    /// Half-width range in the key's unit (continuous parameters).
    #[serde(default)]
    pub t_min: Option<Spanned<f64>>,
    /// Upper end of the half-width range, in the key's unit (see `t_min`).
    #[serde(default)]
    pub t_max: Option<Spanned<f64>>,
    /// Cost model, e.g. `{ model = "power", a = 10, b = 50, k = 0.8 }` (see docs/study-files.md).
    #[serde(default)]
    pub cost: Option<Spanned<crate::allocate::CostModel>>,
    /// Discrete grades: `{ grades = [{ name = "CN", lower = 5, upper = 20, cost = 1.0 }] }`, an
    /// ISO 5753-1 lookup `{ iso5753 = { bore_mm = 20 }, costs = { CN = 1.0 } }` or a user table
    /// `{ table = "grades.csv" }` (see [`super::catalogue_spec`]).
    #[serde(default)]
    pub catalogue: Option<Spanned<super::catalogue_spec::CatalogueSpec>>,
    /// The gear whose one ISO 1328 class this `iso1328` catalogue shares with the gear's other
    /// `class_of` entries: `"pinion"` or `"gear"` (see [`super::gear_class`]).
    #[serde(default)]
    pub class_of: Option<Spanned<String>>,
    /// How parts scatter inside the tolerance: `"uniform"` (default) or `"normal"`.
    #[serde(default)]
    pub distribution: Option<Spanned<String>>,
    /// Process capability of a `normal` distribution: σ = t/(3·cp) (default 1).
    #[serde(default)]
    pub cp: Option<Spanned<f64>>,
    /// Mean of a `normal` process off the zone's centre (the nominal for `± t`), as a fraction of
    /// the zone's half-width (default 0).
    #[serde(default)]
    pub mean_shift: Option<Spanned<f64>>,
    /// Which side of the nominal the tolerance zone lies on: `"both"` (default, nominal ± t),
    /// `"plus"` (nominal + [0, t]) or `"minus"` (nominal − [t, 0]).
    #[serde(default)]
    pub side: Option<Spanned<String>>,
    /// An asymmetric zone `[lower, upper]` as fractions of t: the box is
    /// `[nominal + lower·t, nominal + upper·t]` (−1 ≤ lower ≤ 0 ≤ upper ≤ 1, lower < upper).
    #[serde(default)]
    pub deviation: Option<Spanned<Vec<f64>>>,
    /// Manufacturing processes, each with its own range and cost, e.g. `[{ name = "hobbing",
    /// t_min = 8, t_max = 30, cost = { model = "reciprocal", a = 2, b = 40 } }, …]`; exclusive with
    /// `t_min`, `t_max`, `cost` and `catalogue`.
    #[serde(default)]
    pub processes: Option<Spanned<Vec<crate::allocate::Process>>>,
    /// The drawing's name of the feature, e.g. `"Pinion mass"` (see [`super::drawing`]).
    #[serde(default)]
    pub label: Option<Spanned<String>>,
    /// The drawing precision of the half-width in the key's unit (see [`super::drawing`]).
    #[serde(default)]
    pub round_to: Option<Spanned<f64>>,
    /// The tolerance on the current drawing: a half-width, a grade or a process name.
    #[serde(default)]
    pub current: Option<Spanned<CurrentSpec>>,
}

/// `current = 4.0` (a half-width) or `current = "C3"` (a grade or process name).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum CurrentSpec {
    /// A half-width, in the key's unit.
    HalfWidth(f64),
    /// A catalogue grade's or a process's name.
    Name(String),
}

/// One constraint: the interval bound of an output over the tolerance box against a limit.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// A metric name (see docs/study-files.md) or a natural frequency `f1_hz` … `f5_hz`.
    pub output: Spanned<String>,
    /// `upper`: the upper bound must not exceed the limit; `lower`: the lower bound must not fall below.
    pub bound: Spanned<String>,
    /// Limit in the output's unit.
    pub limit: Spanned<f64>,
    /// Speeds it applies at (default: every speed; natural frequencies are speed-independent).
    #[serde(default)]
    pub speeds_rpm: Option<Spanned<Vec<f64>>>,
    /// `"range"`: every speed of `operating.speed_range_rpm` (instead of `speeds_rpm`).
    #[serde(default)]
    pub speeds: Option<Spanned<String>>,
    /// Name in the tables (default `<output>_<bound>[_<speed>rpm]`).
    #[serde(default)]
    pub name: Option<String>,
    /// Why this limit (shown in the report).
    #[serde(default)]
    pub reason: Option<String>,
    /// A statistical constraint: P(output on the admissible side of the limit) ≥ probability over
    /// the parts' distributions (default: the worst case over the box).
    #[serde(default)]
    pub probability: Option<Spanned<f64>>,
}

/// `[allocation.pareto]`: sweep one constraint's limit.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParetoSpec {
    /// Constraint name (as in the tables).
    pub constraint: Spanned<String>,
    /// Limits from tight to loose, in the output's unit.
    pub from: f64,
    /// The loosest limit of the sweep, in the output's unit (see `from`).
    pub to: f64,
    /// Number of limits in the sweep, evenly spaced from `from` to `to` (default 12, at least 3).
    #[serde(default = "default_pareto_points")]
    pub points: Spanned<u32>,
}

fn default_pareto_points() -> Spanned<u32> {
    Spanned::new(0..0, 12)
}

/// What to do when a point's true-model evaluation fails.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnFailure {
    /// Stop the run with the failing point's error (default).
    #[default]
    Fail,
    /// Leave the point out of the fits and list it in the report.
    Exclude,
}

/// `[model]`: the built-in gear model (`preset`, `set`) or a user's command
/// (`command`, `version`, `timeout_s`, `jobs`, `env`, `[[model.parameters]]`, `[[model.outputs]]`;
/// see [`super::command_spec`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// The gear model's preset (`song2025`, `yi2019`, `song2025-table2`).
    #[serde(default)]
    pub preset: Option<Spanned<String>>,
    /// Parameter overrides: any `geartol presets` key in its unit, or a switch's text.
    #[serde(default)]
    pub set: BTreeMap<Spanned<String>, Spanned<SetValue>>,
    /// A command model's argv (no shell), run in the study file's folder.
    #[serde(default)]
    pub command: Option<Spanned<Vec<String>>>,
    /// A command model's version string: part of the cache identity (required with `command`).
    #[serde(default)]
    pub version: Option<Spanned<String>>,
    /// A command model's time limit per evaluation, in s (default 600).
    #[serde(default)]
    pub timeout_s: Option<Spanned<f64>>,
    /// A command model's evaluations at once (default: the thread count).
    #[serde(default)]
    pub jobs: Option<Spanned<i64>>,
    /// Environment variables passed on to a command model besides `PATH` (when set).
    #[serde(default)]
    pub env: Vec<Spanned<String>>,
    /// `[[model.parameters]]`: a command model's input parameters.
    #[serde(default)]
    pub parameters: Vec<super::command_spec::CommandParameterSpec>,
    /// `[[model.outputs]]`: a command model's outputs.
    #[serde(default)]
    pub outputs: Vec<super::command_spec::CommandOutputSpec>,
}

impl ModelSection {
    /// The command model's keys, when `command` is given.
    pub fn command_wire(&self) -> Option<super::command_spec::CommandWire<'_>> {
        Some(super::command_spec::CommandWire {
            command: self.command.as_ref()?,
            version: self.version.as_ref(),
            timeout_s: self.timeout_s.as_ref(),
            jobs: self.jobs.as_ref(),
            env: &self.env,
            parameters: &self.parameters,
            outputs: &self.outputs,
        })
    }
}

/// `[operating]`: the speeds (pinion, rpm) as a list, as a range, or both (the study then runs at
/// every speed of either, ascending).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingSection {
    /// The operating speeds (pinion), in rpm.
    #[serde(default)]
    pub speeds_rpm: Option<Spanned<Vec<f64>>>,
    /// The operating speed range: `{ from, to, points }` (evenly spaced, ends included) or an
    /// ascending list of speeds. The Campbell diagram and the speed sweep run over it.
    #[serde(default)]
    pub speed_range_rpm: Option<Spanned<SpeedRangeSpec>>,
}

/// `speed_range_rpm`: `{ from, to, points }` or a list of speeds \[rpm\].
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedRangeSpec {
    /// `{ from, to, points }`: `points` evenly spaced speeds from `from` to `to` (ends included),
    /// in rpm.
    Grid {
        /// First speed, in rpm.
        from: f64,
        /// Last speed, in rpm.
        to: f64,
        /// Number of speeds, ends included.
        points: i64,
    },
    /// An ascending list of speeds, in rpm.
    List(Vec<f64>),
}

impl<'de> Deserialize<'de> for SpeedRangeSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = SpeedRangeSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a range { from = 500, to = 5000, points = 10 } in rpm, or a list of speeds [500, 1000, …]")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<SpeedRangeSpec, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(SpeedRangeSpec::List(v))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<SpeedRangeSpec, A::Error> {
                use serde::de::Error;
                let (mut from, mut to, mut points) = (None, None, None);
                while let Some(k) = map.next_key::<String>()? {
                    let slot = match k.as_str() {
                        "from" => &mut from,
                        "to" => &mut to,
                        "points" => {
                            points = Some(map.next_value::<i64>()?);
                            continue;
                        }
                        other => {
                            return Err(A::Error::custom(format!(
                            "unknown key '{other}' in speed_range_rpm (expected from, to, points)"
                        )))
                        }
                    };
                    if slot.is_some() {
                        return Err(A::Error::custom(format!(
                            "speed_range_rpm: '{k}' is given twice"
                        )));
                    }
                    *slot = Some(map.next_value::<f64>()?);
                }
                let missing =
                    |k: &str| A::Error::custom(format!("speed_range_rpm: give '{k}' (rpm)"));
                Ok(SpeedRangeSpec::Grid {
                    from: from.ok_or_else(|| missing("from"))?,
                    to: to.ok_or_else(|| missing("to"))?,
                    points: points.ok_or_else(|| missing("points"))?,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// `[[uncertain]]`: one uncertain parameter of the interval analyses and its boxes (one of
/// `deviation_rates`, `interval`, `half_width`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertainSpec {
    /// Parameter key (its unit is in the name).
    pub parameter: Spanned<String>,
    /// Nominal in the key's unit (default: the model's value).
    #[serde(default)]
    pub nominal: Option<Spanned<f64>>,
    /// Relative deviations r: boxes nominal·(1 ± r).
    #[serde(default)]
    pub deviation_rates: Option<Spanned<Vec<f64>>>,
    /// Explicit interval [lo, hi] in the key's unit.
    #[serde(default)]
    pub interval: Option<Spanned<[f64; 2]>>,
    /// Nominal ± half_width, in the key's unit.
    #[serde(default)]
    pub half_width: Option<Spanned<f64>>,
}

/// Which Chebyshev basis the surrogates use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BasisKind {
    /// Every multi-index with each index at most the order (`(k+1)^m` terms).
    #[default]
    Tensor,
    /// Multi-indices with index sum at most the order (fewer terms for many parameters).
    TotalDegree,
}

/// How the surrogate coefficients are fitted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitKind {
    /// Gauss–Chebyshev tensor collocation (eq 18).
    #[default]
    Collocation,
    /// Least squares (eq 20) on a low-discrepancy design.
    LeastSquares,
}

/// `[surrogate]`: the Chebyshev surrogates' order, basis, fit and validation.
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurrogateSpec {
    /// Polynomial order k.
    pub order: Spanned<u32>,
    /// Tensor (default) or total-degree basis.
    pub basis: BasisKind,
    /// Collocation (default) or least squares.
    pub fit: FitKind,
    /// Least squares: points = oversampling × number of terms.
    pub oversampling: Spanned<f64>,
    /// Validate the surrogate against brute-force true-model evaluations at the widest box.
    pub validation: bool,
    /// Brute-force points per parameter in 1-D (≥ 9); for m ≤ 3, a 5^m grid plus `random_points`.
    pub brute_force_points: Spanned<u32>,
    /// Random brute-force points added to the 5^m grid (m ≤ 3).
    pub random_points: u32,
    /// Relative fit error above which an output is flagged; also the target validated error of
    /// every interval row, as a fraction of the row's width.
    pub warn_relative_error: Spanned<f64>,
    /// Most sub-boxes per interval row when its validation fails (1: refit only, no subdivision).
    pub max_pieces: Spanned<u32>,
    /// Most true-model evaluations per speed for refits and subdivisions of failing rows.
    pub refinement_budget: Spanned<u32>,
}

impl Default for SurrogateSpec {
    fn default() -> Self {
        Self {
            order: Spanned::new(0..0, 4),
            basis: BasisKind::Tensor,
            fit: FitKind::Collocation,
            oversampling: Spanned::new(0..0, 2.0),
            validation: true,
            brute_force_points: Spanned::new(0..0, 9),
            random_points: 50,
            warn_relative_error: Spanned::new(0..0, 0.01),
            max_pieces: Spanned::new(0..0, 8),
            refinement_budget: Spanned::new(0..0, 1000),
        }
    }
}

/// `[analyses]`: which interval analyses run over the uncertain parameters' boxes.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysesSpec {
    /// `[analyses.natural_frequencies]`: bounds of the natural frequencies.
    #[serde(default)]
    pub natural_frequencies: Option<NaturalFrequenciesSpec>,
    /// `[analyses.response_envelopes]`: pointwise bands of simulated channels.
    #[serde(default)]
    pub response_envelopes: Option<EnvelopesSpec>,
    /// `[analyses.mean_value_intervals]`: bounds of steady-window metrics.
    #[serde(default)]
    pub mean_value_intervals: Option<MeanValuesSpec>,
    /// Campbell diagram over the operating speed range.
    #[serde(default)]
    pub campbell: Option<Spanned<CampbellSpec>>,
    /// Metric intervals at every speed of the operating range (the run-up plot).
    #[serde(default)]
    pub speed_sweep: Option<Spanned<MeanValuesSpec>>,
}

/// `[analyses.campbell]`: natural-frequency bands against the mesh harmonics k·z_p·n/60.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampbellSpec {
    /// Modes drawn and crossed (1-based).
    #[serde(default = "all_modes")]
    pub modes: Spanned<Vec<u32>>,
    /// Mesh harmonics k (1 = the mesh frequency).
    #[serde(default = "default_harmonics")]
    pub harmonics: Spanned<Vec<u32>>,
}

fn default_harmonics() -> Spanned<Vec<u32>> {
    Spanned::new(0..0, vec![1, 2, 3])
}

/// `[analyses.natural_frequencies]`: which modes to plot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NaturalFrequenciesSpec {
    /// Which modes to plot (1-based); all five are always computed.
    #[serde(default = "all_modes")]
    pub modes: Spanned<Vec<u32>>,
}

fn all_modes() -> Spanned<Vec<u32>> {
    Spanned::new(0..0, vec![1, 2, 3, 4, 5])
}

/// `[analyses.response_envelopes]`: the channels to band and their sampling.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopesSpec {
    /// Channel names with their units (e.g. `dte_um`; the list is in docs/study-files.md).
    pub channels: Spanned<Vec<String>>,
    /// Points per mesh period kept for the envelopes (divides the simulation's samples per period).
    #[serde(default = "default_envelope_samples")]
    pub samples_per_mesh_period: Spanned<u32>,
}

fn default_envelope_samples() -> Spanned<u32> {
    Spanned::new(0..0, 32)
}

/// `[analyses.mean_value_intervals]` or `[analyses.speed_sweep]`: the metrics to bound.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanValuesSpec {
    /// Metric names with their units (e.g. `dte_rms_um`).
    pub metrics: Spanned<Vec<String>>,
}
