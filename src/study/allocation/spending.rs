//! The true-model evaluations as the budget (issue 30 item 1): what each stage of the allocation
//! spent and what it bought, in the order the stages ran ([`StageSpend`], results.json
//! `allocation.spending[]`, the report's last allocation table).
//!
//! A stage's evaluations are the `computed` counts of the batches it appended to the run's
//! evaluation list (cache hits and points seen before cost nothing); its `points` the batches'
//! points. What it bought is read from the stage's own result, never from a second computation: the
//! design and cost it verified, the cost the local refit saved, the verdicts the true model showed.
//! A stage that needed no evaluation says so (the stricter-limit prices are surrogate re-solves;
//! only an "unreachable" verdict is checked on the true model).

use super::outcome::{
    DrawingOutcome, LocalRefit, Search, StageSpend, StricterLimit, StricterVerdict,
};
use super::verify::VerifiedRun;
use crate::report::format_short;
use crate::study::evaluation::evaluate::BatchStats;

/// The evaluations and points of the batches `evaluations[from..]`.
fn spent(evaluations: &[(String, BatchStats)], from: usize) -> (usize, usize) {
    evaluations[from.min(evaluations.len())..]
        .iter()
        .fold((0, 0), |(c, p), (_, b)| (c + b.computed, p + b.points))
}

/// Records a stage that appended `evaluations[from..]`: its name and what it bought.
pub(crate) fn record(
    ledger: &mut Vec<StageSpend>,
    evaluations: &[(String, BatchStats)],
    from: usize,
    stage: &str,
    bought: String,
) {
    let (computed, points) = spent(evaluations, from);
    ledger.push(StageSpend {
        stage: stage.to_string(),
        computed,
        points,
        bought,
    });
}

/// What the first solve's rounds bought: a verified or a screened design and its cost.
pub(crate) fn first_solve_bought(first: &VerifiedRun) -> String {
    let v = &first.verified;
    let cost = v
        .allocation
        .total_cost
        .map_or("—".into(), |c| format_short(c, 9));
    if v.feasible {
        format!("a design verified on its full sample set, cost {cost}")
    } else if v.verification.screened {
        format!("a design that held at its screening points, cost {cost} (the local refit's start; its full set is not needed)")
    } else {
        "no design held on the true model".into()
    }
}

/// What the local refit or the search bought: the cost change of the reported design.
pub(crate) fn refit_bought(refit: &LocalRefit, search: &Search, reported: Option<f64>) -> String {
    match (refit.accepted, refit.global_cost, reported) {
        (true, Some(g), Some(r)) => format!(
            "cost {} → {} ({}, {} relative), verified on its full sample set",
            format_short(g, 9),
            format_short(r, 9),
            format_short(r - g, 3),
            format_short((r - g) / g, 3),
        ),
        _ if search.ran => format!("search: {}", search.message),
        _ => format!("local refit: {}", refit.message),
    }
}

/// What judging the catalogue grades and (without a verified design) the easiest design bought.
pub(crate) fn alternatives_bought(grades: usize, easiest: bool) -> String {
    format!(
        "{grades} catalogue grade(s) judged; {}",
        if easiest {
            "the easiest design judged (no verified design)"
        } else {
            "no easiest design needed"
        }
    )
}

/// What the stricter-limit prices bought: the verdicts shown on the true model.
pub(crate) fn prices_bought(prices: &[StricterLimit]) -> String {
    let unreachable = prices
        .iter()
        .filter(|p| p.verdict == StricterVerdict::Unreachable)
        .count();
    let priced = prices
        .iter()
        .filter(|p| p.verdict == StricterVerdict::Priced)
        .count();
    format!("{priced} price(s) re-solved on the surrogate (no evaluation); {unreachable} limit(s) shown unreachable on the true model")
}

/// What the drawing stage bought: the drawn design's re-verification and the current drawing's
/// verdict.
pub(crate) fn drawing_bought(d: &DrawingOutcome) -> String {
    let drawn = match (&d.rounded_check, d.cost_of_rounding) {
        (Some(c), Some(extra)) => format!(
            "the drawn design {} on its full set of {} samples (rounding costs {})",
            if c.holds { "holds" } else { "breaks a limit" },
            c.samples,
            format_short(extra, 4)
        ),
        (None, Some(_)) => "the drawn design is the verified one (nothing rounded)".into(),
        _ => "no verified design to draw".into(),
    };
    match &d.current {
        Some(c) => format!(
            "{drawn}; the current drawing {}",
            if c.check.holds {
                "holds"
            } else {
                "breaks a limit"
            }
        ),
        None => drawn,
    }
}
