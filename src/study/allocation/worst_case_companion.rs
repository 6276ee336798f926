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
//! ([`super::drawing::rounded_callouts`]); their boxes lie inside the verified box, and they are not
//! verified again.
//!
//! True-model evaluations: its own stage ("worst-case companion, …" batches), at most
//! [`rounds_at_most`] verification rounds; points the statistical run already evaluated are cache
//! hits.

use super::drawing::{rounded_callouts, DrawingContext};
use super::outcome::WorstCaseCompanion;
use super::verify::verified_allocation;
use super::SurrogateBounds;
use crate::allocate::AllocSettings;
use crate::study::error::AllocationError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::spec::allocation::AllocationStudy;

/// The prefix of the companion's batch labels (its stage in the evaluation table).
pub const STAGE: &str = "worst-case companion";

/// Verification rounds the companion runs at most: the study's `verification_rounds` when it has a
/// companion ([`AllocationStudy::worst_case_companion`]), else none.
pub fn rounds_at_most(alloc: &AllocationStudy) -> u128 {
    if alloc.worst_case_companion {
        u128::from(alloc.verification_rounds)
    } else {
        0
    }
}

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
    let stats: Vec<(String, BatchStats)> = run
        .stats
        .into_iter()
        .map(|(label, s)| (format!("{STAGE}, {label}"), s))
        .collect();
    evaluations.extend(stats.iter().cloned());
    let verified = run.verified;
    let cost = verified.allocation.design_cost;
    let saving_share = statistical_cost
        .filter(|_| verified.feasible && cost > 0.0)
        .map(|s| (cost - s) / cost);
    Ok(Some(WorstCaseCompanion {
        callouts: rounded_callouts(cx.alloc, &verified.allocation.tolerances),
        statistical_cost,
        saving_share,
        samples: run.samples,
        evaluations: stats,
        verified,
    }))
}
