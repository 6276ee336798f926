//! Pareto front of manufacturing cost versus a response limit, with the chosen design marked.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::common::{
    densify, draw_legend, draw_no_data, legend_marker, legend_room, xy_chart, Axes, Xy,
};
use super::elements::{draw_all, draw_one, figure_theme};
use crate::report::data::{check_finite_points, padded_range_with};
use crate::report::error::ReportError;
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
    /// Limits (x) where no design was found: drawn as crosses along the bottom of the chart, so a
    /// front that ends is seen to end rather than to stop being computed.
    #[serde(default)]
    pub infeasible: Vec<f64>,
}

impl ParetoData {
    /// Check finiteness; errors name the series.
    pub fn validate(&self) -> Result<(), ReportError> {
        check_finite_points("front", &self.front)?;
        check_finite_points("dominated", &self.dominated)?;
        let xs: Vec<(f64, f64)> = self.infeasible.iter().map(|&x| (x, 0.0)).collect();
        check_finite_points("infeasible", &xs)?;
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
    let theme = figure_theme(area)?;
    data.validate()?;
    let x = padded_range_with(
        data.all_points()
            .map(|p| p.0)
            .chain(data.infeasible.iter().copied()),
        0.06,
    );
    let y = padded_range_with(data.all_points().map(|p| p.1), 0.1);
    let front_label = data.front_label.as_deref().unwrap_or("Pareto front");
    let mut front = data.front.clone();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let labels = legend_labels(data, front_label);
    let pts = densify(&front, 10).into_iter().chain(data.all_points());
    let (y, legend_pos) = legend_room(area, &theme, &x, y, pts, &labels)?;
    let axes = Axes::numeric(&data.title, &data.x_label, &data.y_label, x, y);
    let mut chart = xy_chart(area, &theme, &axes)?;
    if data.all_points().next().is_none() && data.infeasible.is_empty() {
        return draw_no_data(&chart, &theme);
    }
    let grey = RGBColor(150, 150, 150);
    if !data.dominated.is_empty() {
        let r = theme.marker.saturating_sub(1).max(2);
        draw_all(
            &mut chart,
            data.dominated
                .iter()
                .map(|&p| Circle::new(p, r, grey.mix(0.6).filled())),
        )?
        .label("Other designs")
        .legend(legend_marker(grey, theme.marker, &theme));
    }
    let c = color(0);
    if !data.front.is_empty() {
        let line = LineSeries::new(front.iter().copied(), c.stroke_width(theme.line));
        draw_all(&mut chart, line)?;
        let r = theme.marker + 1;
        draw_all(
            &mut chart,
            front.iter().map(|&p| Circle::new(p, r, c.filled())),
        )?
        .label(front_label)
        .legend(legend_marker(c, theme.marker + 1, &theme));
    }
    if let Some(ch) = &data.chosen {
        draw_chosen(&mut chart, &theme, ch)?;
    }
    draw_infeasible(&mut chart, &theme, &data.infeasible)?;
    draw_legend(&mut chart, &theme, legend_pos)
}

/// The legend's entries, in drawing order: the dominated designs, the front, the chosen design and
/// the limits without a design, each when the figure has it.
fn legend_labels<'a>(data: &'a ParetoData, front_label: &'a str) -> Vec<&'a str> {
    let mut labels = Vec::new();
    if !data.dominated.is_empty() {
        labels.push("Other designs");
    }
    if !data.front.is_empty() {
        labels.push(front_label);
    }
    if let Some(c) = &data.chosen {
        labels.push(c.label.as_str());
    }
    if !data.infeasible.is_empty() {
        labels.push(INFEASIBLE_LABEL);
    }
    labels
}

/// Legend label of the limits without a design.
const INFEASIBLE_LABEL: &str = "no design found (infeasible)";

/// The limits without a design: red crosses along the bottom of the chart.
fn draw_infeasible<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    xs: &[f64],
) -> Result<(), ReportError> {
    if xs.is_empty() {
        return Ok(());
    }
    let y = chart.y_range();
    let at = y.start + 0.04 * (y.end - y.start);
    let red = RGBColor(200, 30, 30);
    let r = theme.marker + 2;
    let w = theme.px(12.0) as i32;
    let width = theme.px(2.0);
    draw_all(
        chart,
        xs.iter()
            .map(|&x| Cross::new((x, at), r, red.stroke_width(width))),
    )?
    .label(INFEASIBLE_LABEL)
    .legend(move |(x, y)| Cross::new((x + w, y), r, red.stroke_width(width)));
    Ok(())
}

impl ParetoData {
    /// Every point: the front, the other designs and the chosen design.
    fn all_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.front
            .iter()
            .chain(&self.dominated)
            .copied()
            .chain(self.chosen.as_ref().map(|c| (c.x, c.y)))
    }
}

/// The chosen design: a ringed marker (labelled in the legend) and its annotation on the side
/// of the chart with more room.
fn draw_chosen<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    ch: &ChosenDesign,
) -> Result<(), ReportError> {
    let x = chart.x_range();
    let r = theme.px(11.0);
    draw_one(
        chart,
        EmptyElement::at((ch.x, ch.y))
            + Circle::new((0, 0), r, ACCENT.stroke_width(theme.px(3.0)))
            + Circle::new((0, 0), theme.marker + 1, ACCENT.filled()),
    )?
    .label(ch.label.as_str())
    .legend(legend_marker(ACCENT, theme.marker + 2, theme));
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
    draw_one(
        chart,
        EmptyElement::at((ch.x, ch.y)) + Text::new(ch.label.clone(), (dx, -(r as i32)), style),
    )?;
    Ok(())
}
