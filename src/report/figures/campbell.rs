//! Campbell diagram: natural-frequency bands against speed, the mesh-harmonic lines
//! f = k·z_p·n/60, the operating range shaded and the crossing-speed intervals marked.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use super::common::{
    draw_empty_panels, draw_polyline, header, xy_chart_with_y_area, y_label_area, Axes, Swatch, Xy,
};
use super::elements::{dashed, draw_all, draw_one, figure_theme};
use crate::report::data::{check_finite, check_len};
use crate::report::error::ReportError;
use crate::report::style::{color, Theme, INK};

/// One mode's band over the speeds of the range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampbellBand {
    /// Legend label, e.g. "f1".
    pub label: String,
    /// Nominal natural frequency at each speed, in Hz.
    pub nominal: Vec<f64>,
    /// Lower bound of the band at each speed, in Hz.
    pub lower: Vec<f64>,
    /// Upper bound of the band at each speed, in Hz.
    pub upper: Vec<f64>,
    /// Validated outer enclosure (or empty).
    #[serde(default)]
    pub outer_lower: Vec<f64>,
    /// Upper end of the outer enclosure at each speed, in Hz (see `outer_lower`).
    #[serde(default)]
    pub outer_upper: Vec<f64>,
}

/// A harmonic line f = slope·n through the origin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HarmonicLine {
    /// Label at the line's end, e.g. "1×".
    pub label: String,
    /// Frequency per speed \[Hz/rpm\].
    pub slope: f64,
}

/// A crossing-speed interval of one band (index into `bands`) and one harmonic line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CrossingMark {
    /// Index of the band in `bands`.
    pub band: usize,
    /// Label of the crossing, e.g. `f1 × 2`.
    pub label: String,
    /// Lowest speed of the crossing interval, in rpm.
    pub speed_lower: f64,
    /// Highest speed of the crossing interval, in rpm.
    pub speed_upper: f64,
    /// Nominal crossing speed and frequency (or none).
    #[serde(default)]
    pub nominal: Option<(f64, f64)>,
    /// Frequency at which the interval is drawn.
    pub frequency: f64,
}

/// Data of a Campbell diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampbellData {
    /// Figure title.
    pub title: String,
    /// Label of the speed axis.
    pub x_label: String,
    /// Label of the frequency axis.
    pub y_label: String,
    /// Speeds of the bands (ascending).
    pub speeds: Vec<f64>,
    /// The operating range (shaded).
    pub operating: (f64, f64),
    /// One band per mode.
    pub bands: Vec<CampbellBand>,
    /// The mesh harmonic lines.
    pub harmonics: Vec<HarmonicLine>,
    /// The crossing-speed intervals, drawn along their harmonic line.
    pub crossings: Vec<CrossingMark>,
}

impl CampbellData {
    /// Lengths and finiteness; errors name the band and series.
    pub fn validate(&self) -> Result<(), ReportError> {
        let n = self.speeds.len();
        check_finite("speeds", &self.speeds)?;
        check_finite("operating range", &[self.operating.0, self.operating.1])?;
        for b in &self.bands {
            for (what, v) in [
                ("nominal", &b.nominal),
                ("lower", &b.lower),
                ("upper", &b.upper),
            ] {
                let name = format!("{} {what}", b.label);
                check_len(&name, v, "speeds", n)?;
                check_finite(&name, v)?;
            }
            for (what, v) in [
                ("outer lower", &b.outer_lower),
                ("outer upper", &b.outer_upper),
            ] {
                if !v.is_empty() {
                    let name = format!("{} {what}", b.label);
                    check_len(&name, v, "speeds", n)?;
                    check_finite(&name, v)?;
                }
            }
        }
        for h in &self.harmonics {
            check_finite(&format!("harmonic {}", h.label), &[h.slope])?;
        }
        for c in &self.crossings {
            check_finite(
                &format!("crossing {}", c.label),
                &[c.speed_lower, c.speed_upper, c.frequency],
            )?;
            if c.band >= self.bands.len() {
                return Err(ReportError::InvalidData(format!(
                    "crossing {} names band {} of {}",
                    c.label,
                    c.band,
                    self.bands.len()
                )));
            }
        }
        Ok(())
    }
}

/// Groups of bands (indices) whose frequency ranges lie close together, lowest first: each gets a
/// panel of its own, so that bands hundreds of Hz apart do not squeeze a cluster of close ones
/// into a few pixels (a broken frequency axis).
fn clusters(data: &CampbellData) -> Vec<Cluster> {
    let span_of = |b: &CampbellBand| {
        let lo = b.lower.iter().chain(&b.outer_lower).copied();
        let hi = b.upper.iter().chain(&b.outer_upper).copied();
        (
            lo.fold(f64::INFINITY, f64::min),
            hi.fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let mut order: Vec<(usize, f64, f64)> = data
        .bands
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let (a, c) = span_of(b);
            (i, a, c)
        })
        .filter(|(_, a, c)| a.is_finite() && c.is_finite())
        .collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1));
    let total = match (order.first(), order.iter().map(|o| o.2).reduce(f64::max)) {
        (Some(f), Some(top)) => (top - f.1).max(f64::MIN_POSITIVE),
        _ => return Vec::new(),
    };
    let mut out: Vec<Cluster> = Vec::new();
    for (i, a, c) in order {
        match out.last_mut() {
            // A gap of more than a quarter of the whole spread breaks the axis.
            Some(last) if a - last.2 <= 0.25 * total => {
                last.0.push(i);
                last.2 = last.2.max(c);
            }
            _ => out.push((vec![i], a, c)),
        }
    }
    out
}

/// Grey of the operating-range strip.
const GREY: RGBColor = RGBColor(90, 90, 90);

/// A cluster of bands from [`clusters`]: the band indices and their frequency span.
type Cluster = (Vec<usize>, f64, f64);

/// Draw the diagram: one panel per cluster of bands (highest on top), sharing the speed axis; in
/// each, the operating range as a grey strip, each band filled (its outer enclosure lighter) with
/// its nominal line, the harmonic lines dashed and labelled, and each crossing as a translucent
/// vertical strip over its speed interval with a bar on the band and a dot at the nominal crossing.
pub fn draw_campbell<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &CampbellData,
) -> Result<(), ReportError> {
    let theme = figure_theme(area)?;
    data.validate()?;
    let body = header(area, &theme, &data.title, &legend_entries(data))?;
    let groups = clusters(data);
    if groups.is_empty() {
        return draw_empty_panels(&body, &theme, &data.x_label, &data.y_label);
    }
    let x = speed_axis(data);
    let panels = split_panels(&body, &groups);
    let last = groups.len() - 1;
    let axes = |pi: usize| {
        let bottom = pi == last;
        Axes::numeric(
            "",
            if bottom { data.x_label.as_str() } else { "" },
            &data.y_label,
            x.clone(),
            window(&groups[last - pi]),
        )
    };
    // Every panel gets the widest y label area, so that their speed axes line up.
    let mut y_area = 0;
    for (pi, panel) in panels.iter().enumerate() {
        y_area = y_area.max(y_label_area(panel, &theme, &axes(pi))?);
    }
    for (pi, panel) in panels.iter().enumerate() {
        draw_panel(panel, &theme, data, &groups[last - pi].0, &axes(pi), y_area)?;
    }
    Ok(())
}

/// The header's legend: one box per band, then the operating range, harmonics and crossings.
fn legend_entries(data: &CampbellData) -> Vec<(String, Swatch)> {
    let mut entries: Vec<(String, Swatch)> = data
        .bands
        .iter()
        .enumerate()
        .map(|(i, b)| (b.label.clone(), Swatch::Box(color(i), 0.45)))
        .collect();
    entries.push(("operating range".into(), Swatch::Box(GREY, 0.15)));
    entries.push(("mesh harmonics k·z_p·n/60".into(), Swatch::Dashed(INK)));
    entries.push(("crossing speeds (• nominal)".into(), Swatch::Outline(INK)));
    entries
}

/// The speed axis: the speeds and the operating range, padded (more on the right, for the
/// band labels), not below zero.
fn speed_axis(data: &CampbellData) -> Range<f64> {
    let (r0, r1) = data.operating;
    let (s0, s1) = (
        data.speeds.first().copied().unwrap_or(r0).min(r0),
        data.speeds.last().copied().unwrap_or(r1).max(r1),
    );
    let pad = (s1 - s0).max(1.0);
    (s0 - 0.05 * pad).max(0.0)..s1 + 0.09 * pad
}

/// The frequency window of a cluster: its span with 30 % room either side.
fn window(g: &Cluster) -> Range<f64> {
    let span = (g.2 - g.1).max(1e-3 * g.2.abs()).max(f64::MIN_POSITIVE);
    (g.1 - 0.3 * span)..(g.2 + 0.3 * span)
}

/// Split `body` into one panel per cluster, highest cluster on top. The x-axis labels live in
/// the bottom one; a panel with more bands is taller.
fn split_panels<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    groups: &[Cluster],
) -> Vec<DrawingArea<DB, Shift>> {
    let weights: Vec<f64> = groups
        .iter()
        .rev()
        .map(|g| 1.0 + g.0.len() as f64)
        .collect();
    let total: f64 = weights.iter().sum();
    let (_, bh) = body.dim_in_pixel();
    let mut breaks = Vec::new();
    let mut acc = 0.0;
    for wgt in &weights[..weights.len() - 1] {
        acc += wgt / total;
        breaks.push((acc * bh as f64) as i32);
    }
    body.split_by_breakpoints(Vec::<i32>::new(), breaks)
}

/// One panel of [`draw_campbell`]: the bands `members` on the frequency window `y`.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    theme: &Theme,
    data: &CampbellData,
    members: &[usize],
    axes: &Axes<'_>,
    y_area: u32,
) -> Result<(), ReportError> {
    let (x, y) = (axes.x.clone(), axes.y.clone());
    let mut chart = xy_chart_with_y_area(area, theme, axes, y_area)?;
    let (r0, r1) = data.operating;
    draw_one(
        &mut chart,
        Rectangle::new(
            [(r0.max(x.start), y.start), (r1.min(x.end), y.end)],
            GREY.mix(0.10).filled(),
        ),
    )?;
    let mine: Vec<&CrossingMark> = data
        .crossings
        .iter()
        .filter(|c| members.contains(&c.band))
        .collect();
    for c in &mine {
        let strip = [
            (c.speed_lower.max(x.start), y.start),
            (c.speed_upper.max(c.speed_lower).min(x.end), y.end),
        ];
        draw_one(
            &mut chart,
            Rectangle::new(strip, color(c.band).mix(0.14).filled()),
        )?;
    }
    for &i in members {
        draw_band(&mut chart, theme, data, i)?;
    }
    for hl in &data.harmonics {
        draw_harmonic(&mut chart, theme, hl)?;
    }
    // Labels go above the band, except on the panel's lowest band, whose labels go below it, so
    // that the labels of two close bands do not sit on each other's band.
    let level = |i: usize| data.bands[i].nominal.first().copied().unwrap_or(0.0);
    let lowest = members
        .iter()
        .copied()
        .min_by(|&a, &b| level(a).total_cmp(&level(b)));
    for c in &mine {
        let above = members.len() == 1 || Some(c.band) != lowest;
        draw_crossing(&mut chart, theme, c, above)?;
    }
    Ok(())
}

/// Band `i`: its outer enclosure (lighter), its fill, thin bound lines, the nominal line and
/// the label right of its last speed.
fn draw_band<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    data: &CampbellData,
    i: usize,
) -> Result<(), ReportError> {
    let x = chart.x_range();
    let line = |v: &[f64]| -> Vec<(f64, f64)> {
        data.speeds.iter().copied().zip(v.iter().copied()).collect()
    };
    let band_poly = |lo: &[f64], hi: &[f64]| -> Vec<(f64, f64)> {
        let mut p = line(hi);
        p.extend(line(lo).into_iter().rev());
        p
    };
    let b = &data.bands[i];
    let c = color(i);
    if !b.outer_lower.is_empty() {
        let poly = band_poly(&b.outer_lower, &b.outer_upper);
        draw_one(chart, Polygon::new(poly, c.mix(0.18).filled()))?;
    }
    draw_one(
        chart,
        Polygon::new(band_poly(&b.lower, &b.upper), c.mix(0.40).filled()),
    )?;
    for v in [&b.lower, &b.upper] {
        draw_polyline(chart, &line(v), c, 1)?;
    }
    draw_polyline(chart, &line(&b.nominal), c, theme.px(2.0))?;
    if let (Some(&n), Some(&f)) = (data.speeds.last(), b.nominal.last()) {
        let style = theme
            .bold(theme.tick)
            .color(&c)
            .pos(Pos::new(HPos::Left, VPos::Center));
        let at = (n + 0.01 * (x.end - x.start), f);
        draw_one(chart, Text::new(b.label.clone(), at, style))?;
    }
    Ok(())
}

/// A harmonic line (if it rises) where it crosses the panel's window, dashed, with its label
/// where it leaves the window (at the top, or near the right edge).
fn draw_harmonic<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    hl: &HarmonicLine,
) -> Result<(), ReportError> {
    let (x, y) = (chart.x_range(), chart.y_range());
    if hl.slope <= 0.0 {
        return Ok(());
    }
    // The part of the line inside the panel's window.
    let n0 = (y.start / hl.slope).max(x.start);
    let n1 = (y.end / hl.slope).min(x.end);
    if n0 >= n1 {
        return Ok(());
    }
    let style = INK.mix(0.7).stroke_width(theme.px(1.5));
    draw_all(
        chart,
        dashed(theme, [(n0, n0 * hl.slope), (n1, n1 * hl.slope)], style),
    )?;
    let exits_top = y.end / hl.slope <= x.end;
    let style = theme.font(theme.tick).pos(Pos::new(HPos::Left, VPos::Top));
    let (lx, ly) = if exits_top {
        (
            n1 + 0.004 * (x.end - x.start),
            y.end - 0.01 * (y.end - y.start),
        )
    } else {
        (n1 - 0.04 * (x.end - x.start), n1 * hl.slope)
    };
    draw_one(chart, Text::new(hl.label.clone(), (lx, ly), style))?;
    Ok(())
}

/// A crossing-speed interval: a thick bar on the band with end ticks, a dot at the nominal
/// crossing, and its label `above` the bar or below it.
fn draw_crossing<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    c: &CrossingMark,
    above: bool,
) -> Result<(), ReportError> {
    let y = chart.y_range();
    let bar = theme.px(6.0) as i32;
    let col = color(c.band);
    let (a, b) = (c.speed_lower, c.speed_upper.max(c.speed_lower));
    draw_one(
        chart,
        PathElement::new(
            vec![(a, c.frequency), (b, c.frequency)],
            col.stroke_width(theme.px(4.0)),
        ),
    )?;
    for xe in [a, b] {
        draw_one(
            chart,
            EmptyElement::at((xe, c.frequency))
                + PathElement::new(vec![(0, -bar), (0, bar)], INK.stroke_width(2)),
        )?;
    }
    if let Some(p) = c.nominal {
        draw_one(chart, Circle::new(p, theme.marker, INK.filled()))?;
    }
    let style = theme.font(theme.tick * 0.85).pos(Pos::new(
        HPos::Center,
        if above { VPos::Bottom } else { VPos::Top },
    ));
    let dy = 0.06 * (y.end - y.start);
    let at = (0.5 * (a + b), c.frequency + if above { dy } else { -dy });
    draw_one(chart, Text::new(c.label.clone(), at, style))?;
    Ok(())
}
