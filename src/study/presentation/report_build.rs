//! Turns a study's results into the report folder's content: results.json, figures (SVG + PNG),
//! report.html and envelope CSVs. Reads results only; runs no model and no solver.

use super::allocation_report::{bound_name, bound_symbol};
use super::allocation_review::Review;
use super::paper::PaperRow;
use super::physical_clip::RangeClip;
use super::report_summary::{embedded_copy_of, status_mark};
use super::results_wire::{ResultsFile, SCHEMA_VERSION};
use super::{allocation_report, allocation_review, report_summary};
use crate::interval::BoundStatus;
use crate::report::figures::validation::RESOLUTION_SHARE;
use crate::report::numfmt::format_short;
use crate::report::{
    envelope_csv, generated_at_text, BoundsVsRateData, Cell, Comparison, ComparisonRow, CsvFile,
    Figure, FigureKind, Flag, KeyValueTable, RangeComparisonData, RangeItem, RateBand, Report,
    ReportBundle, ResultsJson, Section, Table, TimeHistoryData, TornadoBar, TornadoData,
    ValidationPanel,
};
use crate::study::allocation::AllocationOutcome;
use crate::study::allocation::SETTINGS;
use crate::study::analysis::{AnalysisResults, BoundSeries, Envelope, SpeedResults, ValidationRow};
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind};
use crate::study::spec::output::{output_label, Output};
use crate::study::spec::validate::{Analyses, Study};
use crate::study::spec::views::AnalysisView;

fn rates_pct(r: &AnalysisResults) -> Vec<f64> {
    r.rates.iter().map(|x| x * 100.0).collect()
}

fn band(s: &BoundSeries) -> RateBand {
    RateBand {
        label: s.name.clone(),
        lower: s.lower.clone(),
        nominal: vec![s.nominal; s.lower.len()],
        upper: s.upper.clone(),
        outer_lower: s.outer_lower.clone(),
        outer_upper: s.outer_upper.clone(),
        verified: s
            .status
            .iter()
            .map(|st| *st == BoundStatus::Verified)
            .collect(),
    }
}

fn rate_figure(
    name: String,
    title: String,
    unit: &str,
    r: &AnalysisResults,
    s: &BoundSeries,
    floor: Option<f64>,
) -> Figure {
    let values = s
        .lower
        .iter()
        .chain(&s.upper)
        .chain(&s.outer_lower)
        .chain(&s.outer_upper)
        .copied()
        .chain([s.nominal]);
    let y_range = super::speed_range_report::floored(None, values, floor);
    Figure::new(
        name,
        format!("{title}: estimate over nominal·(1 ± r) (dashed, from fits validated on each rate's own box), validated outer enclosure (light band; hatched where not verified), true-model nominal line."),
        FigureKind::BoundsVsRate(BoundsVsRateData {
            title,
            x_label: Some(format!("Deviation rate of {} [%]", r.parameters.iter().map(|p| p.key.as_str()).collect::<Vec<_>>().join(", "))),
            y_label: format!("{} [{unit}]", output_label(&s.name)),
            rates: rates_pct(r),
            bands: vec![band(s)],
            references: vec![],
            y_range,
        }),
    )
}

/// The lower edge of an output's physical range in `study`, for a figure's axis.
fn floor_of(study: &Study, name: &str) -> Option<f64> {
    Output::parse(name)
        .and_then(|o| super::physical_clip::range_of(study, o))
        .and_then(|p| p.lower)
}

/// Whether the output `name` is one of the study's mean-value metrics.
fn is_mean_value_metric(analyses: &Analyses, name: &str) -> bool {
    analyses.mean_value_metrics.iter().any(|m| m.name() == name)
}

fn speed_tag(sp: &SpeedResults) -> String {
    format!("{:.0}rpm", sp.speed_rpm)
}

/// The figures of a study: per speed, each output's bounds vs rate, the envelopes, the tornado and
/// the validation pages.
pub fn figures(study: AnalysisView<'_>, r: &AnalysisResults) -> Vec<Figure> {
    let mut figs = Vec::new();
    for sp in &r.speeds {
        let tag = speed_tag(sp);
        let mut here = rate_figures(study, r, sp, &tag);
        here.extend(sp.envelopes.iter().map(|e| envelope_figure(sp, e, &tag)));
        here.extend(tornado_figure(study, r, sp, &tag));
        here.extend(validation_figures(r, sp, &tag));
        // Every caption names its speed: with a speed range, figures differ by nothing else.
        let speed = format!("{} rpm", format_short(sp.speed_rpm, 6));
        for f in &mut here {
            if !f.caption.contains(&speed) {
                f.caption = format!("{speed}: {}", f.caption);
            }
        }
        figs.extend(here);
    }
    figs
}

/// The natural frequencies and mean values of one speed against the deviation rate.
fn rate_figures(
    study: AnalysisView<'_>,
    r: &AnalysisResults,
    sp: &SpeedResults,
    tag: &str,
) -> Vec<Figure> {
    let mut figs = Vec::new();
    if let Some(modes) = &study.analyses.natural_frequency_modes {
        for &m in modes {
            let s = &sp.natural_frequencies[(m - 1) as usize];
            figs.push(rate_figure(
                format!("natural_frequency_f{m}_{tag}"),
                format!("Natural frequency f{m} vs deviation rate"),
                "Hz",
                r,
                s,
                floor_of(&study, &s.name),
            ));
        }
    }
    // The speed sweep's own metrics are drawn against speed (speed_range), not per speed.
    for s in sp
        .mean_values
        .iter()
        .filter(|s| is_mean_value_metric(study.analyses, &s.name))
    {
        figs.push(rate_figure(
            format!("mean_{}_{tag}", s.name),
            format!("{} at {:.0} rpm", output_label(&s.name), sp.speed_rpm),
            &s.unit,
            r,
            s,
            floor_of(&study, &s.name),
        ));
    }
    figs
}

/// The pointwise envelope of one channel, with its outer enclosure where it is not verified.
fn envelope_figure(sp: &SpeedResults, e: &Envelope, tag: &str) -> Figure {
    let mut th = TimeHistoryData::new(
        format!(
            "{} envelope, ±{:.0} %, {:.0} rpm",
            e.channel,
            e.rate * 100.0,
            sp.speed_rpm
        ),
        format!("{} [{}]", e.channel, e.unit),
        e.t_s.clone(),
        e.lower.clone(),
        e.nominal.clone(),
        e.upper.clone(),
    );
    th.envelope_label = Some(format!("interval bounds (±{:.0} %)", e.rate * 100.0));
    th.nominal_label = Some("nominal (true model)".into());
    let inflated = e
        .status
        .iter()
        .filter(|s| **s != BoundStatus::Verified)
        .count();
    if inflated > 0 {
        // Where the band is not verified, its validated outer enclosure is drawn too.
        for (side, v) in [("upper", &e.outer_upper), ("lower", &e.outer_lower)] {
            th.references.push(crate::report::ReferenceSeries {
                label: format!(
                    "outer enclosure, {side} (not verified at {inflated} of {} samples)",
                    e.t_s.len()
                ),
                points: e.t_s.iter().copied().zip(v.iter().copied()).collect(),
                style: crate::report::ReferenceStyle::Dashed,
            });
        }
    }
    Figure::new(
        format!("envelope_{}_{tag}", e.channel),
        format!(
            "Pointwise envelope of {} over the steady window at the widest deviation rate.",
            e.channel
        ),
        FigureKind::TimeHistory(th),
    )
}

/// Tornado: with one parameter, rank the outputs by relative width; with several, rank the
/// parameters' one-at-a-time widths of the first output.
fn tornado_figure(
    study: AnalysisView<'_>,
    r: &AnalysisResults,
    sp: &SpeedResults,
    tag: &str,
) -> Option<Figure> {
    let scalar: Vec<_> = sp
        .sensitivity
        .iter()
        .filter(|s| {
            study.analyses.natural_frequency_modes.is_some()
                && Output::parse(&s.output).is_some_and(|o| o.is_natural_frequency())
                || is_mean_value_metric(study.analyses, &s.output)
        })
        .collect();
    if scalar.is_empty() {
        return None;
    }
    let bars = if study.analyses.uncertain.len() == 1 {
        scalar
            .iter()
            .map(|s| {
                let (_, lo, hi) = &s.one_at_a_time[0];
                TornadoBar {
                    name: s.output.clone(),
                    low: (lo / s.nominal - 1.0) * 100.0,
                    high: (hi / s.nominal - 1.0) * 100.0,
                }
            })
            .collect()
    } else {
        scalar[0]
            .one_at_a_time
            .iter()
            .map(|(k, lo, hi)| TornadoBar {
                name: k.clone(),
                low: (lo / scalar[0].nominal - 1.0) * 100.0,
                high: (hi / scalar[0].nominal - 1.0) * 100.0,
            })
            .collect()
    };
    Some(Figure::new(
        format!("tornado_{tag}"),
        "Sensitivity ranking at the widest deviation rate: change of each output relative to its nominal.",
        FigureKind::Tornado(TornadoData {
            title: format!("Sensitivity at ±{:.0} %, {:.0} rpm", r.rates.last().unwrap_or(&0.0) * 100.0, sp.speed_rpm),
            x_label: "Change relative to nominal [%]".into(),
            nominal: 0.0,
            bars,
            max_bars: Some(12),
            low_label: Some("lower bound".into()),
            high_label: Some("upper bound".into()),
            origin_label: None,
        }),
    ))
}

/// The surrogate against the true model at the widest rate's validation points, and the bounds
/// against the brute-force ranges.
fn validation_figures(r: &AnalysisResults, sp: &SpeedResults, tag: &str) -> Vec<Figure> {
    let widest_rate = r.rates.last().copied().unwrap_or(0.0);
    let widest: Vec<_> = sp
        .validation
        .iter()
        .filter(|v| v.rate == widest_rate)
        .collect();
    if widest.is_empty() {
        return Vec::new();
    }
    let mut figs = Vec::new();
    figs.extend(Figure::validation_pages(
        &format!("validation_{tag}"),
        "Surrogate against the true model at the brute-force validation points (widest deviation rate), every output.",
        &format!("Surrogate vs true model, {:.0} rpm", sp.speed_rpm),
        widest
            .iter()
            .map(|v| ValidationPanel {
                output: v.output.clone(),
                unit: v.unit.clone(),
                truth: v.true_values.clone(),
                surrogate: v.surrogate_values.clone(),
            })
            .collect(),
        6,
    ));
    figs.push(Figure::new(
        format!("bounds_vs_brute_force_{tag}"),
        "Interval bound (surrogate scan) against the brute-force range of the true model, relative to the nominal.",
        FigureKind::RangeComparison(RangeComparisonData {
            title: format!("Bounds vs brute force, {:.0} rpm", sp.speed_rpm),
            x_label: "Relative to nominal [%]".into(),
            items: widest
                .iter()
                .map(|v| {
                    let nom = sp
                        .sensitivity
                        .iter()
                        .find(|s| s.output == v.output)
                        .map_or(1.0, |s| s.nominal);
                    let rel = |x: f64| (x / nom - 1.0) * 100.0;
                    RangeItem {
                        name: v.output.clone(),
                        bound: (rel(v.surrogate_lower), rel(v.surrogate_upper)),
                        reference: (rel(v.true_lower), rel(v.true_upper)),
                        nominal: Some(0.0),
                    }
                })
                .collect(),
            bound_label: None,
            reference_label: None,
        }),
    ));
    figs
}

fn bound_table(caption: String, rates: &[f64], series: &[BoundSeries]) -> Table {
    let mut rows = Vec::new();
    for s in series {
        for (i, r) in rates.iter().enumerate() {
            rows.push(vec![
                Cell::from(s.name.clone()),
                Cell::from(s.unit.clone()),
                Cell::from(r * 100.0),
                Cell::from(s.lower[i]),
                Cell::from(s.nominal),
                Cell::from(s.upper[i]),
                Cell::from(s.outer_lower[i]),
                Cell::from(s.outer_upper[i]),
                Cell::from(status_mark(s.status[i])),
                Cell::from(s.pieces[i]),
            ]);
        }
    }
    Table {
        caption,
        headers: ["output", "unit", "rate [%]", "lower", "nominal", "upper", "outer lower", "outer upper", "status", "pieces"]
            .map(String::from)
            .to_vec(),
        rows,
        precision: 6,
        note: Some("lower/upper: the estimate — scan bounds of the fit(s) validated on the row's own box, united with every true-model value observed there; outer: the estimate widened by its validated error bound; status: ✓ verified (validated error ≤ the tolerance of the row's width), ▲ inflated (larger; the outer bounds carry it), ≈ below the model's numerical resolution, ? unverified; pieces: sub-boxes of the estimate. The inclusion bounds of eqs 24–25 are in results.json.".into()),
    }
}

/// Flags for the top of the report.
pub fn flags(r: &AnalysisResults) -> Vec<Flag> {
    let mut f = Vec::new();
    for sp in &r.speeds {
        for w in &sp.fit_warnings {
            f.push(Flag::warning(format!("{} rpm: {w}", sp.speed_rpm)));
        }
        for e in &sp.excluded_points {
            f.push(Flag::warning(format!("excluded point: {e}")));
        }
    }
    f
}

/// Everything that goes into the report folder.
pub fn bundle(
    study: &Study,
    analyses: Option<&AnalysisResults>,
    paper: &[PaperRow],
    allocation: Option<&AllocationOutcome>,
) -> ReportBundle {
    let clipped = analyses.map(|a| super::physical_clip::clip_analyses(study, a));
    let analyses = clipped.as_ref().map(|(a, _)| a);
    let clips = clipped.as_ref().map_or(&[][..], |(_, c)| &c[..]);
    // The analyses' part: only a study with `[analyses]` has results of them to show.
    let analysed = study.analysis_view().zip(analyses);
    let review = match (allocation, &study.allocation) {
        (Some(o), Some(a)) => Some((a, o, allocation_review::review(a, o))),
        _ => None,
    };
    let mut parts = Parts {
        flags: analysed.map_or_else(Vec::new, |(_, r)| flags(r)),
        ..Parts::default()
    };
    parts.flags.extend(super::physical_clip::clip_flags(clips));
    if let Some((a, o, rv)) = &review {
        parts.add_allocation(a, o, rv);
    }
    if let Some((view, r)) = analysed {
        parts.add_analyses(view, r);
    }
    let summary = report_summary::summary(
        study,
        analyses,
        review.as_ref().map(|(a, o, rv)| (*a, *o, rv)),
        &parts.flags,
    );
    let extra = table_csv_files(&parts.tables, &parts.csv_files);
    parts.csv_files.extend(extra);
    let results = results_json(study, analyses, paper, review.as_ref(), &parts.flags, clips);
    let report = Report {
        title: study.source.title.clone(),
        generated_at: Some(generated_at_text()),
        summary: Some(summary),
        subtitle: Some(format!(
            "Study '{}' — geartol {}",
            study.source.name,
            env!("CARGO_PKG_VERSION")
        )),
        flags: parts.flags,
        inputs: input_tables(study),
        method: method_sections(study),
        tables: parts.tables,
        figures: vec![],
        comparison: paper_comparison(paper),
        footer: None,
    };
    ReportBundle {
        results_json: Some(ResultsJson::Value(results)),
        figures: parts.figures,
        report: Some(report),
        csv_files: parts.csv_files,
    }
}

/// The report's pieces as they are gathered.
#[derive(Default)]
struct Parts {
    figures: Vec<Figure>,
    tables: Vec<Table>,
    flags: Vec<Flag>,
    csv_files: Vec<CsvFile>,
}

impl Parts {
    /// The allocation's figures, tables, flags and CSV files.
    /// The analyses' figures, tables and envelope CSVs.
    fn add_analyses(&mut self, study: AnalysisView<'_>, r: &AnalysisResults) {
        self.figures
            .extend(super::speed_range_report::figures(&study, r));
        self.tables.extend(super::speed_range_report::tables(r));
        self.figures.extend(figures(study, r));
        for sp in &r.speeds {
            self.tables.extend(speed_tables(study, r, sp));
        }
        self.csv_files.extend(envelope_csv_files(r));
    }

    fn add_allocation(&mut self, a: &AllocationStudy, o: &AllocationOutcome, rv: &Review) {
        self.figures.extend(allocation_report::figures(a, o, rv));
        self.tables.extend(allocation_report::tables(a, o, rv));
        self.flags.extend(allocation_report::flags(o));
        self.flags.extend(allocation_report::review_flags(rv));
        self.flags.extend(allocation_report::gradient_flags(a, o));
        self.flags
            .extend(allocation_report::probability_flags(a, o));
        self.csv_files
            .extend(allocation_report::csv_files(a, o, rv));
    }
}

/// The tables of one analysed speed: bounds vs rate, validation, sensitivity, evaluations.
fn speed_tables(study: AnalysisView<'_>, r: &AnalysisResults, sp: &SpeedResults) -> Vec<Table> {
    let mut tables = Vec::new();
    if study.analyses.natural_frequency_modes.is_some() {
        tables.push(bound_table(
            format!(
                "Natural-frequency bounds vs deviation rate ({} rpm linearisation)",
                sp.speed_rpm
            ),
            &r.rates,
            &sp.natural_frequencies,
        ));
    }
    let mean_values: Vec<BoundSeries> = sp
        .mean_values
        .iter()
        .filter(|s| is_mean_value_metric(study.analyses, &s.name))
        .cloned()
        .collect();
    if !mean_values.is_empty() {
        tables.push(bound_table(
            format!(
                "Mean-value intervals vs deviation rate, {} rpm",
                sp.speed_rpm
            ),
            &r.rates,
            &mean_values,
        ));
    }
    if !sp.validation.is_empty() {
        tables.push(validation_table(&study, sp));
    }
    if !sp.sensitivity.is_empty() {
        tables.push(sensitivity_table(study.analyses, sp));
    }
    tables.push(evaluations_table(sp));
    tables
}

/// Every row's validation at one speed.
fn validation_table(study: &Study, sp: &SpeedResults) -> Table {
    Table {
        caption: format!("Validation of every row, {} rpm: estimate vs the true model at the row's validation points", sp.speed_rpm),
        headers: ["output", "unit", "rate [%]", "estimate lower", "estimate upper", "true lower (observed)", "true upper (observed)", "max |error|", "error [% of width]", "points", "pieces", "status", "share above tolerance, 95 % bound [%]"].map(String::from).to_vec(),
        rows: sp
            .validation
            .iter()
            .map(|v| {
                vec![
                    Cell::from(v.output.clone()),
                    Cell::from(v.unit.clone()),
                    Cell::from(v.rate * 100.0),
                    Cell::from(v.surrogate_lower),
                    Cell::from(v.surrogate_upper),
                    Cell::from(v.true_lower),
                    Cell::from(v.true_upper),
                    error_cell(v),
                    error_share_cell(v),
                    Cell::from(v.points),
                    Cell::from(v.pieces),
                    Cell::from(status_mark(v.status)),
                    v.evidence.as_ref().map_or(Cell::from("—"), |e| Cell::from(e.share_bound * 100.0)),
                ]
            })
            .collect(),
        precision: 6,
        note: Some(format!("Each row is checked at true-model points inside its own box: a grid (or corners and face centres) and a Latin hypercube of 10 points per parameter, the nominal, the fits' arg-extremes and any point computed for a discarded fit. Verified when the largest error is within {tol:.1} % of the row's width at no fewer than {min} distinct points; a verified row's evidence is what it says: no error above {tol:.1} % of the width at its N true-model points, so by the rule of three, with 95 % confidence the share of the box where the error exceeds it is below 3/N (last column; results.json: validation[].evidence). Between the points nothing is proven. An error at the model's resolution (at most 1e-9 of the row's magnitude) reads \"< 1e-9 rel.\", and its share of a width that is itself at that resolution \"— (constant)\". {} refinement evaluations at this speed.", sp.refinement_evaluations, tol = study.surrogate.warn_relative_error * 100.0, min = crate::interval::MIN_VERIFIED_POINTS)),
    }
}

/// The resolution floor of a validation row: [`RESOLUTION_SHARE`] of its largest magnitude (the
/// rule of the validation figures' panels), or `None` for a row of zeros.
fn resolution_floor(v: &ValidationRow) -> Option<f64> {
    let scale = [
        v.true_lower,
        v.true_upper,
        v.surrogate_lower,
        v.surrogate_upper,
    ]
    .iter()
    .fold(0.0f64, |m, x| m.max(x.abs()));
    (scale > 0.0).then_some(RESOLUTION_SHARE * scale)
}

/// A validation row's largest error, or "< 1e-9 rel." where it is at the model's resolution
/// (round-off such as `1.48×10⁻¹²` Hz on a frequency of 620 Hz is not an error of the fit).
fn error_cell(v: &ValidationRow) -> Cell {
    match resolution_floor(v) {
        Some(floor) if v.max_abs_error <= floor => Cell::from("< 1e-9 rel."),
        _ => Cell::from(v.max_abs_error),
    }
}

/// A validation row's largest error as a share of its true width, or "— (constant)" where that
/// width is at the model's resolution (a share of round-off says nothing).
fn error_share_cell(v: &ValidationRow) -> Cell {
    match resolution_floor(v) {
        Some(floor) if v.true_upper - v.true_lower <= floor => Cell::from("— (constant)"),
        _ => Cell::from(v.error_fraction_of_width * 100.0),
    }
}

/// Relative widths and Sobol indices of every output at the widest rate, at one speed.
fn sensitivity_table(analyses: &Analyses, sp: &SpeedResults) -> Table {
    let sens: Vec<_> = sp.sensitivity.iter().collect();
    let mut headers = vec![
        "output".to_string(),
        "unit".into(),
        "nominal".into(),
        "relative width [%]".into(),
    ];
    for u in &analyses.uncertain {
        headers.push(format!("main effect {}", u.key));
        headers.push(format!("total effect {}", u.key));
    }
    Table {
        caption: format!("Sensitivity at the widest rate, {} rpm (relative width of the bound; Sobol indices of the surrogate, uniform measure)", sp.speed_rpm),
        headers,
        rows: sens
            .iter()
            .map(|s| {
                let mut row = vec![Cell::from(s.output.clone()), Cell::from(s.unit.clone()), Cell::from(s.nominal), Cell::from(s.relative_width * 100.0)];
                for (a, b) in s.main_effect.iter().zip(&s.total_effect) {
                    row.push(Cell::from(*a));
                    row.push(Cell::from(*b));
                }
                row
            })
            .collect(),
        precision: 5,
        note: None,
    }
}

/// How the true-model batches of one speed were answered.
fn evaluations_table(sp: &SpeedResults) -> Table {
    let stats: Vec<_> = sp.evaluations.iter().collect();
    Table {
        caption: format!(
            "True-model evaluations, {} rpm (nominal, surrogate design, validation)",
            sp.speed_rpm
        ),
        headers: [
            "batch",
            "points",
            "from cache",
            "computed",
            "corrupt entries recomputed",
            "failed",
        ]
        .map(String::from)
        .to_vec(),
        rows: stats
            .iter()
            .zip(["nominal", "surrogate design", "validation"])
            .map(|(s, n)| {
                vec![
                    Cell::from(n),
                    Cell::from(s.points),
                    Cell::from(s.cache_hits),
                    Cell::from(s.computed),
                    Cell::from(s.corrupt_entries_recomputed),
                    Cell::from(s.failed),
                ]
            })
            .collect(),
        precision: 4,
        note: None,
    }
}

/// Each envelope as a CSV file.
fn envelope_csv_files(r: &AnalysisResults) -> Vec<CsvFile> {
    let mut csv_files = Vec::new();
    for sp in &r.speeds {
        for e in &sp.envelopes {
            if let Ok(text) = envelope_csv(&e.unit, &e.t_s, &e.lower, &e.nominal, &e.upper) {
                csv_files.push(CsvFile {
                    name: format!("envelope_{}_{}", e.channel, speed_tag(sp)),
                    contents: text,
                });
            }
        }
    }
    csv_files
}

/// The report's inputs: the study, its overrides, the toleranced parameters and constraints of an
/// allocation, the uncertain parameters.
fn input_tables(study: &Study) -> Vec<KeyValueTable> {
    let mut inputs = vec![study_inputs(study)];
    if !study.model.overrides.is_empty() {
        inputs.push(override_inputs(study));
    }
    if let Some(a) = &study.allocation {
        inputs.push(tolerance_inputs(a));
        inputs.push(constraint_inputs(a));
    }
    if let Some(analyses) = &study.analyses {
        inputs.push(uncertain_inputs(analyses));
    }
    inputs
}

fn study_inputs(study: &Study) -> KeyValueTable {
    let mut rows = vec![
        ("file".into(), Cell::from(file_text(study))),
        (
            "study file SHA-256".into(),
            Cell::from(study.source.source_sha256.clone()),
        ),
        model_row(study),
        (
            "speeds [rpm]".into(),
            Cell::from(
                study
                    .model
                    .speeds_rpm
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
        ),
        (
            "operating speed range [rpm]".into(),
            Cell::from(speed_range_text(study)),
        ),
        (
            "surrogate".into(),
            Cell::from(format!(
                "order {} {:?} basis, {:?} fit",
                study.surrogate.order, study.surrogate.basis, study.surrogate.fit
            )),
        ),
    ];
    // The integrator's rows describe the gear model's simulation only.
    if study.model.command.is_none() {
        rows.extend(simulation_rows(study));
    }
    KeyValueTable {
        caption: "Study".into(),
        rows,
        precision: 6,
    }
}

/// The study's model: its command (and version) or its preset.
fn model_row(study: &Study) -> (String, Cell) {
    match &study.model.command {
        Some(spec) => (
            "model command".into(),
            Cell::from(format!(
                "{} (version {})",
                spec.command_line(),
                spec.version
            )),
        ),
        None => (
            "model preset".into(),
            Cell::from(study.model.preset.clone()),
        ),
    }
}

/// The gear model's simulation settings: transient and window, integrator and tolerances.
fn simulation_rows(study: &Study) -> [(String, Cell); 2] {
    let settings = &study.model.settings;
    [
        (
            "transient / window".into(),
            Cell::from(format!(
                "{} s / {} revolution(s), {} samples per mesh period",
                settings.transient_s, settings.window_revolutions, settings.samples_per_mesh_period
            )),
        ),
        (
            "integrator".into(),
            Cell::from(format!(
                "{} 5(4) with located mesh switches; rtol {:e}, atol {:e} µm \
                 (velocities as v/ω_ref, ω_ref = {:e} rad/s)",
                integrator_name(study),
                settings.rtol,
                settings.atol,
                settings.velocity_ref_rad_s
            )),
        ),
    ]
}

/// The study file, or what the embedded default study is a copy of.
fn file_text(study: &Study) -> String {
    let p = study.source.source_path.display().to_string();
    match embedded_copy_of(&p) {
        Some(f) => format!(
            "embedded default study (a copy of {f}; run an edited copy with `geartol run {f}`)"
        ),
        None => p,
    }
}

/// The operating speed range, `—` without one.
fn speed_range_text(study: &Study) -> String {
    study.model.speed_range_rpm.as_ref().map_or_else(
        || "—".to_string(),
        |r| {
            format!(
                "{} … {} ({} speeds)",
                r.first().copied().unwrap_or(f64::NAN),
                r.last().copied().unwrap_or(f64::NAN),
                r.len()
            )
        },
    )
}

fn override_inputs(study: &Study) -> KeyValueTable {
    KeyValueTable {
        caption: "Parameter overrides".into(),
        rows: study
            .model
            .overrides
            .iter()
            .map(|(k, v)| (k.clone(), Cell::from(v.clone())))
            .collect(),
        precision: 6,
    }
}

fn tolerance_inputs(a: &AllocationStudy) -> KeyValueTable {
    KeyValueTable {
        caption: "Toleranced parameters (key unit) and their costs".into(),
        rows: a
            .tolerances
            .iter()
            .map(|t| {
                let what = match &t.kind {
                    ToleranceKind::Continuous { t_min, t_max, cost } => format!(
                        "nominal {} {}; half-width {} … {} {}; cost {}",
                        format_short(t.nominal, 6),
                        t.unit,
                        format_short(*t_min, 6),
                        format_short(*t_max, 6),
                        t.unit,
                        cost.formula(t.unit)
                    ),
                    ToleranceKind::Processes(ps) => format!(
                        "nominal {} {}; processes {}",
                        format_short(t.nominal, 6),
                        t.unit,
                        ps.iter()
                            .map(|q| format!(
                                "{} (half-width {} … {} {}; cost {})",
                                q.name,
                                format_short(q.t_min, 6),
                                format_short(q.t_max, 6),
                                t.unit,
                                q.cost.formula(t.unit)
                            ))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    ToleranceKind::Catalogue(c) => format!(
                        "nominal {} {}; catalogue grades (interval: price) {}",
                        format_short(t.nominal, 6),
                        t.unit,
                        c.grades
                            .iter()
                            .map(|g| format!(
                                "{} ({}: {})",
                                g.name,
                                allocation_review::grade_range(g, t.nominal, t.unit),
                                format_short(g.cost, 6)
                            ))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                };
                (format!("{} [{}]", t.key, t.unit), Cell::from(what))
            })
            .collect(),
        precision: 6,
    }
}

fn constraint_inputs(a: &AllocationStudy) -> KeyValueTable {
    KeyValueTable {
        caption: "Constraints".into(),
        rows: a
            .constraints
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    Cell::from(format!(
                        "{} bound of {} {} {} {}{}; {}",
                        bound_name(c.bound),
                        c.output,
                        bound_symbol(c.bound),
                        c.limit,
                        c.unit,
                        c.speed_rpm
                            .map_or(" (equilibrium modes)".into(), |s| format!(" at {s} rpm")),
                        c.reason
                    )),
                )
            })
            .collect(),
        precision: 6,
    }
}

fn uncertain_inputs(analyses: &Analyses) -> KeyValueTable {
    KeyValueTable {
        caption: "Uncertain parameters (key unit)".into(),
        rows: analyses
            .uncertain
            .iter()
            .map(|u| {
                (
                    format!("{} [{}]", u.key, u.unit),
                    Cell::from(format!(
                        "nominal {}; deviation rates {} %; widest box [{}, {}]",
                        format_short(u.nominal, 6),
                        u.rates
                            .iter()
                            .map(|r| format_short(r * 100.0, 4))
                            .collect::<Vec<_>>()
                            .join(", "),
                        format_short(u.boxes.last().map_or(0.0, |b| b.0), 6),
                        format_short(u.boxes.last().map_or(0.0, |b| b.1), 6)
                    )),
                )
            })
            .collect(),
        precision: 6,
    }
}

/// The side-by-side with the paper (`None` without paper rows).
fn paper_comparison(paper: &[PaperRow]) -> Option<Comparison> {
    (!paper.is_empty()).then(|| Comparison {
        caption: "Comparison with Song et al. (2025)".into(),
        rows: paper
            .iter()
            .map(|p| ComparisonRow {
                quantity: p.quantity.clone(),
                unit: p.unit.clone(),
                ours: p.ours,
                theirs: p.theirs,
                why: p.why.clone(),
            })
            .collect(),
        precision: 5,
    })
}

/// results.json (its keys are a public contract: add, never rename or remove; [`ResultsFile`]).
fn results_json(
    study: &Study,
    analyses: Option<&AnalysisResults>,
    paper: &[PaperRow],
    review: Option<&(&AllocationStudy, &AllocationOutcome, Review)>,
    flags: &[Flag],
    clips: &[RangeClip],
) -> serde_json::Value {
    let results = ResultsFile {
        schema_version: SCHEMA_VERSION,
        geartol_version: env!("CARGO_PKG_VERSION"),
        input_sha256: &study.source.source_sha256,
        reproduce: report_summary::reproduce_text(study),
        study,
        analyses,
        allocation: review.map(|(a, o, rv)| allocation_report::json(a, o, rv)),
        campbell: analyses.and_then(|a| a.campbell.as_ref()),
        speed_sweep: analyses.map_or(&[][..], |a| &a.speed_sweep[..]),
        paper_comparison: paper,
        flags: flags.iter().map(|f| f.message.clone()).collect(),
        physical_range_clips: clips,
    };
    // Serialised through a Value: its map lists the keys alphabetically, as results.json always has.
    serde_json::to_value(results).expect("results.json serialises: string keys, finite numbers")
}

/// Every results table of the report as `table_NN_<caption words>.csv` (numbers at full precision,
/// units in the headers), beside the figures: `NN` is the table's place in the report, the words are
/// the caption's up to its first `:`, `—` or `(`, without numbers, so that the name does not change
/// with the results, and the table's speed when it is one speed's ([`caption_speed`]). A table already
/// written under its own name is not written twice.
fn table_csv_files(tables: &[Table], written: &[CsvFile]) -> Vec<CsvFile> {
    tables
        .iter()
        .enumerate()
        .filter_map(|(i, t)| {
            let contents = crate::report::table_csv(t);
            if written.iter().any(|c| c.contents == contents) {
                return None;
            }
            let head = t.caption.split([':', '—', '(']).next().unwrap_or("");
            let mut words: Vec<String> = head
                .split(|c: char| !c.is_ascii_alphabetic())
                .filter(|w| !w.is_empty() && *w != "rpm")
                .take(6)
                .map(str::to_ascii_lowercase)
                .collect();
            words.extend(caption_speed(&t.caption));
            Some(CsvFile {
                name: format!("table_{:02}_{}", i + 1, words.join("_")),
                contents,
            })
        })
        .collect()
}

/// The speed a per-speed table is at, as a file-name tag (`1000rpm`): the first `N rpm` of its
/// caption before any `:` whose `N` is one number (a range `500–5000 rpm` is no speed). The speed is
/// an input, so the name stays put when the results change.
fn caption_speed(caption: &str) -> Option<String> {
    let head = caption.split(':').next().unwrap_or("");
    let tokens: Vec<&str> = head
        .split(|c: char| c.is_whitespace() || c == ',' || c == '(')
        .collect();
    tokens.windows(2).find_map(|w| {
        let n: f64 = w[0].parse().ok()?;
        (w[1] == "rpm" && n.is_finite()).then(|| format!("{}rpm", format_short(n, 6)))
    })
}

/// The Runge–Kutta pair the study integrates with, by its authors.
fn integrator_name(study: &Study) -> &'static str {
    match study.model.settings.method {
        crate::simulate::switched_rk::Method::Tsit5 => "Tsitouras",
        crate::simulate::switched_rk::Method::Dopri5 => "Dormand–Prince",
    }
}

/// The surrogate the study fits, in words.
fn surrogate_text(study: &Study) -> String {
    use crate::study::spec::schema::{BasisKind, FitKind};
    let basis = match study.surrogate.basis {
        BasisKind::Tensor => "tensor",
        BasisKind::TotalDegree => "total-degree",
    };
    match study.surrogate.fit {
        FitKind::Collocation => format!(
            "{basis} Chebyshev basis of order {}, fitted by Gauss–Chebyshev collocation (eq 18) on {} nodes per parameter",
            study.surrogate.order,
            study.surrogate.order + 2
        ),
        FitKind::LeastSquares => format!(
            "{basis} Chebyshev basis of order {}, fitted by least squares (eq 20) on a Sobol design of {} × the number of terms",
            study.surrogate.order, study.surrogate.oversampling
        ),
    }
}

/// The model section, built from the parameters and switches that ran (docs/model.md).
fn model_paragraphs(study: &Study) -> Vec<String> {
    match &study.model.command {
        Some(spec) => crate::study::truth::command::method_paragraphs(spec),
        None => gear_paragraphs(study),
    }
}

/// The gear model's paragraphs of the Method section.
fn gear_paragraphs(study: &Study) -> Vec<String> {
    use crate::model::params::{InertiaScaling, MeshGradient, MeshPhase, MeshStiffnessModel};
    let p = &study.model.params;
    let gradient = match p.mesh_gradient {
        MeshGradient::Full => "the full gradient of δ ∓ b (eq 10: the mesh direction, pressure angle and backlash follow the centre positions)",
        MeshGradient::Frozen => "a frozen gradient (mesh_gradient = frozen: g = (sin ψ, cos ψ, r_bp, −sin ψ, −cos ψ, −r_bg), the dependence of ψ and b on the centre positions left out of the force direction)",
    };
    let stiffness = match p.mesh_stiffness {
        MeshStiffnessModel::PotentialEnergy => "Mesh stiffness by the potential energy method (Hertz, bending, shear, axial compression, Sainsot fillet foundation, root-below-base-circle correction; docs/mesh-stiffness.md), tabulated over mesh phase and centre distance, with the single/double contact jump kept sharp.".to_string(),
        MeshStiffnessModel::SquareWave => format!("Mesh stiffness as a square wave (mesh_stiffness = square-wave) with amplitude ratio a = {} (single/double contact jump 2a·K), as ROSS models it.", p.square_wave_amplitude_ratio),
        MeshStiffnessModel::Constant => format!("Constant mesh stiffness (mesh_stiffness = constant) of {:.4e} N/m.", p.constant_mesh_stiffness),
    };
    let support = support_text(study);
    let inertia = match p.inertia_scaling {
        InertiaScaling::Fixed => "polar inertias fixed",
        InertiaScaling::WithMass => "polar inertias scaled with the masses (J = m r_gyr²)",
    };
    let phase = match p.mesh_phase {
        MeshPhase::Actual => "the mesh phase read from the actual pinion angle",
        MeshPhase::Nominal => "the mesh phase read from the nominal rotation ω_p t (as ROSS)",
    };
    let overrides = if study.model.overrides.is_empty() {
        String::new()
    } else {
        format!(
            " Overrides: {}.",
            study
                .model
                .overrides
                .iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    vec![
        format!("6-DOF spur gear pair (x, y, θ of pinion and gear) on its supports, paper eq 4, with the readings of docs/model.md: module {} mm, speeds in rpm, half backlash b = b0 + R[inv α − inv α0] (eq 15), mesh force with {gradient}, mesh damping eq 14 with the stray R read as a fraction bar; {inertia}; {phase}; gravity {} m/s².", format_short(p.module * 1e3, 6), format_short(p.gravity, 6)),
        stiffness,
        support,
        format!("Preset '{}'.{overrides} Each simulation starts at the static equilibrium, discards a {} s transient and evaluates {} whole pinion-and-gear revolution(s), sampled {} times per mesh period ({} 5(4), rtol {:e}, atol {:e} µm).", study.model.preset, study.model.settings.transient_s, study.model.settings.window_revolutions, study.model.settings.samples_per_mesh_period, integrator_name(study), study.model.settings.rtol, study.model.settings.atol),
    ]
}

/// The Method text's supports: ball bearings (eq 12) with their clearance, or linear supports.
fn support_text(study: &Study) -> String {
    use crate::model::params::SupportModel;
    let p = &study.model.params;
    match p.support {
        SupportModel::HertzBall => {
            let calibration = if study.model.preset.starts_with("song2025") && p.hertz_stiffness == 5e9 {
                " (calibrated: Table 1's 2e8 gives ~230 µm mean backlash against the paper's ~84 µm)"
            } else {
                ""
            };
            format!(
                "Deep-groove ball bearings with radial clearance and rotating cage (eq 12): {} balls, K_b = {:.3e} N/m^1.5{calibration}, radial clearance {:.2} µm (pinion) and {:.2} µm (gear).",
                p.ball_count,
                p.hertz_stiffness,
                p.pinion_bearing_clearance * 1e6,
                p.gear_bearing_clearance * 1e6
            )
        }
        SupportModel::Linear => format!(
            "Linear isotropic supports (support = linear): {:.3e} N/m (pinion) and {:.3e} N/m (gear) per axis, no bearing clearance.",
            p.pinion_support_stiffness, p.gear_support_stiffness
        ),
    }
}

/// The method and assumptions section.
pub fn method_sections(study: &Study) -> Vec<Section> {
    vec![
        Section {
            heading: "Model".into(),
            paragraphs: model_paragraphs(study),
        },
        Section {
            heading: "Interval method".into(),
            paragraphs: vec![
                format!("Surrogate: {} (docs/interval-method.md).", surrogate_text(study)),
                "Chebyshev interval method (Wu et al. 2013; paper eqs 16–25): a Chebyshev polynomial surrogate of every output is fitted over the widest box, and its bounds over a narrower box are its scan bounds there (a dense grid plus projected-Newton polishing).".into(),
                if study.surrogate.validation {
                    format!("Every row (an output at a deviation rate) gets its own evidence (docs/interval-method.md §10): the true model at points inside that row's box (a grid of {} points in 1-D, or corners and face centres; a Latin hypercube of 10 points per parameter; the nominal; the fit's arg-extremes). A row is verified only at no fewer than {min_points} distinct successful points, and its evidence is stated as what it is: no error above the tolerance at N true-model points, so by the rule of three, with 95 % confidence the share of the box where the error exceeds it is below 3/N. Between the points nothing is proven: a region narrower than their spacing (a resonance peak, an attractor switch) can be missed by the points and by the outer bounds. The wide fit is kept where its largest error there is within {} % of the row's width; otherwise the row is refitted on its own box, then split in halves (at most {} pieces, {} refinement evaluations per speed). The estimate unites the pieces' scan bounds with every observed true value; the outer bounds widen it by twice the validated error (never less than the fit's leave-one-out estimate or the numerical resolution, measured at the nominal with 100× tighter integrator tolerances). Status: ✓ verified, ▲ inflated (the outer bounds carry a larger error), ≈ below the numerical resolution, ? unverified.", study.surrogate.brute_force_points, study.surrogate.warn_relative_error * 100.0, study.surrogate.max_pieces, study.surrogate.refinement_budget, min_points = crate::interval::MIN_VERIFIED_POINTS)
                } else {
                    "Validation is off ([surrogate] validation = false): every row is ? unverified and its bounds are the wide fit's scan bounds, with the fit's own leave-one-out error estimate as the only evidence.".to_string()
                },
                "Envelopes of time histories are pointwise bounds at each sample time of the steady window at the widest rate, fitted with the same design; their pointwise error is measured at the widest row's validation points, and the outer enclosure is drawn where it exceeds the tolerance of the channel's range.".into(),
                "The inclusion bound of eqs 24–25 (results.json, inclusion_lower/upper) always contains the wide polynomial's range over a sub-box but overestimates it; it says nothing about the model's error.".into(),
            ],
        },
        Section {
            heading: "Operating speed range".into(),
            paragraphs: super::speed_range_report::method_paragraphs(study),
        },
        Section {
            heading: "Tolerance allocation".into(),
            paragraphs: vec![
                format!("Minimise the sum of the cost models over the half-widths t (and catalogue grades) subject to, for every constraint, the interval bound of its output over the box nominal ± t staying on the right side of its limit. {} is the inner evaluator; the optimiser asks it only for sub-box bounds and their gradients with respect to t (from the arg-extreme points). An output a surrogate cannot fit (estimated error above {} % of its range) is bounded conservatively there, its scan bound moved by {} the estimated error, and flagged.{}", allocation_surrogates_text(study), 100.0 * SETTINGS.unfittable_relative_error, times(SETTINGS.fallback_factor), local_refit_text(study)),
                "Outer optimiser: sequential convex programming; each subproblem is solved by clarabel with the exact convex costs (power and exponential cones), a trust region and slack for infeasible linearisations. Catalogue grades are enumerated exactly. Shadow prices are the duals of the final subproblem.".into(),
                "Verification, always: the true model is evaluated at the vertices and at low-discrepancy points of the optimal box at every speed; a violated limit is tightened by the observed surrogate error, an active limit that leaves unused true margin is loosened by it, and the problem re-solved, until every active limit meets the true model within 1e-5 of its scale (docs/allocation-method.md §4). Only a design that passes is reported as feasible. The Pareto fronts, grid search and uniform design are evaluated on the surrogate.".into(),
                "Review quantities (docs/allocation-method.md §5.1–5.2): the tightening cost of a limit is what making it one unit stricter costs (≥ 0 for upper and lower limits alike, from the shadow price); shares of cost are shares of the variable cost, above each tolerance's loosest choice; the variance shares are Sobol indices of the allocation surrogate re-expanded on the allocated box; every catalogue grade is judged on the true model at its easiest design (continuous tolerances at t_min), which names the limit that rules it out.".into(),
            ],
        },
    ]
    .into_iter()
    .filter(|s| study.allocation.is_some() || s.heading != "Tolerance allocation")
    .filter(|s| study.analyses.is_some() || s.heading != "Interval method")
    .filter(|s| !s.paragraphs.is_empty())
    .collect()
}

/// What the allocation's surrogates are fitted over: the widest box, or one box per combination of
/// catalogue grades ([`crate::study::allocation::grade_cells`]).
fn allocation_surrogates_text(study: &Study) -> String {
    let cells = study.allocation.as_ref().map_or(1, |a| {
        crate::study::allocation::grade_cells::GradeCells::new(a).len()
    });
    if cells > 1 {
        format!("One Chebyshev surrogate per speed and per combination of catalogue grades ({cells} of them), each over the continuous tolerances' widest box and its grades' intervals only,")
    } else {
        "One Chebyshev surrogate per speed over the widest admissible box".into()
    }
}

/// `factor` as a multiplier in words: "twice" for 2, else "<factor> times".
fn times(factor: f64) -> String {
    if factor == 2.0 {
        "twice".into()
    } else {
        format!("{factor} times")
    }
}

/// The search's sentence of the Method section (with the local refit: both are off with
/// `local_refit = false`); its step budget is the one the search reads.
fn search_text() -> String {
    format!(" When the first solve gives no verified design, the search from true-feasible designs screens every grade combination's easiest and loosest design on the true model and runs trust-region steps from the best one that holds, at most {} steps over all combinations (docs/allocation-method.md §8.6).", crate::study::allocation::SETTINGS.max_search_steps)
}

/// The local refit's sentence of the Method section (empty when it is off).
fn local_refit_text(study: &Study) -> String {
    if study.allocation.as_ref().is_some_and(|a| a.local_refit) {
        format!(" Model management (Alexandrov, Dennis, Lewis & Torczon 1998): after the first verified solve, the surrogates are refitted on a trust box about its design (half-widths from t*/{r} to {r}·t*, grades fixed) and the problem re-solved and verified again, at most {n} times; a verified optimum inside its trust box that is cheaper is reported.", r = crate::study::allocation::SETTINGS.trust_factor, n = crate::study::allocation::SETTINGS.max_local_steps) + &search_text()
    } else {
        String::new()
    }
}
