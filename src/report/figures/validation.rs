//! Surrogate-versus-true validation: one scatter panel per output with the y = x line and the
//! fit statistics (R², largest absolute error) in the panel title.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::common::{
    draw_empty_panels, draw_legend, draw_no_data, legend_line, legend_marker, panel_cells,
    titled_panel, with_unit, xy_chart, Axes,
};
use crate::report::data::{check_finite, check_len, padded_range};
use crate::report::error::{draw_err, ReportError};
use crate::report::fonts::ensure_fonts;
use crate::report::numfmt::format_sig;
use crate::report::style::{color, INK};

/// One output: pairs of (true model, surrogate) values at the same sample points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidationPanel {
    /// Output name, e.g. "Mean mesh force".
    pub output: String,
    /// Unit of the output, e.g. "N" (may be empty).
    #[serde(default)]
    pub unit: String,
    /// True-model values.
    pub truth: Vec<f64>,
    /// Surrogate values at the same points.
    pub surrogate: Vec<f64>,
}

impl ValidationPanel {
    /// Coefficient of determination of the surrogate against the truth, `None` if the truth
    /// has no spread or there are no points.
    pub fn r_squared(&self) -> Option<f64> {
        let n = self.truth.len();
        if n == 0 {
            return None;
        }
        let mean = self.truth.iter().sum::<f64>() / n as f64;
        let ss_tot: f64 = self.truth.iter().map(|t| (t - mean).powi(2)).sum();
        let ss_res: f64 = self
            .truth
            .iter()
            .zip(&self.surrogate)
            .map(|(t, s)| (s - t).powi(2))
            .sum();
        (ss_tot > 0.0).then(|| 1.0 - ss_res / ss_tot)
    }

    /// Largest |surrogate − truth|, `None` without points.
    pub fn max_abs_error(&self) -> Option<f64> {
        self.truth
            .iter()
            .zip(&self.surrogate)
            .map(|(t, s)| (s - t).abs())
            .reduce(f64::max)
    }
}

/// Data of a validation figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidationData {
    /// Figure title.
    pub title: String,
    /// One panel per output.
    pub panels: Vec<ValidationPanel>,
}

impl ValidationData {
    /// Check lengths and finiteness; errors name the output.
    pub fn validate(&self) -> Result<(), ReportError> {
        for p in &self.panels {
            let t = format!("{} truth", p.output);
            let s = format!("{} surrogate", p.output);
            check_len(&s, &p.surrogate, &t, p.truth.len())?;
            check_finite(&t, &p.truth)?;
            check_finite(&s, &p.surrogate)?;
        }
        Ok(())
    }
}

/// "R² = 0.99987": enough digits to show 1 − R² to two significant digits, at most 7;
/// closer to 1 than that reads "R² > 0.999999".
fn r_squared_text(r2: f64) -> String {
    if r2 < 1.0 && 1.0 - r2 < 1e-6 || r2 == 1.0 {
        return "R² > 0.999999".into();
    }
    let sig = if r2 > 0.0 && r2 < 1.0 {
        ((-(1.0 - r2).log10()).ceil() as usize + 1).clamp(4, 7)
    } else {
        4
    };
    format!("R² = {}", format_sig(r2, sig))
}

/// Below this share of an output's magnitude a spread or an error is the model's numerical
/// resolution (rounding through the static equilibrium and the eigensolver: a natural frequency
/// of 500 Hz comes back to about 10⁻¹² Hz), not a quantity: a panel whose true values spread less
/// than this reads "constant", not an R² of noise (0.54 over a spread of 10⁻¹² Hz), and an error
/// below it reads "< 1e-9 rel." instead of `1.59e-12 Hz`.
pub const RESOLUTION_SHARE: f64 = 1e-9;

/// A panel's note: its R² and largest absolute error (with the unit), where defined; at the
/// model's resolution ([`RESOLUTION_SHARE`]) it says so instead.
fn panel_stats(p: &ValidationPanel) -> String {
    let scale = p
        .truth
        .iter()
        .chain(&p.surrogate)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let floor = RESOLUTION_SHARE * scale;
    let (lo, hi) = p
        .truth
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let mut stats = Vec::new();
    if scale > 0.0 && hi - lo <= floor {
        stats.push("constant (spread < 1e-9 rel.)".to_string());
    } else if let Some(r2) = p.r_squared() {
        stats.push(r_squared_text(r2));
    }
    match p.max_abs_error() {
        Some(e) if scale > 0.0 && e <= floor => stats.push("max |err| < 1e-9 rel.".into()),
        Some(e) => {
            let unit = if p.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", p.unit)
            };
            stats.push(format!("max |err| = {}{unit}", format_sig(e, 3)));
        }
        None => {}
    }
    stats.join(", ")
}

/// Draw the validation panels under a common title.
pub fn draw_validation<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &ValidationData,
) -> Result<(), ReportError> {
    ensure_fonts()?;
    data.validate()?;
    let (cells, pt) = panel_cells(area, &data.title, data.panels.len())?;

    if data.panels.is_empty() {
        return draw_empty_panels(&cells[0], &pt, "True model", "Surrogate");
    }
    for (p, cell) in data.panels.iter().zip(&cells) {
        let r = padded_range(p.truth.iter().chain(&p.surrogate).copied());
        let body = titled_panel(cell, &pt, &p.output, &panel_stats(p))?;
        let x_desc = with_unit("True model", &p.unit);
        let y_desc = with_unit("Surrogate", &p.unit);
        let mut chart = xy_chart(
            &body,
            &pt,
            &Axes {
                title: "",
                x_desc: &x_desc,
                y_desc: &y_desc,
                x: r.clone(),
                y: r.clone(),
                category_width: None,
            },
        )?;
        if p.truth.is_empty() {
            draw_no_data(&chart, &pt)?;
            continue;
        }
        chart
            .draw_series(LineSeries::new(
                [(r.start, r.start), (r.end, r.end)],
                INK.mix(0.7).stroke_width(pt.px(2.0)),
            ))
            .map_err(draw_err)?
            .label("y = x")
            .legend(legend_line(INK, pt.px(2.0), &pt));
        let c = color(0);
        chart
            .draw_series(
                p.truth
                    .iter()
                    .zip(&p.surrogate)
                    .map(|(&t, &s)| Circle::new((t, s), pt.marker, c.mix(0.65).filled())),
            )
            .map_err(draw_err)?
            .label("Samples")
            .legend(legend_marker(c, pt.marker, &pt));
        // Points hug the diagonal: the upper-left corner is free.
        draw_legend(&mut chart, &pt, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn panel(truth: Vec<f64>, surrogate: Vec<f64>) -> ValidationPanel {
        ValidationPanel {
            output: "f1_hz".into(),
            unit: "Hz".into(),
            truth,
            surrogate,
        }
    }

    #[test]
    fn an_output_constant_to_the_models_resolution_reads_constant_not_an_r2_of_noise() {
        let truth = vec![500.0, 500.0 + 1e-12, 500.0 - 1e-12];
        let surrogate = vec![500.0 + 1.5e-12, 500.0, 500.0];
        assert_eq!(
            panel_stats(&panel(truth, surrogate)),
            "constant (spread < 1e-9 rel.), max |err| < 1e-9 rel."
        );
        // a real spread and a real error keep their numbers
        let s = panel_stats(&panel(vec![400.0, 450.0, 500.0], vec![401.0, 450.0, 499.5]));
        assert!(s.starts_with("R² = "), "{s}");
        assert!(s.ends_with("max |err| = 1.00 Hz"), "{s}");
    }
}
