//! The cost of a stricter limit, by re-solving: what the verified design's binding limits cost when
//! each is made `stricter_share` ([`super::settings`], 1 %) of its magnitude stricter.
//!
//! A shadow price `∂C*/∂L` is a derivative at the optimum; multiplied by a finite step it is a
//! linear extrapolation, and it prices limits no design can reach (the default study's f5 limit 1 %
//! stricter is 2534.4 Hz, below the nominal design's own f5 of 2541.75 Hz). So each active limit is
//! priced by solving the surrogate problem again:
//!
//! ```text
//!   price_j = C*_s(L_s with L_s,j made δ·|L_j| stricter) − C*_s(L_s),     δ = stricter_share
//! ```
//!
//! both on the allocation's surrogates over the widest box ([`super::bounds::SurrogateBounds`]),
//! with every limit at the value the verified solve used (`L_s`, the user's limits moved by the
//! verification rounds) and warm-started from the verified design. Both solves are surrogate
//! optima, so the price is the surrogate's estimate: its error is of the order of the surrogate
//! error the verification observed at that limit (`surrogate_error`, quoted with it). No true-model
//! evaluation is spent on a price.
//!
//! When the stricter surrogate problem has no optimum, the limit may be unreachable. That is a
//! verdict about the true model, so it is given only when the true model shows it: the *easiest*
//! design (every tolerance at `t_min`, [`super::alternatives::easiest_design`]) is judged on the
//! true model at its verification samples; every admissible box contains its box, so one sample of
//! it past the stricter limit is a part every design contains: **unreachable**. That check runs
//! at the limit's speed only and stops at its first batch with such a point (`easiest_past`;
//! [`first_violation_batch`](super::settings::AllocationSettings::first_violation_batch) points a
//! batch, vertices first), so `easiest_true_worst` is then the worst over the samples evaluated
//! (`easiest_samples` of them): a value every design reaches or passes, not the easiest design's
//! own worst. With several grade combinations (grade cells) the easiest design of the chosen grades
//! does not bound the others, so the easiest design of **every** combination (every continuous
//! tolerance at `t_min`, the catalogues at that combination's grades) is judged on its full set at
//! the limit's speed, without stopping: its worst `W_c` is what the best design of combination `c`
//! can achieve on those samples (every design of `c` contains that box), and the limit is
//! unreachable when every `W_c` is past the stricter limit — "unreachable: the best achievable is
//! `min_c W_c`" (upper limit; `max_c` for a lower one), each combination's `W_c` listed. Otherwise —
//! the easiest design meets the stricter limit on all its samples (in some combination), or the
//! limit is a probability limit (a quantile is not monotone in the box) — the report says only that
//! the surrogate finds no design. The job-size bound counts the easiest design's full set per speed
//! and grade combination with the easiest design of a run without a verified design (the two never
//! both run); a stopped check evaluates fewer.

use super::alternatives::{easiest_about, easiest_design, sobol_points, true_worst};
use super::bounds::SurrogateBounds;
use super::outcome::{StricterLimit, StricterVerdict};
use super::settings::SETTINGS;
use super::surrogates::AllocationSurrogates;
use super::verify::verification_points;
use crate::allocate::{
    allocate_from, AllocSettings, BoundSide, Problem, Status, VerifiedAllocation,
};
use crate::report::format_short;
use crate::study::error::{AllocationError, AnalysisError};
use crate::study::fitting::TrueModel;
use crate::study::spec::allocation::AllocationStudy;

/// Everything one price needs from the run.
pub(crate) struct PriceContext<'a> {
    pub alloc: &'a AllocationStudy,
    pub bounds: &'a SurrogateBounds<'a>,
    pub surrogates: &'a AllocationSurrogates,
    pub verified: &'a VerifiedAllocation,
    pub settings: &'a AllocSettings,
}

/// The price of every active limit of a verified design (empty without one), see the module docs.
pub(crate) fn stricter_limits(
    ctx: &PriceContext<'_>,
    true_model: &mut TrueModel,
) -> Result<Vec<StricterLimit>, AllocationError> {
    let a = &ctx.verified.allocation;
    if !ctx.verified.feasible {
        return Ok(Vec::new());
    }
    let solved = solved_problem(&ctx.alloc.problem, a)?;
    let start = a.half_widths();
    let base = allocate_from(&solved, ctx.bounds, ctx.settings, &start).map_err(|source| {
        AllocationError::Allocator {
            during: "cost of a stricter limit",
            source,
        }
    })?;
    let base_cost = base.total_cost.filter(|_| base.status == Status::Optimal);
    let mut easiest: Option<Vec<Option<f64>>> = None;
    let mut seen = EasiestSeen::new();
    let mut out = Vec::new();
    for (j, c) in a.constraints.iter().enumerate().filter(|(_, c)| c.active) {
        let def = &ctx.alloc.constraints[j];
        let step = SETTINGS.stricter_share * def.limit.abs().max(f64::MIN_POSITIVE);
        let stricter_limit = def.limit - def.bound.sign() * step;
        let moved = c.limit - def.bound.sign() * step;
        let stricter_cost = stricter_optimum(ctx, &solved, (j, moved), &start)?;
        let judged = match (base_cost, stricter_cost) {
            (None, _) | (_, Some(_)) => None,
            (Some(_), None) => Some(judge_unsolved(
                ctx,
                (j, stricter_limit),
                true_model,
                (&mut easiest, &mut seen),
            )?),
        };
        let surrogate_error = ctx
            .verified
            .verification
            .constraints
            .iter()
            .find(|v| v.name == c.name)
            .map(|v| v.surrogate_error);
        out.push(priced(
            ctx,
            j,
            stricter_limit,
            (base_cost, stricter_cost),
            surrogate_error,
            judged,
        ));
    }
    Ok(out)
}

/// The true model's word on limit `j` when its stricter problem has no surrogate optimum: the
/// easiest design of every grade combination ([`cells_worst`]), the easiest design stopped at its
/// first sample past the stricter limit ([`easiest_past`]), or, for a probability limit, the
/// easiest design's quantile (`easiest`: every limit's, computed once).
fn judge_unsolved(
    ctx: &PriceContext<'_>,
    (j, stricter_limit): (usize, f64),
    true_model: &mut TrueModel,
    (easiest, seen): (&mut Option<Vec<Option<f64>>>, &mut EasiestSeen),
) -> Result<Judged, AnalysisError> {
    if provable(ctx, j) && ctx.surrogates.cells.len() > 1 {
        return cells_worst(ctx, j, (true_model, seen));
    }
    if provable(ctx, j) {
        return easiest_past(ctx, j, stricter_limit, (true_model, seen));
    }
    let worst = match easiest {
        Some(w) => w[j],
        None => easiest.insert(easiest_worst(ctx, true_model)?)[j],
    };
    Ok(Judged {
        worst,
        samples: None,
        per_cell: Vec::new(),
    })
}

/// The surrogate optimum's cost (`None` without an optimum) of `solved` with limit `j` at `limit`,
/// warm-started from `start`.
fn stricter_optimum(
    ctx: &PriceContext<'_>,
    solved: &Problem,
    (j, limit): (usize, f64),
    start: &[f64],
) -> Result<Option<f64>, AllocationError> {
    let p = solved
        .with_limit_at(j, limit)
        .map_err(|e| AllocationError::Allocator {
            during: "cost of a stricter limit",
            source: e.into(),
        })?;
    let s = allocate_from(&p, ctx.bounds, ctx.settings, start).map_err(|source| {
        AllocationError::Allocator {
            during: "cost of a stricter limit",
            source,
        }
    })?;
    Ok(s.total_cost.filter(|_| s.status == Status::Optimal))
}

/// The study's problem with every limit at the value the verified solve used.
fn solved_problem(
    problem: &Problem,
    a: &crate::allocate::Allocation,
) -> Result<Problem, AllocationError> {
    a.constraints
        .iter()
        .enumerate()
        .try_fold(problem.clone(), |p, (j, c)| p.with_limit_at(j, c.limit))
        .map_err(|e| AllocationError::Allocator {
            during: "cost of a stricter limit",
            source: e.into(),
        })
}

/// The easiest design's true worst value of every constraint.
fn easiest_worst(
    ctx: &PriceContext<'_>,
    true_model: &mut TrueModel,
) -> Result<Vec<Option<f64>>, AnalysisError> {
    let (centre, t) = easiest_about(ctx.alloc, ctx.verified);
    let label = "easiest design (cost of a stricter limit)";
    Ok(true_worst(ctx.alloc, ctx.surrogates, &centre, &t, label, true_model)?.0)
}

/// Whether the true model can show limit `j` unreachable at the easiest design(s): a worst-case
/// limit (module docs).
fn provable(ctx: &PriceContext<'_>, j: usize) -> bool {
    ctx.alloc.constraints[j].probability.is_none()
}

/// What the easiest design's check found for one limit: its worst true value over the samples
/// evaluated and, when the check stopped at its first point past the stricter limit
/// ([`easiest_past`]), how many samples that took. With several grade combinations
/// ([`cells_worst`]): the best of the combinations' worst values, and each combination's
/// (label, worst).
struct Judged {
    worst: Option<f64>,
    samples: Option<usize>,
    per_cell: Vec<(String, f64)>,
}

/// The easiest designs' true outputs per (grade cell, speed, index of its verification point), so
/// that two limits at one speed share their evaluations.
type EasiestSeen = std::collections::HashMap<(usize, usize, usize), Vec<f64>>;

/// Limit `j`'s worst true value over `points` at its speed (grade cell `cell`'s easiest design),
/// in batches of [`first_violation_batch`](super::settings::AllocationSettings::first_violation_batch),
/// stopping after the first batch past `stop` (`None`: every batch); with the samples evaluated.
fn worst_over(
    ctx: &PriceContext<'_>,
    (j, cell): (usize, usize),
    (points, label, stop): (&[Vec<f64>], &str, Option<f64>),
    (true_model, seen): (&mut TrueModel, &mut EasiestSeen),
) -> Result<(Option<f64>, usize), AnalysisError> {
    let def = &ctx.alloc.constraints[j];
    let (si, oi) = ctx.surrogates.site(j);
    let sp = &ctx.surrogates.speeds[si];
    let (mut worst, mut samples) = (None::<f64>, 0);
    let size = SETTINGS.first_violation_batch.max(1);
    for (b, batch) in points.chunks(size).enumerate() {
        if !seen.contains_key(&(cell, si, b * size)) {
            let values = true_model.named_outputs(&sp.ctx, label, batch, &sp.outputs)?;
            for (i, vals) in values.into_iter().enumerate() {
                seen.insert((cell, si, b * size + i), vals);
            }
        }
        for vals in (0..batch.len()).map(|i| &seen[&(cell, si, b * size + i)]) {
            let v = vals[oi];
            worst = Some(worst.map_or(v, |w| match def.bound {
                BoundSide::Upper => w.max(v),
                BoundSide::Lower => w.min(v),
            }));
        }
        samples += batch.len();
        let past = |w: f64| stop.is_some_and(|l| def.bound.sign() * (w - l) > 0.0);
        if worst.is_some_and(past) {
            break;
        }
    }
    Ok((worst, samples))
}

/// Limit `j` at the easiest design of every grade combination, on its full set at the limit's
/// speed (module docs): each combination's worst and the best of them.
fn cells_worst(
    ctx: &PriceContext<'_>,
    j: usize,
    (true_model, seen): (&mut TrueModel, &mut EasiestSeen),
) -> Result<Judged, AnalysisError> {
    let def = &ctx.alloc.constraints[j];
    let cells = &ctx.surrogates.cells;
    let mut per_cell = Vec::new();
    for cell in 0..cells.len() {
        let design = easiest_design(ctx.alloc, &cells.grade_names(cell));
        let (centre, t): (Vec<f64>, Vec<f64>) = design.into_iter().unzip();
        let (centre, t) = crate::study::spec::allocation::boxes(ctx.alloc, &centre, &t);
        let points = verification_points(&centre, &t, sobol_points(ctx.alloc))?;
        let label = format!(
            "easiest design of each grade combination (cost of a stricter limit), {}, {}",
            def.name,
            cells.label(cell)
        );
        let (worst, _) = worst_over(
            ctx,
            (j, cell),
            (&points, &label, None),
            (&mut *true_model, &mut *seen),
        )?;
        per_cell.extend(worst.map(|w| (cells.label(cell), w)));
    }
    let best = per_cell
        .iter()
        .map(|(_, w)| *w)
        .reduce(|a, b| match def.bound {
            BoundSide::Upper => a.min(b),
            BoundSide::Lower => a.max(b),
        });
    Ok(Judged {
        worst: best.filter(|_| per_cell.len() == cells.len()),
        samples: None,
        per_cell,
    })
}

/// The easiest design judged for worst-case limit `j` only: at the limit's speed, its verification
/// points (vertices first: a response monotone in a parameter has its extremes there) in batches
/// of [`first_violation_batch`](super::settings::AllocationSettings::first_violation_batch),
/// stopping after the first batch with a point past `stricter_limit`. One such point suffices: it
/// lies in the easiest box, which every admissible box contains, so no design meets the stricter
/// limit there. Without one, every point is evaluated and the worst is the easiest design's own.
fn easiest_past(
    ctx: &PriceContext<'_>,
    j: usize,
    stricter_limit: f64,
    (true_model, seen): (&mut TrueModel, &mut EasiestSeen),
) -> Result<Judged, AnalysisError> {
    let (centre, t) = easiest_about(ctx.alloc, ctx.verified);
    let (centre, t) = crate::study::spec::allocation::boxes(ctx.alloc, &centre, &t);
    let points = verification_points(&centre, &t, sobol_points(ctx.alloc))?;
    let label = format!(
        "easiest design (cost of a stricter limit), {}: stops at its first batch past the stricter limit",
        ctx.alloc.constraints[j].name
    );
    let (worst, samples) = worst_over(
        ctx,
        (j, 0),
        (&points, &label, Some(stricter_limit)),
        (true_model, seen),
    )?;
    Ok(Judged {
        worst,
        samples: Some(samples),
        per_cell: Vec::new(),
    })
}

/// "unreachable: every design reaches W or worse (…)", with how many of the easiest design's
/// samples showed it (`None`: all of them).
fn unreachable_words(w: f64, unit: &str, samples: Option<usize>) -> String {
    format!(
        "unreachable: every design reaches {} {unit} or worse (true model at {}, every tolerance at t_min: a part inside every design's box)",
        format_short(w, 6),
        samples.map_or("the easiest design's samples".into(), |n| format!(
            "{n} of the easiest design's samples, stopped at the first past the stricter limit"
        )),
    )
}

/// "unreachable: the best achievable is W …", with each grade combination's best achievable
/// (its easiest design's true worst on its full set).
fn unreachable_in_cells(w: f64, unit: &str, per_cell: &[(String, f64)]) -> String {
    let each: Vec<String> = per_cell
        .iter()
        .map(|(label, v)| {
            format!(
                "{label}: the best achievable is {} {unit}",
                format_short(*v, 6)
            )
        })
        .collect();
    format!(
        "unreachable: the best achievable is {} {unit} (true model at the easiest design of every grade combination, every tolerance at t_min, on its full sample set at the limit's speed: a box inside every design of that combination; {})",
        format_short(w, 6),
        each.join("; ")
    )
}

/// "no design found on the surrogate (true model, every tolerance at t_min: W); not shown
/// unreachable on the true model".
fn not_found_words(w: Option<f64>, unit: &str) -> String {
    format!(
        "no design found on the surrogate{}; not shown unreachable on the true model",
        w.map_or(String::new(), |w| format!(
            " (true model, every tolerance at t_min: {} {unit})",
            format_short(w, 6)
        ))
    )
}

/// One limit's verdict and statement from its two costs and, when the stricter problem failed, the
/// easiest design's true worst value.
fn priced(
    ctx: &PriceContext<'_>,
    j: usize,
    stricter_limit: f64,
    (base_cost, stricter_cost): (Option<f64>, Option<f64>),
    surrogate_error: Option<f64>,
    judged: Option<Judged>,
) -> StricterLimit {
    let easiest_true_worst = judged.as_ref().and_then(|e| e.worst);
    let easiest_samples = judged.as_ref().and_then(|e| e.samples);
    let def = &ctx.alloc.constraints[j];
    let unit = def.unit.as_str();
    let violates = |w: f64| def.bound.sign() * (w - stricter_limit) > 0.0;
    let provable = provable(ctx, j);
    let price = base_cost.zip(stricter_cost).map(|(b, s)| s - b);
    let (verdict, statement) = match (base_cost, price, easiest_true_worst) {
        (None, _, _) => (
            StricterVerdict::NotPriced,
            "no price: the surrogate over the widest box has no optimum at the verified limits".into(),
        ),
        (_, Some(p), _) => (
            StricterVerdict::Priced,
            format!(
                "{} (surrogate estimate: both optima re-solved on the surrogate; its error observed by verification at this limit: {} {unit})",
                format_short(p, 3),
                surrogate_error.map_or("not measured".into(), |e| format_short(e.abs(), 3)),
            ),
        ),
        (_, None, Some(w)) if provable && violates(w) => (
            StricterVerdict::Unreachable,
            match judged.as_ref().map(|e| e.per_cell.as_slice()) {
                Some(cells) if !cells.is_empty() => unreachable_in_cells(w, unit, cells),
                _ => unreachable_words(w, unit, easiest_samples),
            },
        ),
        (_, None, w) => (StricterVerdict::NotFoundOnSurrogate, not_found_words(w, unit)),
    };
    StricterLimit {
        constraint: def.name.clone(),
        unit: unit.to_string(),
        bound: def.bound,
        limit: def.limit,
        stricter_limit,
        stricter_share: SETTINGS.stricter_share,
        verdict,
        base_cost,
        stricter_cost,
        price,
        surrogate_error,
        easiest_true_worst,
        easiest_samples,
        statement,
    }
}
