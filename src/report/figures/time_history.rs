//! Time history of an output with its interval envelope shaded and the nominal response.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{
    draw_legend, draw_no_data, draw_polyline, legend_box, legend_line, legend_room, xy_chart, Axes,
    Xy,
};
use super::elements::{draw_one, figure_theme};
use super::reference::{check_references, draw_references, reference_points, ReferenceSeries};
use crate::report::data::{
    check_finite, check_len, decimate_band, decimate_line, padded_range_with,
};
use crate::report::error::ReportError;
use crate::report::style::{color, Theme, INK};

/// Data of a time-history figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeHistoryData {
    /// Figure title.
    pub title: String,
    /// y-axis description with unit, e.g. `"Dynamic mesh force [N]"`.
    pub y_label: String,
    /// x-axis description; `None` gives `"Time t [s]"`.
    #[serde(default)]
    pub x_label: Option<String>,
    /// Time stamps in seconds.
    pub t: Vec<f64>,
    /// Lower bound at each time (same length as `t`).
    pub lower: Vec<f64>,
    /// Nominal response (same length as `t`, or empty for none).
    pub nominal: Vec<f64>,
    /// Upper bound at each time (same length as `t`).
    pub upper: Vec<f64>,
    /// Legend label of the envelope; `None` gives "Interval bounds".
    #[serde(default)]
    pub envelope_label: Option<String>,
    /// Legend label of the nominal line; `None` gives "Nominal".
    #[serde(default)]
    pub nominal_label: Option<String>,
    /// Extra series, e.g. digitised literature curves.
    #[serde(default)]
    pub references: Vec<ReferenceSeries>,
}

impl TimeHistoryData {
    /// Time history with default labels and no reference series.
    pub fn new(
        title: impl Into<String>,
        y_label: impl Into<String>,
        t: Vec<f64>,
        lower: Vec<f64>,
        nominal: Vec<f64>,
        upper: Vec<f64>,
    ) -> Self {
        TimeHistoryData {
            title: title.into(),
            y_label: y_label.into(),
            x_label: None,
            t,
            lower,
            nominal,
            upper,
            envelope_label: None,
            nominal_label: None,
            references: Vec::new(),
        }
    }

    /// Check lengths and finiteness; errors name the offending series.
    pub fn validate(&self) -> Result<(), ReportError> {
        let n = self.t.len();
        check_len("lower", &self.lower, "t", n)?;
        check_len("upper", &self.upper, "t", n)?;
        if !self.nominal.is_empty() {
            check_len("nominal", &self.nominal, "t", n)?;
        }
        check_finite("t", &self.t)?;
        check_finite("lower", &self.lower)?;
        check_finite("nominal", &self.nominal)?;
        check_finite("upper", &self.upper)?;
        check_references(&self.references)
    }
}

/// Draw a time history: shaded envelope between `lower` and `upper`, bound lines, nominal line
/// and optional reference series, with legend.
pub fn draw_time_history<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &TimeHistoryData,
) -> Result<(), ReportError> {
    let theme = figure_theme(area)?;
    data.validate()?;

    let x = padded_range_with(
        data.t
            .iter()
            .copied()
            .chain(reference_points(&data.references).map(|p| p.0)),
        0.0,
    );
    let y = padded_range_with(
        data.lower
            .iter()
            .chain(&data.upper)
            .chain(&data.nominal)
            .copied()
            .chain(reference_points(&data.references).map(|p| p.1)),
        0.08,
    );
    // Legend placement: sample the series; raise the y range if every corner has data.
    let step = (data.t.len() / 600).max(1);
    let sample = (0..data.t.len())
        .step_by(step)
        .flat_map(|i| [(data.t[i], data.upper[i]), (data.t[i], data.lower[i])]);
    let (env_label, nom_label) = data.labels();
    let mut labels = vec![env_label];
    if !data.nominal.is_empty() {
        labels.push(nom_label);
    }
    labels.extend(data.references.iter().map(|r| r.label.as_str()));
    let occupied = sample.chain(reference_points(&data.references));
    let (y, legend_pos) = legend_room(area, &theme, &x, y, occupied, &labels)?;
    let x_label = data.x_label.as_deref().unwrap_or("Time t [s]");
    let axes = Axes::numeric(&data.title, x_label, &data.y_label, x, y);
    let mut chart = xy_chart(area, &theme, &axes)?;
    if data.t.is_empty() && data.references.iter().all(|r| r.points.is_empty()) {
        return draw_no_data(&chart, &theme);
    }
    if !data.t.is_empty() {
        draw_envelope(&mut chart, &theme, data, area.dim_in_pixel().0 as usize)?;
    }
    draw_references(&mut chart, &theme, &data.references, |i| color(i + 1))?;

    draw_legend(&mut chart, &theme, legend_pos)
}

impl TimeHistoryData {
    /// The legend labels of the envelope and of the nominal line (defaults if not given).
    fn labels(&self) -> (&str, &str) {
        (
            self.envelope_label.as_deref().unwrap_or("Interval bounds"),
            self.nominal_label.as_deref().unwrap_or("Nominal"),
        )
    }
}

/// The labelled envelope fill with its bound lines and the labelled nominal line, decimated
/// to `buckets` (about two points per pixel column); the band stays conservative.
fn draw_envelope<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    data: &TimeHistoryData,
    buckets: usize,
) -> Result<(), ReportError> {
    let (env_label, nom_label) = data.labels();
    let band = color(0);
    let (tt, lo, hi) = decimate_band(&data.t, &data.lower, &data.upper, buckets);
    let mut poly: Vec<(f64, f64)> = tt.iter().copied().zip(hi.iter().copied()).collect();
    poly.extend(tt.iter().copied().zip(lo.iter().copied()).rev());
    draw_one(chart, Polygon::new(poly, band.mix(0.22).filled()))?
        .label(env_label)
        .legend(legend_box(band, 0.35, theme));
    for ys in [&hi, &lo] {
        let pts: Vec<(f64, f64)> = tt.iter().copied().zip(ys.iter().copied()).collect();
        draw_polyline(chart, &pts, band, theme.px(1.5))?;
    }
    if !data.nominal.is_empty() {
        let nominal = decimate_line(&data.t, &data.nominal, buckets);
        draw_polyline(chart, &nominal, INK, theme.line)?
            .label(nom_label)
            .legend(legend_line(INK, theme.line, theme));
    }
    Ok(())
}
