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
    /// Validated outer enclosure per rate (or empty for none), drawn as a lighter band.
    #[serde(default)]
    pub outer_lower: Vec<f64>,
    #[serde(default)]
    pub outer_upper: Vec<f64>,
    /// Whether each rate's bounds are verified (or empty: all are); the outer band is hatched
    /// around the rates that are not.
    #[serde(default)]
    pub verified: Vec<bool>,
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
    /// A fixed y range (`None`: fit the data). Band values beyond it are drawn at its edge, so a
    /// huge outer enclosure at one point does not flatten the rest; the caption should say so.
    #[serde(default)]
    pub y_range: Option<(f64, f64)>,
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
            for (what, v) in [
                ("nominal", &b.nominal),
                ("outer lower", &b.outer_lower),
                ("outer upper", &b.outer_upper),
            ] {
                if !v.is_empty() {
                    let name = format!("{} {what}", b.label);
                    check_len(&name, v, "rates", n)?;
                    check_finite(&name, v)?;
                }
            }
            if b.outer_lower.len() != b.outer_upper.len() {
                check_len(
                    &format!("{} outer upper", b.label),
                    &b.outer_upper,
                    "outer lower",
                    b.outer_lower.len(),
                )?;
            }
            if !b.verified.is_empty() && b.verified.len() != n {
                return Err(ReportError::LengthMismatch {
                    series: format!("{} verified", b.label),
                    reference: "rates".into(),
                    expected: n,
                    found: b.verified.len(),
                });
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
    let fitted = padded_range_with(
        data.bands
            .iter()
            .flat_map(|b| {
                b.lower
                    .iter()
                    .chain(&b.upper)
                    .chain(&b.nominal)
                    .chain(&b.outer_lower)
                    .chain(&b.outer_upper)
            })
            .copied()
            .chain(ref_pts().map(|p| p.1)),
        0.08,
    );
    let y = match data.y_range {
        Some((a, b)) if a.is_finite() && b.is_finite() && a < b => a..b,
        _ => fitted,
    };
    let (clamp_lo, clamp_hi) = (y.start, y.end);

    // Order points by rate so lines and polygons do not zig-zag.
    let mut order: Vec<usize> = (0..data.rates.len()).collect();
    order.sort_by(|&a, &b| data.rates[a].total_cmp(&data.rates[b]));
    let line = |v: &[f64]| -> Vec<(f64, f64)> {
        order
            .iter()
            .map(|&i| (data.rates[i], v[i].clamp(clamp_lo, clamp_hi)))
            .collect()
    };
    let empty = data.rates.is_empty() || data.bands.is_empty();
    let bands: Vec<&RateBand> = if empty {
        Vec::new()
    } else {
        data.bands.iter().collect()
    };

    const MARKER_NOTE: &str = "Upper / lower bound";
    const OUTER_NOTE: &str = "Outer enclosure (hatched: not verified)";
    let has_outer = bands.iter().any(|b| !b.outer_lower.is_empty());
    let mut labels: Vec<&str> = bands.iter().map(|b| b.label.as_str()).collect();
    if !bands.is_empty() {
        labels.push(MARKER_NOTE);
    }
    if has_outer {
        labels.push(OUTER_NOTE);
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
        if !b.outer_lower.is_empty() {
            let (ou, ol) = (line(&b.outer_upper), line(&b.outer_lower));
            let mut poly = ou.clone();
            poly.extend(ol.iter().rev());
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.07).filled())))
                .map_err(draw_err)?;
            for bound in [&ou, &ol] {
                chart
                    .draw_series(LineSeries::new(
                        bound.iter().copied(),
                        c.mix(0.5).stroke_width(1),
                    ))
                    .map_err(draw_err)?;
            }
            let hatched = |i: usize| b.verified.get(order[i]).is_some_and(|v| !v);
            for i in 0..ou.len() {
                // Hatch the half-intervals on either side of a rate that is not verified.
                if !hatched(i) {
                    continue;
                }
                let x0 = if i > 0 {
                    0.5 * (ou[i - 1].0 + ou[i].0)
                } else {
                    ou[i].0
                };
                let x1 = if i + 1 < ou.len() {
                    0.5 * (ou[i].0 + ou[i + 1].0)
                } else {
                    ou[i].0
                };
                let lines = 6;
                let span = (x1 - x0).max(f64::MIN_POSITIVE);
                let at = |v: &[(f64, f64)], x: f64| -> f64 { interpolate(v, x) };
                let dx = span / lines as f64;
                let segs: Vec<Vec<(f64, f64)>> = (0..=lines)
                    .map(|j| {
                        let xa = x0 + j as f64 * dx - 0.5 * dx;
                        let xb = xa + dx;
                        let (xa, xb) = (xa.clamp(x0, x1), xb.clamp(x0, x1));
                        vec![(xa, at(&ol, xa)), (xb, at(&ou, xb))]
                    })
                    .collect();
                chart
                    .draw_series(
                        segs.into_iter()
                            .map(|pts| PathElement::new(pts, c.mix(0.8).stroke_width(1))),
                    )
                    .map_err(draw_err)?;
            }
        }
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
    if has_outer {
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())
            .map_err(draw_err)?
            .label(OUTER_NOTE)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -bh), (lw, bh)], grey.mix(0.12).filled())
                    + PathElement::new(vec![(0, bh), (lw / 2, -bh)], grey.stroke_width(1))
                    + PathElement::new(vec![(lw / 2, bh), (lw, -bh)], grey.stroke_width(1))
            });
    }
    let nb = bands.len();
    draw_references(&mut chart, &theme, &data.references, |i| color(nb + i))?;
    draw_legend(&mut chart, &theme, legend_pos)
}

/// Linear interpolation of a polyline sorted by x (clamped at its ends).
fn interpolate(v: &[(f64, f64)], x: f64) -> f64 {
    match v.iter().position(|p| p.0 >= x) {
        None => v.last().map_or(0.0, |p| p.1),
        Some(0) => v[0].1,
        Some(i) => {
            let (a, b) = (v[i - 1], v[i]);
            if b.0 > a.0 {
                a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
            } else {
                b.1
            }
        }
    }
}
