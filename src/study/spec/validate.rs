//! From the wire form to a validated [`Study`]: every key, unit, range, metric and channel is checked
//! here, before anything runs, and each error names the file, the line and the key.

use super::limits::{self, at_most, distinct_names, first_repeat, text_at_most};
use super::schema::{
    BasisKind, FitKind, OnFailure, SetValue, Source, StudyError, StudyFile, SCHEMA_VERSION,
};
use crate::model::params::{ParamSpec, Preset};
use crate::model::{GearBearing, ModelParams};
use crate::simulate::metrics::Metric;
use crate::simulate::series::Channel;
use crate::simulate::SimSettings;
use serde::Serialize;
use std::path::PathBuf;

/// One uncertain (or toleranced) parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Uncertain {
    /// Parameter key (with its unit in the name).
    pub key: String,
    /// The key's unit.
    pub unit: &'static str,
    /// Nominal value in the key's unit.
    pub nominal: f64,
    /// The analysis boxes, narrowest first: (lo, hi) in the key's unit, with their deviation rates
    /// (relative half-width; for explicit intervals, half-width / |nominal|).
    pub boxes: Vec<(f64, f64)>,
    /// The deviation rate of each box (same order as `boxes`).
    pub rates: Vec<f64>,
}

/// `[analyses.campbell]`, validated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampbellSettings {
    /// Modes (1-based) drawn and crossed.
    pub modes: Vec<u32>,
    /// Mesh harmonics k (the line f = k·z_p·n/60).
    pub harmonics: Vec<u32>,
}

/// A validated study: where it came from, the model it runs, its surrogate settings, the analyses
/// and the allocation it asks for. Serialised flat (the sub-structs' keys side by side) under
/// results.json's `study`.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    /// Name, title, description and the input file (flattened into `study`).
    #[serde(flatten)]
    pub source: StudySource,
    /// The model, its overrides, the speeds and the simulation settings (flattened into `study`).
    #[serde(flatten)]
    pub model: ModelSetup,
    /// The `[surrogate]` settings (flattened into `study`).
    #[serde(flatten)]
    pub surrogate: SurrogateSettings,
    /// The interval analyses; `None` when the study lists no `[[uncertain]]` parameter.
    #[serde(flatten, serialize_with = "analyses_or_none")]
    pub analyses: Option<Analyses>,
    /// What to do when a point's true-model evaluation fails.
    pub on_failure: OnFailure,
    /// The report folder (`output_dir`, default `reports/<name>`).
    pub output_dir: PathBuf,
    /// The tolerance allocation, when the study has an `[allocation]` table.
    pub allocation: Option<super::allocation::AllocationStudy>,
}

/// Where a study came from: its name (the report folder's), title and description, and the input
/// file that produced a report.
#[derive(Debug, Clone, Serialize)]
pub struct StudySource {
    /// The study's name: the report folder's name.
    pub name: String,
    /// The report's title (the name when none is given).
    pub title: String,
    /// The study's description (empty when none is given).
    pub description: String,
    /// Path of the study file as given.
    pub source_path: PathBuf,
    /// SHA-256 of the study text (hex): which input produced a report.
    pub source_sha256: String,
    /// The line of `output_dir` (of `name` when the report folder is the default
    /// `reports/<name>`), for errors about the report folder found after validation.
    #[serde(skip)]
    pub output_dir_line: Option<usize>,
}

/// The model a study runs (`[model]`), the speeds it runs at (`[operating]`) and how each
/// simulation is integrated (`[simulation]`).
#[derive(Debug, Clone, Serialize)]
pub struct ModelSetup {
    /// The gear model's preset name.
    pub preset: String,
    /// Overrides as given (for the report).
    pub overrides: Vec<(String, String)>,
    /// The full parameter set after the preset and the overrides (SI units).
    #[serde(skip)]
    pub params: ModelParams,
    /// Every operating speed the study runs at, ascending, in rpm.
    pub speeds_rpm: Vec<f64>,
    /// The operating speed range (ascending; every one is also in `speeds_rpm`), if given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_range_rpm: Option<Vec<f64>>,
    /// The integrator and window settings (`[simulation]`).
    pub settings: SimSettings,
    /// A user's command model (`[model] command`), evaluated instead of the gear model; `params`
    /// then stay the default preset's and are never evaluated.
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "command_or_none"
    )]
    pub command: Option<std::sync::Arc<super::command_spec::CommandSpec>>,
}

fn command_or_none<S: serde::Serializer>(
    c: &Option<std::sync::Arc<super::command_spec::CommandSpec>>,
    s: S,
) -> Result<S::Ok, S::Error> {
    c.as_deref().serialize(s)
}

/// `[surrogate]`: how the interval surrogate is fitted and checked. The analyses use every setting;
/// the allocation its `order` (at most 4) and `warn_relative_error`.
#[derive(Debug, Clone, Serialize)]
pub struct SurrogateSettings {
    /// Polynomial order k of the surrogates.
    pub order: u32,
    /// Tensor or total-degree basis.
    pub basis: BasisKind,
    /// Collocation or least squares.
    pub fit: FitKind,
    /// Least squares: points = oversampling × number of terms.
    pub oversampling: f64,
    /// Whether the surrogates are validated against true-model points.
    pub validation: bool,
    /// Brute-force validation points per parameter in 1-D.
    pub brute_force_points: u32,
    /// Random validation points added to the 5^m grid (m ≤ 3).
    pub random_points: u32,
    /// Relative fit error above which an output is flagged; the target validated error of each
    /// interval row, as a fraction of its width.
    pub warn_relative_error: f64,
    /// Most sub-boxes per interval row when its validation fails.
    pub max_pieces: u32,
    /// Most true-model evaluations per speed for refits and subdivisions.
    pub refinement_budget: u32,
}

/// The interval analyses of a study: its uncertain parameters and what is bounded over their boxes
/// (`[analyses]`).
#[derive(Debug, Clone, Serialize)]
pub struct Analyses {
    /// The uncertain parameters with their boxes, in study order.
    pub uncertain: Vec<Uncertain>,
    /// The natural-frequency modes to plot (1-based); `None` without the analysis.
    pub natural_frequency_modes: Option<Vec<u32>>,
    /// The channels banded by the response envelopes (empty without the analysis).
    pub envelope_channels: Vec<Channel>,
    /// Every how many simulation samples the envelopes keep one.
    pub envelope_stride: usize,
    /// The metrics bounded by the mean-value intervals (empty without the analysis).
    pub mean_value_metrics: Vec<Metric>,
    /// `[analyses.campbell]`, if asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campbell: Option<CampbellSettings>,
    /// `[analyses.speed_sweep]` metrics (bounded at the widest box at every speed of the range).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub sweep_metrics: Vec<Metric>,
}

/// A study without analyses serialises the analyses' keys empty, as results.json always has.
fn analyses_or_none<S: serde::Serializer>(a: &Option<Analyses>, s: S) -> Result<S::Ok, S::Error> {
    const NONE: Analyses = Analyses {
        uncertain: Vec::new(),
        natural_frequency_modes: None,
        envelope_channels: Vec::new(),
        envelope_stride: 1,
        mean_value_metrics: Vec::new(),
        campbell: None,
        sweep_metrics: Vec::new(),
    };
    a.as_ref().unwrap_or(&NONE).serialize(s)
}

impl Study {
    /// An error about the report folder (found when it is checked on disk), at `output_dir`'s
    /// line, or `name`'s for the default folder.
    pub fn output_dir_error(&self, message: impl std::fmt::Display) -> StudyError {
        StudyError {
            file: self.source.source_path.clone(),
            line: self.source.output_dir_line,
            key: "output_dir".into(),
            message: message.to_string(),
        }
    }
}

impl Analyses {
    /// Number of analysis boxes (deviation-rate groups).
    pub fn box_count(&self) -> usize {
        self.uncertain.first().map_or(0, |u| u.boxes.len())
    }

    /// The widest box (the surrogate's fit box): (lo, hi) per uncertain parameter.
    pub fn widest_box(&self) -> Vec<(f64, f64)> {
        self.uncertain
            .iter()
            .map(|u| *u.boxes.last().expect("validated: at least one box"))
            .collect()
    }

    /// The uncertain parameters' keys, in study order.
    pub fn keys(&self) -> Vec<String> {
        self.uncertain.iter().map(|u| u.key.clone()).collect()
    }

    /// The metrics the analyses bound at each speed: the mean-value metrics, then the speed
    /// sweep's that are not among them.
    pub fn response_metrics(&self) -> Vec<Metric> {
        let mut m = self.mean_value_metrics.clone();
        for s in &self.sweep_metrics {
            if !m.contains(s) {
                m.push(*s);
            }
        }
        m
    }

    /// The speeds of `speeds_rpm` the analyses run at: every speed when they simulate responses or
    /// draw a Campbell diagram (whose bands are computed at each speed of the range, to show they do
    /// not change), else the first (natural frequencies alone do not depend on the speed).
    pub fn analysed_speeds<'s>(&self, speeds_rpm: &'s [f64]) -> &'s [f64] {
        if self.needs_response() || self.campbell.is_some() {
            speeds_rpm
        } else {
            &speeds_rpm[..1]
        }
    }

    /// Whether the analyses simulate the response (a metric or a channel is asked for); else they
    /// need the natural frequencies only, which do not depend on the speed.
    pub fn needs_response(&self) -> bool {
        !self.mean_value_metrics.is_empty()
            || !self.sweep_metrics.is_empty()
            || !self.envelope_channels.is_empty()
    }

    /// Whether any analysis is asked for.
    fn asks_anything(&self) -> bool {
        self.natural_frequency_modes.is_some() || self.campbell.is_some() || self.needs_response()
    }
}

/// The study's speeds and where they were given.
struct OperatingSpeeds {
    /// Every speed of `speeds_rpm` and of the range (ascending when a range is given).
    speeds: Vec<f64>,
    range: Option<Vec<f64>>,
    /// The span and key that errors about the speeds name.
    span: std::ops::Range<usize>,
    key: &'static str,
}

const RANGE_KEY: &str = "operating.speed_range_rpm";
const LIST_KEY: &str = "operating.speeds_rpm";

/// `[operating]`: `speeds_rpm`, `speed_range_rpm` or both, each speed a valid model speed, at most
/// [`limits::MAX_SPEEDS`] in all, no two rounding to the same whole rpm.
fn operating_speeds(
    src: &Source,
    op: &super::schema::OperatingSection,
    params: &ModelParams,
) -> Result<OperatingSpeeds, StudyError> {
    let mut speeds = match &op.speeds_rpm {
        Some(sp) => listed_speeds(src, sp, params)?,
        None => Vec::new(),
    };
    let range = match &op.speed_range_rpm {
        Some(r) => Some(speed_range(src, r, params)?),
        None => None,
    };
    let (span, key) = match (&op.speed_range_rpm, &op.speeds_rpm) {
        (Some(r), _) => (r.span(), RANGE_KEY),
        (None, Some(sp)) => (sp.span(), LIST_KEY),
        (None, None) => {
            return Err(src.error(
                LIST_KEY,
                "missing field `speeds_rpm` (or `speed_range_rpm`): give speeds_rpm = [...] or speed_range_rpm = { from, to, points }",
            ))
        }
    };
    if let Some(r) = &range {
        for s in r {
            if !speeds.contains(s) {
                speeds.push(*s);
            }
        }
        speeds.sort_by(f64::total_cmp);
        at_most(
            src,
            &span,
            key,
            "speeds (speeds_rpm and the range together)",
            speeds.len() as u128,
            limits::MAX_SPEEDS as u128,
        )?;
    }
    // Report files and constraint names carry the speed in whole rpm: two speeds that round to the
    // same whole number would overwrite each other's files.
    let whole_rpm: Vec<String> = speeds.iter().map(|s| format!("{s:.0}")).collect();
    if let Some(dup) = first_repeat(&whole_rpm) {
        return Err(src.error_at(
            &span,
            key,
            format!("two speeds round to {dup} rpm (each speed must differ by at least 1 rpm: report files are named by whole rpm)"),
        ));
    }
    Ok(OperatingSpeeds {
        speeds,
        range,
        span,
        key,
    })
}

/// `speeds_rpm`: at least one speed, at most [`limits::MAX_SPEEDS`], each a valid model speed.
fn listed_speeds(
    src: &Source,
    sp: &toml::Spanned<Vec<f64>>,
    params: &ModelParams,
) -> Result<Vec<f64>, StudyError> {
    if sp.get_ref().is_empty() {
        return Err(src.error_at(&sp.span(), LIST_KEY, "give at least one speed"));
    }
    at_most(
        src,
        &sp.span(),
        LIST_KEY,
        "speeds",
        sp.get_ref().len() as u128,
        limits::MAX_SPEEDS as u128,
    )?;
    for s in sp.get_ref() {
        GearBearing::new(params, *s).map_err(|e| src.error_at(&sp.span(), LIST_KEY, e))?;
    }
    Ok(sp.get_ref().clone())
}

/// `speed_range_rpm`: an evenly spaced grid or an ascending list, each a valid model speed.
fn speed_range(
    src: &Source,
    r: &toml::Spanned<super::schema::SpeedRangeSpec>,
    params: &ModelParams,
) -> Result<Vec<f64>, StudyError> {
    use super::schema::SpeedRangeSpec;
    let span = r.span();
    let err = |k: &str, m: String| src.error_at(&span, &format!("{RANGE_KEY}{k}"), m);
    let list = match r.get_ref() {
        SpeedRangeSpec::Grid { from, to, points } => grid_speeds(&err, *from, *to, *points)?,
        SpeedRangeSpec::List(v) => {
            if v.len() < 2 {
                return Err(err(
                    "",
                    format!("a list of {} speed(s): give at least 2, ascending (or {{ from, to, points }})", v.len()),
                ));
            }
            at_most(
                src,
                &span,
                RANGE_KEY,
                "speeds in the range",
                v.len() as u128,
                limits::MAX_SPEEDS as u128,
            )?;
            if let Some(w) = v
                .windows(2)
                .find(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
            {
                return Err(err(
                    "",
                    format!(
                        "the speeds must be strictly ascending: {} is followed by {}",
                        w[0], w[1]
                    ),
                ));
            }
            v.clone()
        }
    };
    for s in &list {
        GearBearing::new(params, *s).map_err(|e| err("", e.to_string()))?;
    }
    Ok(list)
}

/// `{ from, to, points }`: `points` evenly spaced speeds from `from` to `to`, both ends included
/// (`err` names a field of the range).
fn grid_speeds(
    err: &dyn Fn(&str, String) -> StudyError,
    from: f64,
    to: f64,
    points: i64,
) -> Result<Vec<f64>, StudyError> {
    if !(from.is_finite() && to.is_finite() && from < to) {
        return Err(err(
            ".from",
            format!("from = {from} must be below to = {to} (rpm)"),
        ));
    }
    let max = limits::MAX_SPEEDS as i64;
    if !(2..=max).contains(&points) {
        return Err(err(
            ".points",
            format!(
                "points = {points} must be in 2..={max} (the speeds of the range, ends included)"
            ),
        ));
    }
    let step = (to - from) / (points - 1) as f64;
    Ok((0..points)
        .map(|i| {
            if i == points - 1 {
                to
            } else {
                from + i as f64 * step
            }
        })
        .collect())
}

pub(crate) fn validate(src: &Source, f: StudyFile) -> Result<Study, StudyError> {
    let source = study_source(src, &f)?;
    let model = model_setup(src, &f)?;
    let uncertain = uncertain_parameters(src, &f.uncertain, &model.params)?;
    let surrogate = surrogate_settings(src, &f.surrogate)?;
    let asked = analyses(src, &f.analyses, &model)?;
    let allocation = match &f.allocation {
        Some(a) => Some(super::allocation::validate_allocation(
            src,
            a,
            &model.params,
            model.command.as_deref(),
            &model.speeds_rpm,
            model.speed_range_rpm.as_deref(),
        )?),
        None => None,
    };
    let analyses = analyses_over(src, asked, uncertain)?;
    let output_dir = match &f.output_dir {
        Some(d) => output_dir(src, d)?,
        None => PathBuf::from("reports").join(&source.name),
    };
    let span = f.output_dir.as_ref().map_or(f.name.span(), |d| d.span());
    let source = StudySource {
        output_dir_line: Some(super::schema::line_of(src.text, &span)),
        ..source
    };
    Ok(Study {
        source,
        model,
        surrogate,
        analyses,
        on_failure: f.on_failure,
        output_dir,
        allocation,
    })
}

/// The file's header: `schema_version` (this build's), `name` (it names the report folder),
/// `title` and `description` within their lengths, and the text's path and hash.
fn study_source(src: &Source, f: &StudyFile) -> Result<StudySource, StudyError> {
    if *f.schema_version.get_ref() != SCHEMA_VERSION {
        return Err(src.error_at(
            &f.schema_version.span(),
            "schema_version",
            format!(
                "this build reads schema_version = {SCHEMA_VERSION}, the file says {}",
                f.schema_version.get_ref()
            ),
        ));
    }
    text_at_most(
        src,
        &f.name.span(),
        "name",
        f.name.get_ref(),
        limits::MAX_NAME_CHARS,
    )?;
    let name = f.name.get_ref().trim().to_string();
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(src.error_at(
            &f.name.span(),
            "name",
            format!("'{name}' must be non-empty and use only letters, digits, '-' and '_' (it names the report folder)"),
        ));
    }
    for (key, text) in [("title", &f.title), ("description", &f.description)] {
        if let Some(t) = text {
            let max = if key == "title" {
                limits::MAX_TITLE_CHARS
            } else {
                limits::MAX_TEXT_CHARS
            };
            text_at_most(src, &(0..0), key, t, max)?;
        }
    }
    Ok(StudySource {
        title: f.title.clone().unwrap_or_else(|| name.clone()),
        name,
        description: f.description.clone().unwrap_or_default(),
        source_path: src.path.to_path_buf(),
        source_sha256: crate::report::sha256_hex(src.text.as_bytes()),
        output_dir_line: None,
    })
}

/// `[model]`, `[operating]` and `[simulation]`: the model's parameters, its speeds and how each
/// simulation is integrated, every simulation's steady window within its size limit.
fn model_setup(src: &Source, f: &StudyFile) -> Result<ModelSetup, StudyError> {
    if let Some(wire) = f.model.command_wire() {
        return command_setup(src, f, &wire);
    }
    let (preset, params, overrides) = model_params(src, &f.model)?;
    let speeds = operating_speeds(src, &f.operating, &params)?;
    let settings = match &f.simulation {
        Some(s) => {
            s.get_ref()
                .validate()
                .map_err(|e| src.error_at(&s.span(), "simulation", e))?;
            s.get_ref().clone()
        }
        None => SimSettings::default(),
    };
    window_samples_at_most(src, &f.simulation, &params, &settings, &speeds)?;
    Ok(ModelSetup {
        preset: preset.name().to_string(),
        overrides,
        params,
        speeds_rpm: speeds.speeds,
        speed_range_rpm: speeds.range,
        settings,
        command: None,
    })
}

/// `[model] command = [...]`: a command model (no `preset`, `set` or `[simulation]`, and none of the
/// gear model's analyses), its speeds checked as operating conditions.
fn command_setup(
    src: &Source,
    f: &StudyFile,
    wire: &super::command_spec::CommandWire,
) -> Result<ModelSetup, StudyError> {
    let gear_only = [
        (f.model.preset.is_some(), "model.preset"),
        (!f.model.set.is_empty(), "model.set"),
        (f.simulation.is_some(), "simulation"),
    ];
    if let Some((_, key)) = gear_only.iter().find(|(given, _)| *given) {
        return Err(src.error(
            key,
            "is a key of the built-in gear model; a command model ([model] command) takes none",
        ));
    }
    gear_analyses_absent(src, f)?;
    let command = super::command_spec::validate_command(src, wire)?;
    let params = Preset::from_name("song2025")
        .map_err(|e| src.error("model", e))?
        .params();
    let speeds = operating_speeds(src, &f.operating, &params)?;
    Ok(ModelSetup {
        preset: String::new(),
        overrides: Vec::new(),
        params,
        speeds_rpm: speeds.speeds,
        speed_range_rpm: speeds.range,
        settings: SimSettings::default(),
        command: Some(std::sync::Arc::new(command)),
    })
}

/// A command model refuses the interval analyses (`[[uncertain]]`, `[analyses]`): natural
/// frequencies, Campbell and run-up are the gear model's, and the others are not yet wired to a
/// command model's outputs.
fn gear_analyses_absent(src: &Source, f: &StudyFile) -> Result<(), StudyError> {
    let a = &f.analyses;
    let asked = [
        (
            a.natural_frequencies.is_some(),
            "analyses.natural_frequencies",
            "the gear model's natural frequencies",
        ),
        (
            a.campbell.is_some(),
            "analyses.campbell",
            "the gear model's Campbell diagram",
        ),
        (
            a.speed_sweep.is_some(),
            "analyses.speed_sweep",
            "the gear model's run-up (speed sweep)",
        ),
        (
            a.response_envelopes.is_some(),
            "analyses.response_envelopes",
            "the gear model's time series",
        ),
        (
            a.mean_value_intervals.is_some(),
            "analyses.mean_value_intervals",
            "interval analyses, which are not available for a command model yet (use [allocation])",
        ),
        (
            !f.uncertain.is_empty(),
            "uncertain",
            "interval analyses, which are not available for a command model yet (use [allocation])",
        ),
    ];
    match asked.iter().find(|(given, _, _)| *given) {
        Some((_, key, what)) => Err(src.error(
            key,
            format!("a command model ([model] command) cannot run {what}"),
        )),
        None => Ok(()),
    }
}

/// The overrides of `[model] set`, as given: (key, value).
type Overrides = Vec<(String, String)>;

/// `[model]`: the preset with its overrides (as given, for the report), valid parameters and a
/// possible geometry.
fn model_params(
    src: &Source,
    m: &super::schema::ModelSection,
) -> Result<(Preset, ModelParams, Overrides), StudyError> {
    let Some(preset_name) = &m.preset else {
        return Err(src.error(
            "model.preset",
            "missing field `preset` (or `command` for a model of your own)",
        ));
    };
    let preset = Preset::from_name(preset_name.get_ref())
        .map_err(|e| src.error_at(&preset_name.span(), "model.preset", e))?;
    let mut params = preset.params();
    let mut overrides = Vec::new();
    for (k, v) in &m.set {
        let key = format!("model.set.{}", k.get_ref());
        let r = match v.get_ref() {
            SetValue::Number(x) => params.set(k.get_ref(), *x),
            SetValue::Text(t) => params.set_text(k.get_ref(), t),
        };
        r.map_err(|e| src.error_at(&k.span(), &key, e))?;
        overrides.push((
            k.get_ref().clone(),
            match v.get_ref() {
                SetValue::Number(x) => x.to_string(),
                SetValue::Text(t) => t.clone(),
            },
        ));
    }
    params.validate().map_err(|e| src.error("model.set", e))?;
    geometry(src, m, &params)?;
    Ok((preset, params, overrides))
}

/// The gear pair's geometry (eq 3 defined, contact ratio ≥ 1): an impossible one blames the first
/// geometric override, else the preset.
fn geometry(
    src: &Source,
    m: &super::schema::ModelSection,
    params: &ModelParams,
) -> Result<(), StudyError> {
    let Err(e) = crate::model::geometry::GearPair::new(
        params.pinion_teeth,
        params.gear_teeth,
        params.module,
        params.pressure_angle,
        params.centre_distance,
    ) else {
        return Ok(());
    };
    let geometric = [
        "module_mm",
        "pinion_teeth",
        "gear_teeth",
        "pressure_angle_deg",
        "centre_distance_mm",
    ];
    let (span, key) = m
        .set
        .keys()
        .find(|k| geometric.contains(&k.get_ref().as_str()))
        .map(|k| (k.span(), format!("model.set.{}", k.get_ref())))
        .unwrap_or((
            m.preset.as_ref().map_or(0..0, |p| p.span()),
            "model.preset".into(),
        ));
    Err(src.error_at(&span, &key, format!("impossible geometry: {e}")))
}

/// Every simulation's steady window within [`limits::MAX_WINDOW_SAMPLES`] samples, at each speed
/// (blaming `[simulation]`, else the speeds).
fn window_samples_at_most(
    src: &Source,
    simulation: &Option<toml::Spanned<SimSettings>>,
    params: &ModelParams,
    settings: &SimSettings,
    speeds: &OperatingSpeeds,
) -> Result<(), StudyError> {
    for &s in &speeds.speeds {
        let model =
            GearBearing::new(params, s).map_err(|e| src.error_at(&speeds.span, speeds.key, e))?;
        let n = crate::simulate::Sampling::of(&model, settings).n_window as u128;
        let (span, key) = match simulation {
            Some(sim) => (sim.span(), "simulation"),
            None => (speeds.span.clone(), speeds.key),
        };
        at_most(
            src,
            &span,
            key,
            &format!("samples in one simulation's steady window at {s} rpm (window_revolutions × samples_per_mesh_period × mesh periods per window; about {} bytes each)", limits::BYTES_PER_WINDOW_SAMPLE),
            n,
            limits::MAX_WINDOW_SAMPLES as u128,
        )?;
    }
    Ok(())
}

/// `[[uncertain]]`: at most 6 parameters, each valid ([`uncertain_parameter`]), all with the same
/// number of boxes.
fn uncertain_parameters(
    src: &Source,
    specs: &[super::schema::UncertainSpec],
    params: &ModelParams,
) -> Result<Vec<Uncertain>, StudyError> {
    if specs.len() > 6 {
        return Err(src.error(
            "uncertain",
            format!(
                "{} uncertain parameters: at most 6 are supported",
                specs.len()
            ),
        ));
    }
    let mut uncertain = Vec::new();
    for u in specs {
        let one = uncertain_parameter(src, u, params, &uncertain)?;
        uncertain.push(one);
    }
    if let Some(first) = uncertain.first() {
        if uncertain.iter().any(|u| u.boxes.len() != first.boxes.len()) {
            return Err(src.error(
                "uncertain",
                "every uncertain parameter must have the same number of boxes (deviation rates)",
            ));
        }
    }
    Ok(uncertain)
}

/// `value`, if `ok`; else an error at its span naming `key`, with `message(value)`.
fn checked<T: Copy>(
    src: &Source,
    value: &toml::Spanned<T>,
    key: &str,
    ok: impl Fn(T) -> bool,
    message: impl Fn(T) -> String,
) -> Result<T, StudyError> {
    let v = *value.get_ref();
    if ok(v) {
        Ok(v)
    } else {
        Err(src.error_at(&value.span(), key, message(v)))
    }
}

/// `[surrogate]`, each setting within its range.
fn surrogate_settings(
    src: &Source,
    sur: &super::schema::SurrogateSpec,
) -> Result<SurrogateSettings, StudyError> {
    let order = checked(
        src,
        &sur.order,
        "surrogate.order",
        |o| (1..=12).contains(&o),
        |o| format!("order {o} must be in 1..=12"),
    )?;
    let max_oversampling = limits::MAX_OVERSAMPLING;
    let oversampling = checked(
        src,
        &sur.oversampling,
        "surrogate.oversampling",
        |x| x.is_finite() && (1.5..=max_oversampling).contains(&x),
        |x| format!("{x} must be in [1.5, {max_oversampling}]"),
    )?;
    let max_points = limits::MAX_BRUTE_FORCE_POINTS;
    let brute_force_points = checked(
        src,
        &sur.brute_force_points,
        "surrogate.brute_force_points",
        |n| (9..=max_points).contains(&n),
        |n| format!("{n} must be in 9..={max_points}"),
    )?;
    // `random_points` has no span of its own (a plain integer): name the section.
    at_most(
        src,
        &(0..0),
        "surrogate.random_points",
        "random validation points",
        sur.random_points as u128,
        limits::MAX_RANDOM_POINTS as u128,
    )?;
    let (warn_relative_error, max_pieces, refinement_budget) = refinement_limits(src, sur)?;
    Ok(SurrogateSettings {
        order,
        basis: sur.basis,
        fit: sur.fit,
        oversampling,
        validation: sur.validation,
        brute_force_points,
        random_points: sur.random_points,
        warn_relative_error,
        max_pieces,
        refinement_budget,
    })
}

/// `[surrogate]`'s refinement limits, each within its range: the relative error that flags a fit,
/// the most pieces of a subdivided box and the refinement's evaluation budget.
fn refinement_limits(
    src: &Source,
    sur: &super::schema::SurrogateSpec,
) -> Result<(f64, u32, u32), StudyError> {
    let warn_relative_error = checked(
        src,
        &sur.warn_relative_error,
        "surrogate.warn_relative_error",
        |x| x > 0.0 && x < 1.0,
        |x| format!("{x} must be in (0, 1)"),
    )?;
    let max_pieces = checked(
        src,
        &sur.max_pieces,
        "surrogate.max_pieces",
        |n| (1..=limits::MAX_PIECES).contains(&n),
        |n| format!("{n} must be in 1..={}", limits::MAX_PIECES),
    )?;
    let refinement_budget = checked(
        src,
        &sur.refinement_budget,
        "surrogate.refinement_budget",
        |n| n <= limits::MAX_REFINEMENT_BUDGET,
        |n| format!("{n} evaluations: at most {}", limits::MAX_REFINEMENT_BUDGET),
    )?;
    Ok((warn_relative_error, max_pieces, refinement_budget))
}

/// The analyses asked for, over the uncertain parameters: `None` without any, and asking for an
/// analysis without them is an error.
fn analyses_over(
    src: &Source,
    asked: Analyses,
    uncertain: Vec<Uncertain>,
) -> Result<Option<Analyses>, StudyError> {
    if !uncertain.is_empty() {
        return Ok(Some(Analyses { uncertain, ..asked }));
    }
    if asked.asks_anything() {
        return Err(src.error(
            "uncertain",
            "the analyses need at least one [[uncertain]] parameter",
        ));
    }
    Ok(None)
}

/// `output_dir`: a folder path whose last component is a plain name (not "", ".", ".." or "/"), so
/// that the report folder is never the working directory or one of its parents. Whether an existing
/// folder there may be replaced is decided when the report is written (only a geartol report may).
fn output_dir(src: &Source, d: &toml::Spanned<String>) -> Result<PathBuf, StudyError> {
    let text = d.get_ref();
    if text.len() > limits::MAX_PATH_BYTES {
        return Err(src.error_at(
            &d.span(),
            "output_dir",
            format!("is longer than {} bytes", limits::MAX_PATH_BYTES),
        ));
    }
    let path = PathBuf::from(text);
    let last_is_name = matches!(
        path.components().next_back(),
        Some(std::path::Component::Normal(_))
    );
    let refuse = |why: &str| {
        src.error_at(
            &d.span(),
            "output_dir",
            format!("{}: {why}", text.escape_debug()),
        )
    };
    if text.chars().any(char::is_control) {
        return Err(refuse("contains a control character (a newline, a tab or a NUL): a report folder needs a plain name"));
    }
    if text.starts_with('~') {
        return Err(refuse("starts with '~', which geartol does not expand (only a shell does): give the path relative to the working directory, or in full"));
    }
    if text.trim().is_empty() || !last_is_name || text.ends_with("/.") {
        return Err(refuse("must end in a folder name of its own (not \"\", \".\", \"..\" or \"/\"): the report folder is replaced on every run"));
    }
    Ok(path)
}

/// One `[[uncertain]]` entry: its key, nominal and boxes (narrowest first), every corner inside the
/// key's range; `seen` are the entries before it (a key listed twice is an error).
fn uncertain_parameter(
    src: &Source,
    u: &super::schema::UncertainSpec,
    params: &ModelParams,
    seen: &[Uncertain],
) -> Result<Uncertain, StudyError> {
    let key = u.parameter.get_ref();
    let spec = ParamSpec::find(key)
        .map_err(|e| src.error_at(&u.parameter.span(), "uncertain.parameter", e))?;
    let nominal = match &u.nominal {
        Some(n) => {
            spec.check(*n.get_ref())
                .map_err(|e| src.error_at(&n.span(), "uncertain.nominal", e))?;
            *n.get_ref()
        }
        None => (spec.get)(params) / spec.scale,
    };
    let given = [
        u.deviation_rates.is_some(),
        u.interval.is_some(),
        u.half_width.is_some(),
    ]
    .iter()
    .filter(|&&b| b)
    .count();
    if given != 1 {
        return Err(src.error_at(
            &u.parameter.span(),
            "uncertain",
            format!("parameter {key}: give exactly one of deviation_rates, interval or half_width"),
        ));
    }
    let (boxes, rates) = parameter_boxes(src, u, key, nominal)?;
    check_boxes(src, u, spec, &boxes)?;
    if seen.iter().any(|x| x.key == *key) {
        return Err(src.error_at(
            &u.parameter.span(),
            "uncertain.parameter",
            format!("{key} is listed twice"),
        ));
    }
    Ok(Uncertain {
        key: key.clone(),
        unit: spec.unit,
        nominal,
        boxes,
        rates,
    })
}

/// An `[[uncertain]]` entry's boxes: each a fit box of the surrogate, so it must have a width in
/// floating point, and every corner of the widest (the last) a valid parameter value.
fn check_boxes(
    src: &Source,
    u: &super::schema::UncertainSpec,
    spec: &ParamSpec,
    boxes: &[(f64, f64)],
) -> Result<(), StudyError> {
    let key = u.parameter.get_ref();
    for &(lo, hi) in boxes {
        super::limits::has_width(key, lo, hi).map_err(|m| {
            let (span, what) = box_source(u);
            src.error_at(&span, &format!("uncertain.{what}"), m)
        })?;
    }
    let (lo, hi) = *boxes.last().expect("non-empty");
    for v in [lo, hi] {
        spec.check(v).map_err(|e| {
            src.error_at(
                &u.parameter.span(),
                "uncertain",
                format!("the box of {key} leaves the allowed range: {e}"),
            )
        })?;
    }
    Ok(())
}

/// The span and key (under `uncertain.`) that define an `[[uncertain]]` entry's boxes.
fn box_source(u: &super::schema::UncertainSpec) -> (std::ops::Range<usize>, &'static str) {
    if let Some(r) = &u.deviation_rates {
        (r.span(), "deviation_rates")
    } else if let Some(iv) = &u.interval {
        (iv.span(), "interval")
    } else if let Some(h) = &u.half_width {
        (h.span(), "half_width")
    } else {
        (u.parameter.span(), "parameter")
    }
}

/// Boxes `(lo, hi)`, narrowest first, with their deviation rates.
type BoxesAndRates = (Vec<(f64, f64)>, Vec<f64>);

/// The boxes of one `[[uncertain]]` entry (narrowest first) with their deviation rates, from its
/// `deviation_rates`, `interval` or `half_width` (exactly one is given).
fn parameter_boxes(
    src: &Source,
    u: &super::schema::UncertainSpec,
    key: &str,
    nominal: f64,
) -> Result<BoxesAndRates, StudyError> {
    if let Some(r) = &u.deviation_rates {
        deviation_rate_boxes(src, r, key, nominal)
    } else if let Some(iv) = &u.interval {
        let [lo, hi] = *iv.get_ref();
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(src.error_at(
                &iv.span(),
                "uncertain.interval",
                format!("interval [{lo}, {hi}] must have lo < hi"),
            ));
        }
        Ok((vec![(lo, hi)], vec![rate_of(0.5 * (hi - lo), nominal)]))
    } else {
        let h = u.half_width.as_ref().expect("one of three");
        let hw = *h.get_ref();
        if !(hw.is_finite() && hw > 0.0) {
            return Err(src.error_at(
                &h.span(),
                "uncertain.half_width",
                format!("half_width {hw} must be > 0"),
            ));
        }
        Ok((
            vec![(nominal - hw, nominal + hw)],
            vec![rate_of(hw, nominal)],
        ))
    }
}

/// The deviation rate of a box of half-width `half` about `nominal` (NaN about 0).
fn rate_of(half: f64, nominal: f64) -> f64 {
    if nominal != 0.0 {
        half / nominal.abs()
    } else {
        f64::NAN
    }
}

/// `deviation_rates`: distinct rates in (0, 1) about a non-zero nominal, at most
/// [`limits::MAX_DEVIATION_RATES`]; the boxes `nominal·(1 ± rate)`, narrowest first, with their
/// rates.
fn deviation_rate_boxes(
    src: &Source,
    r: &toml::Spanned<Vec<f64>>,
    key: &str,
    nominal: f64,
) -> Result<BoxesAndRates, StudyError> {
    const KEY: &str = "uncertain.deviation_rates";
    let mut rates = r.get_ref().clone();
    at_most(
        src,
        &r.span(),
        KEY,
        "deviation rates",
        rates.len() as u128,
        limits::MAX_DEVIATION_RATES as u128,
    )?;
    if let Some(dup) = first_repeat(&rates) {
        return Err(src.error_at(&r.span(), KEY, format!("rate {dup} is listed twice")));
    }
    if rates.is_empty() {
        return Err(src.error_at(&r.span(), KEY, "give at least one rate"));
    }
    for &x in &rates {
        if !(x.is_finite() && x > 0.0 && x < 1.0) {
            return Err(src.error_at(
                &r.span(),
                KEY,
                format!("rate {x} must be in (0, 1) (a relative half-width, 0.2 = ±20 %)"),
            ));
        }
    }
    if nominal == 0.0 {
        return Err(src.error_at(&r.span(), KEY, format!("parameter {key} has nominal 0: deviation rates need a non-zero nominal; give half_width instead")));
    }
    rates.sort_by(f64::total_cmp);
    let boxes = rates
        .iter()
        .map(|r| {
            let a = nominal * (1.0 - r);
            let b = nominal * (1.0 + r);
            (a.min(b), a.max(b))
        })
        .collect();
    Ok((boxes, rates))
}

/// `[analyses]`: modes, envelope channels (and their stride through the simulation's samples),
/// mean-value and speed-sweep metrics, each known and listed once, and a Campbell diagram; the
/// range analyses need an operating speed range. The uncertain parameters are filled in by
/// [`analyses_over`].
fn analyses(
    src: &Source,
    spec: &super::schema::AnalysesSpec,
    model: &ModelSetup,
) -> Result<Analyses, StudyError> {
    let natural_frequency_modes = match &spec.natural_frequencies {
        Some(nf) => Some(mode_list(
            src,
            &nf.modes,
            "analyses.natural_frequencies.modes",
        )?),
        None => None,
    };
    let campbell = match &spec.campbell {
        Some(c) => Some(campbell_settings(src, c.get_ref())?),
        None => None,
    };
    let (envelope_channels, envelope_stride) = match &spec.response_envelopes {
        Some(env) => response_envelopes(src, env, &model.settings)?,
        None => (Vec::new(), 1),
    };
    let mean_value_metrics = match &spec.mean_value_intervals {
        Some(mv) => metric_list(src, &mv.metrics, "analyses.mean_value_intervals.metrics")?,
        None => Vec::new(),
    };
    let sweep_metrics = match &spec.speed_sweep {
        Some(sw) => speed_sweep_metrics(src, sw.get_ref())?,
        None => Vec::new(),
    };
    if model.speed_range_rpm.is_none() {
        range_analyses_absent(src, spec)?;
    }
    Ok(Analyses {
        uncertain: Vec::new(),
        natural_frequency_modes,
        envelope_channels,
        envelope_stride,
        mean_value_metrics,
        campbell,
        sweep_metrics,
    })
}

/// `[analyses.campbell]`: its modes and mesh harmonics (1..=[`MAX_HARMONIC`], each once).
fn campbell_settings(
    src: &Source,
    c: &super::schema::CampbellSpec,
) -> Result<CampbellSettings, StudyError> {
    let modes = mode_list(src, &c.modes, "analyses.campbell.modes")?;
    let harmonics = c.harmonics.get_ref().clone();
    let key = "analyses.campbell.harmonics";
    if harmonics.is_empty() || harmonics.iter().any(|k| !(1..=MAX_HARMONIC).contains(k)) {
        return Err(src.error_at(
            &c.harmonics.span(),
            key,
            format!("harmonics are whole numbers 1..={MAX_HARMONIC} (1: the mesh frequency), at least one"),
        ));
    }
    if let Some(dup) = first_repeat(&harmonics) {
        return Err(src.error_at(
            &c.harmonics.span(),
            key,
            format!("harmonic {dup} is listed twice"),
        ));
    }
    Ok(CampbellSettings { modes, harmonics })
}

/// `[analyses.response_envelopes]`: known channels, each once, at least one, and the stride
/// through the simulation's samples (its `samples_per_mesh_period` must divide the simulation's).
fn response_envelopes(
    src: &Source,
    env: &super::schema::EnvelopesSpec,
    settings: &SimSettings,
) -> Result<(Vec<Channel>, usize), StudyError> {
    const KEY: &str = "analyses.response_envelopes.channels";
    let names = env.channels.get_ref();
    distinct_names(
        src,
        &env.channels.span(),
        KEY,
        "channel",
        names,
        crate::simulate::series::CHANNELS.len(),
    )?;
    let mut channels = Vec::new();
    for name in names {
        let c = Channel::from_name(name).ok_or_else(|| {
            let known: Vec<&str> = crate::simulate::series::CHANNELS
                .iter()
                .map(|c| c.name)
                .collect();
            src.error_at(
                &env.channels.span(),
                KEY,
                format!("unknown channel '{name}' (known: {})", known.join(", ")),
            )
        })?;
        channels.push(c);
    }
    if channels.is_empty() {
        return Err(src.error_at(&env.channels.span(), KEY, "give at least one channel"));
    }
    let per = *env.samples_per_mesh_period.get_ref();
    if per == 0 || !settings.samples_per_mesh_period.is_multiple_of(per) {
        return Err(src.error_at(
            &env.samples_per_mesh_period.span(),
            "analyses.response_envelopes.samples_per_mesh_period",
            format!(
                "{per} must divide the simulation's samples_per_mesh_period = {}",
                settings.samples_per_mesh_period
            ),
        ));
    }
    Ok((channels, (settings.samples_per_mesh_period / per) as usize))
}

/// `[analyses.speed_sweep]`: known metrics, each once, at least one.
fn speed_sweep_metrics(
    src: &Source,
    sw: &super::schema::MeanValuesSpec,
) -> Result<Vec<Metric>, StudyError> {
    let m = metric_list(src, &sw.metrics, "analyses.speed_sweep.metrics")?;
    if m.is_empty() {
        return Err(src.error_at(
            &sw.metrics.span(),
            "analyses.speed_sweep.metrics",
            "give at least one metric",
        ));
    }
    Ok(m)
}

/// Without an operating speed range: no Campbell diagram and no speed sweep.
fn range_analyses_absent(
    src: &Source,
    spec: &super::schema::AnalysesSpec,
) -> Result<(), StudyError> {
    for (span, key) in [
        (
            spec.campbell.as_ref().map(|c| c.span()),
            "analyses.campbell",
        ),
        (
            spec.speed_sweep.as_ref().map(|c| c.span()),
            "analyses.speed_sweep",
        ),
    ] {
        if let Some(span) = span {
            return Err(src.error_at(
                &span,
                key,
                "needs an operating speed range: add [operating] speed_range_rpm = { from, to, points }",
            ));
        }
    }
    Ok(())
}

/// Highest mesh harmonic a Campbell diagram may draw.
const MAX_HARMONIC: u32 = 20;

/// A list of modes: 1..=5, each at most once, at least one.
fn mode_list(
    src: &Source,
    modes: &toml::Spanned<Vec<u32>>,
    key: &str,
) -> Result<Vec<u32>, StudyError> {
    let list = modes.get_ref().clone();
    if list.is_empty() || list.len() > 5 || list.iter().any(|m| !(1..=5).contains(m)) {
        return Err(src.error_at(
            &modes.span(),
            key,
            "modes are 1..=5, each listed at most once",
        ));
    }
    if let Some(dup) = first_repeat(&list) {
        return Err(src.error_at(&modes.span(), key, format!("mode {dup} is listed twice")));
    }
    Ok(list)
}

/// A list of known metric names, each listed once.
fn metric_list(
    src: &Source,
    metrics: &toml::Spanned<Vec<String>>,
    key: &str,
) -> Result<Vec<Metric>, StudyError> {
    let names = metrics.get_ref();
    distinct_names(
        src,
        &metrics.span(),
        key,
        "metric",
        names,
        Metric::ALL.len(),
    )?;
    names
        .iter()
        .map(|m| {
            Metric::parse(m).ok_or_else(|| {
                src.error_at(
                    &metrics.span(),
                    key,
                    match crate::model::params::did_you_mean(m, Metric::ALL.map(Metric::name)) {
                        Some(k) => format!("unknown metric '{m}' (did you mean '{k}'?)"),
                        None => format!(
                            "unknown metric '{m}' (see the metric list in docs/study-files.md)"
                        ),
                    },
                )
            })
        })
        .collect()
}
