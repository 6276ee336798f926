//! The worst-case design beside the statistical one: what the probability targets save.
//!
//! A statistical study asks of each probability limit `P(y on the admissible side) ≥ P₀` over the
//! parts ([`super::probability`]). Its worst-case companion asks the same limits of *every* part in
//! the box `nominal ± t` (the limit `P₀ → 1`, [`super::probability`] §"As a quantile constraint"):
//! the study with every `probability` dropped, solved on the **same** surrogates (no new fit: the
//! fits cover every tolerance at `t_max`, so the worst case's scan bounds over the design's box come
//! from the same polynomials) and verified by the allocator's own staged verification
//! (`verify::verified_allocation` with `confirm`: the reported design's full sample set — the
//! 2^m box vertices, one surrogate extreme per limit and `verification_points` Sobol points at
//! every constrained speed — holds every limit on the true model).
//!
//! The saving of the probability targets is `(C_wc − C_stat) / C_wc`, the share of the worst-case
//! cost that the statistical design does not pay, given only when both designs are verified. The
//! companion's call-outs are its half-widths rounded to the tighter side
//! ([`super::drawing::rounded_callouts`]); their box lies inside the verified box, and it is
//! verified again as the main design's rounded call-outs are (`drawing::check`: one verification
//! round of the worst-case study — the rounded box's 2^m vertices, one surrogate extreme per limit
//! and `verification_points` Sobol points at every constrained speed, the Sobol points of the
//! companion's verified box reused where they lie inside the rounded one). No check runs when the
//! companion is not verified or rounding moved no half-width (its own verification then holds).
//!
//! True-model evaluations: its own stage ("worst-case companion, …" batches), at most
//! [`rounds_at_most`] verification rounds (the allocator's rounds and the rounded design's check);
//! points the statistical run already evaluated are cache hits.

use super::drawing::{check, rounded_callouts, rounded_design, rounding_changed, DrawingContext};
use super::outcome::WorstCaseCompanion;
use super::verify::verified_allocation;
use super::SurrogateBounds;
use crate::allocate::AllocSettings;
use crate::study::error::AllocationError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::spec::allocation::AllocationStudy;

/// The prefix of the companion's batch labels (its stage in the evaluation table).
pub const STAGE: &str = "worst-case companion";

/// Verification rounds the companion runs at most: the study's `verification_rounds` and the
/// rounded call-outs' check when it has a companion ([`AllocationStudy::worst_case_companion`]),
/// else none.
pub fn rounds_at_most(alloc: &AllocationStudy) -> u128 {
    if alloc.worst_case_companion {
        u128::from(alloc.verification_rounds) + 1
    } else {
        0
    }
}

/// The stage of the companion's rounded call-outs' check inside the companion's own ([`STAGE`]):
/// its batches read `"worst-case companion, <rpm> rpm: rounded call-outs: …"`, like the companion's
/// other batches.
pub const ROUNDED_STAGE: &str = "rounded call-outs";

/// The study with every probability limit asked of every part in the box.
pub fn worst_case_study(alloc: &AllocationStudy) -> AllocationStudy {
    let mut wc = alloc.clone();
    for c in &mut wc.constraints {
        c.probability = None;
    }
    wc.worst_case_companion = false;
    wc
}

/// Solves and verifies the worst-case companion of a statistical study (see the module docs); its
/// batches go to `evaluations` under [`STAGE`]. `None` when the study has no companion.
pub(crate) fn worst_case_companion(
    cx: &DrawingContext,
    settings: &AllocSettings,
    statistical_cost: Option<f64>,
    evaluations: &mut Vec<(String, BatchStats)>,
) -> Result<Option<WorstCaseCompanion>, AllocationError> {
    if !cx.alloc.worst_case_companion {
        return Ok(None);
    }
    let wc = worst_case_study(cx.alloc);
    let bounds = SurrogateBounds::new(&wc, cx.surrogates)?;
    let run = verified_allocation(&wc, cx.surrogates, &bounds, settings, cx.evaluator, true)?;
    let mut stats: Vec<(String, BatchStats)> = run
        .stats
        .into_iter()
        .map(|(label, s)| (format!("{STAGE}, {label}"), s))
        .collect();
    let verified = run.verified;
    let callouts = rounded_callouts(cx.alloc, &verified.allocation.tolerances);
    let rounded_check = if verified.feasible && rounding_changed(&callouts) {
        let wcx = DrawingContext {
            alloc: &wc,
            bounds: &bounds,
            known: Some(&run.known),
            ..*cx
        };
        let design = rounded_design(&verified.allocation.tolerances, &callouts);
        let mut rounded = Vec::new();
        let checked = check(&wcx, ROUNDED_STAGE, &design, &mut rounded)?;
        stats.extend(
            rounded
                .into_iter()
                .map(|(label, s)| (format!("{STAGE}, {label}"), s)),
        );
        Some(checked)
    } else {
        None
    };
    evaluations.extend(stats.iter().cloned());
    let cost = verified.allocation.design_cost;
    let saving_share = statistical_cost
        .filter(|_| verified.feasible && cost > 0.0)
        .map(|s| (cost - s) / cost);
    Ok(Some(WorstCaseCompanion {
        callouts,
        rounded_check,
        statistical_cost,
        saving_share,
        samples: run.samples,
        evaluations: stats,
        verified,
    }))
}
