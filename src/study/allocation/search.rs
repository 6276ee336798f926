//! The search from true-feasible designs: what the allocation does when its first solve, on the
//! surrogates fitted over each grade cell's whole box, gives no verified design.
//!
//! The first solve lives inside the wide-box surrogates. When one of their outputs is rough there
//! (a transmission error whose leave-one-out error is larger than its range), its conservative
//! bound ([`fallback_factor`](super::settings::AllocationSettings::fallback_factor) estimated errors) can make the surrogate
//! problem infeasible before any design is checked on the true model. So, when the first solve is
//! infeasible, fails, or fails its verification, the allocation does not give up:
//!
//! 1. **Screening on the true model.** Per grade cell (combination of catalogue grades,
//!    [`super::grade_cells`]), the *easiest* design (every continuous tolerance at `t_min`) is judged
//!    on the true model (`alternatives::judge`: the box's vertices and Sobol
//!    points at every constrained speed). Every admissible box of the cell contains the easiest one,
//!    so a limit violated there is violated by every design of the cell: the cell is *ruled out*,
//!    with the limit and its true worst value. A cell that is not ruled out has its *loosest* design
//!    (every continuous tolerance at `t_max`, the cell's cheapest) judged as well.
//! 2. **Trust-region model management** (Alexandrov, Dennis, Lewis & Torczon 1998; Conn, Gould &
//!    Toint 2000, ch. 10; docs/allocation-method.md §8.6) from the best true-feasible design of each
//!    cell, cheapest first: the surrogates are fitted over the trust box
//!    `t ∈ [max(t_min, t*/ρ), min(t_max, ρ t*)]` about the current design `t*` (its grades fixed), the
//!    allocation is solved there and verified on the true model with the allocator's own
//!    verification (`local_refit::StepContext::step`). An output the trust box's surrogate
//!    still cannot fit gets no conservative bound there (a catalogue grade's interval does not
//!    shrink with the trust box, so a rough response across it would keep the padded problem
//!    infeasible however small the box): the verification rounds, which tighten a limit by the
//!    error they observe, guard the answer instead. With `Δ = ln ρ`:
//!    - not verified → the centre stays, `Δ ← Δ/2` (a smaller box fits better);
//!    - verified, a half-width on a trust bound that is not the study's own bound, and a gain of at
//!      least [`SMALL_GAIN`] over the centre → recentred there, `Δ ← min(2Δ, MAX_RADIUS)`;
//!    - verified and inside its trust box (or a smaller gain) → the cell's search stops there.
//!
//!    Every centre after the first is a verified design, so the search only ever moves between
//!    designs that hold on the true model. A cell whose cheapest design (its loosest) costs at
//!    least the best verified design found so far is not searched. At most `max_search_steps` steps ([`SETTINGS`]) over
//!    all cells; the trust box collapsing below [`MIN_RADIUS`] ends a cell's search.
//!
//! The cheapest verified design is reported with the status `verified_local`: it holds on the true
//! model at the verification samples (as every reported design does) and it is the optimum of the
//! allocation on surrogates fitted over its own trust box. It is *not* claimed to be the global
//! optimum. The status is `infeasible` only when every cell is ruled out on the true model.
//!
//! Not with process selection (a process choice changes a tolerance's range and cost curve); off
//! with `[allocation] local_refit = false`.

use super::alternatives::{easiest_design, judge};
use super::local_refit::{refine, restore_ranges, skipped, StepContext, TrustCentre};
use super::outcome::{Candidate, LocalRefit, Search, SearchStep};
use super::settings::SETTINGS;
use super::surrogates::AllocationSurrogates;
use super::verify::VerifiedRun;
use crate::study::error::AllocationError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::fitting::TrueModel;
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind};
use crate::study::spec::schema::OnFailure;

/// Largest trust radius `Δ = ln ρ` (ρ ≈ 20).
pub const MAX_RADIUS: f64 = 3.0;
/// Smallest trust radius `Δ = ln ρ` (ρ ≈ 1.05): a box this small that still fails verification ends
/// the cell's search.
pub const MIN_RADIUS: f64 = 0.05;
/// A verified step on a trust bound that saves less than this share of its centre's cost ends the
/// cell's search.
pub const SMALL_GAIN: f64 = 1e-3;

/// Why the search does not run after `first`, `None` when it does.
fn not_searched(alloc: &AllocationStudy, first: &VerifiedRun) -> Option<&'static str> {
    if first.verified.feasible {
        Some("not needed: the first solve's design is verified")
    } else if !alloc.local_refit {
        Some("off ([allocation] local_refit = false)")
    } else if alloc
        .tolerances
        .iter()
        .any(|t| matches!(t.kind, ToleranceKind::Processes(_)))
    {
        Some("not with process selection")
    } else {
        None
    }
}

/// The first solve's design refined by the local refit, or — when it is not verified — the search:
/// the search's record, the local refit's and the run to report. A first solve that was only
/// screened (its design is to be replaced by the local refit's) is refined first; when the refit
/// does not replace it, it is solved again with its designs checked in full, reusing the first
/// solve's true values (`verify::verified_again`: only the full set of its screened design is new).
pub(crate) fn search_or_refine(
    ctx: &StepContext,
    surrogates: &AllocationSurrogates,
    first: VerifiedRun,
    stats: &mut Vec<(String, BatchStats)>,
) -> Result<(Search, LocalRefit, VerifiedRun), AllocationError> {
    let screened = !first.verified.feasible && first.verified.verification.screened;
    let tried = if screened {
        let (refit, refined) = refine_first(ctx, &first, stats)?;
        if let Some(run) = refined {
            let why =
                "not needed: the local refit of the first solve's screened design is verified";
            return Ok((Search::skipped(why), refit, run));
        }
        Some(refit)
    } else {
        None
    };
    // (a screen-only first solve without a screened design is what a checked one gives: no round
    // held at its screening, so none was asked for its full set)
    let first = if screened {
        let bounds = super::bounds::SurrogateBounds::new(ctx.alloc, surrogates)?;
        // the same rounds as the first solve's: only its screened design's full set is new
        let run = super::verify::verified_again(
            ctx.alloc,
            surrogates,
            &bounds,
            ctx.settings,
            ctx.evaluator,
            &first.known,
        )?;
        stats.extend(run.stats.iter().cloned());
        run
    } else {
        first
    };
    // on a trust box, an output still unfittable is not padded: verification guards the answer
    let unpadded = StepContext {
        pad_unfittable: false,
        ..*ctx
    };
    let (record, found) = search(&unpadded, surrogates, &first, stats)?;
    if let Some(run) = found {
        let refit = skipped(&first, "the search from true-feasible designs found the reported design (its last step is the local refit)");
        return Ok((record, refit, run));
    }
    if let Some(mut refit) = tried {
        // the refit of the screened design did not replace it: the design checked in full stands
        refit.first_solve = first.verified.verification.clone();
        refit.first_solve_samples = first.samples.len();
        return Ok((record, refit, first));
    }
    let (refit, refined) = refine_first(ctx, &first, stats)?;
    Ok((record, refit, refined.unwrap_or(first)))
}

fn refine_first(
    ctx: &StepContext,
    first: &VerifiedRun,
    stats: &mut Vec<(String, BatchStats)>,
) -> Result<(LocalRefit, Option<VerifiedRun>), AllocationError> {
    refine(
        ctx.study,
        ctx.alloc,
        first,
        ctx.settings,
        ctx.evaluator,
        stats,
    )
}

/// One grade cell after screening.
struct CellStart {
    grades: String,
    /// The cell's cheapest design's cost (its loosest): no design of the cell costs less.
    lower_bound: f64,
    /// The best true-feasible screened design and its cost (`None`: the cell is ruled out).
    start: Option<(TrustCentre, f64)>,
}

/// The search after a first solve without a verified design (see the module docs): the record and
/// the cheapest verified run found.
fn search(
    ctx: &StepContext,
    surrogates: &AllocationSurrogates,
    first: &VerifiedRun,
    stats: &mut Vec<(String, BatchStats)>,
) -> Result<(Search, Option<VerifiedRun>), AllocationError> {
    if let Some(why) = not_searched(ctx.alloc, first) {
        return Ok((Search::skipped(why), None));
    }
    let mut true_model = TrueModel::new(ctx.evaluator, OnFailure::Fail);
    let (candidates, mut cells) = screen(ctx.alloc, surrogates, &mut true_model)?;
    stats.append(&mut true_model.batches);
    let proven_infeasible = cells.iter().all(|c| c.start.is_none());
    cells.retain(|c| c.start.is_some());
    cells.sort_by(|a, b| start_cost(a).total_cmp(&start_cost(b)));
    let mut steps = Vec::new();
    let mut best: Option<VerifiedRun> = None;
    for cell in &cells {
        let best_cost = best.as_ref().and_then(cost_of);
        if best_cost.is_some_and(|b| cell.lower_bound >= b)
            || steps.len() >= SETTINGS.max_search_steps
        {
            continue;
        }
        if let Some(run) = descend(ctx, cell, &mut steps, stats)? {
            if best_cost.is_none_or(|b| cost_of(&run).is_some_and(|c| c < b)) {
                best = Some(run);
            }
        }
    }
    let best = best.map(|mut run| {
        restore_ranges(ctx.alloc, &mut run.verified.allocation);
        run
    });
    let reported_cost = best.as_ref().and_then(cost_of);
    let message = summary(&candidates, &steps, proven_infeasible, reported_cost);
    let record = Search {
        ran: true,
        candidates,
        steps,
        proven_infeasible,
        reported_cost,
        message,
    };
    Ok((record, best))
}

fn start_cost(c: &CellStart) -> f64 {
    c.start.as_ref().map_or(f64::INFINITY, |s| s.1)
}

fn cost_of(run: &VerifiedRun) -> Option<f64> {
    run.verified
        .feasible
        .then_some(run.verified.allocation.total_cost)
        .flatten()
}

/// The search's one-line conclusion.
fn summary(
    candidates: &[Candidate],
    steps: &[SearchStep],
    proven_infeasible: bool,
    reported_cost: Option<f64>,
) -> String {
    if proven_infeasible {
        return format!(
            "infeasible on the true model: in every grade combination the easiest design (every tolerance at t_min) violates a limit — {}",
            ruled_out(candidates)
        );
    }
    match reported_cost {
        Some(c) => format!(
            "the first solve found no verified design; the search from true-feasible designs did, in {} trust-region step(s): cost {c:.6}, verified on the true model and optimal on surrogates fitted over its own trust box (verified_local, not a proven global optimum)",
            steps.len()
        ),
        None => format!(
            "no verified design found in {} trust-region step(s), and infeasibility is not proven: a screened design holds on the true model at its samples ({})",
            steps.len(),
            feasible_screened(candidates)
        ),
    }
}

/// `"C2: dte_3000rpm true worst 30.1; ..."` for every ruled-out cell.
pub fn ruled_out(candidates: &[Candidate]) -> String {
    candidates
        .iter()
        .filter(|c| c.design == "easiest" && !c.feasible)
        .map(|c| {
            format!(
                "{}: {} true worst {}",
                if c.grades.is_empty() {
                    "the only combination"
                } else {
                    &c.grades
                },
                c.ruling_limit.as_deref().unwrap_or("?"),
                c.ruling_true_worst
                    .map_or("?".to_string(), |w| format!("{w:.6}"))
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn feasible_screened(candidates: &[Candidate]) -> String {
    candidates
        .iter()
        .filter(|c| c.feasible)
        .map(|c| format!("{} {} at cost {:.6}", c.grades, c.design, c.cost))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Screens every grade cell on the true model (module docs, step 1).
fn screen(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    true_model: &mut TrueModel,
) -> Result<(Vec<Candidate>, Vec<CellStart>), AllocationError> {
    let (mut candidates, mut cells) = (Vec::new(), Vec::new());
    for cell in 0..surrogates.cells.len() {
        let grades = surrogates.cells.grade_names(cell);
        let label = surrogates.cells.label(cell);
        let mut judged = |which| screened(alloc, surrogates, &grades, &label, which, true_model);
        let easiest = judged(Extreme::Easiest)?;
        // the easiest design ruled the cell out: its loosest is not judged
        let loosest = if easiest.feasible {
            Some(judged(Extreme::Loosest)?)
        } else {
            None
        };
        let lower_bound = design_cost(
            alloc,
            &design_of(alloc, &grades, Extreme::Loosest).half_widths,
        ) + grade_cost(alloc, &grades);
        let start = match &loosest {
            Some(l) if l.feasible => Some((design_of(alloc, &grades, Extreme::Loosest), l.cost)),
            Some(_) => Some((design_of(alloc, &grades, Extreme::Easiest), easiest.cost)),
            None => None,
        };
        candidates.push(easiest);
        candidates.extend(loosest);
        cells.push(CellStart {
            grades: label,
            lower_bound,
            start,
        });
    }
    Ok((candidates, cells))
}

/// The easiest or the loosest design of a cell.
#[derive(Clone, Copy)]
enum Extreme {
    Easiest,
    Loosest,
}

/// The cell's design at one extreme: continuous tolerances at t_min (easiest) or t_max (loosest),
/// catalogues at the cell's `grades`.
fn design_of(alloc: &AllocationStudy, grades: &[Option<String>], which: Extreme) -> TrustCentre {
    let half_widths = easiest_design(alloc, grades)
        .into_iter()
        .zip(&alloc.tolerances)
        .map(|((_, t), p)| match (&p.kind, which) {
            (ToleranceKind::Continuous { t_max, .. }, Extreme::Loosest) => *t_max,
            _ => t,
        })
        .collect();
    TrustCentre {
        half_widths,
        grades: grades.to_vec(),
    }
}

/// The cost of a design: each continuous tolerance's curve at its half-width, each catalogue's
/// grade price (the grade whose half-width it holds).
fn design_cost(alloc: &AllocationStudy, half_widths: &[f64]) -> f64 {
    alloc
        .tolerances
        .iter()
        .zip(half_widths)
        .map(|(p, &t)| match &p.kind {
            ToleranceKind::Continuous { cost, .. } => cost.value(t),
            ToleranceKind::Catalogue(_) | ToleranceKind::Processes(_) => 0.0,
        })
        .sum()
}

/// The cost of the catalogue grades of `grades`.
fn grade_cost(alloc: &AllocationStudy, grades: &[Option<String>]) -> f64 {
    alloc
        .tolerances
        .iter()
        .zip(grades)
        .filter_map(|(p, g)| match &p.kind {
            ToleranceKind::Catalogue(cat) => {
                cat.grades.iter().find(|x| Some(&x.name) == g.as_ref())
            }
            _ => None,
        })
        .map(|g| g.cost)
        .sum()
}

/// One extreme design of a cell judged on the true model.
fn screened(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    grades: &[Option<String>],
    label: &str,
    which: Extreme,
    true_model: &mut TrueModel,
) -> Result<Candidate, AllocationError> {
    let design = design_of(alloc, grades, which);
    let (centre, t): (Vec<f64>, Vec<f64>) = easiest_design(alloc, grades)
        .into_iter()
        .zip(&design.half_widths)
        .map(|((c, _), &t)| (c, t))
        .unzip();
    let name = match which {
        Extreme::Easiest => "easiest",
        Extreme::Loosest => "loosest",
    };
    let stage = match label {
        "" => format!("search: {name} design"),
        l => format!("search: {name} design, {l}"),
    };
    let j = judge(alloc, surrogates, &centre, &t, &stage, true_model)?;
    let cost = design_cost(alloc, &t) + grade_cost(alloc, grades);
    Ok(Candidate {
        grades: label.to_string(),
        design: name,
        half_widths: t,
        cost,
        feasible: j.feasible,
        ruling_limit: j.ruling_limit,
        ruling_true_worst: j.ruling_true_worst,
        samples: j.samples,
    })
}

/// A step whose design did not verify: the log trust radius halved, and the verdict (stop when the
/// box is at its smallest).
fn shrink(radius: &mut f64) -> (String, bool) {
    *radius *= 0.5;
    let stop = *radius < MIN_RADIUS;
    let v = if stop {
        "stop: not verified, and the trust box is at its smallest"
    } else {
        "shrink: not verified"
    };
    (v.to_string(), stop)
}

/// Trust-region steps in one cell from its screened start (module docs, step 2): the cheapest
/// verified run found there.
fn descend(
    ctx: &StepContext,
    cell: &CellStart,
    steps: &mut Vec<SearchStep>,
    stats: &mut Vec<(String, BatchStats)>,
) -> Result<Option<VerifiedRun>, AllocationError> {
    let Some((mut centre, mut centre_cost)) = cell.start.clone() else {
        return Ok(None);
    };
    let mut radius = SETTINGS.trust_factor.ln();
    let mut best: Option<VerifiedRun> = None;
    while steps.len() < SETTINGS.max_search_steps {
        let rho = radius.exp();
        let (record, run) = ctx.step(steps.len() + 1, (&centre, rho), None, stats)?;
        let (verdict, stop) = match record.total_cost {
            None => shrink(&mut radius),
            Some(cost) => {
                let gain = (centre_cost - cost) / centre_cost.abs().max(f64::MIN_POSITIVE);
                let interior = record.at_trust_bound.is_empty();
                let next = TrustCentre::of(&run.verified.allocation);
                if best.as_ref().and_then(cost_of).is_none_or(|b| cost < b) {
                    best = Some(run);
                }
                if interior {
                    ("stop: verified, inside its trust box".to_string(), true)
                } else if gain < SMALL_GAIN {
                    (
                        "stop: verified, on a trust bound with a gain below SMALL_GAIN".to_string(),
                        true,
                    )
                } else {
                    (centre, centre_cost) = (next, cost);
                    radius = (2.0 * radius).min(MAX_RADIUS);
                    (
                        "recentre and grow: verified, on a trust bound".to_string(),
                        false,
                    )
                }
            }
        };
        steps.push(SearchStep {
            grades: cell.grades.clone(),
            trust_factor: rho,
            verdict,
            step: record,
        });
        if stop {
            break;
        }
    }
    Ok(best)
}
