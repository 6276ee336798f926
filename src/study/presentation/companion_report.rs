//! The worst-case design beside the statistical one in the report: results.json
//! `allocation.worst_case_companion`, the summary's sentence ("worst case 151.9 vs statistical
//! 126.1: the probability targets save 17 %") and the side-by-side table of call-outs. The values
//! come from [`crate::study::allocation::worst_case_companion`]; this file only words and tabulates
//! them.

use super::results_wire::WorstCaseCompanionJson;
use crate::report::{format_short, Cell, Table};
use crate::study::allocation::outcome::WorstCaseCompanion;
use crate::study::allocation::AllocationOutcome;

/// The samples of the companion's reported round (its full verification set); 0 when none held.
pub fn reported_samples(c: &WorstCaseCompanion) -> usize {
    let r = c.verified.verification.reported_round;
    if r == 0 {
        return 0;
    }
    c.samples.iter().filter(|s| s.round == r).count()
}

/// True-model evaluations the companion computed (cache hits and repeats not counted).
pub fn computed(c: &WorstCaseCompanion) -> usize {
    c.evaluations.iter().map(|(_, s)| s.computed).sum()
}

/// Whether the companion's rounded call-outs hold on the true model: their own check, or the
/// companion's verification when rounding moved no half-width.
pub fn rounded_verified(c: &WorstCaseCompanion) -> bool {
    c.verified.feasible && c.rounded_check.as_ref().is_none_or(|r| r.holds)
}

/// What the summary says of the companion's rounded call-outs on the true model.
fn rounded_words(c: &WorstCaseCompanion) -> String {
    match &c.rounded_check {
        None => "rounding moved no half-width, so its call-outs are the verified design".into(),
        Some(r) => super::drawing_report::check_words("the rounded call-outs' design", r),
    }
}

/// results.json `allocation.worst_case_companion` (null without a companion).
pub fn json(o: &AllocationOutcome) -> Option<WorstCaseCompanionJson<'_>> {
    let c = o.worst_case_companion.as_ref()?;
    let v = &c.verified;
    Some(WorstCaseCompanionJson {
        verified: v.feasible,
        design_cost: v.allocation.design_cost,
        statistical_cost: c.statistical_cost,
        saving_share: c.saving_share,
        tolerances: &v.allocation.tolerances,
        callouts: &c.callouts,
        rounded_check: c.rounded_check.as_ref(),
        rounded_verified: rounded_verified(c),
        constraints: &v.verification.constraints,
        verification_rounds: v.verification.rounds,
        verification_samples: reported_samples(c),
        evaluations_computed: computed(c),
        message: &v.verification.message,
    })
}

/// The summary's sentence: both costs, the saving and the companion's call-outs, or why it was
/// not verified.
pub fn paragraph(o: &AllocationOutcome) -> Option<String> {
    let c = o.worst_case_companion.as_ref()?;
    let cost = format_short(c.verified.allocation.design_cost, 5);
    if !c.verified.feasible {
        return Some(format!(
            "Worst-case companion (every limit for every part in the box, same surrogates): no verified design ({}); its surrogate design costs {cost}. What the probability targets save is not known.",
            c.verified.verification.message
        ));
    }
    let callouts: Vec<&str> = c.callouts.iter().map(|k| k.callout.as_str()).collect();
    let comparison = match (c.statistical_cost, c.saving_share) {
        (Some(s), Some(share)) => format!(
            "worst case {cost} vs statistical {}: the probability targets save {} %",
            format_short(s, 5),
            format_short(100.0 * share, 2)
        ),
        _ => format!("worst case {cost} (the statistical design is not verified: no saving)"),
    };
    Some(format!(
        "Beside the statistical design, the worst-case design of the same study (every limit for every part in the box, solved on the same surrogates): {comparison}. Its call-outs (rounded to the tighter side): {}. It was verified on the true model ({} samples, {} evaluations computed for it, its rounded call-outs' check included); {}.",
        callouts.join("; "),
        reported_samples(c),
        computed(c),
        rounded_words(c)
    ))
}

/// Per tolerance, the worst-case and the statistical call-outs side by side, then the costs.
pub fn table(o: &AllocationOutcome) -> Option<Table> {
    let c = o.worst_case_companion.as_ref()?;
    let mut rows: Vec<Vec<Cell>> = c
        .callouts
        .iter()
        .zip(&o.drawing.callouts)
        .map(|(w, s)| {
            vec![
                Cell::from(w.label.clone()),
                Cell::from(w.drawn.clone()),
                Cell::from(s.drawn.clone()),
                Cell::from(w.half_width / s.half_width),
            ]
        })
        .collect();
    rows.push(vec![
        Cell::from("design cost [cost units]"),
        Cell::from(c.verified.allocation.design_cost),
        Cell::from(c.statistical_cost),
        Cell::from(
            c.statistical_cost
                .map(|s| c.verified.allocation.design_cost / s),
        ),
    ]);
    let verdict = match (c.verified.feasible, rounded_verified(c)) {
        (true, true) => "verified on the true model, its rounded call-outs too",
        (true, false) => "verified on the true model; its rounded call-outs break a limit",
        (false, _) => "not verified",
    };
    Some(Table {
        caption: format!("The worst-case design ({verdict}) beside the statistical one"),
        headers: [
            "feature",
            "worst case (drawn)",
            "statistical (drawn)",
            "worst case / statistical",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        // five digits: the costs read as in the summary (151.93 vs 126.07)
        precision: 5,
        note: Some("Worst case: every limit met by every part in the box nominal ± t; statistical: the study's probability targets over the declared part distributions. Both are solved on the same surrogates and verified on the true model; the call-outs are rounded to the tighter side and each drawn design is verified again on the true model (one verification round of its own limits).".into()),
    })
}
