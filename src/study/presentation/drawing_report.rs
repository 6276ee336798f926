//! The design in drawing terms in the report: results.json `allocation.drawing`, the drawing
//! call-outs (rounded to the tighter side, re-verified), the current drawing beside the allocated
//! one, and the summary's sentences about them. The values come from
//! [`crate::study::allocation::drawing`]; this file only words and tabulates them.

use super::allocation_review::Review;
use super::results_wire::DrawingJson;
use crate::report::{format_short, Cell, Table};
use crate::study::allocation::outcome::{DesignCheck, DrawingOutcome};
use crate::study::allocation::AllocationOutcome;
use crate::study::spec::allocation::AllocationStudy;

// ---- results.json `allocation.drawing` (added keys only; one function, to port as a whole) ----

/// results.json `allocation.drawing`: the rounded call-outs, their cost and re-verification, and
/// the current drawing's cost, verdict and saving.
pub fn json(d: &DrawingOutcome) -> DrawingJson<'_> {
    DrawingJson {
        callouts: &d.callouts,
        rounding_changed: d.rounding_changed,
        rounded_cost: d.rounded_cost,
        cost_of_rounding: d.cost_of_rounding,
        rounded_check: d.rounded_check.as_ref(),
        rounded_verified: d
            .rounded_check
            .as_ref()
            .map_or(d.rounded_cost.is_some(), |c| c.holds),
        current: d.current.as_ref(),
    }
}

// ---- tables ----

/// The tolerances to put on the drawing: each allocated half-width rounded to its drawing
/// precision on the tighter side.
pub fn callout_table(alloc: &AllocationStudy, o: &AllocationOutcome) -> Table {
    let d = &o.drawing;
    Table {
        caption:
            "Tolerances to put on the drawing (rounded to the drawing precision, tighter side)"
                .into(),
        headers: [
            "feature",
            "call-out",
            "parameter",
            "allocated ± [unit]",
            "drawn ± [unit]",
            "precision [unit]",
            "unit",
            "cost at drawn [cost units]",
        ]
        .map(String::from)
        .to_vec(),
        rows: d
            .callouts
            .iter()
            .zip(&alloc.tolerances)
            .map(|(c, p)| {
                vec![
                    Cell::from(c.label.clone()),
                    Cell::from(c.drawn.clone()),
                    Cell::from(c.parameter.clone()),
                    Cell::from(c.allocated_half_width),
                    Cell::from(c.half_width),
                    Cell::from(c.step.map_or(c.precision_from.to_string(), |s| {
                        format!("{} ({})", format_short(s, 6), c.precision_from)
                    })),
                    Cell::from(p.unit),
                    Cell::from(c.cost),
                ]
            })
            .collect(),
        precision: 6,
        note: Some(rounding_words(d)),
    }
}

/// The current drawing beside the drawn (rounded) design: per tolerance its call-out and cost.
pub fn current_table(o: &AllocationOutcome) -> Option<Table> {
    let cur = o.drawing.current.as_ref()?;
    Some(Table {
        caption: format!(
            "The current drawing (cost {}) beside the allocated design",
            format_short(cur.cost, 6)
        ),
        headers: [
            "feature",
            "current call-out",
            "current cost [cost units]",
            "allocated call-out (drawn)",
            "drawn cost [cost units]",
        ]
        .map(String::from)
        .to_vec(),
        rows: cur
            .tolerances
            .iter()
            .zip(&o.drawing.callouts)
            .map(|(t, c)| {
                let current = if t.from_drawing {
                    t.callout.clone()
                } else {
                    format!("{} (no `current`: allocated)", t.callout)
                };
                vec![
                    Cell::from(t.label.clone()),
                    Cell::from(current),
                    Cell::from(t.cost),
                    Cell::from(c.drawn.clone()),
                    Cell::from(c.cost),
                ]
            })
            .collect(),
        precision: 6,
        note: Some("A current grade is that grade; a current process is that process at its loosest half-width (its t_max). Costs are the study's cost models.".into()),
    })
}

/// Every limit at the current drawing and at the drawn design, on the true model.
pub fn current_limits_table(o: &AllocationOutcome, r: &Review) -> Option<Table> {
    let cur = o.drawing.current.as_ref()?;
    let drawn = o.drawing.rounded_check.as_ref();
    Some(Table {
        caption: format!(
            "Limits on the true model: the current drawing {} ({} samples)",
            if cur.check.holds { "holds every limit" } else { "breaks limits" },
            cur.check.samples
        ),
        headers: [
            "constraint",
            "limit [unit]",
            "current: true worst [unit]",
            "current holds",
            "past the limit by [unit]",
            "drawn design: true worst [unit]",
        ]
        .map(String::from)
        .to_vec(),
        rows: cur
            .check
            .limits
            .iter()
            .enumerate()
            .map(|(j, l)| {
                let drawn_worst = match drawn {
                    Some(d) => d.limits[j].true_worst,
                    None => r.constraints.get(j).and_then(|c| c.true_worst),
                };
                vec![
                    Cell::from(l.constraint.clone()),
                    Cell::from(l.limit),
                    Cell::from(l.true_worst),
                    Cell::from(if l.holds { "yes" } else { "no" }),
                    Cell::from((!l.holds).then_some(l.excess)),
                    Cell::from(drawn_worst),
                ]
            })
            .collect(),
        precision: 6,
        note: Some("True worst: the worst value over one verification round's samples of the design's box (its vertices, Sobol points and, for a probability limit, the corrected quantile over the Monte Carlo parts), as the allocator verifies its own designs. The drawn design's column is its re-verification (or the allocated design's verification when rounding changed nothing).".into()),
    })
}

// ---- words ----

/// What rounding cost and whether the drawn design was re-verified.
fn rounding_words(d: &DrawingOutcome) -> String {
    let (Some(cost), Some(extra)) = (d.rounded_cost, d.cost_of_rounding) else {
        return "No verified design: nothing is rounded.".into();
    };
    let check = match &d.rounded_check {
        None => "it is the verified design (rounding moved no half-width)".to_string(),
        Some(c) => check_words("it", c),
    };
    format!(
        "Each half-width is rounded down to its drawing precision (the study's round_to, else two significant digits), never below t_min, so the drawn box lies inside the verified one; the drawn design costs {} (rounding: {} cost units) and {check}.",
        format_short(cost, 6),
        format_short(extra, 4),
    )
}

/// "`what` re-verified on the true model (N samples): every limit is met (…)" or the limits it
/// breaks. A probability limit is met by its corrected quantile, not at every part, so the words do
/// not say "holds" of it.
pub(super) fn check_words(what: &str, c: &DesignCheck) -> String {
    if c.holds {
        return format!(
            "{what} was re-verified on the true model ({} samples): every limit is met (a worst-case limit at every sample, a probability limit by its corrected quantile over the Monte Carlo parts)",
            c.samples
        );
    }
    format!(
        "{what} was checked on the true model ({} samples{}) and breaks {}",
        c.samples,
        if c.complete {
            ""
        } else {
            "; the check stopped at its first batch with a violation, so each excess is a lower bound"
        },
        broken(c)
    )
}

/// The limits a checked design breaks: "name (true worst W vs limit L, past by E)".
fn broken(c: &DesignCheck) -> String {
    c.limits
        .iter()
        .filter(|l| !l.holds)
        .map(|l| {
            format!(
                "{} (true worst {} vs limit {}, past by {}{})",
                l.constraint,
                l.true_worst.map_or("—".into(), |w| format_short(w, 6)),
                format_short(l.limit, 6),
                if c.complete { "" } else { "at least " },
                format_short(l.excess, 3)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The summary's sentences: the drawn call-outs with the cost of rounding and its verification,
/// and the current drawing's cost, verdict and saving.
pub fn paragraphs(o: &AllocationOutcome) -> Vec<String> {
    let d = &o.drawing;
    let mut out = Vec::new();
    if let (Some(cost), Some(extra)) = (d.rounded_cost, d.cost_of_rounding) {
        let callouts: Vec<&str> = d.callouts.iter().map(|c| c.callout.as_str()).collect();
        let verdict = match &d.rounded_check {
            None => "rounding moved no half-width, so the drawn design is the verified one".into(),
            Some(c) if c.holds => check_words("the drawn design", c),
            Some(c) => format!(
                "{}: a tighter box breaking a limit the verified box meets means the true model is not monotone in the box there; draw the full-precision design until this is understood",
                check_words("the drawn design", c)
            ),
        };
        out.push(format!(
            "On the drawing (rounded to the drawing precision, tighter side): {}. Rounding costs {} (drawn total {}); {verdict}.",
            callouts.join("; "),
            format_short(extra, 4),
            format_short(cost, 6)
        ));
    }
    if let Some(cur) = &d.current {
        let verdict = if cur.check.holds {
            format!(
                "it holds every limit on the true model ({} samples)",
                cur.check.samples
            )
        } else {
            format!(
                "on the true model ({} samples) it breaks {}",
                cur.check.samples,
                broken(&cur.check)
            )
        };
        let saving = match cur.saving {
            Some(s) if s >= 0.0 => format!(
                "; the drawn design saves {} ({} % of the current cost)",
                format_short(s, 4),
                format_short(100.0 * s / cur.cost, 3)
            ),
            Some(s) => format!(
                "; the drawn design costs {} more than the current drawing",
                format_short(-s, 4)
            ),
            None => String::new(),
        };
        out.push(format!(
            "The current drawing costs {}; {verdict}{saving}.",
            format_short(cur.cost, 6)
        ));
    }
    out
}

/// The command line's drawing block: a heading that says whether the drawn design was
/// re-verified on the true model, then one `Label: value ± t unit` line per tolerance (empty
/// without a verified design).
pub fn cli_lines(o: &AllocationOutcome) -> Vec<String> {
    let d = &o.drawing;
    let (Some(cost), Some(extra)) = (d.rounded_cost, d.cost_of_rounding) else {
        return Vec::new();
    };
    let verdict = match &d.rounded_check {
        None => "rounding moved no half-width: it is the verified design".to_string(),
        Some(c) if c.holds => format!(
            "re-verified on the true model, {} samples: every limit met",
            c.samples
        ),
        Some(c) => format!(
            "checked on the true model, {} samples: it BREAKS {}",
            c.samples,
            broken(c)
        ),
    };
    let mut out = vec![format!(
        "On the drawing (rounded to the drawing precision, tighter side; {verdict}); drawn cost {} (rounding {}):",
        format_short(cost, 6),
        format_short(extra, 4)
    )];
    out.extend(
        d.callouts
            .iter()
            .map(|c| format!("  {}: {}", c.label, c.drawn)),
    );
    out
}
