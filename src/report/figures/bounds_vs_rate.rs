//! Bounds of one or more metrics versus the deviation rate (tolerance as % of nominal).

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{densify, draw_legend, draw_no_data, legend_room, xy_chart, Axes};
use super::reference::{check_references, draw_references, ReferenceSeries};
use crate::report::data::{check_finite, check_len, padded_range_with};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::style::{color, Theme};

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

/// Draw each band as a shaded region between dashed bound lines (▲ upper, × lower) with a
/// solid nominal line with dots; one legend entry per band plus one explaining the markers.
pub fn draw_bounds_vs_rate<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &BoundsVsRateData,
) -> Result<(), ReportError> {
    ensure_fonts()?;
    data.validate()?;
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);

    let ref_pts = || {
        data.references
            .iter()
            .flat_map(|r| r.points.iter().copied())
    };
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

    // Order points by rate so lines and polygons do not zig-zag.
    let mut order: Vec<usize> = (0..data.rates.len()).collect();
    order.sort_by(|&a, &b| data.rates[a].total_cmp(&data.rates[b]));
    let line =
        |v: &[f64]| -> Vec<(f64, f64)> { order.iter().map(|&i| (data.rates[i], v[i])).collect() };
    let empty = data.rates.is_empty() || data.bands.is_empty();
    let bands: Vec<&RateBand> = if empty {
        Vec::new()
    } else {
        data.bands.iter().collect()
    };

    const MARKER_NOTE: &str = "Upper / lower bound";
    let mut labels: Vec<&str> = bands.iter().map(|b| b.label.as_str()).collect();
    if !bands.is_empty() {
        labels.push(MARKER_NOTE);
    }
    labels.extend(data.references.iter().map(|r| r.label.as_str()));
    let mut pts: Vec<(f64, f64)> = ref_pts().collect();
    for b in &bands {
        pts.extend(densify(&line(&b.upper), 12));
        pts.extend(densify(&line(&b.lower), 12));
    }
    let (y, legend_pos) = legend_room(area, &theme, &x, y, pts, &labels)?;

    let x_label = data.x_label.as_deref().unwrap_or("Deviation rate [%]");
    let mut chart = xy_chart(
        area,
        &theme,
        &Axes {
            title: &data.title,
            x_desc: x_label,
            y_desc: &data.y_label,
            x,
            y,
            category_width: None,
        },
    )?;
    if bands.is_empty() && ref_pts().next().is_none() {
        return draw_no_data(&chart, &theme);
    }

    let m = theme.marker;
    let lw = theme.px(24.0) as i32;
    let (bh, dot, tri, cross, stroke) = (
        theme.px(7.0) as i32,
        theme.px(4.0),
        theme.px(6.0),
        theme.px(5.0),
        theme.px(3.0),
    );
    for (k, b) in bands.iter().enumerate() {
        let c = color(k);
        let (upper, lower) = (line(&b.upper), line(&b.lower));
        let mut poly = upper.clone();
        poly.extend(lower.iter().rev());
        let has_nominal = !b.nominal.is_empty();
        chart
            .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.16).filled())))
            .map_err(draw_err)?
            .label(b.label.as_str())
            .legend(move |(x, y)| {
                // The nominal line and dot are invisible for a band without nominal.
                let nc = c.mix(if has_nominal { 1.0 } else { 0.0 });
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -bh), (lw, bh)], c.mix(0.3).filled())
                    + PathElement::new(vec![(0, 0), (lw, 0)], nc.stroke_width(stroke))
                    + Circle::new((lw / 2, 0), dot, nc.filled())
            });
        for bound in [&upper, &lower] {
            chart
                .draw_series(DashedLineSeries::new(
                    bound.iter().copied(),
                    theme.px(10.0),
                    theme.px(6.0),
                    c.stroke_width(theme.px(2.0)),
                ))
                .map_err(draw_err)?;
        }
        chart
            .draw_series(
                upper
                    .iter()
                    .map(|&p| TriangleMarker::new(p, m + 2, c.filled())),
            )
            .map_err(draw_err)?;
        chart
            .draw_series(
                lower
                    .iter()
                    .map(|&p| Cross::new(p, m + 1, c.stroke_width(2))),
            )
            .map_err(draw_err)?;
        if has_nominal {
            let nominal = line(&b.nominal);
            chart
                .draw_series(LineSeries::new(
                    nominal.iter().copied(),
                    c.stroke_width(theme.line),
                ))
                .map_err(draw_err)?;
            chart
                .draw_series(nominal.iter().map(|&p| Circle::new(p, m, c.filled())))
                .map_err(draw_err)?;
        }
    }
    if !bands.is_empty() {
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())
            .map_err(draw_err)?
            .label(MARKER_NOTE)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + TriangleMarker::new((lw / 4, -1), tri, grey.filled())
                    + Cross::new((3 * lw / 4, 0), cross, grey.stroke_width(2))
            });
    }
    let nb = bands.len();
    draw_references(&mut chart, &theme, &data.references, |i| color(nb + i))?;
    draw_legend(&mut chart, &theme, legend_pos)
}
