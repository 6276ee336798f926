//! Interval bound versus brute-force (sampled) range, one row per output or case.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{category_labels, draw_no_data, header, xy_chart, Swatch, Xy};
use super::elements::{draw_all, figure_theme, Rows};
use crate::report::data::{check_finite, padded_range_with};
use crate::report::error::ReportError;
use crate::report::style::{Theme, ACCENT, INK, PALETTE};

/// Colour of the bounds (palette colour 0).
const BOUND: RGBColor = PALETTE[0];
/// Colour of the sampled ranges (palette colour 6).
const REFERENCE: RGBColor = PALETTE[6];

/// One row: the method's bound and the reference (sampled) range of the same quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeItem {
    /// Row label, e.g. "f1 @ 5 %".
    pub name: String,
    /// Method bound (lower, upper).
    pub bound: (f64, f64),
    /// Brute-force range (min, max).
    pub reference: (f64, f64),
    /// Nominal value, drawn as a tick (optional).
    #[serde(default)]
    pub nominal: Option<f64>,
}

/// Data of a bound-versus-brute-force figure. All rows share the x axis (one unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeComparisonData {
    /// Figure title.
    pub title: String,
    /// x-axis description with unit.
    pub x_label: String,
    /// Rows, drawn top to bottom in this order.
    pub items: Vec<RangeItem>,
    /// Legend label of the bounds; `None` gives "Interval bound (surrogate)".
    #[serde(default)]
    pub bound_label: Option<String>,
    /// Legend label of the reference; `None` gives "Brute-force range (sampling)".
    #[serde(default)]
    pub reference_label: Option<String>,
}

impl RangeComparisonData {
    /// Check finiteness; errors name the row.
    pub fn validate(&self) -> Result<(), ReportError> {
        for it in &self.items {
            check_finite(&format!("{} bound", it.name), &[it.bound.0, it.bound.1])?;
            check_finite(
                &format!("{} reference", it.name),
                &[it.reference.0, it.reference.1],
            )?;
            if let Some(v) = it.nominal {
                check_finite(&format!("{} nominal", it.name), &[v])?;
            }
        }
        Ok(())
    }
}

/// Relative tolerance of the "bound misses" outline: the sampled range must stick out of the
/// bound by more than this fraction of the sampled range's width.
pub const MISS_TOLERANCE: f64 = 1e-3;

/// Draw the comparison; bounds that do not contain the sampled range (by more than
/// [`MISS_TOLERANCE`] of its width) get a red outline.
pub fn draw_range_comparison<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &RangeComparisonData,
) -> Result<(), ReportError> {
    let theme = figure_theme(area)?;
    data.validate()?;
    let rows = Rows {
        n: data.items.len(),
    };
    let misses: Vec<usize> = (0..rows.n)
        .filter(|&i| bound_misses(&data.items[i]))
        .collect();
    let body = header(
        area,
        &theme,
        &data.title,
        &legend_entries(data, !misses.is_empty()),
    )?;
    let names: Vec<String> = data.items.iter().map(|i| i.name.clone()).collect();
    let (cat_w, names) = category_labels(&body, &theme, &names)?;
    let x = padded_range_with(
        data.items.iter().flat_map(|i| {
            [i.bound.0, i.bound.1, i.reference.0, i.reference.1]
                .into_iter()
                .chain(i.nominal)
        }),
        0.06,
    );
    let axes = rows.axes(&data.x_label, x, rows.range(0.6, 0.4), cat_w);
    let mut chart = xy_chart(&body, &theme, &axes)?;
    if rows.n == 0 {
        return draw_no_data(&chart, &theme);
    }
    draw_rows(&mut chart, &theme, data, rows, &misses)?;
    rows.draw_names(&body, &chart, &theme, names)
}

/// Whether the sampled range sticks out of the bound by more than [`MISS_TOLERANCE`] of its
/// width (less is round-off or fit noise, not a finding).
fn bound_misses(it: &RangeItem) -> bool {
    let (bl, bu) = (it.bound.0.min(it.bound.1), it.bound.0.max(it.bound.1));
    let (rl, ru) = (
        it.reference.0.min(it.reference.1),
        it.reference.0.max(it.reference.1),
    );
    let tol = MISS_TOLERANCE * (ru - rl).max(f64::EPSILON * rl.abs().max(ru.abs()));
    rl < bl - tol || ru > bu + tol
}

/// The header's legend: bound and reference boxes, the nominal tick if any row has one, the
/// miss outline if any bound misses.
fn legend_entries(data: &RangeComparisonData, any_miss: bool) -> Vec<(String, Swatch)> {
    let mut entries = vec![
        (
            data.bound_label
                .as_deref()
                .unwrap_or("Interval bound (surrogate)")
                .to_string(),
            Swatch::Box(BOUND, 0.55),
        ),
        (
            data.reference_label
                .as_deref()
                .unwrap_or("Brute-force range (sampling)")
                .to_string(),
            Swatch::Box(REFERENCE, 0.75),
        ),
    ];
    if data.items.iter().any(|i| i.nominal.is_some()) {
        entries.push(("Nominal".to_string(), Swatch::Line(INK)));
    }
    if any_miss {
        entries.push((
            "Bound misses part of sampled range".to_string(),
            Swatch::Outline(ACCENT),
        ));
    }
    entries
}

/// Each row: the bound above the centre line, the reference below it, the outlines of the
/// bounds that miss, and the nominal ticks.
fn draw_rows<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    data: &RangeComparisonData,
    rows: Rows,
    misses: &[usize],
) -> Result<(), ReportError> {
    let row = |i: usize| rows.y(i);
    let rect = |y0: f64, y1: f64, (a, b): (f64, f64)| [(a.min(b), y0), (a.max(b), y1)];
    draw_all(
        chart,
        data.items.iter().enumerate().map(|(i, it)| {
            Rectangle::new(
                rect(row(i) + 0.02, row(i) + 0.36, it.bound),
                BOUND.mix(0.55).filled(),
            )
        }),
    )?;
    draw_all(
        chart,
        data.items.iter().enumerate().map(|(i, it)| {
            Rectangle::new(
                rect(row(i) - 0.36, row(i) - 0.02, it.reference),
                REFERENCE.mix(0.75).filled(),
            )
        }),
    )?;
    draw_all(
        chart,
        misses.iter().map(|&i| {
            Rectangle::new(
                rect(row(i) + 0.02, row(i) + 0.36, data.items[i].bound),
                ACCENT.stroke_width(theme.px(2.5)),
            )
        }),
    )?;
    draw_all(
        chart,
        data.items.iter().enumerate().filter_map(|(i, it)| {
            it.nominal.map(|v| {
                PathElement::new(
                    vec![(v, row(i) - 0.42), (v, row(i) + 0.42)],
                    INK.stroke_width(theme.px(2.5)),
                )
            })
        }),
    )?;
    Ok(())
}
