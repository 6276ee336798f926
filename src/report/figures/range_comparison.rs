//! Interval bound versus brute-force (sampled) range, one row per output or case.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{
    category_labels, draw_category_names, draw_no_data, header, xy_chart, Axes, Swatch,
};
use crate::report::data::{check_finite, padded_range_with};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::style::{color, Theme, ACCENT, INK};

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
    ensure_fonts()?;
    data.validate()?;
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);
    let n = data.items.len();
    let (bc, rc) = (color(0), color(6));
    let misses: Vec<usize> = (0..n)
        .filter(|&i| {
            let it = &data.items[i];
            let (bl, bu) = (it.bound.0.min(it.bound.1), it.bound.0.max(it.bound.1));
            let (rl, ru) = (
                it.reference.0.min(it.reference.1),
                it.reference.0.max(it.reference.1),
            );
            // Misses below 0.1 % of the sampled width are round-off / fit noise, not a finding.
            let tol = MISS_TOLERANCE * (ru - rl).max(f64::EPSILON * rl.abs().max(ru.abs()));
            rl < bl - tol || ru > bu + tol
        })
        .collect();
    let mut entries = vec![
        (
            data.bound_label
                .as_deref()
                .unwrap_or("Interval bound (surrogate)")
                .to_string(),
            Swatch::Box(bc, 0.55),
        ),
        (
            data.reference_label
                .as_deref()
                .unwrap_or("Brute-force range (sampling)")
                .to_string(),
            Swatch::Box(rc, 0.75),
        ),
    ];
    if data.items.iter().any(|i| i.nominal.is_some()) {
        entries.push(("Nominal".to_string(), Swatch::Line(INK)));
    }
    if !misses.is_empty() {
        entries.push((
            "Bound misses part of sampled range".to_string(),
            Swatch::Outline(ACCENT),
        ));
    }
    let body = header(area, &theme, &data.title, &entries)?;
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
    let mut chart = xy_chart(
        &body,
        &theme,
        &Axes {
            title: "",
            x_desc: &data.x_label,
            y_desc: "",
            x,
            y: -0.6..(n.max(1) as f64 - 0.4),
            category_width: Some(cat_w),
        },
    )?;
    if n == 0 {
        return draw_no_data(&chart, &theme);
    }
    let row = |i: usize| (n - 1 - i) as f64;
    let rect = |y0: f64, y1: f64, (a, b): (f64, f64)| [(a.min(b), y0), (a.max(b), y1)];
    chart
        .draw_series(data.items.iter().enumerate().map(|(i, it)| {
            Rectangle::new(
                rect(row(i) + 0.02, row(i) + 0.36, it.bound),
                bc.mix(0.55).filled(),
            )
        }))
        .map_err(draw_err)?;
    chart
        .draw_series(data.items.iter().enumerate().map(|(i, it)| {
            Rectangle::new(
                rect(row(i) - 0.36, row(i) - 0.02, it.reference),
                rc.mix(0.75).filled(),
            )
        }))
        .map_err(draw_err)?;
    chart
        .draw_series(misses.iter().map(|&i| {
            Rectangle::new(
                rect(row(i) + 0.02, row(i) + 0.36, data.items[i].bound),
                ACCENT.stroke_width(theme.px(2.5)),
            )
        }))
        .map_err(draw_err)?;
    chart
        .draw_series(data.items.iter().enumerate().filter_map(|(i, it)| {
            it.nominal.map(|v| {
                PathElement::new(
                    vec![(v, row(i) - 0.42), (v, row(i) + 0.42)],
                    INK.stroke_width(theme.px(2.5)),
                )
            })
        }))
        .map_err(draw_err)?;
    let labelled: Vec<(String, f64)> = names.into_iter().zip((0..n).map(row)).collect();
    draw_category_names(&body, &chart, &theme, &labelled)
}
