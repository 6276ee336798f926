//! The report's summary, the answer first: the chosen tolerances as drawing call-outs, the total cost,
//! the limits that bind and what each costs, the headline bounds of the analyses, the flags that
//! matter, and how to reproduce the report.

use super::allocation_report::{bound_symbol, feasible, reported_monte_carlo, status_word};
use super::allocation_review::{ConstraintReview, Review};
use super::probability_words::probability_sentence;
use crate::interval::BoundStatus;
use crate::report::{format_short, Cell, Flag, Severity, Summary, Table};
use crate::study::allocation::AllocationOutcome;
use crate::study::analysis::{AnalysisResults, BoundSeries};
use crate::study::spec::allocation::AllocationStudy;
use crate::study::spec::validate::Study;

/// The command that reproduces the report, and what the user should know about the input.
pub fn reproduce_text(study: &Study) -> String {
    let path = study.source.source_path.display().to_string();
    let what = match embedded_copy_of(&path) {
        Some(p) => format!(
            "This is the embedded default study (a copy of {p}): `geartol` without arguments reproduces it. Edits to {p} do not change it; run an edited copy with `geartol run {p}`."
        ),
        None => format!("Reproduce with `geartol run {path}`."),
    };
    format!(
        "{what} geartol {}; study file SHA-256 {}.",
        env!("CARGO_PKG_VERSION"),
        study.source.source_sha256
    )
}

/// The file the embedded default study is a copy of, from its source path (`None`: a study file).
pub fn embedded_copy_of(source_path: &str) -> Option<&str> {
    source_path.strip_suffix(" (embedded)")
}

/// A row's status as a table mark.
pub fn status_mark(s: BoundStatus) -> &'static str {
    match s {
        BoundStatus::Verified => "✓ verified",
        BoundStatus::Inflated => "▲ inflated",
        BoundStatus::Unverified => "? unverified",
        BoundStatus::BelowResolution => "≈ below resolution",
    }
}

fn flag_text(flags: &[Flag]) -> Option<String> {
    if flags.is_empty() {
        return None;
    }
    let count = |s: Severity| flags.iter().filter(|f| f.severity == s).count();
    let (e, w) = (count(Severity::Error), count(Severity::Warning));
    let t = format!(
        "{} flag(s) in the Flags box below ({e} error(s), {w} warning(s)): read them before using the numbers.",
        flags.len()
    );
    Some(t)
}

fn allocation_paragraph(a: &AllocationStudy, o: &AllocationOutcome, r: &Review) -> String {
    let v = &o.verified.verification;
    let speeds = o.speed_outputs.len();
    match status_word(o) {
        w @ ("optimal" | "verified_local") => {
            let binding: Vec<String> = r.binding().iter().map(|c| c.name.clone()).collect();
            let statistical = a.constraints.iter().any(|c| c.probability.is_some());
            let holds = if statistical {
                "every worst-case limit holds at every sample and every probability limit's corrected quantile meets its limit"
            } else {
                "every limit holds"
            };
            let what = if w == "optimal" {
                "optimal"
            } else {
                "found by the search from true-feasible designs (verified_local: optimal within its trust box, not a proven global optimum)"
            };
            format!(
                "Allocation {what} and verified on the true model: {} samples at {speeds} speed(s), {holds} (largest normalised violation {}). Total cost {} (cost units). {} limit(s) bind: {}.",
                o.samples.len(),
                v.max_violation.map_or("—".into(), |x| format!("{x:.2e}")),
                o.verified.allocation.total_cost.map_or("—".into(), |c| format_short(c, 6)),
                binding.len(),
                if binding.is_empty() { "none".into() } else { binding.join(", ") }
            )
        }
        s => {
            let al = &o.verified.allocation;
            // unresolved: the allocator's culprits are the surrogate's, not shown on the true model
            let (claim, fault) = match s {
                "unresolved" => (
                    "The surrogate bounds suggest (not shown on the true model): ",
                    "Limits the surrogate suggests",
                ),
                _ => ("", "Limits at fault"),
            };
            format!(
                "Allocation status {s}: no design is reported as feasible. {claim}{} {}",
                al.message,
                if al.binding_constraints.is_empty() {
                    String::new()
                } else {
                    format!("{fault}: {}.", al.binding_constraints.join(", "))
                }
            )
        }
    }
}

/// The gears' ISO 1328 classes of the verified design as a drawing calls them up (`None` without
/// `class_of` or a feasible design).
fn gear_class_paragraph(a: &AllocationStudy, o: &AllocationOutcome) -> Option<String> {
    let classes = super::allocation_report::chosen_classes(a, o);
    (!classes.is_empty()).then(|| {
        let each: Vec<String> = classes
            .iter()
            .map(|c| {
                let runout = c
                    .runout_callout
                    .as_ref()
                    .map_or(String::new(), |r| format!("runout {r}, "));
                format!(
                    "{} ({runout}price {} cost units)",
                    c.callout,
                    format_short(c.cost, 6)
                )
            })
            .collect();
        format!(
            "Gear accuracy, one class per gear as the drawing calls it up: {}.",
            each.join("; ")
        )
    })
}

/// The probability limits as the true-model Monte Carlo reads them, one sentence each (`None`
/// for a worst-case study).
fn probability_paragraph(a: &AllocationStudy, o: &AllocationOutcome) -> Option<String> {
    let sentences: Vec<String> = a
        .constraints
        .iter()
        .filter_map(|def| probability_sentence(def, reported_monte_carlo(o, &def.name)?))
        .collect();
    (!sentences.is_empty()).then(|| {
        format!(
            "Probability limits on the true model (the share of random parts meeting the limit, with its Wilson 95 % interval; the verdict follows the interval): {}.",
            sentences.join("; ")
        )
    })
}

/// A binding limit's true-model value: its worst verification sample, or for a probability limit
/// the Monte Carlo quantile of the true model.
fn true_worst_cell(o: &AllocationOutcome, c: &ConstraintReview) -> Cell {
    let mc = c.probability.and_then(|_| reported_monte_carlo(o, &c.name));
    match (mc, c.true_worst) {
        (Some(m), _) => Cell::from(format!(
            "{} {} (true-model quantile, {} parts)",
            format_short(m.true_quantile, 6),
            c.unit,
            m.probability.samples
        )),
        (None, Some(w)) => Cell::from(format!("{} {}", format_short(w, 6), c.unit)),
        (None, None) => Cell::Empty,
    }
}

fn binding_table(o: &AllocationOutcome, r: &Review) -> Option<Table> {
    let b = r.binding();
    if b.is_empty() {
        return None;
    }
    Some(Table {
        caption: "Limits that bind, most expensive first (by the cost of a 1 % stricter limit)".into(),
        headers: [
            "limit",
            "evaluated at",
            "limit value",
            "true worst on the true model (a quantile for a probability limit)",
            "tightening cost [cost units per unit]",
            "cost of a 1 % stricter limit [cost units]",
        ]
        .map(String::from)
        .to_vec(),
        rows: b
            .iter()
            .map(|c| {
                let t = c.tightening_cost_per_unit.unwrap_or(0.0);
                vec![
                    Cell::from(c.name.clone()),
                    Cell::from(c.speed_label.clone()),
                    Cell::from(format!(
                        "{} {} {}{}",
                        bound_symbol(c.bound),
                        format_short(c.limit, 6),
                        c.unit,
                        c.probability.map_or(String::new(), |p| format!(
                            " for {} % of the parts",
                            format_short(p * 100.0, 4)
                        ))
                    )),
                    true_worst_cell(o, c),
                    Cell::from(format!("{} per {}", format_short(t, 3), c.unit)),
                    stricter_cell(c),
                ]
            })
            .collect(),
        precision: 3,
        note: Some("Tightening cost: the increase of the total cost per unit by which the limit is made stricter; from the final subproblem's duals (surrogate), at the verified design. Cost of a 1 % stricter limit: the surrogate problem re-solved with that limit (the surrogate's estimate; not a linear extrapolation of the tightening cost); \"unreachable\" only where the true model shows that the easiest design (every tolerance at t_min, contained in every design's box) already violates the stricter limit. True worst: the worst true-model verification sample; for a probability limit, the quantile of the true model over its Monte Carlo parts (the allocation itself checks the surrogate's quantile over its quasi-random parts, corrected by the paired error at the Monte Carlo parts: the constraint table's verification value).".into()),
    })
}

// ---- prices: the summary's cost of a stricter limit (allocation/prices.rs) ----

/// The re-solved cost of a limit made 1 % stricter, or why there is none.
fn stricter_cell(c: &ConstraintReview) -> Cell {
    match &c.stricter {
        Some(s) => match s.price {
            Some(p) => Cell::from(p),
            None => Cell::from(s.statement.clone()),
        },
        None => Cell::Empty,
    }
}

// ---- end prices ----

/// The widest row of a series: (nominal, lower, upper, outer lower, outer upper, status).
type Headline = (f64, f64, f64, Option<f64>, Option<f64>, BoundStatus);

fn headline(s: &BoundSeries) -> Option<Headline> {
    let k = s.lower.len().checked_sub(1)?;
    Some((
        s.nominal,
        s.lower[k],
        s.upper[k],
        s.outer_lower.get(k).copied(),
        s.outer_upper.get(k).copied(),
        s.status.get(k).copied().unwrap_or(BoundStatus::Unverified),
    ))
}

/// The distinct headline rows: (output, unit, speeds, row). A row whose numbers are identical at
/// several speeds (a speed-independent output such as a natural frequency of the static
/// linearisation) is one row with all its speeds.
fn distinct_headlines(r: &AnalysisResults) -> Vec<(&str, &str, Vec<f64>, Headline)> {
    let mut rows: Vec<(&str, &str, Vec<f64>, Headline)> = Vec::new();
    for sp in &r.speeds {
        for s in sp.natural_frequencies.iter().chain(&sp.mean_values) {
            let Some(h) = headline(s) else { continue };
            match rows.iter_mut().find(|x| x.0 == s.name && x.3 == h) {
                Some(x) => x.2.push(sp.speed_rpm),
                None => rows.push((&s.name, &s.unit, vec![sp.speed_rpm], h)),
            }
        }
    }
    rows
}

fn speeds_text(speeds: &[f64]) -> String {
    match speeds {
        [one] => format!("{} rpm", format_short(*one, 6)),
        many => format!("every speed ({} speeds: identical)", many.len()),
    }
}

fn analyses_table(r: &AnalysisResults) -> Option<Table> {
    let widest = *r.rates.last()?;
    let rows: Vec<Vec<Cell>> = distinct_headlines(r)
        .into_iter()
        .map(|(name, unit, speeds, h)| {
            vec![
                Cell::from(name),
                Cell::from(unit),
                Cell::from(speeds_text(&speeds)),
                Cell::from(h.0),
                Cell::from(h.1),
                Cell::from(h.2),
                Cell::from(h.3),
                Cell::from(h.4),
                Cell::from(status_mark(h.5)),
            ]
        })
        .collect();
    if rows.is_empty() {
        return None;
    }
    let verified = rows
        .iter()
        .filter(|r| matches!(r.last(), Some(Cell::Text(t)) if t.starts_with('✓')))
        .count();
    Some(Table {
        caption: format!(
            "Interval bounds at the widest deviation rate (±{} %): {verified} of {} distinct rows verified on the true model",
            format_short(widest * 100.0, 4),
            rows.len()
        ),
        headers: [
            "output",
            "unit",
            "speed",
            "nominal",
            "lower (estimate)",
            "upper (estimate)",
            "outer lower",
            "outer upper",
            "status",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        precision: 6,
        note: Some("Estimate: the surrogate's bound, checked at true-model points inside the box; outer: the estimate widened by its validated error. ✓ verified: the error is within the study's tolerance of the width; ▲ inflated: only the outer bounds can be trusted; ≈ below resolution: narrower than the simulation's own accuracy.".into()),
    })
}

/// The summary of one run.
pub fn summary(
    study: &Study,
    analyses: Option<&AnalysisResults>,
    allocation: Option<(&AllocationStudy, &AllocationOutcome, &Review)>,
    flags: &[Flag],
) -> Summary {
    let mut s = Summary::default();
    if let Some((a, o, r)) = allocation {
        s.paragraphs.push(allocation_paragraph(a, o, r));
        s.paragraphs.extend(gear_class_paragraph(a, o));
        s.paragraphs.extend(probability_paragraph(a, o));
        s.paragraphs.extend(super::drawing_report::paragraphs(o));
        s.paragraphs.extend(super::companion_report::paragraph(o));
        if feasible(o) {
            s.tables.push(super::drawing_report::callout_table(a, o));
            s.tables.extend(binding_table(o, r));
        }
        s.tables.extend(super::drawing_report::current_table(o));
        s.tables.extend(super::companion_report::table(o));
    }
    if let Some(r) = analyses {
        s.paragraphs
            .extend(super::speed_range_report::summary_paragraphs(r));
    }
    if let Some(t) = analyses.and_then(analyses_table) {
        s.tables.push(t);
    }
    s.paragraphs.extend(flag_text(flags));
    s.paragraphs.push(reproduce_text(study));
    s
}
