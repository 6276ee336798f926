//! The interval analyses of a study: natural-frequency bounds, mean-value intervals and response
//! envelopes versus deviation rate, the evidence behind every row, and sensitivity.
//!
//! Method (per speed; `docs/interval-method.md`):
//! 1. One Chebyshev surrogate of every requested output over the *widest* box (the paper's largest
//!    deviation rate). Outputs: f1 … f5, the requested metrics, and each requested channel at each
//!    sample time of the steady window (pointwise envelopes share the design and the factorisation).
//! 2. Every deviation rate is a *row* whose box is centred on the nominal. Each row gets its own
//!    evidence ([`crate::interval::enclosure`]): the wide fit is validated at true-model points in the
//!    row's box (a grid or the box's corners and face centres, the nominal, the surrogate's
//!    arg-extremes); where it fails it is refitted on the row's box, then subdivided, within
//!    `max_pieces` and `refinement_budget`. Each row carries an estimate, a validated outer
//!    enclosure and a status.
//! 3. The numerical resolution of each output is measured at the nominal point: the same simulation
//!    with tolerances 100× tighter. A row no wider than twice it is `below_resolution`.
//! 4. Envelopes (widest rate): pointwise error measured at the widest row's validation points.
//!
//! The plan ([`plan()`]) fixes the nominal, the design and each row's structured validation points,
//! so `plan`/`eval --shard` precompute them; refits and subdivisions depend on what the
//! validation finds and run in `run` (through the cache).
//!
//! The files: [`plan`](mod@plan) (the evaluations, fixed before anything runs, and their count), [`layout`]
//! (the surrogate's output order, decided once), [`wide_fit`] (the nominal, the wide fit, the
//! resolution and the validation values of one speed), [`rows`] (each row's enclosure and its
//! tables), [`envelopes`], [`speed_range`] (the speed sweep and the Campbell diagram, read off the
//! per-speed results) and [`results`] (every result type, a leaf). [`run_analyses`] (this file) only
//! sequences them.

pub mod envelopes;
pub mod layout;
pub mod plan;
pub mod results;
pub mod rows;
pub mod speed_range;
pub mod wide_fit;

pub use crate::study::error::AnalysisError;
pub use plan::{plan, validation_point_count, SpeedPlan, StudyPlan};
pub use results::{
    AnalysisResults, BoundSeries, CampbellResults, Crossing, Envelope, ModeBand, SensitivityRow,
    SpeedResults, SweepRow, ValidationRow,
};

use crate::interval::EnclosureSettings;
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::fitting::TrueModel;
use crate::study::spec::validate::Study;
use crate::study::spec::views::AnalysisView;
use envelopes::envelopes;
use rows::{
    bound_series, enclose_rows, inclusion_bounds, row_warnings, sensitivity_rows, validation_rows,
};
use wide_fit::wide_fit;

/// Runs every analysis of `study` (an error for a study without `[analyses]`).
pub fn run_analyses(
    study: &Study,
    evaluator: &Evaluator,
) -> Result<AnalysisResults, AnalysisError> {
    let study = &plan::view(study)?;
    let plan = plan::plan_of(study)?;
    let speeds = plan
        .speeds
        .iter()
        .map(|sp| speed_results(study, &plan, sp, evaluator))
        .collect::<Result<Vec<_>, _>>()?;
    let mut results = AnalysisResults {
        rates: study.analyses.uncertain[0].rates.clone(),
        parameters: study.analyses.uncertain.clone(),
        order: study.surrogate.order,
        basis: plan.basis.kind().name(),
        fit_method: format!("{:?}", plan.method),
        speeds,
        campbell: None,
        speed_sweep: Vec::new(),
    };
    results.campbell = speed_range::campbell(study, &results);
    results.speed_sweep = speed_range::speed_sweep(study, &results);
    Ok(results)
}

/// The results at one speed (see the module docs).
fn speed_results(
    study: &AnalysisView,
    plan: &StudyPlan,
    sp: &SpeedPlan,
    evaluator: &Evaluator,
) -> Result<SpeedResults, AnalysisError> {
    let speed = sp.ctx.speed_rpm;
    let mut ev = TrueModel::new(evaluator, study.on_failure);
    let w = wide_fit(study, plan, sp, &mut ev)?;
    let settings = EnclosureSettings {
        tolerance: study.surrogate.warn_relative_error,
        max_pieces: study.surrogate.max_pieces as usize,
        grid_points: study.surrogate.brute_force_points as usize,
        max_simulations: study.surrogate.refinement_budget as usize,
        validate: study.surrogate.validation,
        ..EnclosureSettings::default()
    };
    let (rows, refinement_evaluations) = enclose_rows(study, sp, &w, &settings, &mut ev)?;
    let inclusion = inclusion_bounds(study, &w)?;
    let series = |i: usize| bound_series(&w, &rows, &inclusion, i);
    let natural_frequencies: Vec<BoundSeries> = (0..w.lay.n_modes).map(series).collect();
    let mean_values: Vec<BoundSeries> = w.lay.metric_range.clone().map(series).collect();
    let (lay, scalar, wide) = (&w.lay, w.scalar(), &w.surrogate);
    let rates = &study.analyses.uncertain[0].rates;
    let validation = if study.surrogate.validation {
        validation_rows(speed, rates, lay, scalar, &rows)
    } else {
        Vec::new()
    };
    let widest = rows.last().expect("rates");
    let (envelopes, envelope_warnings) = envelopes(study, sp, &w, &settings)?;
    let sensitivity = sensitivity_rows(study, speed, lay, scalar, wide, &w.nominal, widest)?;
    let mut fit_warnings = row_warnings(study, rates, lay, scalar, &rows, wide, &w.nominal);
    fit_warnings.extend(envelope_warnings);
    Ok(SpeedResults {
        speed_rpm: speed,
        natural_frequencies,
        mean_values,
        envelopes,
        validation,
        sensitivity,
        fit_warnings,
        excluded_points: ev.excluded,
        evaluations: ev.batches.into_iter().map(|(_, stats)| stats).collect(),
        resolution: w.resolution[..scalar].to_vec(),
        refinement_evaluations,
    })
}
