//! The allocated design in drawing terms, and the current drawing, on the true model.
//!
//! **Rounded call-outs.** A drawing gives a half-width to its drawing precision `s`: the study's
//! `round_to` of the tolerance, else two significant digits of the allocated half-width `t`
//! (`s = 10^(⌊log₁₀ t⌋ − 1)`: 0.1765 kg → steps of 0.01 kg). The drawn half-width is rounded to the
//! tighter side, `t_d = max(⌊t/s⌋·s, t_min)` ≤ `t` (`t_min` of the tolerance, or of its chosen
//! process), so its box lies inside the verified one. A catalogue grade is a drawing value already:
//! nothing to round. Interval bounds grow with the box, so in a model monotone in the box a tighter
//! box cannot break a limit the verified box meets — but the samples of a smaller box are other
//! points, so the rounded design is verified again, by one verification round of the allocator's own
//! (`verify::verify_design`: the box's 2^m vertices, `verification_points` Sobol points
//! and the Monte Carlo parts of probability limits, at every constrained speed). The cost of
//! rounding is `C(t_d) − C(t)` summed over the tolerances (≥ 0: cost models fall with `t`).
//!
//! **The current drawing.** Each tolerance's `current` key — a half-width, a grade, or a process
//! at its loosest half-width (`t_max` of that process) — makes a design; a tolerance without the
//! key keeps its allocated value (marked). The design is priced by the study's cost models and
//! judged by one verification round against the study's limits: which limits it breaks and by how
//! much (true worst − limit, in the output's unit). Its saving is the current cost minus the cost of
//! the rounded (drawn) design, when that design holds on the true model.
//!
//! True-model evaluations: at most [`checked_designs`] verification rounds (the rounded design only
//! when rounding moved a half-width; the current design only when some tolerance has `current`).

use super::bounds::SurrogateBounds;
use super::outcome::{
    Callout, CurrentDrawing, CurrentTolerance, DesignCheck, DrawingOutcome, LimitCheck,
};
use super::surrogates::AllocationSurrogates;
use super::verify::{verify_design, Known};
use crate::allocate::{BoundSide, ToleranceResult, VerifiedAllocation};
use crate::study::error::AnalysisError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind, Toleranced};
use crate::study::spec::drawing::Current;

/// Where the stage's true model is: the study, its surrogates (the verification's cells and
/// quantiles) and the run's evaluator.
pub(crate) struct DrawingContext<'a> {
    pub alloc: &'a AllocationStudy,
    pub surrogates: &'a AllocationSurrogates,
    pub bounds: &'a SurrogateBounds<'a>,
    pub evaluator: &'a Evaluator<'a>,
    /// What the allocation's verification evaluated: a design whose box lies inside the verified
    /// one reuses its Sobol points there (`None`: every design has its own points).
    pub known: Option<&'a Known>,
}

/// A design as the allocator's variables: (centre, half-width) per parameter.
type Design = Vec<(f64, f64)>;

/// Verification rounds the drawing step runs at most: the rounded design, and the current one when
/// some tolerance has `current`.
pub fn checked_designs(alloc: &AllocationStudy) -> u128 {
    let current = alloc.tolerances.iter().any(|p| p.drawing.current.is_some());
    1 + u128::from(current)
}

/// The drawing precision of half-width `t`: `round_to`, else two significant digits of `t`.
pub fn drawing_step(t: f64, round_to: Option<f64>) -> (f64, &'static str) {
    match round_to {
        Some(s) => (s, "round_to"),
        None => (
            10f64.powf(t.log10().floor() - 1.0),
            "two significant digits",
        ),
    }
}

/// `t` rounded down to a multiple of `step`, at least `t_min` (never above `t`). The multiple is
/// cleaned of float noise at the step's decimals (0.17, not 0.17000000000000001).
pub fn round_tighter(t: f64, step: f64, t_min: f64) -> f64 {
    // a half-width on the grid to 1e-9 relative stays (the optimiser's t_max may come back as
    // 0.29999999999 kg; `min(t)` below keeps the drawn value ≤ t)
    let k = (t / step * (1.0 + 1e-9)).floor();
    let decimals = (-step.log10().floor()).clamp(0.0, 15.0) as i32 + 1;
    let scale = 10f64.powi(decimals);
    let drawn = (k * step * scale).round() / scale;
    drawn.min(t).max(t_min)
}

/// A readable name made from a parameter key: its unit suffix dropped, words capitalised once
/// (`pinion_mass_kg` → `Pinion mass`).
pub fn readable_name(key: &str, unit: &str) -> String {
    let words: Vec<&str> = key.split('_').collect();
    let words = if !unit.is_empty() && words.len() > 1 {
        &words[..words.len() - 1]
    } else {
        &words[..]
    };
    let text = words.join(" ");
    let mut chars = text.chars();
    match chars.next() {
        Some(c) => c.to_uppercase().chain(chars).collect(),
        None => key.to_string(),
    }
}

/// The name a tolerance goes by on the drawing: its `label`, else [`readable_name`].
pub fn label_of(p: &Toleranced) -> String {
    p.drawing
        .label
        .clone()
        .unwrap_or_else(|| readable_name(&p.key, p.unit))
}

/// Each tolerance of the allocated design rounded to the tighter side (see the module docs).
pub fn rounded_callouts(alloc: &AllocationStudy, design: &[ToleranceResult]) -> Vec<Callout> {
    alloc
        .tolerances
        .iter()
        .zip(design)
        .map(|(p, r)| {
            let label = label_of(p);
            let priced = |t_min: f64, cost: &crate::allocate::CostModel| {
                let (step, from) = drawing_step(r.half_width, p.drawing.round_to);
                let t = round_tighter(r.half_width, step, t_min);
                (Some(step), from, t, cost.value(t))
            };
            let (step, precision_from, half_width, cost) = match &p.kind {
                ToleranceKind::Continuous { t_min, cost, .. } => priced(*t_min, cost),
                ToleranceKind::Processes(ps) => {
                    match ps.iter().find(|q| Some(&q.name) == r.process.as_ref()) {
                        Some(q) => priced(q.t_min, &q.cost),
                        None => (None, "no process chosen", r.half_width, r.cost),
                    }
                }
                ToleranceKind::Catalogue(_) => (None, "grade", r.half_width, r.cost),
            };
            let drawn = drawn(p, r, half_width);
            Callout {
                parameter: p.key.clone(),
                callout: format!("{label} {drawn}"),
                drawn,
                label,
                allocated_half_width: r.half_width,
                step,
                precision_from,
                half_width,
                cost,
            }
        })
        .collect()
}

/// The call-out of tolerance `p` at half-width `t` (`r`: its allocated result, for a grade's or
/// process's name): `6.57 ± 0.17 kg`, `C3 (13 … 28 µm)`, `… (grinding)`.
fn drawn(p: &Toleranced, r: &ToleranceResult, t: f64) -> String {
    match &p.kind {
        ToleranceKind::Continuous { .. } => p.zone.callout(p.nominal, t, p.unit),
        ToleranceKind::Processes(_) => format!(
            "{} ({})",
            p.zone.callout(p.nominal, t, p.unit),
            r.process.as_deref().unwrap_or("—")
        ),
        ToleranceKind::Catalogue(c) => {
            match c.grades.iter().find(|g| Some(&g.name) == r.grade.as_ref()) {
                Some(g) => {
                    let (centre, h) = g.centre_half_width(p.nominal);
                    grade_callout(&g.name, centre, h, p.unit)
                }
                None => "—".into(),
            }
        }
    }
}

fn grade_callout(name: &str, centre: f64, h: f64, unit: &str) -> String {
    use crate::report::format_short;
    format!(
        "{name} ({} … {} {unit})",
        format_short(centre - h, 6),
        format_short(centre + h, 6)
    )
}

/// The design's limits against `worst` (per constraint, from [`verify_design`]).
fn judged(alloc: &AllocationStudy, worst: &[f64], samples: usize) -> DesignCheck {
    let limits: Vec<LimitCheck> = alloc
        .constraints
        .iter()
        .zip(worst)
        .map(|(c, &w)| {
            let true_worst = w.is_finite().then_some(w);
            let past = true_worst.map_or(0.0, |w| match c.bound {
                BoundSide::Upper => w - c.limit,
                BoundSide::Lower => c.limit - w,
            });
            LimitCheck {
                constraint: c.name.clone(),
                limit: c.limit,
                true_worst,
                holds: past <= 0.0,
                excess: past.max(0.0),
            }
        })
        .collect();
    DesignCheck {
        holds: limits.iter().all(|l| l.holds),
        limits,
        samples,
        complete: true,
    }
}

/// One design checked on the true model; its batches are appended to `evaluations`.
pub(crate) fn check(
    cx: &DrawingContext,
    stage: &str,
    design: &[(f64, f64)],
    evaluations: &mut Vec<(String, BatchStats)>,
) -> Result<DesignCheck, AnalysisError> {
    let (centre, t): (Vec<f64>, Vec<f64>) = design.iter().copied().unzip();
    let found = verify_design(
        cx.alloc,
        cx.surrogates,
        cx.bounds,
        stage,
        &centre,
        &t,
        cx.evaluator,
        cx.known,
    )?;
    evaluations.extend(found.stats);
    let mut checked = judged(cx.alloc, &found.worst, found.samples);
    checked.complete = found.complete;
    Ok(checked)
}

/// The current drawing's tolerances (see the module docs); `None` unless some tolerance has
/// `current`. Returns them with the design (centre, half-width per parameter).
fn current_tolerances(
    alloc: &AllocationStudy,
    design: &[ToleranceResult],
) -> Option<(Vec<CurrentTolerance>, Design)> {
    alloc
        .tolerances
        .iter()
        .any(|p| p.drawing.current.is_some())
        .then(|| {
            alloc
                .tolerances
                .iter()
                .zip(design)
                .map(|(p, r)| current_of(p, r))
                .unzip()
        })
}

/// One tolerance of the current drawing, with its (centre, half-width).
fn current_of(p: &Toleranced, r: &ToleranceResult) -> (CurrentTolerance, (f64, f64)) {
    let kept = (drawn(p, r, r.half_width), r.cost, (r.nominal, r.half_width));
    let (callout, cost, box_) = match (&p.drawing.current, &p.kind) {
        (Some(Current::HalfWidth(h)), ToleranceKind::Continuous { cost, .. }) => (
            p.zone.callout(p.nominal, *h, p.unit),
            cost.value(*h),
            (p.nominal, *h),
        ),
        (Some(Current::Grade(name)), ToleranceKind::Catalogue(c)) => {
            match c.grades.iter().find(|g| &g.name == name) {
                Some(g) => {
                    let (centre, h) = g.centre_half_width(p.nominal);
                    (grade_callout(name, centre, h, p.unit), g.cost, (centre, h))
                }
                None => kept,
            }
        }
        (Some(Current::Process(name)), ToleranceKind::Processes(ps)) => {
            match ps.iter().find(|q| &q.name == name) {
                Some(q) => (
                    format!("{} ({name})", p.zone.callout(p.nominal, q.t_max, p.unit)),
                    q.cost.value(q.t_max),
                    (p.nominal, q.t_max),
                ),
                None => kept,
            }
        }
        _ => kept,
    };
    let tolerance = CurrentTolerance {
        parameter: p.key.clone(),
        label: label_of(p),
        from_drawing: p.drawing.current.is_some(),
        callout,
        half_width: box_.1,
        cost,
    };
    (tolerance, box_)
}

/// The design the call-outs draw: each tolerance's centre with its rounded half-width.
pub(crate) fn rounded_design(design: &[ToleranceResult], callouts: &[Callout]) -> Design {
    design
        .iter()
        .zip(callouts)
        .map(|(r, c)| (r.nominal, c.half_width))
        .collect()
}

/// Whether rounding moved any half-width of `callouts`.
pub fn rounding_changed(callouts: &[Callout]) -> bool {
    callouts
        .iter()
        .any(|c| c.half_width != c.allocated_half_width)
}

/// The rounded call-outs re-verified and the current drawing judged (see the module docs); the
/// true-model batches are appended to `evaluations`.
pub(crate) fn drawing_outcome(
    cx: &DrawingContext,
    verified: &VerifiedAllocation,
    evaluations: &mut Vec<(String, BatchStats)>,
) -> Result<DrawingOutcome, AnalysisError> {
    let a = &verified.allocation;
    let callouts = rounded_callouts(cx.alloc, &a.tolerances);
    let rounding_changed = rounding_changed(&callouts);
    // a design's cost: the allocated one plus each tolerance's change
    let priced = |costs: Vec<f64>| {
        a.design_cost
            + costs
                .iter()
                .zip(&a.tolerances)
                .map(|(c, r)| c - r.cost)
                .sum::<f64>()
    };
    let (mut rounded_cost, mut cost_of_rounding, mut rounded_check) = (None, None, None);
    if verified.feasible {
        let cost = priced(callouts.iter().map(|c| c.cost).collect());
        rounded_cost = Some(cost);
        cost_of_rounding = Some(cost - a.design_cost);
        if rounding_changed {
            let design = rounded_design(&a.tolerances, &callouts);
            rounded_check = Some(check(cx, "drawing: rounded design", &design, evaluations)?);
        }
    }
    let current = match current_tolerances(cx.alloc, &a.tolerances) {
        None => None,
        Some((tolerances, design)) => {
            let cost = priced(tolerances.iter().map(|c| c.cost).collect());
            let check = check(cx, "drawing: current design", &design, evaluations)?;
            let drawn_holds = rounded_check.as_ref().is_none_or(|c| c.holds);
            Some(CurrentDrawing {
                saving: rounded_cost.filter(|_| drawn_holds).map(|r| cost - r),
                tolerances,
                cost,
                check,
            })
        }
    };
    Ok(DrawingOutcome {
        callouts,
        rounding_changed,
        rounded_cost,
        cost_of_rounding,
        rounded_check,
        current,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_significant_digits_round_down() {
        let (s, _) = drawing_step(0.1765, None);
        assert!((s - 0.01).abs() < 1e-15);
        assert_eq!(round_tighter(0.1765, s, 0.01), 0.17);
        let (s, _) = drawing_step(6.597, None);
        assert_eq!(round_tighter(6.597, s, 1.0), 6.5);
        // already on the grid: unchanged
        assert_eq!(round_tighter(0.17, 0.01, 0.01), 0.17);
        assert_eq!(round_tighter(12.0, 1.0, 1.0), 12.0);
        // t_max as the optimiser returns it: stays (not 0.29)
        assert_eq!(
            round_tighter(0.2999999999935009, 0.01, 0.01),
            0.2999999999935009
        );
    }

    #[test]
    fn round_to_steps_and_t_min_floor() {
        assert_eq!(round_tighter(0.1765, 0.05, 0.01), 0.15);
        assert_eq!(round_tighter(7.9, 0.5, 0.5), 7.5);
        // no drawing step between t_min and t: t_min
        assert_eq!(round_tighter(0.012, 0.05, 0.01), 0.01);
    }

    #[test]
    fn readable_names_drop_the_unit() {
        assert_eq!(readable_name("pinion_mass_kg", "kg"), "Pinion mass");
        assert_eq!(readable_name("half_backlash_um", "µm"), "Half backlash");
        assert_eq!(readable_name("damping", ""), "Damping");
    }
}
