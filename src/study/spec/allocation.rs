//! The `[allocation]` section as validated domain types, and the allocator [`Problem`] it defines.
//!
//! A toleranced parameter is a model key with a nominal and either a half-width range [t_min, t_max]
//! priced by a convex cost model, or a catalogue of grades (each a half-width about the nominal or an
//! explicit interval, with a price). A constraint is one output (a metric or a natural frequency) at one
//! speed, whose interval bound over the tolerance box must stay on the right side of a limit. One
//! `[[allocation.constraints]]` entry with several speeds becomes one constraint per speed.

use super::catalogue_spec;
use super::command_spec::CommandSpec;
use super::limits::{self, at_most, first_repeat, text_at_most};
use super::output::Output;
use super::part_distribution::PartDistribution;
use super::schema::{
    AllocationSpec, ConstraintSpec, ParetoSpec, Source, StudyError, ToleranceSpec,
};
use crate::allocate::{
    AllocSettings, BoundSide, Constraint, CostModel, ParameterSpec, Problem, ProblemSpec, Process,
};
use crate::model::params::did_you_mean;
use crate::model::params::ParamSpec;
use crate::model::ModelParams;
use serde::Serialize;

pub use super::toleranced::{catalogue_axes, linked_with, ToleranceKind, Toleranced, Zone};

/// The boxes (centre, half-width per parameter) the allocator's design `(centre, t)` stands for:
/// a continuous tolerance or process at `t` spans its [`Zone`]; a catalogue grade's box is its own.
pub fn boxes(alloc: &AllocationStudy, centre: &[f64], t: &[f64]) -> (Vec<f64>, Vec<f64>) {
    alloc
        .tolerances
        .iter()
        .zip(centre.iter().zip(t))
        .map(|(p, (&c, &t))| match p.kind {
            ToleranceKind::Catalogue(_) => (c, t),
            _ => (c + p.zone.shift() * t, p.zone.radius() * t),
        })
        .unzip()
}

/// One constraint of the allocation problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintDef {
    /// Name in the tables (default `<output>_<bound>[_<speed>rpm]`).
    pub name: String,
    /// A metric or a natural frequency `f1_hz` … `f5_hz`.
    pub output: Output,
    /// The output's unit (the limit's).
    pub unit: String,
    /// Whether the bound must stay below (`upper`) or above (`lower`) the limit.
    pub bound: BoundSide,
    /// The limit, in the output's unit.
    pub limit: f64,
    /// Speed \[rpm\]; `None` for natural frequencies (evaluated at the first speed's equilibrium).
    pub speed_rpm: Option<f64>,
    /// Where it is evaluated: the index of its speed in the study's `speeds_rpm` (the first for
    /// natural frequencies).
    #[serde(skip)]
    pub speed: usize,
    /// The index of the `[[allocation.constraints]]` entry it comes from: the copies of one limit at
    /// several speeds share it (and move together on a Pareto front).
    #[serde(skip)]
    pub entry: usize,
    /// Why this limit (shown in the report; empty when none was given).
    pub reason: String,
    /// A statistical constraint's target `P(output on the admissible side) ≥ probability`;
    /// `None` for the worst case.
    pub probability: Option<f64>,
}

/// The validated `[allocation]` section.
#[derive(Debug, Clone, Serialize)]
pub struct AllocationStudy {
    /// The toleranced parameters, in study order.
    pub tolerances: Vec<Toleranced>,
    /// The gears whose tolerances buy one ISO 1328 class together (`class_of`,
    /// [`super::gear_class`]), pinion first.
    pub gear_classes: Vec<super::gear_class::GearClass>,
    /// The constraints, one per (constraint entry, speed), in problem order.
    pub constraints: Vec<ConstraintDef>,
    /// (constraint name, limits from tight to loose).
    pub pareto: Option<(String, Vec<f64>)>,
    /// Low-discrepancy true-model points per speed in each verification round (plus the box
    /// vertices).
    pub verification_points: u32,
    /// Most solve-and-verify rounds.
    pub verification_rounds: u32,
    /// Whether the derivative-free cross-check (Nelder–Mead from several starts) runs.
    pub compare_methods: bool,
    /// Re-solve on surrogates refitted around the verified design
    /// ([`crate::study::allocation::local_refit`]).
    pub local_refit: bool,
    /// Solve and verify the worst-case design beside the statistical one
    /// ([`crate::study::allocation::worst_case_companion`]): only with a probability limit.
    pub worst_case_companion: bool,
    /// Points per parameter of the grid search (0: off).
    pub grid_points: u32,
    /// Most grid combinations judged (a larger grid is sampled).
    pub grid_budget: u32,
    /// The allocation problem handed to the allocator (tolerances, costs, constraints).
    #[serde(skip)]
    pub problem: Problem,
}

/// A cost or catalogue [`SpecError`] as a study error at `span`: the error's own field path is the
/// key (it starts with `key`), the rest of its text the message, so the path is named once.
fn spec_error(
    src: &Source,
    span: &std::ops::Range<usize>,
    key: &str,
    e: crate::allocate::SpecError,
) -> StudyError {
    let text = e.to_string();
    match text.split_once(": ") {
        Some((field, message)) if field.starts_with(key) => src.error_at(span, field, message),
        _ => src.error_at(span, key, text),
    }
}

/// The tolerance zone (`side` or `deviation`) of a continuous tolerance or process.
fn zone(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
) -> Result<Zone, StudyError> {
    let zone = match (&t.side, &t.deviation) {
        (None, None) => return Ok(Zone::SYMMETRIC),
        (Some(s), Some(_)) => {
            return Err(src.error_at(&s.span(), &here("side"), "give side or deviation, not both"))
        }
        (Some(s), None) => side_zone(src, s, here)?,
        (None, Some(d)) => deviation_zone(src, d, here)?,
    };
    if t.catalogue.is_some() {
        let span = t
            .side
            .as_ref()
            .map(|s| s.span())
            .or(t.deviation.as_ref().map(|d| d.span()))
            .unwrap_or_default();
        return Err(src.error_at(
            &span,
            &here(if t.side.is_some() { "side" } else { "deviation" }),
            "a catalogue's grades give their own intervals (lower, upper): side/deviation apply to continuous tolerances and processes",
        ));
    }
    Ok(zone)
}

/// The zone of `side = "both" | "plus" | "minus"`.
fn side_zone(
    src: &Source,
    s: &toml::Spanned<String>,
    here: &dyn Fn(&str) -> String,
) -> Result<Zone, StudyError> {
    match s.get_ref().as_str() {
        "both" => Ok(Zone::SYMMETRIC),
        "plus" => Ok(Zone {
            lower: 0.0,
            upper: 1.0,
        }),
        "minus" => Ok(Zone {
            lower: -1.0,
            upper: 0.0,
        }),
        other => Err(src.error_at(
            &s.span(),
            &here("side"),
            format!("unknown side '{other}' (\"both\", \"plus\" or \"minus\")"),
        )),
    }
}

/// The zone of `deviation = [lower, upper]` (fractions of t, −1 ≤ lower ≤ 0 ≤ upper ≤ 1).
fn deviation_zone(
    src: &Source,
    d: &toml::Spanned<Vec<f64>>,
    here: &dyn Fn(&str) -> String,
) -> Result<Zone, StudyError> {
    let v = d.get_ref();
    let ok = v.len() == 2
        && v.iter().all(|x| x.is_finite())
        && (-1.0..=0.0).contains(&v[0])
        && (0.0..=1.0).contains(&v[1])
        && v[0] < v[1];
    if !ok {
        return Err(src.error_at(
            &d.span(),
            &here("deviation"),
            format!(
                "{v:?} is not [lower, upper] with −1 ≤ lower ≤ 0 ≤ upper ≤ 1 and lower < upper (fractions of t: the box is [nominal + lower·t, nominal + upper·t])"
            ),
        ));
    }
    Ok(Zone {
        lower: v[0],
        upper: v[1],
    })
}

/// The declared distribution of a tolerance's parts (`distribution`, `cp`, `mean_shift`).
fn part_distribution(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
) -> Result<PartDistribution, StudyError> {
    let kind = t
        .distribution
        .as_ref()
        .map(|d| (d.get_ref().as_str(), d.span()));
    match kind {
        None | Some(("uniform", _)) => {
            if let Some((span, key)) =
                t.cp.as_ref()
                    .map(|v| (v.span(), "cp"))
                    .or(t.mean_shift.as_ref().map(|v| (v.span(), "mean_shift")))
            {
                return Err(src.error_at(
                    &span,
                    &here(key),
                    format!("{key} applies to distribution = \"normal\" only"),
                ));
            }
            Ok(PartDistribution::Uniform)
        }
        Some(("normal", _)) => {
            let cp = t.cp.as_ref().map_or(1.0, |v| *v.get_ref());
            if !(0.2..=5.0).contains(&cp) {
                let span = t.cp.as_ref().map(|v| v.span()).unwrap_or_default();
                return Err(src.error_at(
                    &span,
                    &here("cp"),
                    format!("cp = {cp} is not in [0.2, 5] (σ = t/(3·cp))"),
                ));
            }
            let mean_shift = t.mean_shift.as_ref().map_or(0.0, |v| *v.get_ref());
            if !(mean_shift.is_finite() && mean_shift.abs() < 1.0) {
                let span = t.mean_shift.as_ref().map(|v| v.span()).unwrap_or_default();
                return Err(src.error_at(
                    &span,
                    &here("mean_shift"),
                    format!(
                        "mean_shift = {mean_shift} is not in (−1, 1) (a fraction of the half-width)"
                    ),
                ));
            }
            Ok(PartDistribution::Normal { cp, mean_shift })
        }
        Some((other, span)) => Err(src.error_at(
            &span,
            &here("distribution"),
            match did_you_mean(other, ["uniform", "normal"]) {
                Some(k) => format!("unknown distribution '{other}' (did you mean '{k}'?)"),
                None => format!("unknown distribution '{other}' (\"uniform\" or \"normal\")"),
            },
        )),
    }
}

/// A tolerance with `processes`: checks that no key of the other kinds is given (naming it), the
/// processes themselves, and returns the kind with the surrogate's box `nominal ± max_q t_max,q`
/// (it must cover the widest process's loosest tolerance).
fn process_tolerance(
    src: &Source,
    t: &super::schema::ToleranceSpec,
    procs: &toml::Spanned<Vec<Process>>,
    i: usize,
    nominal: f64,
) -> Result<(ToleranceKind, f64, f64), StudyError> {
    let here = |k: &str| format!("allocation.tolerances[{i}].{k}");
    let clash = [
        ("t_min", t.t_min.is_some()),
        ("t_max", t.t_max.is_some()),
        ("cost", t.cost.is_some()),
        ("catalogue", t.catalogue.is_some()),
    ]
    .into_iter()
    .find(|(_, given)| *given);
    if let Some((key, _)) = clash {
        return Err(src.error_at(
            &procs.span(),
            &here(key),
            "does not apply with `processes` (each process has its own t_min, t_max and cost)",
        ));
    }
    at_most(
        src,
        &procs.span(),
        &here("processes"),
        "processes",
        procs.get_ref().len() as u128,
        limits::MAX_GRADES as u128,
    )?;
    for (q, p) in procs.get_ref().iter().enumerate() {
        if let CostModel::Tabulated { half_width, .. } = &p.cost {
            at_most(
                src,
                &procs.span(),
                &here(&format!("processes[{q}].cost.half_width")),
                "rows in the cost table",
                half_width.len() as u128,
                limits::MAX_COST_TABLE_ROWS as u128,
            )?;
        }
    }
    crate::allocate::validate_processes(procs.get_ref(), &here("processes"))
        .map_err(|e| spec_error(src, &procs.span(), &here("processes"), e))?;
    let widest = procs
        .get_ref()
        .iter()
        .map(|p| p.t_max)
        .fold(f64::NEG_INFINITY, f64::max);
    Ok((
        ToleranceKind::Processes(procs.get_ref().clone()),
        nominal - widest,
        nominal + widest,
    ))
}

/// Validates `[allocation]`, naming the file, line and key of anything wrong: its tolerances, its
/// constraints (one per speed), the allocator's problem they make, the Pareto sweep and the search
/// and verification settings.
/// What the study's model offers to tolerance and constrain: the gear model's parameters and
/// outputs, or a command model's declared ones.
struct ModelVocabulary<'a> {
    params: &'a ModelParams,
    command: Option<&'a CommandSpec>,
}

impl ModelVocabulary<'_> {
    /// The parameter's spec and its nominal in the model, in the key's unit.
    fn parameter(&self, key: &str) -> Result<(&'static ParamSpec, f64), String> {
        match self.command {
            Some(cmd) => {
                let p = cmd.parameter(key).ok_or_else(|| {
                    let declared: Vec<&str> =
                        cmd.parameters.iter().map(|p| p.key.as_str()).collect();
                    format!(
                        "unknown parameter '{key}' (the command model declares {})",
                        declared.join(", ")
                    )
                })?;
                Ok((super::command_spec::param_spec(p), p.nominal))
            }
            None => {
                let ps = ParamSpec::find(key).map_err(|e| e.to_string())?;
                Ok((ps, (ps.get)(self.params) / ps.scale))
            }
        }
    }
}

/// Validates `[allocation]` against the model's parameters (or the command model's) and the study's
/// speeds.
pub fn validate_allocation(
    src: &Source,
    spec: &AllocationSpec,
    params: &ModelParams,
    command: Option<&CommandSpec>,
    speeds: &[f64],
    speed_range: Option<&[f64]>,
) -> Result<AllocationStudy, StudyError> {
    let model = ModelVocabulary { params, command };
    entry_counts(src, spec)?;
    let mut tolerances: Vec<Toleranced> = Vec::new();
    for (i, t) in spec.tolerances.iter().enumerate() {
        let one = toleranced(src, t, i, &model, &tolerances)?;
        tolerances.push(one);
    }
    let gear_classes = super::gear_class::link_classes(src, spec, &mut tolerances)?;
    grade_combinations(src, spec, &tolerances)?;
    let mut constraints: Vec<ConstraintDef> = Vec::new();
    for (i, c) in spec.constraints.iter().enumerate() {
        let at = ConstraintSpeeds {
            speeds,
            range: speed_range,
        };
        for def in constraint_defs(src, c, i, &at, &model)? {
            if constraints.iter().any(|x| x.name == def.name) {
                return Err(src.error_at(
                    &c.output.span(),
                    &format!("allocation.constraints[{i}].name"),
                    format!("constraint name '{}' is used twice", def.name),
                ));
            }
            constraints.push(def);
        }
    }
    if constraints.is_empty() {
        return Err(src.error("allocation.constraints", "give at least one constraint"));
    }
    let problem = problem(src, &tolerances, &constraints)?;
    let pareto = match &spec.pareto {
        Some(p) => Some(pareto(src, p, &constraints)?),
        None => None,
    };
    let search = search_settings(src, spec)?;
    let worst_case_companion = worst_case_companion(src, spec, &constraints)?;
    Ok(AllocationStudy {
        tolerances,
        gear_classes,
        constraints,
        pareto,
        verification_points: search.verification_points,
        verification_rounds: search.verification_rounds,
        compare_methods: spec.compare_methods,
        local_refit: spec.local_refit,
        worst_case_companion,
        grid_points: search.grid_points,
        grid_budget: search.grid_budget,
        problem,
    })
}

/// At most [`limits::MAX_GRADE_CELLS`] combinations of catalogue grades (one surrogate each, over
/// the [`catalogue_axes`]), and
/// at most the allocator's enumeration limit ([`AllocSettings::max_combinations`]) of discrete
/// choices: each catalogue grade and each process is one option of its parameter, and the
/// allocator enumerates every combination of options.
fn grade_combinations(
    src: &Source,
    spec: &AllocationSpec,
    tolerances: &[Toleranced],
) -> Result<(), StudyError> {
    let grades = |t: &Toleranced| match &t.kind {
        ToleranceKind::Catalogue(c) => c.grades.len() as u128,
        _ => 1,
    };
    let options = |t: &Toleranced| match &t.kind {
        ToleranceKind::Processes(ps) => ps.len() as u128,
        _ => grades(t),
    };
    // one factor per axis: a link's catalogues share one grade index
    let cells: u128 = catalogue_axes(tolerances)
        .iter()
        .map(|a| grades(&tolerances[a[0]]))
        .product();
    let processes: u128 = tolerances
        .iter()
        .filter(|t| matches!(t.kind, ToleranceKind::Processes(_)))
        .map(options)
        .product();
    // The (first) entry with the most options is where the message points.
    let widest = (0..tolerances.len())
        .rev()
        .max_by_key(|&i| options(&tolerances[i]))
        .unwrap_or(0);
    let span = spec.tolerances[widest].parameter.span();
    at_most(
        src,
        &span,
        "allocation.tolerances",
        "combinations of catalogue grades (one surrogate each)",
        cells,
        limits::MAX_GRADE_CELLS as u128,
    )?;
    at_most(
        src,
        &span,
        "allocation.tolerances",
        "combinations of catalogue grades and processes (the allocator enumerates each one)",
        cells.saturating_mul(processes),
        AllocSettings::default().max_combinations as u128,
    )
}

/// At least one toleranced parameter, and at most [`limits::MAX_TOLERANCES`] of them and
/// [`limits::MAX_CONSTRAINTS`] constraint entries.
fn entry_counts(src: &Source, spec: &AllocationSpec) -> Result<(), StudyError> {
    if spec.tolerances.is_empty() {
        return Err(src.error(
            "allocation.tolerances",
            "give at least one toleranced parameter",
        ));
    }
    at_most(
        src,
        &spec.tolerances[0].parameter.span(),
        "allocation.tolerances",
        "toleranced parameters",
        spec.tolerances.len() as u128,
        limits::MAX_TOLERANCES as u128,
    )?;
    if let Some(c) = spec.constraints.first() {
        at_most(
            src,
            &c.output.span(),
            "allocation.constraints",
            "constraints",
            spec.constraints.len() as u128,
            limits::MAX_CONSTRAINTS as u128,
        )?;
    }
    Ok(())
}

/// The `i`-th `[[allocation.tolerances]]` entry: a known parameter toleranced once (`seen` are the
/// entries before it), its nominal, how it is bought, its zone and parts' distribution, and the
/// surrogate's box, which must stay inside the parameter's range.
fn toleranced(
    src: &Source,
    t: &ToleranceSpec,
    i: usize,
    model: &ModelVocabulary,
    seen: &[Toleranced],
) -> Result<Toleranced, StudyError> {
    let key = t.parameter.get_ref();
    let here = |k: &str| format!("allocation.tolerances[{i}].{k}");
    let (ps, model_nominal) = model
        .parameter(key)
        .map_err(|e| src.error_at(&t.parameter.span(), &here("parameter"), e))?;
    if seen.iter().any(|x| x.key == *key) {
        return Err(src.error_at(
            &t.parameter.span(),
            &here("parameter"),
            format!("{key} is toleranced twice"),
        ));
    }
    let nominal = t.nominal.unwrap_or(model_nominal);
    ps.check(nominal)
        .map_err(|e| src.error_at(&t.parameter.span(), &here("nominal"), e))?;
    let (kind, lo, hi) = match (&t.cost, &t.catalogue, &t.processes) {
        (_, _, Some(procs)) => process_tolerance(src, t, procs, i, nominal)?,
        (Some(cost), None, None) => continuous_tolerance(src, t, cost, &here, ps, nominal)?,
        (None, Some(spec), None) => {
            catalogue_tolerance(src, t, spec, &here, (ps, model.params), nominal)?
        }
        _ => {
            return Err(src.error_at(
                &t.parameter.span(),
                &here("cost"),
                "give either `cost` (with t_min, t_max), `catalogue` or `processes`",
            ));
        }
    };
    let tolerance_zone = zone(src, t, &here)?;
    let (lo, hi) = zone_box(
        src,
        t,
        &here,
        ps,
        (&kind, tolerance_zone, nominal),
        (lo, hi),
    )?;
    box_widths(src, t, &here, &kind, tolerance_zone, nominal, (lo, hi))?;
    Ok(Toleranced {
        key: key.clone(),
        unit: ps.unit,
        nominal,
        box_lo: lo,
        box_hi: hi,
        distribution: part_distribution(src, t, &here)?,
        zone: tolerance_zone,
        drawing: super::drawing::drawing(src, t, &here, &bought(&kind))?,
        kind,
    })
}

/// The surrogate's box of a tolerance whose symmetric widest box is `(lo, hi)`: it spans the
/// widest zone, `[nominal + lower·t_max, nominal + upper·t_max]` (a catalogue's box is its grades'),
/// and must stay inside the parameter's allowed range.
fn zone_box(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
    ps: &ParamSpec,
    (kind, tolerance_zone, nominal): (&ToleranceKind, Zone, f64),
    (lo, hi): (f64, f64),
) -> Result<(f64, f64), StudyError> {
    let (lo, hi) = match kind {
        _ if tolerance_zone.is_symmetric() => (lo, hi),
        ToleranceKind::Catalogue(_) => (lo, hi),
        _ => {
            let widest = 0.5 * (hi - lo);
            (
                nominal + tolerance_zone.lower * widest,
                nominal + tolerance_zone.upper * widest,
            )
        }
    };
    let key = t.parameter.get_ref();
    for v in [lo, hi] {
        ps.check(v).map_err(|e| {
            src.error_at(
                &t.parameter.span(),
                &here("t_max"),
                format!("the widest tolerance box of {key} leaves the allowed range: {e}"),
            )
        })?;
    }
    Ok((lo, hi))
}

/// The surrogate is fitted over the widest box `(lo, hi)`, and the allocator may choose the
/// tightest tolerance: both must have a width in floating point
/// ([`has_width`](super::limits::has_width)); an error names what set the box.
fn box_widths(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
    kind: &ToleranceKind,
    tolerance_zone: Zone,
    nominal: f64,
    (lo, hi): (f64, f64),
) -> Result<(), StudyError> {
    let key = t.parameter.get_ref();
    let tightest = kind.half_width_span().map(|(t_min, _)| {
        (
            nominal + tolerance_zone.lower * t_min,
            nominal + tolerance_zone.upper * t_min,
        )
    });
    super::limits::has_width(key, lo, hi).map_err(|m| {
        let (span, k) = box_source(t);
        src.error_at(&span, &here(k), m)
    })?;
    if let Some((a, b)) = tightest {
        super::limits::has_width(key, a, b).map_err(|m| {
            let (span, k) = match (&t.t_min, &t.processes) {
                (Some(v), _) => (v.span(), "t_min"),
                (None, Some(p)) => (p.span(), "processes"),
                (None, None) => (t.parameter.span(), "parameter"),
            };
            src.error_at(&span, &here(k), format!("at the tightest tolerance, {m}"))
        })?;
    }
    Ok(())
}

/// The span and key (under the entry) of what sets a tolerance's widest box: its `deviation` or
/// `side` if given, else its `processes`, `t_max` or `catalogue`.
fn box_source(t: &ToleranceSpec) -> (std::ops::Range<usize>, &'static str) {
    let given = [
        (t.deviation.as_ref().map(|v| v.span()), "deviation"),
        (t.side.as_ref().map(|v| v.span()), "side"),
        (t.processes.as_ref().map(|v| v.span()), "processes"),
        (t.t_max.as_ref().map(|v| v.span()), "t_max"),
        (t.catalogue.as_ref().map(|v| v.span()), "catalogue"),
    ];
    given
        .into_iter()
        .find_map(|(span, key)| span.map(|s| (s, key)))
        .unwrap_or((t.parameter.span(), "parameter"))
}

/// How `kind` is bought, for the drawing keys.
fn bought(kind: &ToleranceKind) -> super::drawing::Bought<'_> {
    use super::drawing::Bought;
    match kind {
        ToleranceKind::Continuous { t_min, t_max, .. } => Bought::Continuous {
            t_min: *t_min,
            t_max: *t_max,
        },
        ToleranceKind::Catalogue(c) => {
            Bought::Grades(c.grades.iter().map(|g| g.name.as_str()).collect())
        }
        ToleranceKind::Processes(ps) => Bought::Processes(
            ps.iter()
                .map(|p| (p.name.as_str(), p.t_min, p.t_max))
                .collect(),
        ),
    }
}

/// A continuous tolerance (`cost` with `t_min`, `t_max`): `0 < t_min < t_max`, a valid cost model
/// over them; the kind with the surrogate's box `nominal ± t_max`.
fn continuous_tolerance(
    src: &Source,
    t: &ToleranceSpec,
    cost: &toml::Spanned<CostModel>,
    here: &dyn Fn(&str) -> String,
    ps: &ParamSpec,
    nominal: f64,
) -> Result<(ToleranceKind, f64, f64), StudyError> {
    let (Some(tmin), Some(tmax)) = (&t.t_min, &t.t_max) else {
        return Err(src.error_at(
            &t.parameter.span(),
            &here("t_min"),
            "a continuous tolerance needs t_min and t_max",
        ));
    };
    if let CostModel::Tabulated { half_width, .. } = cost.get_ref() {
        at_most(
            src,
            &cost.span(),
            &here("cost.half_width"),
            "rows in the cost table",
            half_width.len() as u128,
            limits::MAX_COST_TABLE_ROWS as u128,
        )?;
    }
    let (a, b) = (*tmin.get_ref(), *tmax.get_ref());
    if !(a.is_finite() && b.is_finite() && a > 0.0 && a < b) {
        return Err(src.error_at(
            &tmin.span(),
            &here("t_min"),
            format!(
                "need 0 < t_min < t_max, got t_min = {a}, t_max = {b} {}",
                ps.unit
            ),
        ));
    }
    cost.get_ref()
        .validate(&here("cost"), a, b)
        .map_err(|e| spec_error(src, &cost.span(), &here("cost"), e))?;
    Ok((
        ToleranceKind::Continuous {
            t_min: a,
            t_max: b,
            cost: cost.get_ref().clone(),
        },
        nominal - b,
        nominal + b,
    ))
}

/// A catalogue tolerance (no `t_min`/`t_max`): its grades, at most [`limits::MAX_GRADES`], valid;
/// the kind with the surrogate's box spanning every grade's interval.
fn catalogue_tolerance(
    src: &Source,
    t: &ToleranceSpec,
    spec: &toml::Spanned<catalogue_spec::CatalogueSpec>,
    here: &dyn Fn(&str) -> String,
    (ps, params): (&ParamSpec, &ModelParams),
    nominal: f64,
) -> Result<(ToleranceKind, f64, f64), StudyError> {
    if t.t_min.is_some() || t.t_max.is_some() {
        return Err(src.error_at(
            &spec.span(),
            &here("catalogue"),
            "t_min/t_max do not apply to a catalogue",
        ));
    }
    let key = t.parameter.get_ref();
    let linked = t.class_of.is_some();
    let at = (ps.unit, params, linked);
    let cat = catalogue_spec::expand(src, spec, key, at, &here("catalogue"))?;
    at_most(
        src,
        &spec.span(),
        &here("catalogue.grades"),
        "grades",
        cat.grades.len() as u128,
        limits::MAX_GRADES as u128,
    )?;
    cat.validate(&here("catalogue"))
        .map_err(|e| spec_error(src, &spec.span(), &here("catalogue"), e))?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for g in &cat.grades {
        let (c, h) = g.centre_half_width(nominal);
        lo = lo.min(c - h);
        hi = hi.max(c + h);
    }
    Ok((ToleranceKind::Catalogue(cat), lo, hi))
}

/// The study's speeds a constraint may name: every operating speed, and the range if given.
struct ConstraintSpeeds<'a> {
    speeds: &'a [f64],
    range: Option<&'a [f64]>,
}

/// The `i`-th `[[allocation.constraints]]` entry: a known output with a bound, a finite limit and
/// an optional probability target, as one constraint per speed it names.
fn constraint_defs(
    src: &Source,
    c: &ConstraintSpec,
    i: usize,
    at: &ConstraintSpeeds,
    model: &ModelVocabulary,
) -> Result<Vec<ConstraintDef>, StudyError> {
    let here = |k: &str| format!("allocation.constraints[{i}].{k}");
    texts_at_most(src, c, &here)?;
    let output = known_output(src, c, &here, model)?;
    let (bound, limit) = bound_and_limit(src, c, &here)?;
    let probability = probability_target(src, c, &here)?;
    let range_speeds = range_speeds(src, c, &here, at.range)?;
    let speeds_here = constraint_speeds(src, c, output, &here, range_speeds, at.speeds)?;
    // A speed suffix unless the entry is named and holds one speed.
    let several = c
        .speeds_rpm
        .as_ref()
        .map_or(range_speeds.map_or(at.speeds.len(), <[f64]>::len), |v| {
            v.get_ref().len()
        })
        > 1;
    let base = c
        .name
        .clone()
        .unwrap_or_else(|| format!("{output}_{}", c.bound.get_ref()));
    Ok(speeds_here
        .into_iter()
        .map(|speed| ConstraintDef {
            name: match speed.map(|i| at.speeds[i]) {
                Some(s) if c.name.is_none() || several => format!("{base}_{s:.0}rpm"),
                _ => base.clone(),
            },
            output,
            unit: output.unit().to_string(),
            bound,
            limit,
            speed_rpm: speed.map(|i| at.speeds[i]),
            speed: speed.unwrap_or(0),
            entry: i,
            reason: c.reason.clone().unwrap_or_default(),
            probability,
        })
        .collect())
}

/// A constraint's `name` and `reason`, each within its length limit.
fn texts_at_most(
    src: &Source,
    c: &ConstraintSpec,
    here: &dyn Fn(&str) -> String,
) -> Result<(), StudyError> {
    if let Some(n) = &c.name {
        text_at_most(
            src,
            &c.output.span(),
            &here("name"),
            n,
            limits::MAX_NAME_CHARS,
        )?;
    }
    if let Some(r) = &c.reason {
        text_at_most(
            src,
            &c.output.span(),
            &here("reason"),
            r,
            limits::MAX_TEXT_CHARS,
        )?;
    }
    Ok(())
}

/// A constraint's side (`upper` or `lower`) and its finite limit.
fn bound_and_limit(
    src: &Source,
    c: &ConstraintSpec,
    here: &dyn Fn(&str) -> String,
) -> Result<(BoundSide, f64), StudyError> {
    let bound = match c.bound.get_ref().as_str() {
        "upper" => BoundSide::Upper,
        "lower" => BoundSide::Lower,
        other => {
            return Err(src.error_at(
                &c.bound.span(),
                &here("bound"),
                format!("'{other}' is not 'upper' or 'lower'"),
            ))
        }
    };
    let limit = *c.limit.get_ref();
    if !limit.is_finite() {
        return Err(src.error_at(
            &c.limit.span(),
            &here("limit"),
            format!("limit {limit} is not a finite number"),
        ));
    }
    Ok((bound, limit))
}

/// A constraint's output: a metric or a natural frequency, or a command model's declared output.
fn known_output(
    src: &Source,
    c: &ConstraintSpec,
    here: &dyn Fn(&str) -> String,
    model: &ModelVocabulary,
) -> Result<Output, StudyError> {
    let name = c.output.get_ref();
    if let Some(cmd) = model.command {
        return cmd
            .output(name)
            .map(|o| Output::External(o.output))
            .ok_or_else(|| {
                let declared: Vec<&str> = cmd.outputs.iter().map(|o| o.output.name).collect();
                src.error_at(
                    &c.output.span(),
                    &here("output"),
                    format!(
                        "unknown output '{name}' (the command model declares {})",
                        declared.join(", ")
                    ),
                )
            });
    }
    Output::parse(name).ok_or_else(|| {
        src.error_at(
            &c.output.span(),
            &here("output"),
            match Output::suggest(name) {
                Some(k) => format!("unknown output '{name}' (did you mean '{k}'?)"),
                None => format!(
                    "unknown output '{name}' (a metric name from docs/study-files.md, or f1_hz … f5_hz)"
                ),
            },
        )
    })
}

/// Most quasi-random parts the surrogate's quantile of a probability constraint uses
/// (`crate::study::allocation::probability::surrogate_sample_size`).
pub const MAX_SURROGATE_PARTS: usize = 65_536;

/// Parts needed to resolve a target `P`: by the rule of three (Hanley & Lippman-Hand, JAMA 249,
/// 1983, 1743–1745), `N` parts without a failure bound the failure share below `3/N` at 95 %
/// confidence, so a failure share `1 − P` is resolved only when `1 − P ≥ 3/N`, i.e. `N ≥ 3/(1 − P)`.
pub fn parts_to_resolve(probability: f64) -> f64 {
    3.0 / (1.0 - probability)
}

/// A statistical constraint's `probability` target, in [0.5, 1) and resolvable by the surrogate's
/// parts ([`parts_to_resolve`], [`MAX_SURROGATE_PARTS`]); `None` for the worst case.
fn probability_target(
    src: &Source,
    c: &ConstraintSpec,
    here: &dyn Fn(&str) -> String,
) -> Result<Option<f64>, StudyError> {
    let Some(p) = &c.probability else {
        return Ok(None);
    };
    let v = *p.get_ref();
    if !(0.5..1.0).contains(&v) {
        return Err(src.error_at(
            &p.span(),
            &here("probability"),
            format!(
                "{v} is not in [0.5, 1): a probability target below 1 (omit the key for the worst case)"
            ),
        ));
    }
    let needed = parts_to_resolve(v);
    if needed > MAX_SURROGATE_PARTS as f64 {
        return Err(src.error_at(
            &p.span(),
            &here("probability"),
            format!(
                "{v} cannot be resolved: a failure share of {:.3e} needs {:.0} parts by the rule of three (3/(1 − P)), and the allocation's quantile uses at most {MAX_SURROGATE_PARTS}; the highest target it resolves is {}",
                1.0 - v,
                needed.ceil(),
                1.0 - 3.0 / MAX_SURROGATE_PARTS as f64
            ),
        ));
    }
    Ok(Some(v))
}

/// `speeds = "range"`: every speed of the operating range (which must be given), not with
/// `speeds_rpm`; `None` without the key.
fn range_speeds<'a>(
    src: &Source,
    c: &ConstraintSpec,
    here: &dyn Fn(&str) -> String,
    speed_range: Option<&'a [f64]>,
) -> Result<Option<&'a [f64]>, StudyError> {
    let Some(v) = &c.speeds else {
        return Ok(None);
    };
    if v.get_ref() != "range" {
        return Err(src.error_at(
            &v.span(),
            &here("speeds"),
            format!(
                "'{}' is not \"range\" (list speeds in speeds_rpm)",
                v.get_ref()
            ),
        ));
    }
    if c.speeds_rpm.is_some() {
        return Err(src.error_at(
            &v.span(),
            &here("speeds"),
            "give speeds = \"range\" or speeds_rpm, not both",
        ));
    }
    Ok(Some(speed_range.ok_or_else(|| {
        src.error_at(
            &v.span(),
            &here("speeds"),
            "speeds = \"range\" needs [operating] speed_range_rpm",
        )
    })?))
}

/// The speeds a constraint holds at, as indices into `speeds`: none for a natural frequency (which
/// does not depend on the speed), else the range (every speed of which is an operating speed), its
/// `speeds_rpm` (operating speeds, each once) or every operating speed.
fn constraint_speeds(
    src: &Source,
    c: &ConstraintSpec,
    output: Output,
    here: &dyn Fn(&str) -> String,
    range_speeds: Option<&[f64]>,
    speeds: &[f64],
) -> Result<Vec<Option<usize>>, StudyError> {
    if output.is_natural_frequency() {
        if let Some((span, key)) = c
            .speeds_rpm
            .as_ref()
            .map(|sp| (sp.span(), "speeds_rpm"))
            .or(c.speeds.as_ref().map(|sp| (sp.span(), "speeds")))
        {
            return Err(src.error_at(
                &span,
                &here(key),
                format!("natural frequencies do not depend on the speed: remove {key}"),
            ));
        }
        return Ok(vec![None]);
    }
    if let Some(r) = range_speeds {
        return Ok(r
            .iter()
            .filter_map(|v| speeds.iter().position(|s| s == v))
            .map(Some)
            .collect());
    }
    match &c.speeds_rpm {
        Some(sp) => listed_speeds(src, sp, here, speeds),
        None => Ok((0..speeds.len()).map(Some).collect()),
    }
}

/// The indices in `speeds` (operating.speeds_rpm) of a constraint's `speeds_rpm`, each listed once.
fn listed_speeds(
    src: &Source,
    sp: &toml::Spanned<Vec<f64>>,
    here: &dyn Fn(&str) -> String,
    speeds: &[f64],
) -> Result<Vec<Option<usize>>, StudyError> {
    at_most(
        src,
        &sp.span(),
        &here("speeds_rpm"),
        "speeds",
        sp.get_ref().len() as u128,
        speeds.len() as u128,
    )?;
    if let Some(dup) = first_repeat(sp.get_ref()) {
        return Err(src.error_at(
            &sp.span(),
            &here("speeds_rpm"),
            format!("{dup} rpm is listed twice"),
        ));
    }
    sp.get_ref()
        .iter()
        .map(|v| {
            let i = speeds.iter().position(|s| s == v).ok_or_else(|| {
                src.error_at(
                    &sp.span(),
                    &here("speeds_rpm"),
                    format!("{v} rpm is not one of operating.speeds_rpm {speeds:?}"),
                )
            })?;
            Ok(Some(i))
        })
        .collect()
}

/// The allocator's problem: one parameter per tolerance, one constraint per definition, checked by
/// [`ProblemSpec::validate`].
fn problem(
    src: &Source,
    tolerances: &[Toleranced],
    constraints: &[ConstraintDef],
) -> Result<Problem, StudyError> {
    ProblemSpec {
        parameters: tolerances.iter().map(parameter_spec).collect(),
        constraints: constraints
            .iter()
            .map(|c| {
                let base = match c.bound {
                    BoundSide::Upper => Constraint::upper(c.name.clone(), c.limit),
                    BoundSide::Lower => Constraint::lower(c.name.clone(), c.limit),
                };
                let base = base.with_unit(c.unit.clone());
                match c.speed_rpm {
                    Some(s) => base.with_speed_rpm(s),
                    None => base,
                }
            })
            .collect(),
    }
    .validate()
    .map_err(|e| src.error("allocation", e))
}

/// A tolerance as the allocator's parameter.
fn parameter_spec(t: &Toleranced) -> ParameterSpec {
    let kind = &t.kind;
    ParameterSpec {
        name: t.key.clone(),
        unit: t.unit.to_string(),
        nominal: t.nominal,
        t_min: match kind {
            ToleranceKind::Continuous { t_min, .. } => Some(*t_min),
            _ => None,
        },
        t_max: match kind {
            ToleranceKind::Continuous { t_max, .. } => Some(*t_max),
            _ => None,
        },
        cost: match kind {
            ToleranceKind::Continuous { cost, .. } => Some(cost.clone()),
            _ => None,
        },
        catalogue: match kind {
            ToleranceKind::Catalogue(c) => Some(c.clone()),
            _ => None,
        },
        processes: match kind {
            ToleranceKind::Processes(ps) => Some(ps.clone()),
            _ => None,
        },
    }
}

/// `[allocation.pareto]`: a known constraint and its limits from `from` to `to` (at least 3, at
/// most [`limits::MAX_PARETO_POINTS`]).
fn pareto(
    src: &Source,
    p: &ParetoSpec,
    constraints: &[ConstraintDef],
) -> Result<(String, Vec<f64>), StudyError> {
    let name = p.constraint.get_ref();
    if !constraints.iter().any(|c| c.name == *name) {
        let known: Vec<&str> = constraints.iter().map(|c| c.name.as_str()).collect();
        return Err(src.error_at(
            &p.constraint.span(),
            "allocation.pareto.constraint",
            format!("no constraint named '{name}' (known: {})", known.join(", ")),
        ));
    }
    let n = *p.points.get_ref();
    at_most(
        src,
        &p.points.span(),
        "allocation.pareto.points",
        "Pareto points",
        n as u128,
        limits::MAX_PARETO_POINTS as u128,
    )?;
    if n < 3 || !p.from.is_finite() || !p.to.is_finite() || p.from == p.to {
        return Err(src.error_at(
            &p.points.span(),
            "allocation.pareto",
            format!(
                "need from ≠ to (finite) and points ≥ 3, got from = {}, to = {}, points = {n}",
                p.from, p.to
            ),
        ));
    }
    Ok((
        name.clone(),
        crate::allocate::sweep_limits(p.from, p.to, n as usize),
    ))
}

/// How the allocator verifies its optimum and searches the grid.
struct SearchSettings {
    verification_points: u32,
    verification_rounds: u32,
    grid_points: u32,
    grid_budget: u32,
}

/// `verification_points` (10 up to [`limits::MAX_VERIFICATION_POINTS`]), `verification_rounds`
/// (1..=20), `grid_points` (0 or 2..=20) and `grid_budget` (1 up to
/// [`limits::MAX_GRID_SEARCH_POINTS`]).
/// `allocation.worst_case_companion`: on by default for a study with a probability limit; asked
/// for (`true`) without one, an error (there is no statistical design to set it beside).
fn worst_case_companion(
    src: &Source,
    spec: &AllocationSpec,
    constraints: &[ConstraintDef],
) -> Result<bool, StudyError> {
    let statistical = constraints.iter().any(|c| c.probability.is_some());
    match &spec.worst_case_companion {
        Some(k) if *k.get_ref() && !statistical => Err(src.error_at(
            &k.span(),
            "allocation.worst_case_companion",
            "the study has no probability limit: the companion is the worst-case design beside a \
             statistical one (give some constraint a `probability`, or drop the key)",
        )),
        Some(k) => Ok(*k.get_ref()),
        None => Ok(statistical && crate::study::allocation::SETTINGS.worst_case_companion),
    }
}

fn search_settings(src: &Source, spec: &AllocationSpec) -> Result<SearchSettings, StudyError> {
    let vp = *spec.verification_points.get_ref();
    at_most(
        src,
        &spec.verification_points.span(),
        "allocation.verification_points",
        "verification points per speed and round",
        vp as u128,
        limits::MAX_VERIFICATION_POINTS as u128,
    )?;
    if vp < 10 {
        return Err(src.error_at(
            &spec.verification_points.span(),
            "allocation.verification_points",
            format!("{vp} is too few: at least 10 (200 recommended)"),
        ));
    }
    let verification_rounds = *spec.verification_rounds.get_ref();
    if !(1..=20).contains(&verification_rounds) {
        return Err(src.error_at(
            &spec.verification_rounds.span(),
            "allocation.verification_rounds",
            format!("{verification_rounds} must be in 1..=20"),
        ));
    }
    let grid_points = *spec.grid_points.get_ref();
    if grid_points == 1 || grid_points > 20 {
        return Err(src.error_at(
            &spec.grid_points.span(),
            "allocation.grid_points",
            format!("{grid_points} must be 0 (off) or 2..=20"),
        ));
    }
    let grid_budget = *spec.grid_budget.get_ref();
    at_most(
        src,
        &spec.grid_budget.span(),
        "allocation.grid_budget",
        "surrogate points in the grid search",
        grid_budget as u128,
        limits::MAX_GRID_SEARCH_POINTS,
    )?;
    if grid_budget == 0 {
        return Err(src.error_at(
            &spec.grid_budget.span(),
            "allocation.grid_budget",
            "0 must be at least 1 (set grid_points = 0 to skip the grid search)".to_string(),
        ));
    }
    Ok(SearchSettings {
        verification_points: vp,
        verification_rounds,
        grid_points,
        grid_budget,
    })
}
