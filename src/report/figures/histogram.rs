//! Distribution of outputs over the manufactured parts at one design: one panel per output
//! with a density histogram of the surrogate values, the true-model values as a step outline
//! on the same bins, the constraint's limit as a dashed vertical line and the inadmissible
//! side shaded.
//!
//! # Binning
//!
//! The bin width follows the Freedman–Diaconis rule on the surrogate values (the larger
//! sample),
//!
//! ```text
//! h = 2 · IQR · n^(−1/3)      [unit of the output]
//! ```
//!
//! (Freedman & Diaconis 1981, "On the histogram as a density estimator: L2 theory",
//! Z. Wahrscheinlichkeitstheorie verw. Gebiete 57, 453–476), with IQR the interquartile range
//! (quantiles by linear interpolation between order statistics). The bins cover the padded
//! range of values ∪ true values ∪ {limit}, so the limit line is always in view; their number
//! `⌈span / h⌉` is clamped to [`MIN_BINS`]…[`MAX_BINS`] (a zero IQR gives the maximum). The bins
//! are then shifted (by less than one width, one bin added) so that the limit is a bin edge: no bar
//! straddles the limit, so a bar drawn in the inadmissible zone holds only inadmissible parts, and
//! the axis spans the bins.
//!
//! # Density
//!
//! Bin `i` of width `w` holding `c_i` of `n` values has height `c_i / (n · w)` [1/unit], so
//! each histogram integrates to one and the two samples compare directly whatever their sizes.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{
    draw_empty_panels, draw_legend, draw_no_data, draw_polyline, legend_box, legend_dashed,
    legend_line, legend_room, panel_cells, titled_panel, with_unit, xy_chart, Axes, Xy,
};
use super::elements::{dashed, draw_all, draw_one};
use crate::report::data::{check_finite, padded_range};
use crate::report::error::ReportError;
use crate::report::fonts::ensure_fonts;
use crate::report::style::{color, Theme, ACCENT};

/// Fewest bins a panel gets.
pub const MIN_BINS: usize = 10;
/// Most bins a panel gets.
pub const MAX_BINS: usize = 60;

/// One output's distribution over the parts at a design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistogramPanel {
    /// Panel title, e.g. "min_backlash_4000rpm".
    pub output: String,
    /// Unit of the output, e.g. "µm" (may be empty).
    #[serde(default)]
    pub unit: String,
    /// Surrogate values at many parts (thousands).
    pub values: Vec<f64>,
    /// True-model values at a few hundred parts (may be empty).
    #[serde(default)]
    pub true_values: Vec<f64>,
    /// The constraint's limit (vertical line).
    pub limit: f64,
    /// `true`: the admissible side is value ≤ limit; `false`: value ≥ limit.
    pub upper: bool,
    /// Second title line, e.g. the estimated probability of admissibility (may be empty).
    #[serde(default)]
    pub note: String,
}

/// Data of a histogram figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistogramData {
    /// Figure title.
    pub title: String,
    /// One panel per output.
    pub panels: Vec<HistogramPanel>,
}

impl HistogramData {
    /// Check finiteness of the values, true values and limit; errors name the output.
    pub fn validate(&self) -> Result<(), ReportError> {
        for p in &self.panels {
            check_finite(&format!("{} values", p.output), &p.values)?;
            check_finite(&format!("{} true values", p.output), &p.true_values)?;
            check_finite(&format!("{} limit", p.output), &[p.limit])?;
        }
        Ok(())
    }
}

/// Equal-width bins over a range.
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    /// Left edge of the first bin.
    pub start: f64,
    /// Width of every bin.
    pub width: f64,
    /// Number of bins.
    pub count: usize,
}

impl Bins {
    /// Freedman–Diaconis bins over `range` for the sample `values` (see the module docs).
    pub fn freedman_diaconis(values: &[f64], range: Range<f64>) -> Self {
        let span = range.end - range.start;
        let h = 2.0 * interquartile_range(values) / (values.len() as f64).cbrt();
        let count = if h > 0.0 && h.is_finite() {
            ((span / h).ceil() as usize).clamp(MIN_BINS, MAX_BINS)
        } else {
            MAX_BINS
        };
        Bins {
            start: range.start,
            width: span / count as f64,
            count,
        }
    }

    /// The same bins shifted left by less than one width (one bin added) so that `edge` is a bin
    /// edge; unchanged if it already is one or lies outside them.
    pub fn with_edge_at(self, edge: f64) -> Self {
        let end = self.start + self.width * self.count as f64;
        let inside = self.width > 0.0 && (self.start..=end).contains(&edge);
        if !inside {
            return self;
        }
        let shift = (edge - self.start).rem_euclid(self.width);
        if shift < 1e-12 * self.width || self.width - shift < 1e-12 * self.width {
            return self;
        }
        Bins {
            start: self.start - (self.width - shift),
            width: self.width,
            count: self.count + 1,
        }
    }

    /// From the left edge of the first bin to the right edge of the last.
    pub fn span(&self) -> Range<f64> {
        self.start..self.start + self.width * self.count as f64
    }

    /// Left and right edge of bin `i`.
    pub fn edges(&self, i: usize) -> (f64, f64) {
        let left = self.start + self.width * i as f64;
        (left, left + self.width)
    }

    /// Density of `values` in each bin [1/unit]: count / (n · width). Values outside the bins
    /// go to the nearest end bin.
    pub fn density(&self, values: &[f64]) -> Vec<f64> {
        let mut counts = vec![0usize; self.count];
        for v in values {
            let i = ((v - self.start) / self.width).floor().max(0.0) as usize;
            counts[i.min(self.count - 1)] += 1;
        }
        let norm = values.len() as f64 * self.width;
        counts.into_iter().map(|c| c as f64 / norm).collect()
    }
}

/// Interquartile range Q3 − Q1, quantiles by linear interpolation; 0 for fewer than 2 values.
pub fn interquartile_range(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let pos = p * (s.len() - 1) as f64;
        let (i, f) = (pos.floor() as usize, pos.fract());
        let next = s[(i + 1).min(s.len() - 1)];
        s[i] + f * (next - s[i])
    };
    q(0.75) - q(0.25)
}

/// Step outline of a density histogram from the baseline up and back down, over the bins
/// from the first to the last non-empty one (none if all are empty).
fn step_outline(bins: &Bins, density: &[f64]) -> Vec<(f64, f64)> {
    let (Some(first), Some(last)) = (
        density.iter().position(|&d| d > 0.0),
        density.iter().rposition(|&d| d > 0.0),
    ) else {
        return Vec::new();
    };
    let mut pts = Vec::with_capacity(2 * (last - first) + 4);
    pts.push((bins.edges(first).0, 0.0));
    for (i, &d) in density.iter().enumerate().take(last + 1).skip(first) {
        let (l, r) = bins.edges(i);
        pts.push((l, d));
        pts.push((r, d));
    }
    pts.push((bins.edges(last).1, 0.0));
    pts
}

/// Draw the histogram panels under a common title.
pub fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &HistogramData,
) -> Result<(), ReportError> {
    ensure_fonts()?;
    data.validate()?;
    let (cells, pt) = panel_cells(area, &data.title, data.panels.len())?;
    if data.panels.is_empty() {
        return draw_empty_panels(&cells[0], &pt, "Value", "Density");
    }
    for (p, cell) in data.panels.iter().zip(&cells) {
        let body = titled_panel(cell, &pt, &p.output, &p.note)?;
        draw_panel(&body, &pt, p)?;
    }
    Ok(())
}

/// One panel: shading, surrogate bars, true-model outline, limit line, legend.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pt: &Theme,
    p: &HistogramPanel,
) -> Result<(), ReportError> {
    let (x_desc, y_desc) = axis_descriptions(p);
    let x = padded_range(
        p.values
            .iter()
            .chain(&p.true_values)
            .copied()
            .chain([p.limit]),
    );
    if p.values.is_empty() {
        let axes = Axes::numeric("", &x_desc, &y_desc, x, 0.0..1.0);
        let chart = xy_chart(area, pt, &axes)?;
        return draw_no_data(&chart, pt);
    }
    let bins = Bins::freedman_diaconis(&p.values, x).with_edge_at(p.limit);
    let x = bins.span();
    let axes = |y: Range<f64>| Axes::numeric("", &x_desc, &y_desc, x.clone(), y);
    let surrogate = bins.density(&p.values);
    let truth = (!p.true_values.is_empty()).then(|| bins.density(&p.true_values));
    let top = surrogate
        .iter()
        .chain(truth.iter().flatten())
        .copied()
        .fold(0.0, f64::max);

    let labels = legend_labels(p, truth.is_some());
    let shown: Vec<&str> = labels.iter().map(String::as_str).collect();
    let occupied = occupied_points(&bins, &surrogate, truth.as_deref(), p.limit, top);
    let (y, pos) = legend_room(area, pt, &x, 0.0..top * 1.08, occupied, &shown)?;

    let mut chart = xy_chart(area, pt, &axes(y.clone()))?;
    let (bad_lo, bad_hi) = if p.upper {
        (p.limit, x.end)
    } else {
        (x.start, p.limit)
    };
    draw_one(
        &mut chart,
        Rectangle::new(
            [(bad_lo, y.start), (bad_hi, y.end)],
            ACCENT.mix(0.07).filled(),
        ),
    )?;
    draw_densities(&mut chart, pt, &bins, &surrogate, truth.as_deref(), &shown)?;
    let limit_line = [(p.limit, y.start), (p.limit, y.end)];
    draw_all(
        &mut chart,
        dashed(pt, limit_line, ACCENT.stroke_width(pt.px(2.5))),
    )?
    .label(*shown.last().expect("the limit is always labelled"))
    .legend(legend_dashed(ACCENT, pt.px(2.5), pt));
    draw_legend(&mut chart, pt, pos)
}

/// The panel's axis descriptions: the output with its unit, and the density per unit.
fn axis_descriptions(p: &HistogramPanel) -> (String, String) {
    let y_desc = if p.unit.is_empty() {
        "density".to_string()
    } else {
        format!("density [1/{}]", p.unit)
    };
    (with_unit(&p.output, &p.unit), y_desc)
}

/// The legend's entries: the surrogate's parts, the true model's (when it has any), the limit.
fn legend_labels(p: &HistogramPanel, has_truth: bool) -> Vec<String> {
    let mut labels = vec![format!("surrogate, {} parts", p.values.len())];
    if has_truth {
        labels.push(format!("true model, {} parts", p.true_values.len()));
    }
    labels.push("limit".to_string());
    labels
}

/// Points the legend must not cover: the top corners and middle of every non-empty bar (of
/// either histogram), its foot, and the limit line up to `top` (+8 %).
fn occupied_points(
    bins: &Bins,
    surrogate: &[f64],
    truth: Option<&[f64]>,
    limit: f64,
    top: f64,
) -> Vec<(f64, f64)> {
    let mut occupied = Vec::new();
    for (i, d) in surrogate
        .iter()
        .chain(truth.into_iter().flatten())
        .enumerate()
    {
        if *d > 0.0 {
            let (l, r) = bins.edges(i % bins.count);
            occupied.extend([(l, *d), (0.5 * (l + r), *d), (r, *d), (0.5 * (l + r), 0.0)]);
        }
    }
    occupied.extend((0..=20).map(|k| (limit, top * 1.08 * k as f64 / 20.0)));
    occupied
}

/// The surrogate's bars and the true model's step outline (if any), labelled `shown[0]` and
/// `shown[1]`.
fn draw_densities<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    pt: &Theme,
    bins: &Bins,
    surrogate: &[f64],
    truth: Option<&[f64]>,
    shown: &[&str],
) -> Result<(), ReportError> {
    let blue = color(0);
    draw_all(
        chart,
        surrogate
            .iter()
            .enumerate()
            .filter(|(_, d)| **d > 0.0)
            .map(|(i, &d)| {
                let (l, r) = bins.edges(i);
                Rectangle::new([(l, 0.0), (r, d)], blue.mix(0.55).filled())
            }),
    )?
    .label(shown[0])
    .legend(legend_box(blue, 0.55, pt));

    if let Some(truth) = truth {
        let orange = color(1);
        draw_polyline(chart, &step_outline(bins, truth), orange, pt.line)?
            .label(shown[1])
            .legend(legend_line(orange, pt.line, pt));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqr_interpolates_between_order_statistics() {
        // Quartile positions 0.75 and 2.25 of 0..=3 → 0.75 and 2.25.
        assert_eq!(interquartile_range(&[3.0, 0.0, 2.0, 1.0]), 1.5);
        assert_eq!(interquartile_range(&[4.0]), 0.0);
    }

    #[test]
    fn freedman_diaconis_width_and_clamps() {
        // 1000 evenly spread values on [0, 1): IQR = 0.4995, h = 2·0.4995/10 ≈ 0.0999,
        // so a span of 2 needs ⌈2/0.0999⌉ = 21 bins.
        let v: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        let b = Bins::freedman_diaconis(&v, 0.0..2.0);
        let h = 2.0 * interquartile_range(&v) / 10.0;
        assert_eq!(b.count, 21);
        assert_eq!(b.count, (2.0 / h).ceil() as usize);
        assert!((b.width * b.count as f64 - 2.0).abs() < 1e-12);
        // Eight values spread over [0, 1]: h = 2·0.5/2 = 0.5, two bins, clamped up to the minimum.
        let few: Vec<f64> = (0..8).map(|i| i as f64 / 7.0).collect();
        assert_eq!(Bins::freedman_diaconis(&few, 0.0..1.0).count, MIN_BINS);
        // A span far wider than the spread: clamped down to the maximum.
        assert_eq!(Bins::freedman_diaconis(&v, 0.0..100.0).count, MAX_BINS);
        // No spread at all: the maximum.
        assert_eq!(
            Bins::freedman_diaconis(&[5.0; 50], 4.0..6.0).count,
            MAX_BINS
        );
    }

    #[test]
    fn the_limit_is_a_bin_edge() {
        let b = Bins {
            start: 0.0,
            width: 1.0,
            count: 10,
        };
        let s = b.clone().with_edge_at(3.4);
        assert_eq!(s.count, 11);
        assert!((s.start + 0.6).abs() < 1e-12);
        assert!(s.span().end >= 10.0 && s.span().start <= 0.0);
        let k = ((3.4 - s.start) / s.width).round();
        assert!((s.start + k * s.width - 3.4).abs() < 1e-12);
        // Already an edge, or outside: unchanged.
        assert_eq!(b.clone().with_edge_at(3.0), b);
        assert_eq!(b.clone().with_edge_at(12.0), b);
    }

    #[test]
    fn outline_spans_the_non_empty_bins() {
        let b = Bins {
            start: 0.0,
            width: 1.0,
            count: 4,
        };
        let pts = step_outline(&b, &[0.0, 0.5, 0.5, 0.0]);
        assert_eq!(
            pts,
            [
                (1.0, 0.0),
                (1.0, 0.5),
                (2.0, 0.5),
                (2.0, 0.5),
                (3.0, 0.5),
                (3.0, 0.0)
            ]
        );
        assert!(step_outline(&b, &[0.0; 4]).is_empty());
    }

    #[test]
    fn density_integrates_to_one_and_keeps_edge_values() {
        let v = [0.0, 0.1, 0.5, 0.99, 1.0, 1.0];
        let b = Bins {
            start: 0.0,
            width: 0.25,
            count: 4,
        };
        let d = b.density(&v);
        let integral: f64 = d.iter().map(|d| d * b.width).sum();
        assert!((integral - 1.0).abs() < 1e-12, "{integral}");
        // 1.0 is the right edge of the last bin: counted there, not dropped.
        assert_eq!(d[3], 3.0 / (6.0 * 0.25));
        assert_eq!(d[0], 2.0 / (6.0 * 0.25));
    }
}
