//! Drawing steps several figures share: a figure's theme, one element or one series drawn
//! with the error mapped, the figures' dashed line, a line across the chart at an x value, and
//! the rows of a horizontal category (bar) chart.

use std::borrow::Borrow;
use std::ops::Range;

use plotters::chart::SeriesAnno;
use plotters::coord::Shift;
use plotters::element::{CoordMapper, Drawable, PointCollection};
use plotters::prelude::*;

use super::common::{draw_category_names, Axes, Xy};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::style::Theme;

/// The first step of every single-chart figure: load the fonts and give the theme for
/// `area`'s pixel size.
pub fn figure_theme<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
) -> Result<Theme, ReportError> {
    ensure_fonts()?;
    let (w, h) = area.dim_in_pixel();
    Ok(Theme::for_size(w, h))
}

/// Draw a series of elements on `chart`; returns the series annotation for legends.
pub fn draw_all<'a, 'c, DB, B, E, R, S>(
    chart: &'c mut ChartContext<'a, DB, Xy>,
    series: S,
) -> Result<&'c mut SeriesAnno<'a, DB>, ReportError>
where
    DB: DrawingBackend + 'a,
    B: CoordMapper,
    for<'b> &'b E: PointCollection<'b, (f64, f64), B>,
    E: Drawable<DB, B>,
    R: Borrow<E>,
    S: IntoIterator<Item = R>,
{
    chart.draw_series(series).map_err(draw_err)
}

/// Draw one element on `chart`; returns the series annotation for legends.
pub fn draw_one<'a, 'c, DB, B, E>(
    chart: &'c mut ChartContext<'a, DB, Xy>,
    element: E,
) -> Result<&'c mut SeriesAnno<'a, DB>, ReportError>
where
    DB: DrawingBackend + 'a,
    B: CoordMapper,
    for<'b> &'b E: PointCollection<'b, (f64, f64), B>,
    E: Drawable<DB, B>,
{
    draw_all(chart, std::iter::once(element))
}

/// The figures' dashed line through `points`: 10 px dashes with 6 px gaps (scaled).
pub fn dashed<I>(theme: &Theme, points: I, style: ShapeStyle) -> DashedLineSeries<I::IntoIter, u32>
where
    I: IntoIterator<Item = (f64, f64)>,
    I::IntoIter: Clone,
{
    DashedLineSeries::new(points, theme.px(10.0), theme.px(6.0), style)
}

/// The two ends of a vertical line at `x` across the chart's whole y range.
pub fn vertical<DB: DrawingBackend>(chart: &ChartContext<'_, DB, Xy>, x: f64) -> [(f64, f64); 2] {
    let yr = chart.y_range();
    [(x, yr.start), (x, yr.end)]
}

/// Draw a solid vertical line at `x` across the chart.
pub fn draw_vertical<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    x: f64,
    style: ShapeStyle,
) -> Result<(), ReportError> {
    let ends = vertical(chart, x);
    draw_one(chart, PathElement::new(ends.to_vec(), style))?;
    Ok(())
}

/// The rows of a horizontal category chart with `n` rows: row 0 is drawn on top.
#[derive(Debug, Clone, Copy)]
pub struct Rows {
    /// Number of rows.
    pub n: usize,
}

impl Rows {
    /// The y coordinate of row `i`: `n − 1 − i`, so the first row is on top.
    pub fn y(&self, i: usize) -> f64 {
        (self.n - 1 - i) as f64
    }

    /// The y range: `below` under the last row's centre to `above` under the first row's
    /// centre plus one (at least one row's room when there are none).
    pub fn range(&self, below: f64, above: f64) -> Range<f64> {
        -below..(self.n.max(1) as f64 - above)
    }

    /// The axes of a category chart: no title, the value axis `x`, the rows' range `y` and
    /// `category_width` reserved for the names.
    pub fn axes<'s>(
        &self,
        x_desc: &'s str,
        x: Range<f64>,
        y: Range<f64>,
        category_width: u32,
    ) -> Axes<'s> {
        Axes {
            title: "",
            x_desc,
            y_desc: "",
            x,
            y,
            category_width: Some(category_width),
        }
    }

    /// Draw the (shortened) category `names`, one per row, left of the plot.
    pub fn draw_names<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        chart: &ChartContext<'_, DB, Xy>,
        theme: &Theme,
        names: Vec<String>,
    ) -> Result<(), ReportError> {
        let labelled: Vec<(String, f64)> = names
            .into_iter()
            .zip((0..self.n).map(|i| self.y(i)))
            .collect();
        draw_category_names(area, chart, theme, &labelled)
    }
}

impl<'s> Axes<'s> {
    /// A numeric chart's axes (no category names).
    pub fn numeric(
        title: &'s str,
        x_desc: &'s str,
        y_desc: &'s str,
        x: Range<f64>,
        y: Range<f64>,
    ) -> Self {
        Axes {
            title,
            x_desc,
            y_desc,
            x,
            y,
            category_width: None,
        }
    }
}
