//! The operating speed range in the report: the Campbell figure, the run-up figures, their tables
//! and the Method paragraphs, drawn from [`crate::study::analysis::speed_range`]'s results.

use super::physical_clip::range_of;
use crate::interval::BoundStatus;
use crate::report::{
    BoundsVsRateData, CampbellBand, CampbellData, Cell, CrossingMark, Figure, FigureKind,
    HarmonicLine, RateBand, Table,
};
use crate::simulate::metrics::Metric;
use crate::study::analysis::AnalysisResults;
use crate::study::analysis::{CampbellResults, SweepRow};
use crate::study::spec::output::Output;
use crate::study::spec::validate::Study;

/// The Campbell figure and the run-up figures (one per sweep metric).
pub fn figures(study: &Study, r: &AnalysisResults) -> Vec<Figure> {
    let mut figs: Vec<Figure> = r.campbell.iter().map(|c| campbell_figure(r, c)).collect();
    for m in study.analyses.iter().flat_map(|a| &a.sweep_metrics) {
        let rows: Vec<&SweepRow> = r.speed_sweep.iter().filter(|s| &s.metric == m).collect();
        if !rows.is_empty() {
            let floor = range_of(study, Output::Metric(*m)).and_then(|p| p.lower);
            figs.push(sweep_figure(r, *m, &rows, floor));
        }
    }
    figs
}

/// The Campbell diagram: the frequency bands, the mesh harmonics and their crossings.
fn campbell_figure(r: &AnalysisResults, c: &CampbellResults) -> Figure {
    let bands = c
        .bands
        .iter()
        .map(|b| CampbellBand {
            label: format!("f{}", b.mode),
            nominal: b.nominal.clone(),
            lower: b.lower.clone(),
            upper: b.upper.clone(),
            outer_lower: b.outer_lower.clone(),
            outer_upper: b.outer_upper.clone(),
        })
        .collect();
    let crossings = crossing_marks(c);
    Figure::new(
        "campbell",
        format!(
            "Campbell diagram: natural-frequency bands over the box {} (dark: estimate; light: validated outer enclosure; line: nominal) against the mesh harmonics k·z_p·n/60 (z_p = {}); grey strip: the operating range {}–{} rpm; coloured strips and bars: the speed intervals of the crossings, dots: the nominal crossing speeds. Panels: the frequency axis is broken between groups of modes far apart. {}",
            box_text(r),
            c.pinion_teeth,
            c.range_rpm[0],
            c.range_rpm[1],
            c.method_note
        ),
        FigureKind::Campbell(CampbellData {
            title: "Campbell diagram over the tolerance box".into(),
            x_label: "Pinion speed [rpm]".into(),
            y_label: "Frequency [Hz]".into(),
            speeds: c.speeds_rpm.clone(),
            operating: (c.range_rpm[0], c.range_rpm[1]),
            bands,
            harmonics: c
                .harmonics
                .iter()
                .map(|&k| HarmonicLine {
                    label: format!("{k}×"),
                    slope: k as f64 * c.pinion_teeth / 60.0,
                })
                .collect(),
            crossings,
        }),
    )
}

/// The crossings of the Campbell diagram as marks on its bands: the speed interval, the nominal
/// crossing and the frequency (Hz) at the nominal crossing speed (the interval's middle without one).
fn crossing_marks(c: &CampbellResults) -> Vec<CrossingMark> {
    c.crossings
        .iter()
        .filter_map(|x| {
            let band = c.bands.iter().position(|b| b.mode == x.mode)?;
            let slope = x.harmonic as f64 * c.pinion_teeth / 60.0;
            let mid = x
                .nominal_rpm
                .unwrap_or(0.5 * (x.speed_lower_rpm + x.speed_upper_rpm));
            Some(CrossingMark {
                band,
                label: format!("f{} × {}", x.mode, x.harmonic),
                speed_lower: x.speed_lower_rpm,
                speed_upper: x.speed_upper_rpm,
                nominal: x.nominal_rpm.map(|n| (n, n * slope)),
                frequency: mid * slope,
            })
        })
        .collect()
}

/// The run-up figure of one sweep metric (`rows`: its speeds, not empty; `floor`: the lower edge
/// of its physical range, below which the axis does not go).
fn sweep_figure(r: &AnalysisResults, m: Metric, rows: &[&SweepRow], floor: Option<f64>) -> Figure {
    let first = rows[0];
    let get = |f: fn(&SweepRow) -> f64| rows.iter().map(|s| f(s)).collect::<Vec<f64>>();
    let (y_range, clipped) = sweep_axis(rows);
    let y_range = floored(
        y_range,
        rows.iter()
            .flat_map(|s| [s.lower, s.upper, s.nominal, s.outer_lower, s.outer_upper]),
        floor,
    );
    let clip_note = if clipped.is_empty() {
        String::new()
    } else {
        format!(
            " The outer enclosure leaves the axis (drawn at its edge) at {}.",
            clipped.join(", ")
        )
    };
    let crossing_note = crossing_note(r);
    Figure::new(
        format!("speed_sweep_{m}"),
        format!("Run-up: {} over the box {} at every speed of the range — estimate (dashed, from fits validated at each speed), validated outer enclosure (light band; hatched where not verified), true-model nominal.{clip_note}{crossing_note}", m.doc(), box_text(r)),
        FigureKind::BoundsVsRate(BoundsVsRateData {
            title: format!("Run-up: {}", m.doc()),
            x_label: Some("Pinion speed [rpm]".into()),
            y_label: format!("{} [{}]", m.doc(), first.unit),
            rates: get(|s| s.speed_rpm),
            bands: vec![RateBand {
                label: format!("{m} over the box"),
                lower: get(|s| s.lower),
                nominal: get(|s| s.nominal),
                upper: get(|s| s.upper),
                outer_lower: get(|s| s.outer_lower),
                outer_upper: get(|s| s.outer_upper),
                verified: rows
                    .iter()
                    .map(|s| s.status == BoundStatus::Verified)
                    .collect(),
            }],
            references: vec![],
            y_range,
        }),
    )
}

/// The run-up's y range and the speeds whose outer bounds it clips. An outer enclosure far wider
/// than the estimates (a rough speed near a resonance) would flatten every other speed: the axis
/// then covers the estimates with room around them, and the caption names the speeds it clips.
fn sweep_axis(rows: &[&SweepRow]) -> (Option<(f64, f64)>, Vec<String>) {
    let (est_lo, est_hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| {
            (
                a.0.min(s.lower).min(s.nominal),
                a.1.max(s.upper).max(s.nominal),
            )
        });
    let (out_lo, out_hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| {
            (a.0.min(s.outer_lower), a.1.max(s.outer_upper))
        });
    let est_span = (est_hi - est_lo).max(1e-9 * est_hi.abs());
    let view = (est_lo - 0.35 * est_span, est_hi + 0.35 * est_span);
    let y_range = (out_hi - out_lo > 2.5 * est_span).then_some(view);
    let clipped: Vec<String> = rows
        .iter()
        .filter(|s| y_range.is_some() && (s.outer_lower < view.0 || s.outer_upper > view.1))
        .map(|s| {
            format!(
                "{} rpm [{}, {}]",
                s.speed_rpm,
                crate::report::format_sig(s.outer_lower, 5),
                crate::report::format_sig(s.outer_upper, 5)
            )
        })
        .collect();
    (y_range, clipped)
}

/// A figure's y range that does not go below `floor`: the fixed range, or the range the figure
/// would fit to `values`, with its lower end raised to the floor where it lies under it.
pub fn floored(
    fixed: Option<(f64, f64)>,
    values: impl IntoIterator<Item = f64>,
    floor: Option<f64>,
) -> Option<(f64, f64)> {
    let Some(f) = floor else { return fixed };
    let (lo, hi) = fixed.unwrap_or_else(|| {
        let r = crate::report::data::padded_range_with(values, 0.08);
        (r.start, r.end)
    });
    if lo >= f {
        return fixed;
    }
    (hi > f).then_some((f, hi)).or(fixed)
}

/// The Campbell crossing speeds for the run-up captions (empty without crossings).
fn crossing_note(r: &AnalysisResults) -> String {
    r.campbell.as_ref().map_or(String::new(), |c| {
        let list: Vec<String> = c
            .crossings
            .iter()
            .map(|x| {
                format!(
                    "f{}×{} {}–{}",
                    x.mode,
                    x.harmonic,
                    crate::report::format_sig(x.speed_lower_rpm, 4),
                    crate::report::format_sig(x.speed_upper_rpm, 4)
                )
            })
            .collect();
        if list.is_empty() {
            String::new()
        } else {
            format!(
                " Campbell crossing speeds [rpm]: {} (figure campbell).",
                list.join(", ")
            )
        }
    })
}

/// The widest box in words: `key lo–hi unit, …`.
fn box_text(r: &AnalysisResults) -> String {
    use crate::report::format_sig;
    r.parameters
        .iter()
        .filter_map(|u| {
            let (lo, hi) = u.boxes.last()?;
            Some(format!(
                "{} {}–{} {}",
                u.key,
                format_sig(*lo, 5),
                format_sig(*hi, 5),
                u.unit
            ))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The run-up's answers for the summary, first: the speed intervals where a mesh harmonic meets a
/// natural-frequency band (overlapping ones merged into one span to avoid, each crossing with its
/// mode and harmonic order), then the speeds whose sweep rows are not verified. Empty without a
/// speed range.
pub fn summary_paragraphs(r: &AnalysisResults) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(c) = &r.campbell {
        out.push(crossing_paragraph(c));
    }
    out.extend(unverified_paragraph(&r.speed_sweep));
    out
}

/// A speed interval in whole rpm, rounded outward (a span to avoid never shrinks): `1258–1323`.
fn rpm_span(lo: f64, hi: f64) -> String {
    format!("{}–{}", lo.floor(), hi.ceil())
}

/// One crossing in words: `f1 × 1 at 1258–1323 rpm (nominal 1290)`, with its status when it is
/// not verified.
fn crossing_words(x: &crate::study::analysis::Crossing) -> String {
    format!(
        "f{} × {} at {} rpm{}{}",
        x.mode,
        x.harmonic,
        rpm_span(x.speed_lower_rpm, x.speed_upper_rpm),
        x.nominal_rpm
            .map_or(String::new(), |n| format!(" (nominal {})", n.round())),
        if x.status == BoundStatus::Verified {
            String::new()
        } else {
            format!(
                ", {} (outer {} rpm)",
                x.status.name().replace('_', " "),
                rpm_span(x.outer_speed_lower_rpm, x.outer_speed_upper_rpm)
            )
        }
    )
}

/// The crossings merged into spans to avoid, lowest speed first.
fn crossing_paragraph(c: &CampbellResults) -> String {
    let mut xs: Vec<_> = c.crossings.iter().collect();
    xs.sort_by(|a, b| a.speed_lower_rpm.total_cmp(&b.speed_lower_rpm));
    let mut spans: Vec<(f64, f64, Vec<String>)> = Vec::new();
    for x in xs {
        match spans.last_mut() {
            Some(s) if x.speed_lower_rpm <= s.1 => {
                s.1 = s.1.max(x.speed_upper_rpm);
                s.2.push(crossing_words(x));
            }
            _ => spans.push((
                x.speed_lower_rpm,
                x.speed_upper_rpm,
                vec![crossing_words(x)],
            )),
        }
    }
    let range = format!("{}–{} rpm", c.range_rpm[0], c.range_rpm[1]);
    if spans.is_empty() {
        return format!("Resonance: no mesh harmonic (orders {:?}) meets a natural-frequency band inside {range}.", c.harmonics);
    }
    let list: Vec<String> = spans
        .iter()
        .map(|(lo, hi, w)| format!("avoid {} rpm: {}", rpm_span(*lo, *hi), w.join(", ")))
        .collect();
    format!(
        "Resonance crossings inside {range} (mode f_i × harmonic order k: the speeds at which the k-th mesh harmonic lies inside mode i's band over the box): {}.",
        list.join("; ")
    )
}

/// The speed-sweep rows that are not verified, by metric with their speeds (`None` when every row
/// is verified).
fn unverified_paragraph(rows: &[SweepRow]) -> Option<String> {
    let open: Vec<&SweepRow> = rows
        .iter()
        .filter(|s| s.status != BoundStatus::Verified)
        .collect();
    if open.is_empty() {
        return None;
    }
    let mut metrics: Vec<Metric> = open.iter().map(|s| s.metric).collect();
    metrics.sort_unstable();
    metrics.dedup();
    let by_metric: Vec<String> = metrics
        .iter()
        .map(|m| {
            let speeds: Vec<String> = open
                .iter()
                .filter(|s| s.metric == *m)
                .map(|s| crate::report::format_short(s.speed_rpm, 6))
                .collect();
            format!("{} at {} rpm", m.doc(), speeds.join(", "))
        })
        .collect();
    Some(format!(
        "Run-up: {} of {} speed-sweep intervals are verified on the true model. Not verified (the validated surrogate error exceeds the study's tolerance; read the outer bounds, which carry it): {}.",
        rows.len() - open.len(),
        rows.len(),
        by_metric.join("; ")
    ))
}

/// The crossing table and the sweep table.
pub fn tables(r: &AnalysisResults) -> Vec<Table> {
    let mut out: Vec<Table> = r.campbell.iter().map(|c| crossing_table(r, c)).collect();
    if !r.speed_sweep.is_empty() {
        out.push(sweep_table(r));
    }
    out
}

/// The Campbell crossings.
fn crossing_table(r: &AnalysisResults, c: &CampbellResults) -> Table {
    Table {
        caption: format!(
            "Campbell crossings inside {}–{} rpm: speeds at which a mesh harmonic meets a natural-frequency band over the box {}",
            c.range_rpm[0],
            c.range_rpm[1],
            box_text(r)
        ),
        headers: [
            "mode",
            "harmonic k",
            "speed lower [rpm]",
            "nominal [rpm]",
            "speed upper [rpm]",
            "outer lower [rpm]",
            "outer upper [rpm]",
            "status",
            "method",
            "inside range",
        ]
        .map(String::from)
        .to_vec(),
        rows: c
            .crossings
            .iter()
            .map(|x| {
                vec![
                    Cell::from(format!("f{}", x.mode)),
                    Cell::from(x.harmonic as usize),
                    Cell::from(x.speed_lower_rpm),
                    x.nominal_rpm.map_or(Cell::from("—"), Cell::from),
                    Cell::from(x.speed_upper_rpm),
                    Cell::from(x.outer_speed_lower_rpm),
                    Cell::from(x.outer_speed_upper_rpm),
                    Cell::from(x.status.name()),
                    Cell::from(x.method),
                    Cell::from(if x.inside_range { "yes" } else { "partly" }),
                ]
            })
            .collect(),
        precision: 6,
        note: Some(c.method_note.clone()),
    }
}

/// The speed sweep's intervals at every speed.
fn sweep_table(r: &AnalysisResults) -> Table {
    Table {
        caption: format!(
            "Speed sweep: metric intervals at every speed of the range over the box {}",
            box_text(r)
        ),
        headers: [
            "speed [rpm]",
            "metric",
            "unit",
            "lower",
            "nominal",
            "upper",
            "outer lower",
            "outer upper",
            "status",
            "pieces",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .speed_sweep
            .iter()
            .map(|s| {
                vec![
                    Cell::from(s.speed_rpm),
                    Cell::from(s.metric.name()),
                    Cell::from(s.unit.clone()),
                    Cell::from(s.lower),
                    Cell::from(s.nominal),
                    Cell::from(s.upper),
                    Cell::from(s.outer_lower),
                    Cell::from(s.outer_upper),
                    Cell::from(s.status.name()),
                    Cell::from(s.pieces),
                ]
            })
            .collect(),
        precision: 6,
        note: Some("Each speed is bounded on its own (fit, per-row validation, refit and subdivision as in every other table): near a resonance the response is rough and the rows there may need more pieces or be inflated.".into()),
    }
}

/// The report's method paragraphs for the range analyses (none without them).
pub fn method_paragraphs(study: &Study) -> Vec<String> {
    let Some(range) = &study.model.speed_range_rpm else {
        return Vec::new();
    };
    let mut out = vec![format!(
        "The operating range {} … {} rpm is {} speeds of the study; each is analysed like any other speed (its own surrogate, per-row validation, refits and subdivision within {} refinement evaluations per speed).",
        range[0],
        range[range.len() - 1],
        range.len(),
        study.surrogate.refinement_budget
    )];
    let sweep_metrics = study
        .analyses
        .as_ref()
        .map_or(&[][..], |a| &a.sweep_metrics[..]);
    if study
        .analyses
        .as_ref()
        .is_some_and(|a| a.campbell.is_some())
    {
        out.push("Campbell diagram: the band of each mode is its natural-frequency row over the widest box. The k-th mesh harmonic is the line f = k·z_p·n/60 (n the pinion speed in rpm). A crossing-speed interval is where the line lies inside the band: in closed form n = 60 f/(k z_p) on the bounds when the band does not depend on the speed (in this model the natural frequencies are the linearisation at the static equilibrium under gravity and the mean torques, so they depend on the load, not on the speed; docs/model.md §8), else by linear interpolation between the range's speeds (docs/interval-method.md §11).".into());
    }
    if !sweep_metrics.is_empty() {
        out.push(format!("Speed sweep ({}): each metric's interval over the widest box at every speed of the range, with its validated outer enclosure and status; near a resonance the response can change abruptly across the box (contact loss), and such speeds show as inflated rows with wide outer bounds.", sweep_metrics.iter().map(|m| m.name()).collect::<Vec<_>>().join(", ")));
    }
    out
}
