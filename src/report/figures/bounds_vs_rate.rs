//! Bounds of one or more metrics versus the deviation rate (tolerance as % of nominal).

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{densify, draw_legend, draw_no_data, legend_room, xy_chart, Axes, Xy};
use super::elements::{dashed, draw_all, draw_one, figure_theme};
use super::reference::{check_references, draw_references, reference_points, ReferenceSeries};
use crate::report::data::{check_finite, check_len, padded_range_with};
use crate::report::error::ReportError;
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
    /// Upper end of the outer enclosure per rate (see `outer_lower`).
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

/// Legend label of the entry explaining the bound markers.
const MARKER_NOTE: &str = "Upper / lower bound";
/// Legend label of the entry explaining the outer band.
const OUTER_NOTE: &str = "Outer enclosure (hatched: not verified)";
/// Grey of the legend entries that explain markers and hatching.
const NOTE_GREY: RGBColor = RGBColor(110, 110, 110);

/// Draw each band as a shaded region between dashed bound lines (▲ upper, × lower) with a
/// solid nominal line with dots; one legend entry per band plus one explaining the markers.
pub fn draw_bounds_vs_rate<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &BoundsVsRateData,
) -> Result<(), ReportError> {
    let theme = figure_theme(area)?;
    data.validate()?;

    let (x, y) = data_ranges(data);
    let lines = RateLines::new(&data.rates, &y);
    let empty = data.rates.is_empty() || data.bands.is_empty();
    let bands: Vec<&RateBand> = if empty {
        Vec::new()
    } else {
        data.bands.iter().collect()
    };
    let has_outer = bands.iter().any(|b| !b.outer_lower.is_empty());
    let labels = legend_labels(data, &bands, has_outer);
    let mut pts: Vec<(f64, f64)> = reference_points(&data.references).collect();
    for b in &bands {
        pts.extend(densify(&lines.line(&b.upper), 12));
        pts.extend(densify(&lines.line(&b.lower), 12));
    }
    let (y, legend_pos) = legend_room(area, &theme, &x, y, pts, &labels)?;

    let x_label = data.x_label.as_deref().unwrap_or("Deviation rate [%]");
    let axes = Axes::numeric(&data.title, x_label, &data.y_label, x, y);
    let mut chart = xy_chart(area, &theme, &axes)?;
    if bands.is_empty() && reference_points(&data.references).next().is_none() {
        return draw_no_data(&chart, &theme);
    }
    for (k, b) in bands.iter().enumerate() {
        if !b.outer_lower.is_empty() {
            draw_outer_band(&mut chart, b, &lines, color(k))?;
        }
        draw_band(&mut chart, &theme, b, &lines, color(k))?;
    }
    draw_legend_notes(&mut chart, &theme, !bands.is_empty(), has_outer)?;
    let nb = bands.len();
    draw_references(&mut chart, &theme, &data.references, |i| color(nb + i))?;
    draw_legend(&mut chart, &theme, legend_pos)
}

/// The x range (rates and references, padded) and the y range (the fixed one if valid, else
/// every band value and reference, padded) before legend room is made.
fn data_ranges(data: &BoundsVsRateData) -> (Range<f64>, Range<f64>) {
    let x = padded_range_with(
        data.rates
            .iter()
            .copied()
            .chain(reference_points(&data.references).map(|p| p.0)),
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
            .chain(reference_points(&data.references).map(|p| p.1)),
        0.08,
    );
    let y = match data.y_range {
        Some((a, b)) if a.is_finite() && b.is_finite() && a < b => a..b,
        _ => fitted,
    };
    (x, y)
}

/// The legend labels in the order the entries are drawn: bands, the marker note, the outer
/// note, references.
fn legend_labels<'d>(
    data: &'d BoundsVsRateData,
    bands: &[&'d RateBand],
    has_outer: bool,
) -> Vec<&'d str> {
    let mut labels: Vec<&str> = bands.iter().map(|b| b.label.as_str()).collect();
    if !bands.is_empty() {
        labels.push(MARKER_NOTE);
    }
    if has_outer {
        labels.push(OUTER_NOTE);
    }
    labels.extend(data.references.iter().map(|r| r.label.as_str()));
    labels
}

/// A band series as a polyline: points ordered by rate (so lines and polygons do not
/// zig-zag), values clamped to the y range.
struct RateLines<'d> {
    rates: &'d [f64],
    order: Vec<usize>,
    clamp: (f64, f64),
}

impl<'d> RateLines<'d> {
    fn new(rates: &'d [f64], y: &Range<f64>) -> Self {
        let mut order: Vec<usize> = (0..rates.len()).collect();
        order.sort_by(|&a, &b| rates[a].total_cmp(&rates[b]));
        RateLines {
            rates,
            order,
            clamp: (y.start, y.end),
        }
    }

    fn line(&self, v: &[f64]) -> Vec<(f64, f64)> {
        self.order
            .iter()
            .map(|&i| (self.rates[i], v[i].clamp(self.clamp.0, self.clamp.1)))
            .collect()
    }

    /// Whether the `i`-th point in rate order is marked not verified in `verified`.
    fn unverified(&self, verified: &[bool], i: usize) -> bool {
        verified.get(self.order[i]).is_some_and(|v| !v)
    }
}

/// The region between `upper` and `lower` as one polygon.
fn band_polygon(upper: &[(f64, f64)], lower: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut poly = upper.to_vec();
    poly.extend(lower.iter().rev());
    poly
}

/// The outer enclosure: a light fill, thin bound lines, and hatching around every rate that is
/// not verified.
fn draw_outer_band<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    b: &RateBand,
    lines: &RateLines<'_>,
    c: RGBColor,
) -> Result<(), ReportError> {
    let (ou, ol) = (lines.line(&b.outer_upper), lines.line(&b.outer_lower));
    draw_one(
        chart,
        Polygon::new(band_polygon(&ou, &ol), c.mix(0.07).filled()),
    )?;
    for bound in [&ou, &ol] {
        draw_all(
            chart,
            LineSeries::new(bound.iter().copied(), c.mix(0.5).stroke_width(1)),
        )?;
    }
    for i in 0..ou.len() {
        if lines.unverified(&b.verified, i) {
            draw_hatching(chart, &ou, &ol, i, c)?;
        }
    }
    Ok(())
}

/// Hatch the half-intervals on either side of the `i`-th rate between the outer bounds.
fn draw_hatching<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    ou: &[(f64, f64)],
    ol: &[(f64, f64)],
    i: usize,
    c: RGBColor,
) -> Result<(), ReportError> {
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
    let dx = span / lines as f64;
    let segs: Vec<Vec<(f64, f64)>> = (0..=lines)
        .map(|j| {
            let xa = x0 + j as f64 * dx - 0.5 * dx;
            let xb = xa + dx;
            let (xa, xb) = (xa.clamp(x0, x1), xb.clamp(x0, x1));
            vec![(xa, interpolate(ol, xa)), (xb, interpolate(ou, xb))]
        })
        .collect();
    draw_all(
        chart,
        segs.into_iter()
            .map(|pts| PathElement::new(pts, c.mix(0.8).stroke_width(1))),
    )?;
    Ok(())
}

/// One band: the labelled fill, dashed bounds with ▲ (upper) and × (lower) markers, and the
/// nominal line with dots if the band has one.
fn draw_band<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    b: &RateBand,
    lines: &RateLines<'_>,
    c: RGBColor,
) -> Result<(), ReportError> {
    let m = theme.marker;
    let (upper, lower) = (lines.line(&b.upper), lines.line(&b.lower));
    let has_nominal = !b.nominal.is_empty();
    let (lw, bh) = (theme.px(24.0) as i32, theme.px(7.0) as i32);
    let (dot, stroke) = (theme.px(4.0), theme.px(3.0));
    draw_one(
        chart,
        Polygon::new(band_polygon(&upper, &lower), c.mix(0.16).filled()),
    )?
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
        draw_all(
            chart,
            dashed(theme, bound.iter().copied(), c.stroke_width(theme.px(2.0))),
        )?;
    }
    draw_all(
        chart,
        upper
            .iter()
            .map(|&p| TriangleMarker::new(p, m + 2, c.filled())),
    )?;
    draw_all(
        chart,
        lower
            .iter()
            .map(|&p| Cross::new(p, m + 1, c.stroke_width(2))),
    )?;
    if has_nominal {
        let nominal = lines.line(&b.nominal);
        draw_all(
            chart,
            LineSeries::new(nominal.iter().copied(), c.stroke_width(theme.line)),
        )?;
        draw_all(
            chart,
            nominal.iter().map(|&p| Circle::new(p, m, c.filled())),
        )?;
    }
    Ok(())
}

/// The legend entries without data: the marker note (if there are bands) and the outer note
/// (if any band has an outer enclosure).
fn draw_legend_notes<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    markers: bool,
    outer: bool,
) -> Result<(), ReportError> {
    let (lw, bh) = (theme.px(24.0) as i32, theme.px(7.0) as i32);
    let (tri, cross) = (theme.px(6.0), theme.px(5.0));
    let grey = NOTE_GREY;
    if markers {
        draw_all(chart, std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label(MARKER_NOTE)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + TriangleMarker::new((lw / 4, -1), tri, grey.filled())
                    + Cross::new((3 * lw / 4, 0), cross, grey.stroke_width(2))
            });
    }
    if outer {
        draw_all(chart, std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label(OUTER_NOTE)
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -bh), (lw, bh)], grey.mix(0.12).filled())
                    + PathElement::new(vec![(0, bh), (lw / 2, -bh)], grey.stroke_width(1))
                    + PathElement::new(vec![(lw / 2, bh), (lw, -bh)], grey.stroke_width(1))
            });
    }
    Ok(())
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
