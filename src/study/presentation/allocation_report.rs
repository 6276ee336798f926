//! The allocation's part of the report: results.json `"allocation"`, tables, figures and flags.

use super::allocation_review::Review;
use super::probability_words::{out_of_limit_ppm, TargetVerdict, UNIFORM_EDGE_CPK};
use super::results_wire::{
    AllocationJson, BatchJson, ConstraintJson, GradientCheckJson, OutOfLimitJson, ParetoFrontJson,
    PriorityJson, ProbabilityVerdictJson, SolverJson, ToleranceJson, VerificationJson,
    WorstGradientJson,
};
use crate::allocate::{BoundSide, ParetoFront, Status};
use crate::report::{
    format_short, table_csv, unit_token, AllocationData, BarSeries, Cell, ChosenDesign, CsvFile,
    Figure, FigureKind, Flag, HistogramPanel, ParetoData, Severity, Table, TornadoBar, TornadoData,
    ValidationPanel,
};
use crate::study::allocation::AllocationOutcome;
use crate::study::allocation::ConstraintYield;
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind};
use crate::study::spec::gear_class::ChosenClass;

/// Whether the allocation produced a verified, feasible design.
pub fn feasible(o: &AllocationOutcome) -> bool {
    o.verified.feasible
}

/// The status word of the allocation: the allocator's, or `unverified` when the surrogate optimum
/// failed its true-model verification.
pub fn status_word(o: &AllocationOutcome) -> &'static str {
    if o.search.ran {
        return search_status(o);
    }
    match o.verified.allocation.status {
        Status::Optimal if o.verified.verification.passed => "optimal",
        Status::Optimal => "unverified",
        Status::Infeasible => "infeasible",
        Status::NumericalFailure => "numerical_failure",
        Status::IterationLimit => "iteration_limit",
    }
}

/// The status after the search from true-feasible designs ([`crate::study::allocation::search`]):
/// `verified_local` when it found the reported design, `infeasible` only when every grade cell's
/// easiest design violates a limit on the true model, else `unresolved`.
fn search_status(o: &AllocationOutcome) -> &'static str {
    if o.search.found() && o.verified.feasible {
        "verified_local"
    } else if o.search.proven_infeasible {
        "infeasible"
    } else {
        "unresolved"
    }
}

/// Names of the limits that decide the design: the active constraints when a design was found, the
/// allocator's culprits (most violated first) when the problem is infeasible.
pub fn binding_names(o: &AllocationOutcome) -> Vec<String> {
    let a = &o.verified.allocation;
    match a.status {
        Status::Optimal => a
            .constraints
            .iter()
            .filter(|c| c.active)
            .map(|c| c.name.clone())
            .collect(),
        _ => a.binding_constraints.clone(),
    }
}

/// The true-model Monte Carlo of a probability constraint at the reported design (the last round's
/// when no round held).
pub fn reported_monte_carlo<'a>(
    o: &'a AllocationOutcome,
    constraint: &str,
) -> Option<&'a crate::study::allocation::TrueProbability> {
    let mut mine = o.monte_carlo.iter().filter(|m| m.constraint == constraint);
    match o.verified.verification.reported_round {
        0 => mine.next_back(),
        r => mine.rfind(|m| m.round == r),
    }
}

/// results.json `"allocation"` (the required keys first).
pub fn json<'a>(
    alloc: &'a AllocationStudy,
    o: &'a AllocationOutcome,
    r: &'a Review,
) -> AllocationJson<'a> {
    let a = &o.verified.allocation;
    AllocationJson {
        status: status_word(o),
        total_cost: feasible(o).then_some(a.total_cost).flatten(),
        design_cost: a.design_cost,
        message: &a.message,
        binding_constraints: binding_names(o),
        tolerances: tolerances_json(alloc, o, r),
        constraints: constraints_json(alloc, o, r),
        monte_carlo: &o.monte_carlo,
        verification: verification_json(o),
        pareto: o.pareto.as_ref().map_or(&[][..], |p| &p.points[..]),
        pareto_constraint: alloc.pareto.as_ref().map(|p| p.0.as_str()),
        pareto_monotone_violations: o.pareto.as_ref().map(|p| &p.violations[..]),
        pareto_fronts: fronts_json(o),
        method_comparison: o.comparison.as_ref(),
        grid_search: o.grid.as_ref(),
        tightest_uniform: &o.tightest_uniform,
        solver: solver_json(o),
        sensitivity: &o.sensitivity,
        surrogate_points_per_speed: o.surrogate_points_per_speed,
        evaluations: batches_json(o),
        spending: &o.spending,
        fit_warnings: &o.fit_warnings,
        conservative_bounds: &o.conservative_bounds,
        local_refit: &o.local_refit,
        search: &o.search,
        variance_shares: &o.variance_shares,
        alternatives: &o.alternatives,
        easiest_design: o.easiest_design.as_ref(),
        yields: &o.yields,
        out_of_limit_ppm: out_of_limit_json(o),
        probability_verdicts: probability_verdicts_json(alloc, o),
        priority_ranking: priority_ranking(alloc, o),
        gradient_check: gradient_check_json(alloc, o),
        // ---- prices: the cost of a stricter limit, by re-solving (allocation/prices.rs) ----
        stricter_limits: &o.stricter_limits,
        // ---- gear classes: one ISO 1328 class per gear (spec/gear_class.rs) ----
        gear_classes: chosen_classes(alloc, o),
        // ---- drawing: call-outs, current drawing (allocation/drawing.rs), prices of the alternatives ----
        drawing: super::drawing_report::json(&o.drawing),
        alternative_prices: &o.alternative_prices,
        worst_case_companion: super::companion_report::json(o),
    }
}

/// results.json `allocation.pareto_fronts`: the surrogate front of every other active limit.
fn fronts_json(o: &AllocationOutcome) -> Vec<ParetoFrontJson<'_>> {
    o.active_fronts
        .iter()
        .map(|f| ParetoFrontJson {
            constraint: &f.constraint,
            points: &f.points,
            verified: false,
        })
        .collect()
}

/// results.json `allocation.evaluations`: every labelled batch with its counts.
fn batches_json(o: &AllocationOutcome) -> Vec<BatchJson<'_>> {
    o.evaluations
        .iter()
        .map(|(l, s)| BatchJson { batch: l, stats: s })
        .collect()
}

/// results.json `allocation.gear_classes`: each gear's ISO 1328 class of the verified design
/// (`class_of`, [`crate::study::spec::gear_class`]) as a drawing calls it up; empty without
/// `class_of` or without a feasible design.
pub fn chosen_classes(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<ChosenClass> {
    if !feasible(o) {
        return Vec::new();
    }
    let grades: Vec<Option<String>> = o
        .verified
        .allocation
        .tolerances
        .iter()
        .map(|t| t.grade.clone())
        .collect();
    alloc
        .gear_classes
        .iter()
        .filter_map(|g| g.chosen(&alloc.tolerances, &grades))
        .collect()
}

/// results.json `allocation.probability_verdicts`: each probability limit's true-model share
/// against its target, in the words of [`TargetVerdict`].
fn probability_verdicts_json<'a>(
    alloc: &'a AllocationStudy,
    o: &'a AllocationOutcome,
) -> Vec<ProbabilityVerdictJson<'a>> {
    alloc
        .constraints
        .iter()
        .filter_map(|def| {
            let p0 = def.probability?;
            let m = reported_monte_carlo(o, &def.name)?;
            let ci = m.probability.ci95?;
            Some(ProbabilityVerdictJson {
                constraint: &def.name,
                target: p0,
                probability_true: m.probability.value,
                ci95: ci,
                parts: m.probability.samples,
                verdict: TargetVerdict::of(ci, p0).words(),
                true_quantile: m.true_quantile,
            })
        })
        .collect()
}

/// results.json `allocation.tolerances`: the allocator's result of each tolerance (its keys win
/// over the review's of the same name: `parameter`, `unit`), its part distribution and the review.
fn tolerances_json<'a>(
    alloc: &'a AllocationStudy,
    o: &'a AllocationOutcome,
    r: &'a Review,
) -> Vec<ToleranceJson<'a>> {
    let a = &o.verified.allocation;
    a.tolerances
        .iter()
        .zip(&r.tolerances)
        .zip(&alloc.tolerances)
        .map(|((t, tr), def)| ToleranceJson {
            allocated: t,
            distribution: &def.distribution,
            callout: &tr.callout,
            variable_cost: tr.variable_cost,
            variable_cost_share: tr.variable_cost_share,
            marginal_cost_per_unit: tr.marginal_cost_per_unit,
            cost_formula: &tr.cost_formula,
            no_effect: tr.no_effect,
        })
        .collect()
}

/// results.json `allocation.constraints`.
fn constraints_json<'a>(
    alloc: &'a AllocationStudy,
    o: &'a AllocationOutcome,
    r: &'a Review,
) -> Vec<ConstraintJson<'a>> {
    let a = &o.verified.allocation;
    a.constraints
        .iter()
        .zip(&r.constraints)
        .enumerate()
        .map(|(j, (c, cr))| {
            let def = alloc.constraints.iter().find(|d| d.name == c.name);
            ConstraintJson {
                review: cr,
                output: def.map(|d| d.output),
                speed_rpm: c.speed_rpm,
                shadow_price: c.shadow_price,
                shadow_price_degenerate: c.shadow_price_degenerate,
                shadow_price_one_sided: c.shadow_price_one_sided,
                reason: def.map(|d| d.reason.as_str()),
                probability_surrogate: o.surrogate_probabilities.get(j).cloned().flatten(),
                probability_true: reported_monte_carlo(o, &c.name),
            }
        })
        .collect()
}

/// results.json `allocation.verification`.
fn verification_json(o: &AllocationOutcome) -> VerificationJson<'_> {
    let v = &o.verified.verification;
    VerificationJson {
        samples: o.samples.len(),
        samples_per_round: o.samples.iter().filter(|s| s.round == 1).count(),
        max_violation: v.max_violation,
        passed: v.passed,
        rounds: v.rounds,
        reported_round: v.reported_round,
        converged: v.converged,
        message: &v.message,
        constraints: &v.constraints,
        history: &v.history,
        refit_check: &o.refit,
    }
}

/// results.json `allocation.solver`.
fn solver_json(o: &AllocationOutcome) -> SolverJson<'_> {
    let a = &o.verified.allocation;
    SolverJson {
        iterations: a.iterations,
        bound_evaluations: a.bound_evaluations,
        clarabel_solves: a.clarabel_solves,
        clarabel_iterations: a.clarabel_iterations,
        clarabel_time_s: a.clarabel_time_s,
        wall_time_s: a.wall_time_s,
        nonsmooth_constraints: &a.nonsmooth_constraints,
    }
}

/// results.json `allocation.gradient_check`.
fn gradient_check_json<'a>(
    alloc: &'a AllocationStudy,
    o: &'a AllocationOutcome,
) -> Vec<GradientCheckJson<'a>> {
    o.gradient_checks
        .iter()
        .map(|(at, g)| GradientCheckJson {
            at,
            step: g.step,
            entries: g.entries,
            non_smooth: g.non_smooth,
            worst_smooth: g.worst_smooth.as_ref().map(|w| WorstGradientJson {
                constraint: alloc.constraints.get(w.constraint).map(|c| c.name.as_str()),
                parameter: alloc.tolerances.get(w.parameter).map(|p| p.key.as_str()),
                analytic: w.analytic,
                finite_difference: w.finite_difference,
                relative_error: w.relative_error,
            }),
        })
        .collect()
}

/// A flag for every gradient check whose smooth entries disagree with central differences.
pub fn gradient_flags(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<Flag> {
    o.gradient_checks
        .iter()
        .filter(|(_, g)| !g.agrees(crate::allocate::GRADIENT_TOLERANCE))
        .filter_map(|(at, g)| {
            let w = g.worst_smooth.as_ref()?;
            Some(Flag::warning(format!(
                "gradient check at the {at}: ∂({})/∂t of {} is {} from the bounds but {} by central differences (relative error {:.2e}); the optimiser's steps rely on it",
                alloc.constraints.get(w.constraint).map_or("?", |c| c.name.as_str()),
                alloc.tolerances.get(w.parameter).map_or("?", |p| p.key.as_str()),
                format_short(w.analytic, 6),
                format_short(w.finite_difference, 6),
                w.relative_error
            )))
        })
        .collect()
}

/// Which tolerance to control first: the tolerances ordered by their largest total Sobol effect on
/// any active constraint over the allocated box (all constraints when none is active).
pub fn priority_ranking(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<PriorityJson> {
    let active: Vec<&str> = o
        .verified
        .allocation
        .constraints
        .iter()
        .filter(|c| c.active)
        .map(|c| c.name.as_str())
        .collect();
    let counts = |v: &&crate::study::allocation::VarianceShare| {
        active.is_empty() || active.contains(&v.constraint.as_str())
    };
    let mut rows: Vec<(String, f64, String)> = alloc
        .tolerances
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let best = o
                .variance_shares
                .iter()
                .filter(counts)
                .filter_map(|v| v.total.get(i).map(|&s| (s, v.constraint.clone())))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            let (share, on) = best.unwrap_or((0.0, String::new()));
            (p.key.clone(), share, on)
        })
        .collect();
    rows.sort_by(|a, b| b.1.total_cmp(&a.1));
    rows.into_iter()
        .enumerate()
        .map(
            |(k, (parameter, total_effect, on_constraint))| PriorityJson {
                rank: k + 1,
                parameter,
                total_effect,
                on_constraint,
            },
        )
        .collect()
}

/// Yield and capability with the declared part distributions: surrogate estimates, and the true
/// model's yield at its Monte Carlo parts or (uniform parts) at the verification samples.
fn yield_table(alloc: &AllocationStudy, o: &AllocationOutcome) -> Option<Table> {
    if o.yields.is_empty() {
        return None;
    }
    let uniform = alloc.tolerances.iter().all(|t| t.distribution.is_uniform());
    Some(Table {
        caption: if uniform {
            "Yield and capability with parts spread uniformly over their tolerance box (estimates)".into()
        } else {
            "Yield and capability with the parts following their declared distributions (estimates)".into()
        },
        headers: ["constraint", "design", "yield, surrogate [%]", "± std. error [%]", "yield, true model [%]", "true 95 % interval [%]", "true samples", "expected out-of-limit rate, true model [ppm]", "its 95 % interval [ppm]", "Cpk", "reliability index η"].map(String::from).to_vec(),
        rows: o
            .yields
            .iter()
            .map(|y| {
                let ppm = out_of_limit(y);
                vec![
                    Cell::from(y.constraint.clone()),
                    Cell::from(y.design.clone()),
                    Cell::from(y.yield_surrogate * 100.0),
                    Cell::from(y.standard_error * 100.0),
                    Cell::from(y.yield_true.map(|p| p * 100.0)),
                    Cell::from(y.yield_true_ci95.map(|(a, b)| format!("{} … {}", format_short(a * 100.0, 4), format_short(b * 100.0, 4)))),
                    Cell::from(y.true_samples),
                    Cell::from(ppm.map(|p| p.0)),
                    Cell::from(ppm.map(|(_, (lo, hi))| format!("{} … {}", format_short(lo, 3), format_short(hi, 3)))),
                    Cell::from(y.cpk.is_finite().then_some(y.cpk)),
                    Cell::from(y.reliability_index.is_finite().then_some(y.reliability_index)),
                ]
            })
            .collect(),
        precision: 4,
        note: Some(format!("Yield: the share of {} quasi-random parts (Sobol points through the declared distributions; with uniform parts, the safe-volume ratio of the box) where the surrogate meets the limit; the true model's yield is counted at the design's Monte Carlo parts where a probability constraint drew them, else (uniform parts only) at its verification samples inside the box. Expected out-of-limit rate: (1 − true yield)·10⁶ parts per million, with the rate interval from the yield's Wilson 95 % interval — the number to read. Cpk = σ(L − mean)/(3·std) is shown for reference only: its reading (Cpk 1.33 ⇔ 32 ppm) assumes normal parts; parts spread uniformly over their box with the limit at its edge give Cpk = 1/√3 = {} at 100 % yield. Reliability index η = centre/radius of the margin interval over the box (η ≥ 1: the whole box is safe). A worst-case design has yield 100 % by construction; the loosest design shows what the tolerances buy (docs/allocation-method.md §5.3).", crate::study::allocation::SETTINGS.yield_samples, format_short(UNIFORM_EDGE_CPK, 3))),
    })
}

/// The true-model expected out-of-limit rate of a yield row and its interval [ppm].
fn out_of_limit(y: &ConstraintYield) -> Option<(f64, (f64, f64))> {
    Some(out_of_limit_ppm(y.yield_true?, y.yield_true_ci95?))
}

/// results.json `allocation.out_of_limit_ppm`: the true-model out-of-limit rate of every yield row.
fn out_of_limit_json(o: &AllocationOutcome) -> Vec<OutOfLimitJson<'_>> {
    o.yields
        .iter()
        .filter_map(|y| {
            let (ppm, ci) = out_of_limit(y)?;
            Some(OutOfLimitJson {
                constraint: &y.constraint,
                design: &y.design,
                ppm,
                ppm_ci95: ci,
                true_samples: y.true_samples,
            })
        })
        .collect()
}

/// The probability constraints: target, the surrogate's probability and quantile, and the true
/// model's Monte Carlo at the reported design.
fn probability_table(alloc: &AllocationStudy, o: &AllocationOutcome) -> Option<Table> {
    let a = &o.verified.allocation;
    let rows: Vec<Vec<Cell>> = alloc
        .constraints
        .iter()
        .zip(&a.constraints)
        .zip(&o.surrogate_probabilities)
        .filter_map(|((def, c), ps)| {
            let (p0, ps) = (def.probability?, ps.as_ref()?);
            let mc = reported_monte_carlo(o, &def.name);
            Some(vec![
                Cell::from(def.name.clone()),
                Cell::from(p0 * 100.0),
                Cell::from(ps.value * 100.0),
                Cell::from(ps.standard_error.map(|e| e * 100.0)),
                Cell::from(ps.samples),
                Cell::from(c.value),
                Cell::from(def.unit.clone()),
                Cell::from(mc.map(|m| m.probability.value * 100.0)),
                Cell::from(mc.and_then(|m| m.probability.ci95).map(|(lo, hi)| {
                    format!(
                        "{} … {}",
                        format_short(lo * 100.0, 4),
                        format_short(hi * 100.0, 4)
                    )
                })),
                Cell::from(mc.map(|m| m.probability.samples)),
                Cell::from(mc.map(|m| m.true_quantile - m.surrogate_quantile)),
            ])
        })
        .collect();
    if rows.is_empty() {
        return None;
    }
    Some(Table {
        caption: "Probability constraints: P(output on the admissible side of its limit) at the allocated design".into(),
        headers: ["constraint", "target P₀ [%]", "P, surrogate [%]", "± std. error [%]", "surrogate parts", "quantile, surrogate [unit]", "unit", "P, true model [%]", "true 95 % interval [%]", "true-model parts", "true − surrogate quantile (same parts) [unit]"].map(String::from).to_vec(),
        rows,
        precision: 5,
        note: Some("A probability constraint bounds the quantile of its output: P(y ≤ L) ≥ P₀ ⇔ q_P₀(y) ≤ L (lower limits: q_(1−P₀)(y) ≥ L), with a kernel-smoothed quantile of the surrogate over quasi-random parts drawn from the declared distributions. The true model is run at independent random parts (the zero-failure demonstration size for P₀ at 95 % confidence, at least 100); its share meeting the limit is given with the Wilson 95 % interval. The last column is the paired difference of the two models' quantile estimates on those parts: the surrogate's error, by which verification moves the surrogate limit (docs/allocation-method.md §9).".into()),
    })
}

/// A flag for every probability target that the true-model Monte Carlo rejects (the whole Wilson
/// 95 % interval below it), and a note where the observed share is below the target but the
/// interval still contains it.
pub fn probability_flags(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<Flag> {
    alloc
        .constraints
        .iter()
        .filter_map(|def| {
            let p0 = def.probability?;
            let m = reported_monte_carlo(o, &def.name)?;
            let (lo, hi) = m.probability.ci95?;
            let shown = format!(
                "{}: P = {} % on the true model ({} parts, 95 % interval {} … {} %) against the target {} %",
                def.name,
                format_short(m.probability.value * 100.0, 4),
                m.probability.samples,
                format_short(lo * 100.0, 4),
                format_short(hi * 100.0, 4),
                format_short(p0 * 100.0, 4)
            );
            if hi < p0 {
                Some(Flag::warning(format!(
                    "{shown}: the Monte Carlo rejects the target although the surrogate meets it; the surrogate's error at the parts is {} {}",
                    format_short(m.true_quantile - m.surrogate_quantile, 4),
                    def.unit
                )))
            } else if m.probability.value < p0 {
                Some(Flag {
                    severity: Severity::Info,
                    message: format!("{shown}: below the target but within the sampling error of {} parts (the design meets the target on the surrogate's {} parts, and the two models agree at the same parts)", m.probability.samples, o.surrogate_probabilities.iter().flatten().map(|p| p.samples).max().unwrap_or(0)),
                })
            } else {
                None
            }
        })
        .chain(resolution_flags(alloc, o))
        .collect()
}

// ---- prices: probability targets the true-model parts cannot resolve (rule of three) ----

/// A probability target whose failure share is below `3/n` for the `n` true-model parts that
/// checked it ([`crate::study::spec::allocation::parts_to_resolve`]): the Monte Carlo cannot
/// demonstrate it, and the verdict rests on the surrogate's parts. `check` refuses targets that
/// not even the surrogate's parts resolve; this one it cannot know (the true-model count is capped
/// at run time, and failed parts are left out).
fn resolution_flags<'a>(
    alloc: &'a AllocationStudy,
    o: &'a AllocationOutcome,
) -> impl Iterator<Item = Flag> + 'a {
    alloc.constraints.iter().filter_map(move |def| {
        let p0 = def.probability?;
        let m = reported_monte_carlo(o, &def.name)?;
        let needed = crate::study::spec::allocation::parts_to_resolve(p0);
        ((m.probability.samples as f64) < needed).then(|| {
            Flag::warning(format!(
                "{}: the target P ≥ {} % cannot be resolved by the {} true-model parts that checked it (the rule of three needs 3/(1 − P) = {} parts): the true model does not demonstrate it, the verdict rests on the surrogate's parts",
                def.name,
                format_short(p0 * 100.0, 6),
                m.probability.samples,
                needed.ceil()
            ))
        })
    })
}

// ---- end prices ----

/// Flags from the review: tolerances that buy nothing.
pub fn review_flags(r: &Review) -> Vec<Flag> {
    r.tolerances
        .iter()
        .filter(|t| t.no_effect)
        .map(|t| {
            Flag::warning(format!(
                "{}: no constraint's bound moves when this tolerance spans its whole range, so it buys nothing and is left at its loosest choice ({}); drop it from [allocation] to save its share of the surrogate's simulations",
                t.parameter, t.callout
            ))
        })
        .collect()
}

/// What the true model says at the easiest design when no verified design was found.
pub fn true_model_verdict(o: &AllocationOutcome) -> Option<String> {
    if o.search.ran && !o.verified.feasible {
        return Some(o.search.message.clone());
    }
    let j = o.easiest_design.as_ref()?;
    Some(match (&j.ruling_limit, j.ruling_true_worst) {
        (Some(name), Some(w)) => format!(
            "on the true model, the easiest design (every tolerance at t_min) already violates {name}: true worst {} at {} samples per speed — no tolerance choice can meet it",
            format_short(w, 7),
            j.samples
        ),
        _ => format!(
            "on the true model, the easiest design (every tolerance at t_min) meets every limit at {} samples per speed: a feasible design exists, but the surrogate did not find one (its error over the widest box is too large; narrow t_max or raise the surrogate order)",
            j.samples
        ),
    })
}

/// Flags for the top of the report.
pub fn flags(o: &AllocationOutcome) -> Vec<Flag> {
    let mut f = Vec::new();
    let a = &o.verified.allocation;
    match status_word(o) {
        "optimal" => {}
        "verified_local" => f.push(Flag {
            severity: Severity::Info,
            message: o.search.message.clone(),
        }),
        "unverified" => f.push(Flag::warning(format!(
            "the surrogate optimum did not pass true-model verification after {} round(s): {} — no design is reported as feasible",
            o.verified.verification.rounds, o.verified.verification.message
        ))),
        s => f.push(Flag::warning(format!("allocation status {s}: {} {}", a.message, a.binding_constraints.join(", ")))),
    }
    if let Some(t) = true_model_verdict(o) {
        f.push(Flag {
            severity: Severity::Error,
            message: t,
        });
    }
    for r in o.refit.iter().filter(|r| r.margin < 0.0) {
        f.push(Flag::warning(format!(
            "{}: the verification samples meet the limit, but a surrogate refitted on them bounds it at {} against the limit {} (a surrogate estimate, not a true-model violation)",
            r.constraint,
            format_short(r.refit_bound, 6),
            format_short(r.limit, 6)
        )));
    }
    for w in &o.fit_warnings {
        f.push(Flag::warning(format!("allocation surrogate fit: {w}")));
    }
    for c in &o.conservative_bounds {
        let at = match c.grades.as_str() {
            "" => format!("{} rpm", c.speed_rpm),
            g => format!("{} rpm, {g}", c.speed_rpm),
        };
        f.push(Flag::warning(format!(
            "{} at {at} cannot be fitted (estimated error {:.1} % of its range): the allocator uses a conservative bound there, the scan bound moved to the unsafe side by {} ({} estimated errors); the reported design is still judged on the true model",
            c.output,
            100.0 * c.relative_error,
            format_short(c.widened_by, 4),
            crate::study::allocation::SETTINGS.fallback_factor,
        )));
    }
    if let Some(p) = &o.pareto {
        for v in &p.violations {
            f.push(Flag::warning(format!("Pareto front not monotone: {v:?}")));
        }
    }
    f
}

/// The side of a limit in words: `upper` or `lower`.
pub fn bound_name(b: BoundSide) -> &'static str {
    match b {
        BoundSide::Upper => "upper",
        BoundSide::Lower => "lower",
    }
}

/// The side of a limit as a relation: `≤` or `≥`.
pub fn bound_symbol(b: BoundSide) -> &'static str {
    match b {
        BoundSide::Upper => "≤",
        BoundSide::Lower => "≥",
    }
}

fn bound_word(b: BoundSide) -> String {
    format!("{} {}", bound_name(b), bound_symbol(b))
}

/// The columns of `table` named by `headers`, in that order, under `caption` (without the note):
/// a shorter view of the same table.
pub fn columns_of(table: Table, caption: impl Into<String>, headers: &[&str]) -> Table {
    let picked: Vec<usize> = headers
        .iter()
        .map(|h| {
            table
                .headers
                .iter()
                .position(|x| x == h)
                .expect("a column of the table")
        })
        .collect();
    Table {
        caption: caption.into(),
        headers: picked.iter().map(|&i| table.headers[i].clone()).collect(),
        rows: table
            .rows
            .iter()
            .map(|row| picked.iter().map(|&i| row[i].clone()).collect())
            .collect(),
        precision: table.precision,
        note: None,
    }
}

/// The allocation at a glance (the command line's table): the main columns of the
/// [`tolerance_table`] and the [`constraint_table`].
pub fn overview_tables(alloc: &AllocationStudy, o: &AllocationOutcome) -> [Table; 2] {
    let r = super::allocation_review::review(alloc, o);
    let tolerances = tolerance_table(alloc, o, &r);
    let caption = tolerances.caption.clone();
    [
        columns_of(
            tolerances,
            caption,
            &[
                "parameter",
                "call-out",
                "grade",
                "process",
                "cost [cost units]",
                "share of variable cost [%]",
            ],
        ),
        columns_of(
            constraint_table(alloc, &r),
            "Constraints",
            &[
                "constraint",
                "unit",
                "limit [unit]",
                "surrogate bound [unit]",
                "true worst (verification) [unit]",
                "active",
                "tightening cost [cost units per unit]",
            ],
        ),
    ]
}

/// The tolerance table (also written as `allocation_tolerances.csv`).
pub fn tolerance_table(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Table {
    let a = &o.verified.allocation;
    Table {
        caption: format!(
            "Tolerance allocation — status {}, total cost {}",
            status_word(o),
            a.total_cost.map_or("—".into(), |c| format_short(c, 7))
        ),
        headers: [
            "parameter",
            "call-out",
            "nominal [unit]",
            "± half-width [unit]",
            "unit",
            "grade",
            "process",
            "cost [cost units]",
            "variable cost [cost units]",
            "share of variable cost [%]",
            "marginal cost −dC/dt [cost units per unit]",
            "t_min [unit]",
            "t_max [unit]",
            "parts' distribution",
        ]
        .map(String::from)
        .to_vec(),
        rows: a
            .tolerances
            .iter()
            .zip(&r.tolerances)
            .zip(&alloc.tolerances)
            .map(|((x, tr), def)| {
                vec![
                    Cell::from(x.parameter.clone()),
                    Cell::from(tr.callout.clone()),
                    Cell::from(x.nominal),
                    Cell::from(x.half_width),
                    Cell::from(x.unit.clone()),
                    Cell::from(x.grade.clone()),
                    Cell::from(x.process.clone()),
                    Cell::from(x.cost),
                    Cell::from(tr.variable_cost),
                    share_cell(tr.variable_cost_share * 100.0),
                    Cell::from(tr.marginal_cost_per_unit),
                    Cell::from(x.t_min),
                    Cell::from(x.t_max),
                    Cell::from(def.distribution.label()),
                ]
            })
            .collect(),
        precision: 5,
        note: Some(
            "Variable cost: the cost above the loosest choice (t_max, the cheapest grade, or the cheapest process at its t_max); the fixed part of a cost model is paid whatever the tolerance, so the shares of the variable cost say what drives the cost. Marginal cost: what loosening the tolerance by one unit of its parameter saves. Costs are the study's cost models, listed with the inputs (illustrative unless replaced by shop data).".into(),
        ),
    }
}

/// The constraint table (also written as `allocation_constraints.csv`).
pub fn constraint_table(alloc: &AllocationStudy, r: &Review) -> Table {
    Table {
        caption: "Constraints: interval bound over the allocated box against its limit".into(),
        headers: [
            "constraint",
            "evaluated at",
            "bound",
            "limit [unit]",
            "unit",
            "surrogate limit after verification [unit]",
            "surrogate shift [unit]",
            "surrogate bound [unit]",
            "true worst (verification) [unit]",
            "true margin [unit]",
            "margin paid [unit]",
            "active",
            "tightening cost [cost units per unit]",
            "probability target [%]",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .constraints
            .iter()
            .zip(&alloc.constraints)
            .map(|(c, def)| {
                vec![
                    Cell::from(c.name.clone()),
                    Cell::from(c.speed_label.clone()),
                    Cell::from(bound_word(c.bound)),
                    Cell::from(c.limit),
                    Cell::from(c.unit.clone()),
                    Cell::from(c.surrogate_limit),
                    Cell::from(c.surrogate_shift),
                    Cell::from(c.surrogate_bound),
                    Cell::from(c.true_worst),
                    Cell::from(c.true_margin),
                    Cell::from(if c.active { Some(c.margin_paid) } else { None }),
                    Cell::from(if c.active { "yes" } else { "no" }),
                    Cell::from(c.tightening_cost_per_unit),
                    Cell::from(def.probability.map(|p| p * 100.0)),
                ]
            })
            .collect(),
        precision: 7,
        note: Some("Tightening cost: the increase of the total cost when the limit is made stricter by one unit of its output (lowered for an upper limit, raised for a lower one), from the duals of the final convex subproblem; 0 for a limit that does not bind. Surrogate limit: the limit the surrogate problem was solved with; verification moves it by the surrogate's observed error, stricter where the surrogate was optimistic and looser where an active limit kept unused true margin (surrogate shift, > 0 stricter). True margin ≥ 0: the limit holds at every verification sample; margin paid: the true margin an active limit leaves unused. A constraint with a probability target bounds the quantile of its output over the parts instead of its extreme over the box (its bound and true worst are quantiles; see the probability table).".into()),
    }
}

/// Every catalogue grade on the true model.
fn alternatives_table(o: &AllocationOutcome) -> Option<Table> {
    if o.alternatives.is_empty() {
        return None;
    }
    Some(Table {
        caption: "Catalogue grades on the true model: can a design with this grade meet every limit?".into(),
        headers: ["parameter", "grade", "price [cost units]", "chosen", "feasible (true model)", "ruled out by", "its true worst there", "samples per speed"].map(String::from).to_vec(),
        rows: o
            .alternatives
            .iter()
            .map(|g| {
                vec![
                    Cell::from(g.parameter.clone()),
                    Cell::from(g.grade.clone()),
                    Cell::from(g.cost),
                    Cell::from(if g.chosen { "yes" } else { "" }),
                    Cell::from(if g.feasible { "yes" } else { "no" }),
                    Cell::from(g.ruling_limit.clone().unwrap_or_default()),
                    Cell::from(g.ruling_true_worst),
                    Cell::from(g.samples),
                ]
            })
            .collect(),
        precision: 6,
        note: Some("Each grade is judged at its easiest design: every continuous tolerance at t_min (other catalogues at their allocated grade); every admissible box with the grade contains that box, so a limit violated there rules the grade out. Sampled at the box's vertices and Sobol points, like the verification.".into()),
    })
}

/// What tightening each tolerance alone to its tightest choice costs and buys on each constraint.
fn tightening_table(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Option<Table> {
    if o.sensitivity.is_empty() {
        return None;
    }
    let mut headers = vec!["tolerance".to_string(), "tightest choice".into()];
    for c in &r.constraints {
        headers.push(format!("{} change of the bound [{}]", c.name, c.unit));
    }
    let rows = alloc
        .tolerances
        .iter()
        .map(|p| {
            let tightest = match &p.kind {
                ToleranceKind::Continuous { t_min, .. } => {
                    format!("± {} {}", format_short(*t_min, 4), p.unit)
                }
                ToleranceKind::Processes(_) => {
                    p.kind.tightest_process().map_or("—".into(), |q| {
                        format!("± {} {} ({})", format_short(q.t_min, 4), p.unit, q.name)
                    })
                }
                ToleranceKind::Catalogue(c) => c
                    .grades
                    .iter()
                    .min_by(|a, b| {
                        a.centre_half_width(p.nominal)
                            .1
                            .total_cmp(&b.centre_half_width(p.nominal).1)
                    })
                    .map_or("—".into(), |g| format!("grade {}", g.name)),
            };
            let mut row = vec![Cell::from(p.key.clone()), Cell::from(tightest)];
            for c in &r.constraints {
                row.push(Cell::from(
                    o.sensitivity
                        .iter()
                        .find(|s| s.parameter == p.key && s.constraint == c.name)
                        .map(|s| s.at_tightest - s.at_optimum),
                ));
            }
            row
        })
        .collect();
    Some(Table {
        caption: "What tightening one tolerance buys: change of each constraint's surrogate bound when that tolerance alone goes to its tightest choice, the others at the allocation".into(),
        headers,
        rows,
        precision: 4,
        note: Some("Negative for an upper limit and positive for a lower limit means more margin. Surrogate estimates (one at a time), not verified on the true model.".into()),
    })
}

/// The reporting resolution of a share in percent: a nonzero share below it is shown as
/// `< 0.01` (a Sobol share of 4·10⁻⁹ % is the surrogate's residue, not a contribution).
pub const SHARE_RESOLUTION_PCT: f64 = 0.01;

/// A share in percent as a table cell: the number, or `< 0.01` below [`SHARE_RESOLUTION_PCT`].
pub fn share_cell(pct: f64) -> Cell {
    if pct != 0.0 && pct.abs() < SHARE_RESOLUTION_PCT {
        Cell::from(format!("< {SHARE_RESOLUTION_PCT}"))
    } else {
        Cell::from(pct)
    }
}

/// Variance shares (Sobol total effects) of each tolerance in each constrained output over the
/// allocated box.
fn variance_share_table(alloc: &AllocationStudy, o: &AllocationOutcome) -> Option<Table> {
    if o.variance_shares.is_empty() {
        return None;
    }
    let mut headers = vec!["constraint".to_string()];
    for p in &alloc.tolerances {
        headers.push(format!("{} main [%]", p.key));
        headers.push(format!("{} total [%]", p.key));
    }
    Some(Table {
        caption: "Contribution of each tolerance to the variation of each constrained output over the allocated box (Sobol indices of the allocation surrogate, uniform parts)".into(),
        headers,
        rows: o
            .variance_shares
            .iter()
            .map(|v| {
                let mut row = vec![Cell::from(v.constraint.clone())];
                for (m, t) in v.main.iter().zip(&v.total) {
                    row.push(share_cell(m * 100.0));
                    row.push(share_cell(t * 100.0));
                }
                row
            })
            .collect(),
        precision: 3,
        note: Some(format!("Main effect: the share of the output's variance explained by that tolerance alone; total effect: including its interactions. Computed exactly from the surrogate re-expanded on the allocated box. A share below {SHARE_RESOLUTION_PCT} % (the table's resolution; the surrogate's own error is larger) reads \"< {SHARE_RESOLUTION_PCT}\".")),
    })
}

/// Tables: allocation, constraints, tightening, variance shares, verification rounds, method comparison.
pub fn tables(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Vec<Table> {
    let mut t = vec![tolerance_table(alloc, o, r), constraint_table(alloc, r)];
    t.extend(super::drawing_report::current_limits_table(o, r));
    t.extend(alternatives_table(o));
    t.extend(super::price_report::table(o));
    t.extend(probability_table(alloc, o));
    t.extend(yield_table(alloc, o));
    t.extend(tightening_table(alloc, o, r));
    t.extend(variance_share_table(alloc, o));
    t.push(verification_table(o));
    t.extend(local_refit_table(alloc, o));
    t.push(comparison_table(o));
    t.push(spending_table(o));
    t
}

/// The true-model evaluations by stage and what each bought (`allocation/spending.rs`).
fn spending_table(o: &AllocationOutcome) -> Table {
    let total: usize = o.spending.iter().map(|s| s.computed).sum();
    Table {
        caption: format!("True-model evaluations by stage, and what each bought: {total} in all"),
        headers: ["stage", "evaluations", "points asked", "bought"].map(String::from).to_vec(),
        rows: o
            .spending
            .iter()
            .map(|s| {
                vec![
                    Cell::from(s.stage.clone()),
                    Cell::from(s.computed),
                    Cell::from(s.points),
                    Cell::from(s.bought.clone()),
                ]
            })
            .collect(),
        precision: 6,
        note: Some("Evaluations: simulations computed in this run (cache hits and points evaluated earlier in the run cost none); points asked: the points the stage's batches asked the cache or the model for. The batches themselves are in results.json allocation.evaluations.".into()),
    }
}

/// The verification rounds on the true model.
fn verification_table(o: &AllocationOutcome) -> Table {
    let v = &o.verified.verification;
    Table {
        caption: format!(
            "Verification on the true model: {} samples in {} round(s); max normalised violation {}",
            o.samples.len(),
            v.rounds,
            v.max_violation.map_or("—".into(), |x| format!("{x:.3e}"))
        ),
        headers: ["round", "status", "cost", "max violation (≤ 0 holds)"].map(String::from).to_vec(),
        rows: v
            .history
            .iter()
            .map(|h| vec![Cell::from(h.round), Cell::from(format!("{:?}", h.status)), Cell::from(h.total_cost), Cell::from(h.max_violation)])
            .collect(),
        precision: 5,
        note: Some("Each round evaluates the true model at the 2^m vertices and the low-discrepancy points of the optimal box, at every speed; a violated limit is tightened by the observed surrogate error, an active limit with unused true margin loosened by it, and the problem re-solved; the cheapest round that held is reported.".into()),
    }
}

/// The local refit's steps (`None` when it did not run).
fn local_refit_table(alloc: &AllocationStudy, o: &AllocationOutcome) -> Option<Table> {
    let l = &o.local_refit;
    if l.steps.is_empty() {
        return None;
    }
    let range = |lo: &[f64], hi: &[f64]| {
        alloc
            .tolerances
            .iter()
            .zip(lo.iter().zip(hi))
            .map(|(t, (a, b))| {
                format!(
                    "{} {} … {}",
                    t.key,
                    format_short(*a, 4),
                    format_short(*b, 4)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let mut rows = vec![vec![
        Cell::from("first solve"),
        Cell::from("every tolerance up to t_max"),
        Cell::from(l.global_cost),
        Cell::from(if l.first_solve.passed {
            "yes"
        } else if l.first_solve.screened {
            "screened (its full sample set is not needed: a local step replaces it)"
        } else {
            "no"
        }),
        Cell::from(""),
        Cell::from(if l.reported_step == 0 { "yes" } else { "" }),
    ]];
    rows.extend(l.steps.iter().map(|s| {
        vec![
            Cell::from(format!("local step {}", s.step)),
            Cell::from(range(&s.t_lower, &s.t_upper)),
            Cell::from(s.total_cost),
            Cell::from(if s.total_cost.is_some() { "yes" } else { "no" }),
            Cell::from(s.at_trust_bound.join(", ")),
            Cell::from(if l.reported_step == s.step { "yes" } else { "" }),
        ]
    }));
    Some(Table {
        caption: format!("Local refit (model management): {}", l.message),
        headers: ["solve", "half-width range (trust box)", "verified cost [cost units]", "verified", "on a trust bound", "reported"].map(String::from).to_vec(),
        rows,
        precision: 8,
        note: Some(format!("Each local step refits the surrogates on the parameter box its trust box spans (half-widths from t*/{r} to {r}·t* about the last design, grades fixed) and re-solves with the same two-sided verification (docs/allocation-method.md §8). A step ending on a trust bound only recentres the next; a verified step inside its trust box is reported when it is cheaper than the first solve.", r = crate::study::allocation::SETTINGS.trust_factor)),
    })
}

/// The allocator against the other methods, the grid search and the tightest uniform design, on
/// the surrogate.
fn comparison_table(o: &AllocationOutcome) -> Table {
    let a = &o.verified.allocation;
    let mut rows = vec![vec![
        Cell::from("SCP (clarabel)"),
        Cell::from(a.total_cost),
        Cell::from(a.bound_evaluations),
        Cell::from(a.iterations),
        Cell::from(format_short(a.wall_time_s, 2)),
    ]];
    if let Some(c) = &o.comparison {
        rows = c
            .methods
            .iter()
            .map(|m| {
                vec![
                    Cell::from(if m.stopped_by_budget {
                        format!("{} (stopped at its evaluation budget)", m.method)
                    } else {
                        m.method.clone()
                    }),
                    Cell::from(m.total_cost),
                    Cell::from(m.bound_evaluations),
                    Cell::from(m.iterations),
                    Cell::from(format_short(m.time_s, 2)),
                ]
            })
            .collect();
    }
    rows.extend(o.grid.as_ref().map(grid_row));
    rows.push(vec![
        Cell::from(format!(
            "tightest uniform design ({})",
            if o.tightest_uniform.feasible_on_surrogate {
                "feasible"
            } else {
                "infeasible"
            }
        )),
        Cell::from(o.tightest_uniform.cost),
        Cell::Empty,
        Cell::Empty,
        Cell::Empty,
    ]);
    Table {
        caption: "Optimiser comparison on the surrogate (original limits)".into(),
        headers: [
            "method",
            "cost",
            "bound evaluations",
            "iterations",
            "wall time [s]",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        precision: 6,
        note: None,
    }
}

/// The grid search's row of the comparison table.
fn grid_row(g: &crate::study::allocation::GridSearch) -> Vec<Cell> {
    vec![
        Cell::from(if g.sampled {
            format!(
                "grid search {}^m, Sobol sample ({} feasible of {} judged; the grid has {})",
                g.points_per_parameter, g.feasible, g.evaluated, g.combinations
            )
        } else {
            format!(
                "grid search {}^m ({} feasible of {})",
                g.points_per_parameter, g.feasible, g.combinations
            )
        }),
        Cell::from(g.best_cost),
        Cell::from(g.evaluated),
        Cell::Empty,
        Cell::Empty,
    ]
}

/// `half-width / loosest admissible half-width` of one tolerance (a catalogue grade against the
/// catalogue's widest grade, a tolerance with processes against the widest process's t_max).
fn loosest_fraction(p: &crate::study::spec::allocation::Toleranced, half_width: f64) -> f64 {
    let loosest = match &p.kind {
        ToleranceKind::Continuous { .. } | ToleranceKind::Processes(_) => {
            p.kind.half_width_span().map_or(0.0, |s| s.1)
        }
        ToleranceKind::Catalogue(c) => c
            .grades
            .iter()
            .map(|g| g.centre_half_width(p.nominal).1)
            .fold(0.0, f64::max),
    };
    if loosest > 0.0 {
        half_width / loosest
    } else {
        0.0
    }
}

fn allocation_figure(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Figure {
    let a = &o.verified.allocation;
    Figure::new(
        "allocation",
        "Allocated half-widths as a share of each parameter's loosest admissible half-width (t_max, or the widest grade of a catalogue), and each tolerance's share of the variable cost (the cost above its loosest choice).",
        FigureKind::Allocation(AllocationData {
            title: "Tolerance allocation".into(),
            x_label: "[%]".into(),
            categories: a
                .tolerances
                .iter()
                .map(|x| match (&x.grade, &x.process) {
                    (Some(g), _) => format!("{} (grade {g})", x.parameter),
                    (None, Some(q)) => format!("{} ({q})", x.parameter),
                    (None, None) => x.parameter.clone(),
                })
                .collect(),
            series: vec![
                BarSeries {
                    label: "half-width / loosest admissible".into(),
                    values: a
                        .tolerances
                        .iter()
                        .zip(&alloc.tolerances)
                        .map(|(x, p)| loosest_fraction(p, x.half_width) * 100.0)
                        .collect(),
                },
                BarSeries {
                    label: "share of variable cost".into(),
                    values: r.tolerances.iter().map(|x| x.variable_cost_share * 100.0).collect(),
                },
            ],
            reference: None,
            value_digits: Some(2),
        }),
    )
}

// ---- fronts that agree with the design (issue 26 item 8) ----

fn pareto_figure(
    name: &str,
    file: String,
    front: &ParetoFront,
    r: &Review,
    total_cost: Option<f64>,
) -> Option<Figure> {
    let c = r.constraints.iter().find(|c| c.name == name)?;
    let pts: Vec<(f64, f64)> = front
        .points
        .iter()
        .filter_map(|q| q.total_cost.map(|cost| (q.limit, cost)))
        .collect();
    let infeasible: Vec<f64> = front
        .points
        .iter()
        .filter(|q| q.total_cost.is_none())
        .map(|q| q.limit)
        .collect();
    if pts.len() < 2 && infeasible.is_empty() {
        return None;
    }
    let from_design = front.points.iter().filter(|q| q.verified_design).count();
    let from_design = if from_design > 0 {
        format!(" {from_design} point(s) where the verified design meets the limit on the true model and costs less than the surrogate optimum there are the design's cost.")
    } else {
        String::new()
    };
    let ends = if infeasible.is_empty() {
        String::new()
    } else {
        format!(
            " Crosses: {} limit(s) where no design was found on the surrogate (infeasible there).",
            infeasible.len()
        )
    };
    Some(Figure::new(
        file,
        format!("Minimum cost against the limit of {name} ({}, {} bound), the other limits as the verified design was solved with; a limit that holds at several speeds moves at all of them. The front's points are surrogate optima, not verified on the true model; the marked design is the allocation, verified on the true model.{from_design}{ends}", c.speed_label, match c.bound { BoundSide::Upper => "upper", BoundSide::Lower => "lower" }),
        FigureKind::Pareto(ParetoData {
            title: format!("Cost vs limit of {name}"),
            x_label: format!("limit of {} [{}]", c.output, c.unit),
            y_label: "total cost [cost units]".into(),
            front: pts,
            dominated: vec![],
            chosen: total_cost.map(|cost| ChosenDesign {
                x: c.limit,
                y: cost,
                label: "allocated design (verified)".into(),
            }),
            front_label: Some("surrogate optima (estimates)".into()),
            infeasible,
        }),
    ))
}

// ---- end fronts ----

// ---- prices: the figure of what each binding limit costs, from the re-solves (allocation/prices.rs) ----

/// What each binding limit costs made 1 % stricter, from the re-solves: a bar per priced limit; the
/// limits without a price (unreachable, or no design on the surrogate) are named in the caption.
fn tightening_figure(r: &Review) -> Option<Figure> {
    let binding = r.binding();
    let priced: Vec<_> = binding
        .iter()
        .filter_map(|c| Some((c, c.stricter.as_ref()?.price?)))
        .collect();
    if binding.is_empty() {
        return None;
    }
    let unpriced = binding
        .iter()
        .filter_map(|c| {
            let s = c.stricter.as_ref()?;
            s.price.is_none().then(|| {
                format!(
                    "{} ({} {} stricter): {}",
                    c.name,
                    format_short(s.stricter_limit, 6),
                    c.unit,
                    s.statement
                )
            })
        })
        .collect::<Vec<_>>();
    let unpriced = if unpriced.is_empty() {
        String::new()
    } else {
        format!(" Not drawn: {}.", unpriced.join("; "))
    };
    let share = 100.0 * crate::study::allocation::SETTINGS.stricter_share;
    Some(Figure::new(
        "shadow_prices",
        format!("What each binding limit costs: the increase of the total cost when the limit is made {share} % of its value stricter (lowered for an upper limit, raised for a lower one), from re-solving the surrogate problem with that limit (the surrogate's estimate, not verified on the true model). Limits that do not bind cost nothing at the margin and are not drawn.{unpriced}"),
        FigureKind::Allocation(AllocationData {
            title: "Which limits drive the cost".into(),
            x_label: format!("cost of tightening the limit by {share} % of its value [cost units]"),
            categories: priced.iter().map(|(c, _)| c.name.clone()).collect(),
            series: vec![BarSeries {
                label: format!("cost of a {share} % stricter limit (surrogate re-solve)"),
                values: priced.iter().map(|(_, p)| *p).collect(),
            }],
            reference: None,
            value_digits: Some(3),
        }),
    ))
}

// ---- end prices ----

/// Legend words for the tightest and loosest choice of the tolerances in a sensitivity tornado.
fn choice_words(alloc: &AllocationStudy) -> (&'static str, &'static str) {
    let catalogue = alloc
        .tolerances
        .iter()
        .filter(|p| matches!(p.kind, ToleranceKind::Catalogue(_)))
        .count();
    match catalogue {
        0 => ("tolerance at t_min", "tolerance at t_max"),
        n if n == alloc.tolerances.len() => ("tightest grade", "loosest grade"),
        _ => (
            "tightest choice (t_min or grade)",
            "loosest choice (t_max or grade)",
        ),
    }
}

fn tornado_figure(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Option<Figure> {
    let top = *r.binding().first()?;
    let bars: Vec<TornadoBar> = o
        .sensitivity
        .iter()
        .filter(|s| s.constraint == top.name)
        .map(|s| TornadoBar {
            name: s.parameter.clone(),
            low: s.at_tightest - s.at_optimum,
            high: s.at_loosest - s.at_optimum,
        })
        .collect();
    if bars.is_empty() {
        return None;
    }
    let (low, high) = choice_words(alloc);
    Some(Figure::new(
        "tornado",
        format!("Sensitivity of the surrogate bound of {} (the binding limit that costs most to tighten by 1 %) to each tolerance alone, from its tightest to its loosest choice, the others at the allocation.", top.name),
        FigureKind::Tornado(TornadoData {
            title: format!("What moves the bound of {}", top.name),
            x_label: format!("change of the bound of {} [{}]", top.output, top.unit),
            nominal: 0.0,
            bars,
            max_bars: Some(12),
            low_label: Some(low.into()),
            high_label: Some(high.into()),
            origin_label: Some(format!("0: the bound at the allocated design ({} {})", format_short(top.surrogate_bound, 6), top.unit)),
        }),
    ))
}

/// Surrogate against the true model at the verification samples: one panel per constrained output
/// and speed, paged six to a figure.
fn validation_figures(o: &AllocationOutcome) -> Vec<Figure> {
    let mut panels = Vec::new();
    let first = o.speed_outputs.first().map(|s| s.0);
    for (speed, outputs) in &o.speed_outputs {
        let mine: Vec<_> = o.samples.iter().filter(|s| s.speed_rpm == *speed).collect();
        for (oi, output) in outputs.iter().enumerate() {
            let unit = output.unit().to_string();
            // The unit is on the axes: the name drops its unit suffix so the title fits.
            let suffix = format!("_{}", unit_token(&unit).to_lowercase());
            let name = output.name();
            let short = name.strip_suffix(suffix.as_str()).unwrap_or(&name);
            let modal = output.is_natural_frequency() && Some(*speed) == first;
            panels.push(ValidationPanel {
                output: if modal {
                    format!("{short}, static equilibrium")
                } else {
                    format!("{short} @ {} rpm", format_short(*speed, 6))
                },
                unit,
                truth: mine.iter().map(|s| s.true_values[oi]).collect(),
                surrogate: mine.iter().map(|s| s.surrogate_values[oi]).collect(),
            });
        }
    }
    Figure::validation_pages(
        "allocation_validation",
        "Allocation surrogate against the true model at every verification sample, for every constrained output and speed.",
        "Surrogate vs true model at the verification samples",
        panels,
        6,
    )
}

/// The output of every constraint over the parts at the allocated design: the surrogate at many
/// quasi-random parts, the true model at its Monte Carlo parts (or, with uniform parts, at the
/// verification samples inside the box), the limit, and the probability of meeting it.
fn histogram_figures(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<Figure> {
    if !feasible(o) {
        return Vec::new();
    }
    let panels = alloc
        .constraints
        .iter()
        .zip(&o.output_samples)
        .enumerate()
        .map(|(j, (c, sample))| {
            let share = |y: &[f64]| {
                crate::study::allocation::probability::fraction_meeting(c, y) as f64
                    / y.len().max(1) as f64
            };
            let mut note = match o.surrogate_probabilities.get(j).cloned().flatten() {
                Some(p) => format!(
                    "P {} ± {} % (target {})",
                    format_short(p.value * 100.0, 4),
                    format_short(p.standard_error.unwrap_or(0.0) * 100.0, 2),
                    format_short(c.probability.unwrap_or(1.0) * 100.0, 4)
                ),
                None => format!(
                    "yield {} % (worst-case limit)",
                    format_short(share(&sample.surrogate) * 100.0, 4)
                ),
            };
            if !sample.truth.is_empty() {
                note.push_str(&format!(
                    ", true {} %",
                    format_short(share(&sample.truth) * 100.0, 4)
                ));
            }
            HistogramPanel {
                output: c.name.clone(),
                unit: c.unit.clone(),
                values: sample.surrogate.clone(),
                true_values: sample.truth.clone(),
                limit: c.limit,
                upper: c.bound == BoundSide::Upper,
                note,
            }
        })
        .collect();
    let dists: Vec<String> = alloc
        .tolerances
        .iter()
        .map(|t| format!("{} {}", t.key, t.distribution.label()))
        .collect();
    Figure::histogram_pages(
        "allocation_histograms",
        &format!(
            "Each constraint's output over parts drawn from the declared distributions ({}) at the allocated design: the surrogate at quasi-random parts, the true model at its Monte Carlo parts (probability constraints) or, with uniform parts, at the verification samples inside the box. The dashed line is the limit; the shaded side fails it.",
            dists.join(", ")
        ),
        "Outputs over the parts at the allocated design",
        panels,
        6,
    )
}

/// Figures: allocation bars, Pareto fronts, what the limits cost, sensitivity tornado,
/// verification scatter, output histograms.
pub fn figures(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Vec<Figure> {
    let total = o.verified.allocation.total_cost.filter(|_| feasible(o));
    let mut figs = vec![allocation_figure(alloc, o, r)];
    if let (Some(p), Some((name, _))) = (&o.pareto, &alloc.pareto) {
        figs.extend(pareto_figure(name, "pareto".into(), p, r, total));
    }
    for f in &o.active_fronts {
        figs.extend(pareto_figure(
            &f.constraint,
            format!("pareto_{}", f.constraint),
            f,
            r,
            total,
        ));
    }
    figs.extend(tightening_figure(r));
    figs.extend(tornado_figure(alloc, o, r));
    figs.extend(validation_figures(o));
    figs.extend(histogram_figures(alloc, o));
    figs
}

/// `allocation_tolerances.csv` and `allocation_constraints.csv`: the two main tables with units in
/// their headers.
pub fn csv_files(alloc: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> Vec<CsvFile> {
    vec![
        CsvFile {
            name: "allocation_tolerances".into(),
            contents: table_csv(&tolerance_table(alloc, o, r)),
        },
        CsvFile {
            name: "allocation_constraints".into(),
            contents: table_csv(&constraint_table(alloc, r)),
        },
    ]
}
