//! Bounds of one or more metrics versus the deviation rate (tolerance as % of nominal).

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{draw_legend, draw_no_data, normalise, xy_chart, Axes};
use super::reference::{check_references, draw_references, ReferenceSeries};
use crate::report::data::{check_finite, check_len, padded_range_with};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::style::{color, legend_corner, Theme};

/// One metric's band: lower/upper bound (and optionally nominal) at each rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RateBand {
    /// Metric name for the legend, e.g. "f1" or "mean mesh force".
    pub label: String,
    /// Lower bound per rate.
    pub lower: Vec<f64>,
    /// Nominal value per rate (or empty).
    #[serde(default)]
    pub nominal: Vec<f64>,
    /// Upper bound per rate.
    pub upper: Vec<f64>,
}

/// Data of a bounds-versus-deviation-rate figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundsVsRateData {
    /// Figure title.
    pub title: String,
    /// x-axis description; `None` gives "Deviation rate [%]".
    #[serde(default)]
    pub x_label: Option<String>,
    /// y-axis description with unit.
    pub y_label: String,
    /// Deviation rates [%].
    pub rates: Vec<f64>,
    /// One band per metric; all share the y axis.
    pub bands: Vec<RateBand>,
    /// Extra series (e.g. the paper's values).
    #[serde(default)]
    pub references: Vec<ReferenceSeries>,
}

impl BoundsVsRateData {
    /// Check lengths and finiteness; errors name the offending band and series.
    pub fn validate(&self) -> Result<(), ReportError> {
        let n = self.rates.len();
        check_finite("rates", &self.rates)?;
        for b in &self.bands {
            for (what, v) in [("lower", &b.lower), ("upper", &b.upper)] {
                let name = format!("{} {what}", b.label);
                check_len(&name, v, "rates", n)?;
                check_finite(&name, v)?;
            }
            if !b.nominal.is_empty() {
                let name = format!("{} nominal", b.label);
                check_len(&name, &b.nominal, "rates", n)?;
                check_finite(&name, &b.nominal)?;
            }
        }
        check_references(&self.references)
    }
}

/// Draw each band as a shaded region with dashed bound lines and a nominal line with markers.
pub fn draw_bounds_vs_rate<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &BoundsVsRateData,
) -> Result<(), ReportError> {
    ensure_fonts()?;
    data.validate()?;
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);

    let ref_pts = || data.references.iter().flat_map(|r| r.points.iter().copied());
    let x = padded_range_with(
        data.rates.iter().copied().chain(ref_pts().map(|p| p.0)),
        0.04,
    );
    let y = padded_range_with(
        data.bands
            .iter()
            .flat_map(|b| b.lower.iter().chain(&b.upper).chain(&b.nominal))
            .copied()
            .chain(ref_pts().map(|p| p.1)),
        0.08,
    );
    let x_label = data.x_label.as_deref().unwrap_or("Deviation rate [%]");
    let mut chart = xy_chart(
        area,
        &theme,
        &Axes {
            title: &data.title,
            x_desc: x_label,
            y_desc: &data.y_label,
            x: x.clone(),
            y: y.clone(),
            category_width: None,
        },
    )?;
    let empty = data.rates.is_empty() || data.bands.is_empty();
    if empty && ref_pts().next().is_none() {
        return draw_no_data(&chart, &theme);
    }

    // Order points by rate so lines and polygons do not zig-zag.
    let mut order: Vec<usize> = (0..data.rates.len()).collect();
    order.sort_by(|&a, &b| data.rates[a].total_cmp(&data.rates[b]));
    let r = |i: usize| data.rates[i];
    let m = theme.marker;
    for (k, b) in data.bands.iter().enumerate() {
        if empty {
            break;
        }
        let c = color(k);
        let mut poly: Vec<(f64, f64)> = order.iter().map(|&i| (r(i), b.upper[i])).collect();
        poly.extend(order.iter().rev().map(|&i| (r(i), b.lower[i])));
        chart
            .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.16).filled())))
            .map_err(draw_err)?;
        let bound_style = c.stroke_width(theme.px(2.0));
        for (bound, upper) in [(&b.upper, true), (&b.lower, false)] {
            let pts: Vec<(f64, f64)> = order.iter().map(|&i| (r(i), bound[i])).collect();
            chart
                .draw_series(DashedLineSeries::new(
                    pts.iter().copied(),
                    theme.px(10.0),
                    theme.px(6.0),
                    bound_style,
                ))
                .map_err(draw_err)?;
            let series = chart
                .draw_series(pts.iter().map(|&p| {
                    if upper {
                        TriangleMarker::new(p, m + 2, c.filled()).into_dyn()
                    } else {
                        Cross::new(p, m + 1, c.stroke_width(2)).into_dyn()
                    }
                }))
                .map_err(draw_err)?;
            if upper {
                let lw = theme.px(24.0) as i32;
                series
                    .label(format!("{} bounds", b.label))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + lw, y + 6)], c.mix(0.3).filled())
                    });
            }
        }
        if !b.nominal.is_empty() {
            let pts: Vec<(f64, f64)> = order.iter().map(|&i| (r(i), b.nominal[i])).collect();
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    c.stroke_width(theme.line),
                ))
                .map_err(draw_err)?;
            let lw = theme.px(24.0) as i32;
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, m, c.filled())))
                .map_err(draw_err)?
                .label(format!("{} nominal", b.label))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (lw, 0)], c.stroke_width(3))
                        + Circle::new((lw / 2, 0), 4, c.filled())
                });
        }
    }
    let nb = data.bands.len();
    draw_references(&mut chart, &theme, &data.references, |i| color(nb + i))?;

    let pts = data.bands.iter().flat_map(|b| {
        order.iter().flat_map(move |&i| {
            [(r(i), b.upper[i]), (r(i), b.lower[i])]
                .into_iter()
                .chain(b.nominal.get(i).map(|&v| (r(i), v)))
        })
    });
    let pts = pts
        .chain(ref_pts())
        .map(|p| normalise(&x, &y, p))
        .collect::<Vec<_>>();
    draw_legend(&mut chart, &theme, legend_corner(pts))
}
