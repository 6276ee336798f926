//! Allocation bar chart: one value per parameter (cost share, or tolerance half-width relative
//! to its allowed range), optionally several series side by side (e.g. before / after).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::common::{
    category_labels, draw_category_names, draw_no_data, header, xy_chart, Axes, Swatch,
};
use crate::report::data::{check_finite, check_len, include, padded_range_with};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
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
    ensure_fonts()?;
    data.validate()?;
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);
    let n = data.categories.len();
    let k = data.series.len();

    let mut entries: Vec<(String, Swatch)> = if k > 1 {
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
    let body = header(area, &theme, &data.title, &entries)?;
    let (cat_w, names) = category_labels(&body, &theme, &data.categories)?;

    let values = || data.series.iter().flat_map(|s| s.values.iter().copied());
    let digits = data.value_digits.unwrap_or(3);
    // Room on the right (and left, for negatives) for the printed values.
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
    let mut chart = xy_chart(
        &body,
        &theme,
        &Axes {
            title: "",
            x_desc: &data.x_label,
            y_desc: "",
            x,
            y: -0.55..(n.max(1) as f64 - 0.45),
            category_width: Some(cat_w),
        },
    )?;
    if n == 0 || k == 0 {
        return draw_no_data(&chart, &theme);
    }
    let row = |i: usize| (n - 1 - i) as f64;
    let band = 0.8;
    let sub = band / k as f64;
    for (j, s) in data.series.iter().enumerate() {
        let c = color(j);
        // Series 0 on top within the row.
        let y_hi = |i: usize| row(i) + band / 2.0 - sub * j as f64;
        chart
            .draw_series(s.values.iter().enumerate().map(|(i, &v)| {
                Rectangle::new(
                    [(0.0, y_hi(i) - sub * 0.92), (v, y_hi(i))],
                    c.mix(0.85).filled(),
                )
            }))
            .map_err(draw_err)?;
        if digits > 0 {
            let gap = theme.px(6.0) as i32;
            let size = theme.tick * if k > 2 { 0.8 } else { 1.0 };
            let font = theme.font(size);
            let dy = super::common::center_nudge::<DB>(size);
            chart
                .draw_series(s.values.iter().enumerate().map(|(i, &v)| {
                    let (hp, dx) = if v >= 0.0 {
                        (HPos::Left, gap)
                    } else {
                        (HPos::Right, -gap)
                    };
                    EmptyElement::at((v, y_hi(i) - sub * 0.46))
                        + Text::new(
                            format_sig(v, digits),
                            (dx, dy),
                            font.clone().pos(Pos::new(hp, VPos::Center)),
                        )
                }))
                .map_err(draw_err)?;
        }
    }
    let zero_style = INK.stroke_width(theme.px(1.5));
    let yr = chart.y_range();
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, yr.start), (0.0, yr.end)],
            zero_style,
        )))
        .map_err(draw_err)?;
    if let Some(r) = &data.reference {
        chart
            .draw_series(DashedLineSeries::new(
                [(r.value, yr.start), (r.value, yr.end)],
                theme.px(10.0),
                theme.px(6.0),
                ACCENT.stroke_width(theme.px(2.5)),
            ))
            .map_err(draw_err)?;
    }
    let labelled: Vec<(String, f64)> = names.into_iter().zip((0..n).map(row)).collect();
    draw_category_names(&body, &chart, &theme, &labelled)
}
