//! Fit quality: leave-one-out error, coefficient-tail decay and typed warnings.
//!
//! Both fits are linear least-squares projections `f̂ = H f` on the design (the quadrature fit is
//! the least-squares fit on its grid, see [`crate::interval::fit()`]), so the leave-one-out residual
//! is exact without refitting (PRESS):
//!
//! ```text
//! e_(p) = (f_p − f̂_p) / (1 − h_pp)
//! ```
//!
//! It is defined when every `h_pp < 1 − 1e-8`, i.e. when the design has more points than the basis
//! has terms (an interpolating fit with `n = k + 1` nodes and a tensor basis has `h ≡ 1` and no
//! held-out information). The estimated error of an output is `max_p |e_(p)|`; without
//! leave-one-out it is the last coefficient shell (`Σ|c_i|` over terms of the top degree), the usual
//! truncation heuristic, which cannot tell an exactly resolved polynomial from a poor fit — so that
//! case is reported as [`FitWarning::Unverified`], not as a large error.
//!
//! The coefficient tail: shell `d` is `s_d = Σ_{deg(i) = d} |c_i|` (degree = largest index for the
//! tensor basis, index sum for total degree), and `tail_ratio = s_k / max_{1≤d≤k} s_d`. A smooth
//! (analytic) response decays geometrically (`tail_ratio ≪ 1`); a kink or contact loss decays
//! algebraically. For an output above the threshold, the same design is also fitted at order
//! `k − 2` and the gain `e_LOO(k−2)/e_LOO(k)` decides the suggestion: an analytic response gains
//! about ρ² per two orders (ρ: Bernstein ellipse parameter), a kink only about `k/(k−2)`; at a gain
//! of at least [`ORDER_GAIN_FOR_RAISE`] raising the order is suggested, otherwise splitting the box
//! along the parameter carrying most of the high-order content (`Σ_i |c_i| (i_l/k)²`).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::basis::Basis;
use super::boxes::ParamBox;

/// Where an error estimate comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ErrorSource {
    /// Exact leave-one-out residuals (PRESS).
    LeaveOneOut,
    /// Sum of the top-degree coefficient shell (no held-out information).
    CoefficientTail,
}

/// Quality figures of one output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputQuality {
    /// Output index.
    pub output: usize,
    /// `max − min` of the values at the design points (output units).
    pub range: f64,
    /// Largest fit residual at the design points.
    pub residual_max: f64,
    /// RMS leave-one-out error, when defined.
    pub loo_rms: Option<f64>,
    /// Largest leave-one-out error, when defined.
    pub loo_max: Option<f64>,
    /// Coefficient shells `s_0..s_k` (L1 norm per degree).
    pub shell_norms: Vec<f64>,
    /// `s_k / max_{1≤d≤k} s_d` (0 when all non-constant shells vanish).
    pub tail_ratio: f64,
    /// Estimated error (output units).
    pub estimated_error: f64,
    /// `estimated_error / range` (0 for an exactly constant output, `f64::MAX` for a non-zero
    /// error on a zero range).
    pub relative_error: f64,
    /// Which estimate `estimated_error` is.
    pub source: ErrorSource,
    /// Index of the parameter with the most high-order coefficient content.
    pub worst_parameter: usize,
    /// For outputs above the warning threshold: leave-one-out error of the order `k − 2` fit
    /// (order 1 when `k = 2`) divided by that of order `k` — how much the last two orders gained.
    pub order_gain: Option<f64>,
    /// Constant output of round-off size (never warned about).
    pub negligible: bool,
}

/// What to do about a poor fit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Error)]
pub enum Suggestion {
    /// The error falls quickly with the order: more terms should help.
    #[error(
        "raise the order from {order} to {suggested} (the error falls quickly with the order)"
    )]
    RaiseOrder {
        /// Current polynomial order of the fit.
        order: usize,
        /// Order to try next.
        suggested: usize,
    },
    /// Raising the order gains little (non-smooth response, e.g. contact loss): split the box.
    #[error(
        "split the box along `{param}` (#{index}): more orders gain little, as for a non-smooth \
         response (e.g. contact loss)"
    )]
    SplitBox {
        /// Name of the parameter to split along (the one with the most high-order content).
        param: String,
        /// Zero-based index of that parameter in the box.
        index: usize,
    },
}

/// A typed fit-quality warning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Error)]
pub enum FitWarning {
    /// The estimated error exceeds the threshold relative to the output's range.
    #[error(
        "output {output}: estimated surrogate error {estimated_error:.3e} ({estimate:?}) is \
         {:.2}% of the output range {range:.3e}, above the {:.2}% threshold{}; {suggestion}",
        100.0 * relative, 100.0 * threshold, gain_note(*order_gain)
    )]
    LargeError {
        /// Zero-based index of the output.
        output: usize,
        /// Estimated surrogate error, in the output's unit.
        estimated_error: f64,
        /// `max − min` of the output at the design points, in the output's unit.
        range: f64,
        /// `estimated_error / range`.
        relative: f64,
        /// Relative error above which a fit is warned about.
        threshold: f64,
        /// Which estimate `estimated_error` is (always leave-one-out here).
        estimate: ErrorSource,
        /// Leave-one-out error ratio of order `k − 2` to order `k` (see
        /// `OutputQuality::order_gain`).
        order_gain: Option<f64>,
        /// What to do about it: raise the order or split the box.
        suggestion: Suggestion,
    },
    /// No held-out information and a large last coefficient shell: the error cannot be verified.
    #[error(
        "output {output}: the fit interpolates (no held-out points) and the last coefficient shell \
         is {tail:.3e} = {:.2}% of the range {range:.3e}; the error cannot be verified: use at least \
         order + 2 nodes per dimension or an oversampled least-squares design",
        100.0 * relative
    )]
    Unverified {
        /// Zero-based index of the output.
        output: usize,
        /// Sum of the top-degree coefficient shell (the error estimate here), in the output's unit.
        tail: f64,
        /// `max − min` of the output at the design points, in the output's unit.
        range: f64,
        /// `tail / range`.
        relative: f64,
        /// Relative error above which a fit is warned about.
        threshold: f64,
    },
}

impl FitWarning {
    /// The output the warning is about.
    pub fn output(&self) -> usize {
        match self {
            FitWarning::LargeError { output, .. } | FitWarning::Unverified { output, .. } => {
                *output
            }
        }
    }
}

fn gain_note(g: Option<f64>) -> String {
    match g {
        Some(g) => format!(" (the last two orders reduced the error {g:.2}x)"),
        None => String::new(),
    }
}

/// Shell norms `s_d` of one coefficient vector.
pub fn shell_norms(basis: &Basis, coeffs: &[f64]) -> Vec<f64> {
    let mut s = vec![0.0; basis.order() + 1];
    for (t, c) in coeffs.iter().enumerate() {
        s[basis.degree(t)] += c.abs();
    }
    s
}

/// Largest leave-one-out residual of one output, if the hat diagonal allows it.
pub(crate) fn loo_max(resid: &[f64], hat: &[f64]) -> Option<f64> {
    if !hat.iter().all(|&h| h < 1.0 - 1e-8) {
        return None;
    }
    Some(
        resid
            .iter()
            .zip(hat)
            .map(|(r, h)| (r / (1.0 - h)).abs())
            .fold(0.0, f64::max),
    )
}

/// RMS and largest leave-one-out residual `r_p / (1 − h_p)` (the hat values `h_p < 1`).
fn leave_one_out(resid: &[f64], hat: &[f64]) -> (f64, f64) {
    let mut sq = 0.0;
    let mut mx: f64 = 0.0;
    for (r, h) in resid.iter().zip(hat) {
        let e = r / (1.0 - h);
        sq += e * e;
        mx = mx.max(e.abs());
    }
    ((sq / resid.len() as f64).sqrt(), mx)
}

/// The parameter with the most coefficient content `Σ_{i≠0} |c_i|·(i_l/k)²` (the last among
/// equals).
fn most_content(basis: &Basis, c: &[f64]) -> usize {
    let (m, k) = (basis.dim(), basis.order());
    let mut content = vec![0.0; m];
    for t in 1..basis.len() {
        let idx = basis.multi_index(t);
        for l in 0..m {
            let r = idx[l] as f64 / k as f64;
            content[l] += c[t].abs() * r * r;
        }
    }
    (0..m)
        .max_by(|&a, &b| content[a].total_cmp(&content[b]))
        .unwrap_or(0)
}

/// Quality figures of every output (no warnings yet).
pub(crate) fn assess(
    basis: &Basis,
    coeffs: &[f64],
    f: &DMatrix<f64>,
    resid: &DMatrix<f64>,
    hat: &[f64],
) -> Vec<OutputQuality> {
    let nt = basis.len();
    let k = basis.order();
    let loo_ok = hat.iter().all(|&h| h < 1.0 - 1e-8);
    let mut qualities = Vec::with_capacity(f.ncols());
    for o in 0..f.ncols() {
        let c = &coeffs[o * nt..(o + 1) * nt];
        let col = f.column(o);
        let range = col.max() - col.min();
        let rcol = resid.column(o);
        let residual_max = rcol.amax();
        let (loo_rms, loo_max) = if loo_ok {
            let (rms, max) = leave_one_out(rcol.as_slice(), hat);
            (Some(rms), Some(max))
        } else {
            (None, None)
        };
        let shells = shell_norms(basis, c);
        let top = shells[1..].iter().copied().fold(0.0, f64::max);
        let tail_ratio = if top > 0.0 { shells[k] / top } else { 0.0 };
        let (estimated_error, source) = match loo_max {
            Some(e) => (e, ErrorSource::LeaveOneOut),
            None => (shells[k], ErrorSource::CoefficientTail),
        };
        let relative_error = if range > 0.0 {
            estimated_error / range
        } else if estimated_error == 0.0 {
            0.0
        } else {
            f64::MAX // finite, so that the quality serialises to JSON
        };
        let worst_parameter = most_content(basis, c);
        let scale = col.amax().max(f64::MIN_POSITIVE);
        qualities.push(OutputQuality {
            output: o,
            range,
            residual_max,
            loo_rms,
            loo_max,
            shell_norms: shells,
            tail_ratio,
            estimated_error,
            relative_error,
            source,
            worst_parameter,
            order_gain: None,
            negligible: range <= 1e-12 * scale && estimated_error <= 1e-12 * scale,
        });
    }
    qualities
}

/// Whether an output's estimate exceeds the threshold (a constant output of round-off size never
/// does).
pub(crate) fn exceeds(q: &OutputQuality, threshold: f64) -> bool {
    q.relative_error > threshold && !q.negligible
}

/// Warnings for the outputs whose estimate exceeds `threshold`; `order_gain` must already be
/// filled in for the leave-one-out ones where it could be computed.
pub(crate) fn warnings(
    bx: &ParamBox,
    basis: &Basis,
    qualities: &[OutputQuality],
    threshold: f64,
) -> Vec<FitWarning> {
    let k = basis.order();
    let mut out = Vec::new();
    for q in qualities.iter().filter(|q| exceeds(q, threshold)) {
        match q.source {
            ErrorSource::LeaveOneOut => {
                let raise = match q.order_gain {
                    Some(g) => g >= ORDER_GAIN_FOR_RAISE,
                    None => k < 3,
                };
                let suggestion = if raise {
                    Suggestion::RaiseOrder {
                        order: k,
                        suggested: k + 2,
                    }
                } else {
                    Suggestion::SplitBox {
                        param: bx.params()[q.worst_parameter].name.clone(),
                        index: q.worst_parameter,
                    }
                };
                out.push(FitWarning::LargeError {
                    output: q.output,
                    estimated_error: q.estimated_error,
                    range: q.range,
                    relative: q.relative_error,
                    threshold,
                    estimate: q.source,
                    order_gain: q.order_gain,
                    suggestion,
                });
            }
            ErrorSource::CoefficientTail => out.push(FitWarning::Unverified {
                output: q.output,
                tail: q.estimated_error,
                range: q.range,
                relative: q.relative_error,
                threshold,
            }),
        }
    }
    out
}

/// Error reduction from order `k − 2` to `k` above which raising the order is suggested. An
/// analytic response with Bernstein ellipse parameter ρ gains about ρ²; a kink gains about
/// k/(k − 2) (≈ 1.5 at k = 6).
pub const ORDER_GAIN_FOR_RAISE: f64 = 3.0;
