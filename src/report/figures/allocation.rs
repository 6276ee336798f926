//! Allocation bar chart: one value per parameter (cost share, or tolerance half-width relative
//! to its allowed range), optionally several series side by side (e.g. before / after).

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::common::{category_labels, center_nudge, draw_no_data, header, xy_chart, Swatch, Xy};
use super::elements::{dashed, draw_all, draw_vertical, figure_theme, vertical, Rows};
use crate::report::data::{check_finite, check_len, include, padded_range_with};
use crate::report::error::ReportError;
use crate::report::numfmt::format_sig;
use crate::report::style::{color, Theme, ACCENT, INK};

/// One series of bars, one value per category.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BarSeries {
    /// Legend label, e.g. "Allocated".
    pub label: String,
    /// One value per category.
    pub values: Vec<f64>,
}

/// A vertical reference line, e.g. 100 % of the allowed range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceLine {
    /// Position on the value axis.
    pub value: f64,
    /// Legend label.
    pub label: String,
}

/// Data of an allocation bar chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AllocationData {
    /// Figure title.
    pub title: String,
    /// Value-axis description with unit, e.g. "Half-width / allowed range [%]".
    pub x_label: String,
    /// Parameter names, top to bottom.
    pub categories: Vec<String>,
    /// Bar series (each as long as `categories`).
    pub series: Vec<BarSeries>,
    /// Optional reference line.
    #[serde(default)]
    pub reference: Option<ReferenceLine>,
    /// Significant digits of the value printed at each bar end; `None` gives 3, `Some(0)`
    /// prints none.
    #[serde(default)]
    pub value_digits: Option<usize>,
}

impl AllocationData {
    /// Check lengths and finiteness; errors name the series.
    pub fn validate(&self) -> Result<(), ReportError> {
        for s in &self.series {
            check_len(&s.label, &s.values, "categories", self.categories.len())?;
            check_finite(&s.label, &s.values)?;
        }
        if let Some(r) = &self.reference {
            check_finite(&r.label, &[r.value])?;
        }
        Ok(())
    }
}

/// Draw horizontal grouped bars from zero with their values printed at the bar ends.
pub fn draw_allocation<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &AllocationData,
) -> Result<(), ReportError> {
    let theme = figure_theme(area)?;
    data.validate()?;
    let rows = Rows {
        n: data.categories.len(),
    };
    let k = data.series.len();

    let body = header(area, &theme, &data.title, &legend_entries(data))?;
    let (cat_w, names) = category_labels(&body, &theme, &data.categories)?;
    let digits = data.value_digits.unwrap_or(3);
    let axes = rows.axes(
        &data.x_label,
        value_axis(data, digits),
        rows.range(0.55, 0.45),
        cat_w,
    );
    let mut chart = xy_chart(&body, &theme, &axes)?;
    if rows.n == 0 || k == 0 {
        return draw_no_data(&chart, &theme);
    }
    let band = 0.8;
    let sub = band / k as f64;
    for (j, s) in data.series.iter().enumerate() {
        // Series 0 on top within the row.
        let y_hi = |i: usize| rows.y(i) + band / 2.0 - sub * j as f64;
        let c = color(j);
        draw_all(
            &mut chart,
            s.values.iter().enumerate().map(|(i, &v)| {
                Rectangle::new(
                    [(0.0, y_hi(i) - sub * 0.92), (v, y_hi(i))],
                    c.mix(0.85).filled(),
                )
            }),
        )?;
        if digits > 0 {
            let at: Vec<(f64, f64)> = s
                .values
                .iter()
                .enumerate()
                .map(|(i, &v)| (v, y_hi(i) - sub * 0.46))
                .collect();
            draw_values(&mut chart, &theme, &at, digits, k)?;
        }
    }
    draw_vertical(&mut chart, 0.0, INK.stroke_width(theme.px(1.5)))?;
    if let Some(r) = &data.reference {
        let ends = vertical(&chart, r.value);
        let style = ACCENT.stroke_width(theme.px(2.5));
        draw_all(&mut chart, dashed(&theme, ends, style))?;
    }
    rows.draw_names(&body, &chart, &theme, names)
}

/// The header's legend: one box per series if there are several, the reference line.
fn legend_entries(data: &AllocationData) -> Vec<(String, Swatch)> {
    let mut entries: Vec<(String, Swatch)> = if data.series.len() > 1 {
        data.series
            .iter()
            .enumerate()
            .map(|(i, s)| (s.label.clone(), Swatch::Box(color(i), 0.85)))
            .collect()
    } else {
        Vec::new()
    };
    if let Some(r) = &data.reference {
        entries.push((r.label.clone(), Swatch::Dashed(ACCENT)));
    }
    entries
}

/// The value axis: every value, zero and the reference line, with room on the right (and left,
/// for negatives) for the printed values; starting (or ending) at zero when all values are on
/// one side of it.
fn value_axis(data: &AllocationData, digits: usize) -> Range<f64> {
    let values = || data.series.iter().flat_map(|s| s.values.iter().copied());
    let mut x = padded_range_with(values().chain([0.0]), if digits > 0 { 0.14 } else { 0.05 });
    if let Some(r) = &data.reference {
        x = include(x, r.value);
    }
    let (lo, hi) = crate::report::data::min_max(values().chain([0.0]));
    if lo >= 0.0 && hi > 0.0 {
        x.start = 0.0;
    }
    if hi <= 0.0 && lo < 0.0 {
        x.end = 0.0;
    }
    x
}

/// Print each value `(v, y)` at its bar end: right of it for v ≥ 0, left of it below zero;
/// smaller with more than two series (`k`).
fn draw_values<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    at: &[(f64, f64)],
    digits: usize,
    k: usize,
) -> Result<(), ReportError> {
    let gap = theme.px(6.0) as i32;
    let size = theme.tick * if k > 2 { 0.8 } else { 1.0 };
    let font = theme.font(size);
    let dy = center_nudge::<DB>(size);
    draw_all(
        chart,
        at.iter().map(|&(v, y)| {
            let (hp, dx) = if v >= 0.0 {
                (HPos::Left, gap)
            } else {
                (HPos::Right, -gap)
            };
            EmptyElement::at((v, y))
                + Text::new(
                    format_sig(v, digits),
                    (dx, dy),
                    font.clone().pos(Pos::new(hp, VPos::Center)),
                )
        }),
    )?;
    Ok(())
}
