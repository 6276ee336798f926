//! Tornado chart: output swing when each parameter goes to its low/high limit, widest on top.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{
    category_labels, draw_category_names, draw_no_data, header, xy_chart, Axes, Swatch,
};
use crate::report::data::{check_finite, padded_range_with};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::numfmt::format_sig;
use crate::report::style::{color, Theme, INK};

/// One parameter's bar: output with the parameter at its lower and at its upper limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TornadoBar {
    /// Parameter name (with its unit if helpful).
    pub name: String,
    /// Output value with the parameter at its lower limit.
    pub low: f64,
    /// Output value with the parameter at its upper limit.
    pub high: f64,
}

/// Data of a tornado chart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TornadoData {
    /// Figure title.
    pub title: String,
    /// x-axis description: the output with unit.
    pub x_label: String,
    /// Output at nominal parameters (the bars' common origin).
    pub nominal: f64,
    /// Bars in any order; drawn sorted by |high − low|, widest on top.
    pub bars: Vec<TornadoBar>,
    /// Show at most this many bars (the widest); `None` shows all.
    #[serde(default)]
    pub max_bars: Option<usize>,
    /// Legend label of the lower-limit segments; `None` gives "Parameter at lower limit".
    #[serde(default)]
    pub low_label: Option<String>,
    /// Legend label of the upper-limit segments; `None` gives "Parameter at upper limit".
    #[serde(default)]
    pub high_label: Option<String>,
}

impl TornadoData {
    /// Check finiteness; errors name the parameter.
    pub fn validate(&self) -> Result<(), ReportError> {
        check_finite("nominal", &[self.nominal])?;
        for b in &self.bars {
            check_finite(&format!("{} (low/high)", b.name), &[b.low, b.high])?;
        }
        Ok(())
    }

    /// Bars sorted widest first, truncated to `max_bars`.
    pub fn sorted_bars(&self) -> Vec<&TornadoBar> {
        let mut bars: Vec<&TornadoBar> = self.bars.iter().collect();
        bars.sort_by(|a, b| (b.high - b.low).abs().total_cmp(&(a.high - a.low).abs()));
        if let Some(m) = self.max_bars {
            bars.truncate(m);
        }
        bars
    }
}

/// Draw the tornado chart.
pub fn draw_tornado<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &TornadoData,
) -> Result<(), ReportError> {
    ensure_fonts()?;
    data.validate()?;
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);
    let bars = data.sorted_bars();
    let n = bars.len();

    let lo_c = color(0);
    let hi_c = color(1);
    let low_label = data
        .low_label
        .as_deref()
        .unwrap_or("Parameter at lower limit");
    let high_label = data
        .high_label
        .as_deref()
        .unwrap_or("Parameter at upper limit");
    let nominal_label = format!("Nominal = {}", format_sig(data.nominal, 4));
    let body = header(
        area,
        &theme,
        &data.title,
        &[
            (low_label.to_string(), Swatch::Box(lo_c, 0.85)),
            (high_label.to_string(), Swatch::Box(hi_c, 0.85)),
            (nominal_label, Swatch::Line(INK)),
        ],
    )?;
    let names: Vec<String> = bars.iter().map(|b| b.name.clone()).collect();
    let (cat_w, names) = category_labels(&body, &theme, &names)?;
    let x = padded_range_with(
        bars.iter()
            .flat_map(|b| [b.low, b.high])
            .chain([data.nominal]),
        0.06,
    );
    // Row i (0 = widest) sits at y = n-1-i so the widest bar is on top.
    let y = -0.6..(n.max(1) as f64 - 0.4);
    let mut chart = xy_chart(
        &body,
        &theme,
        &Axes {
            title: "",
            x_desc: &data.x_label,
            y_desc: "",
            x,
            y,
            category_width: Some(cat_w),
        },
    )?;
    if n == 0 {
        return draw_no_data(&chart, &theme);
    }
    let half = 0.36;
    let row = |i: usize| (n - 1 - i) as f64;
    let seg = |i: usize, v: f64| [(data.nominal, row(i) - half), (v, row(i) + half)];
    chart
        .draw_series((0..n).map(|i| Rectangle::new(seg(i, bars[i].low), lo_c.mix(0.85).filled())))
        .map_err(draw_err)?;
    chart
        .draw_series((0..n).map(|i| Rectangle::new(seg(i, bars[i].high), hi_c.mix(0.85).filled())))
        .map_err(draw_err)?;
    let yr = chart.y_range();
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(data.nominal, yr.start), (data.nominal, yr.end)],
            INK.stroke_width(theme.px(2.0)),
        )))
        .map_err(draw_err)?;

    let labelled: Vec<(String, f64)> = names.into_iter().zip((0..n).map(row)).collect();
    draw_category_names(&body, &chart, &theme, &labelled)
}
