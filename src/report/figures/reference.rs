//! Extra reference series drawn on top of a figure (e.g. points digitised from the paper).

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{draw_polyline, legend_line, legend_marker, Xy};
use crate::report::data::check_finite_points;
use crate::report::error::{draw_err, ReportError};
use crate::report::style::Theme;

/// How a reference series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReferenceStyle {
    /// Markers only (digitised points).
    #[default]
    Markers,
    /// Dashed line.
    Dashed,
    /// Solid line with markers.
    LineMarkers,
}

/// A labelled set of (x, y) points drawn over the main data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceSeries {
    /// Legend label, e.g. "Song et al. 2025, Fig. 7 (digitised)".
    pub label: String,
    /// Points in the figure's units.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    #[serde(default)]
    pub style: ReferenceStyle,
}

impl ReferenceSeries {
    /// Markers-only reference series.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        ReferenceSeries {
            label: label.into(),
            points,
            style: ReferenceStyle::Markers,
        }
    }
}

/// The points of every series, in order.
pub fn reference_points(refs: &[ReferenceSeries]) -> impl Iterator<Item = (f64, f64)> + '_ {
    refs.iter().flat_map(|r| r.points.iter().copied())
}

/// Reject non-finite reference points, naming the series.
pub fn check_references(refs: &[ReferenceSeries]) -> Result<(), ReportError> {
    for r in refs {
        check_finite_points(&format!("reference '{}'", r.label), &r.points)?;
    }
    Ok(())
}

/// Draw reference series with colours starting at `color0` (cross markers, dashed lines).
pub fn draw_references<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    refs: &[ReferenceSeries],
    colors: impl Fn(usize) -> RGBColor,
) -> Result<(), ReportError> {
    for (i, r) in refs.iter().enumerate() {
        if r.points.is_empty() {
            continue;
        }
        let c = colors(i);
        let m = theme.marker + 1;
        let dx = theme.px(12.0) as i32;
        match r.style {
            ReferenceStyle::Markers => {
                chart
                    .draw_series(
                        r.points
                            .iter()
                            .map(|&p| Cross::new(p, m + 1, c.stroke_width(theme.line))),
                    )
                    .map_err(draw_err)?
                    .label(r.label.as_str())
                    .legend(move |(x, y)| Cross::new((x + dx, y), m + 1, c.stroke_width(2)));
            }
            ReferenceStyle::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(
                        r.points.iter().copied(),
                        theme.px(10.0),
                        theme.px(6.0),
                        c.stroke_width(theme.line),
                    ))
                    .map_err(draw_err)?
                    .label(r.label.as_str())
                    .legend(legend_line(c, theme.line, theme));
            }
            ReferenceStyle::LineMarkers => {
                draw_polyline(chart, &r.points, c, theme.line)?;
                chart
                    .draw_series(r.points.iter().map(|&p| Circle::new(p, m, c.filled())))
                    .map_err(draw_err)?
                    .label(r.label.as_str())
                    .legend(legend_marker(c, m, theme));
            }
        }
    }
    Ok(())
}
