//! Pareto front of manufacturing cost versus a response limit, with the chosen design marked.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::common::{
    densify, draw_legend, draw_no_data, legend_marker, legend_room, xy_chart, Axes,
};
use crate::report::data::{check_finite_points, padded_range_with};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::style::{color, Theme, ACCENT};

/// The design picked from the front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChosenDesign {
    /// Limit value (x).
    pub x: f64,
    /// Cost (y).
    pub y: f64,
    /// Annotation next to the marker, e.g. "chosen: 12 µm limit"; also the legend label.
    pub label: String,
}

/// Data of a Pareto figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParetoData {
    /// Figure title.
    pub title: String,
    /// x-axis description with unit (the limit).
    pub x_label: String,
    /// y-axis description with unit (the cost).
    pub y_label: String,
    /// Non-dominated points (any order; drawn sorted by x).
    pub front: Vec<(f64, f64)>,
    /// Other evaluated designs, drawn faintly (may be empty).
    #[serde(default)]
    pub dominated: Vec<(f64, f64)>,
    /// The chosen design.
    #[serde(default)]
    pub chosen: Option<ChosenDesign>,
    /// Legend label of the front; `None` gives "Pareto front".
    #[serde(default)]
    pub front_label: Option<String>,
}

impl ParetoData {
    /// Check finiteness; errors name the series.
    pub fn validate(&self) -> Result<(), ReportError> {
        check_finite_points("front", &self.front)?;
        check_finite_points("dominated", &self.dominated)?;
        if let Some(c) = &self.chosen {
            check_finite_points("chosen", &[(c.x, c.y)])?;
        }
        Ok(())
    }
}

/// Draw the front as a line with markers, other designs as grey dots, the chosen design as a
/// large ringed marker with its label.
pub fn draw_pareto<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &ParetoData,
) -> Result<(), ReportError> {
    ensure_fonts()?;
    data.validate()?;
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);
    let all = || {
        data.front
            .iter()
            .chain(&data.dominated)
            .copied()
            .chain(data.chosen.as_ref().map(|c| (c.x, c.y)))
    };
    let x = padded_range_with(all().map(|p| p.0), 0.06);
    let y = padded_range_with(all().map(|p| p.1), 0.1);
    let front_label = data.front_label.as_deref().unwrap_or("Pareto front");
    let mut front = data.front.clone();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut labels = Vec::new();
    if !data.dominated.is_empty() {
        labels.push("Other designs");
    }
    if !front.is_empty() {
        labels.push(front_label);
    }
    if let Some(c) = &data.chosen {
        labels.push(c.label.as_str());
    }
    let pts = densify(&front, 10).into_iter().chain(all());
    let (y, legend_pos) = legend_room(area, &theme, &x, y, pts, &labels)?;
    let mut chart = xy_chart(
        area,
        &theme,
        &Axes {
            title: &data.title,
            x_desc: &data.x_label,
            y_desc: &data.y_label,
            x: x.clone(),
            y,
            category_width: None,
        },
    )?;
    if all().next().is_none() {
        return draw_no_data(&chart, &theme);
    }
    let grey = RGBColor(150, 150, 150);
    if !data.dominated.is_empty() {
        chart
            .draw_series(data.dominated.iter().map(|&p| {
                Circle::new(
                    p,
                    theme.marker.saturating_sub(1).max(2),
                    grey.mix(0.6).filled(),
                )
            }))
            .map_err(draw_err)?
            .label("Other designs")
            .legend(legend_marker(grey, theme.marker, &theme));
    }
    let c = color(0);
    if !data.front.is_empty() {
        chart
            .draw_series(LineSeries::new(
                front.iter().copied(),
                c.stroke_width(theme.line),
            ))
            .map_err(draw_err)?;
        chart
            .draw_series(
                front
                    .iter()
                    .map(|&p| Circle::new(p, theme.marker + 1, c.filled())),
            )
            .map_err(draw_err)?
            .label(front_label)
            .legend(legend_marker(c, theme.marker + 1, &theme));
    }
    if let Some(ch) = &data.chosen {
        let r = theme.px(11.0);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((ch.x, ch.y))
                    + Circle::new((0, 0), r, ACCENT.stroke_width(theme.px(3.0)))
                    + Circle::new((0, 0), theme.marker + 1, ACCENT.filled()),
            ))
            .map_err(draw_err)?
            .label(ch.label.as_str())
            .legend(legend_marker(ACCENT, theme.marker + 2, &theme));
        // Annotate to the side with more room.
        let right_half = (ch.x - x.start) / (x.end - x.start) > 0.6;
        let (hpos, dx) = if right_half {
            (HPos::Right, -(r as i32) - theme.px(6.0) as i32)
        } else {
            (HPos::Left, r as i32 + theme.px(6.0) as i32)
        };
        let style = theme
            .bold(theme.legend)
            .color(&ACCENT)
            .pos(Pos::new(hpos, VPos::Bottom));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((ch.x, ch.y))
                    + Text::new(ch.label.clone(), (dx, -(r as i32)), style),
            ))
            .map_err(draw_err)?;
    }
    draw_legend(&mut chart, &theme, legend_pos)
}
