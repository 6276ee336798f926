//! A finite-difference check of a [`BoundModel`]'s gradient, at a design.
//!
//! For every continuous half-width `t_i` and constraint `j`, the central difference
//!
//! ```text
//!   D_ji = (g_j(t + h_i e_i) − g_j(t − h_i e_i)) / (2 h_i),     h_i = step · t_i
//! ```
//!
//! is compared with the model's `∂g_j/∂t_i` (the mean of the gradients at `t ± h_i e_i`, so that a
//! bound whose arg-extreme switches inside the interval is not mistaken for a wrong gradient when
//! the two one-sided gradients bracket the difference). The error of an entry is
//!
//! ```text
//!   e_ji = max(0, |∂g_j/∂t_i − D_ji| − r_ji) / max(|D_ji|, |∂g_j/∂t_i|, floor_ji),
//!   floor_ji = 1e-7 · max(|g_j|, 1) / t_i,     r_ji = 8 ε · max(|g_j|, 1) / h_i
//! ```
//!
//! (the floor is the slope that moves `g_j` by 1e-7 of itself over the whole half-width: a gradient
//! below it is zero for the optimiser; `r_ji` is the round-off of the central difference, 8 ulps of
//! `g_j` over `2 h_i` with `ε` = 2.2e-16, which alone would otherwise give `e ≈ 2e-5` per ulp on a
//! zero gradient at `step = 1e-4`).
//!
//! and an entry is **non-smooth** when the gradients at `t − h` and `t + h` differ by more than the
//! tolerance (the bound has a kink there: an arg-extreme switch). A wrong gradient shows as a large
//! `e_ji` on a smooth entry. Central differences err by `O(h²)`; with `step = 1e-4` a smooth bound
//! gives `e ≲ 1e-6`.

use serde::Serialize;

use super::bounds::BoundModel;

/// The worst entry of a gradient check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GradientEntry {
    /// Constraint index (problem order).
    pub constraint: usize,
    /// Parameter index (problem order).
    pub parameter: usize,
    /// The model's gradient (mean of the two sides).
    pub analytic: f64,
    /// The central difference.
    pub finite_difference: f64,
    /// Relative error `e_ji` (module docs).
    pub relative_error: f64,
}

/// The outcome of a gradient check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GradientCheck {
    /// Relative step `h_i / t_i`.
    pub step: f64,
    /// The worst entry where the bound is smooth (`None` when no entry was checked).
    pub worst_smooth: Option<GradientEntry>,
    /// Entries where the gradient jumps across the difference interval (kinks of the bound).
    pub non_smooth: usize,
    /// Entries compared.
    pub entries: usize,
}

impl GradientCheck {
    /// Whether every smooth entry agrees within `tolerance`.
    pub fn agrees(&self, tolerance: f64) -> bool {
        self.worst_smooth
            .as_ref()
            .is_none_or(|w| w.relative_error <= tolerance)
    }

    /// Makes the smooth entry `entry` the worst one when its error exceeds the current worst's
    /// (or there is none yet).
    fn keep_if_worse(&mut self, entry: GradientEntry) {
        if self
            .worst_smooth
            .as_ref()
            .is_none_or(|w| entry.relative_error > w.relative_error)
        {
            self.worst_smooth = Some(entry);
        }
    }
}

/// Tolerance above which an entry counts as wrong or non-smooth.
pub const GRADIENT_TOLERANCE: f64 = 1e-3;

/// Checks `model`'s gradient at the box `centre ± t` for the parameters in `continuous` (indices),
/// with relative step `step`. A model error at a shifted point leaves that parameter out.
pub fn gradient_check<M: BoundModel>(
    model: &M,
    centre: &[f64],
    t: &[f64],
    continuous: &[usize],
    step: f64,
) -> GradientCheck {
    let m = model.n_constraints();
    let n = t.len();
    let eval = |tt: &[f64]| -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
        let mut v = vec![0.0; m];
        let mut g = vec![vec![0.0; n]; m];
        model.eval(centre, tt, &mut v, &mut g).ok()?;
        v.iter().all(|x| x.is_finite()).then_some((v, g))
    };
    let mut out = GradientCheck {
        step,
        worst_smooth: None,
        non_smooth: 0,
        entries: 0,
    };
    let Some((base, _)) = eval(t) else {
        return out;
    };
    for &i in continuous {
        let h = step * t[i];
        let (mut lo, mut hi) = (t.to_vec(), t.to_vec());
        lo[i] -= h;
        hi[i] += h;
        let (Some((vl, gl)), Some((vh, gh))) = (eval(&lo), eval(&hi)) else {
            continue;
        };
        for j in 0..m {
            let fd = (vh[j] - vl[j]) / (2.0 * h);
            let analytic = 0.5 * (gl[j][i] + gh[j][i]);
            let floor = 1e-7 * base[j].abs().max(1.0) / t[i];
            let size = fd.abs().max(analytic.abs()).max(floor);
            let round_off = 8.0 * f64::EPSILON * base[j].abs().max(1.0) / h;
            let jump = (gh[j][i] - gl[j][i]).abs() / size;
            out.entries += 1;
            if jump > GRADIENT_TOLERANCE {
                out.non_smooth += 1;
                continue;
            }
            let relative_error = ((analytic - fd).abs() - round_off).max(0.0) / size;
            out.keep_if_worse(GradientEntry {
                constraint: j,
                parameter: i,
                analytic,
                finite_difference: fd,
                relative_error,
            });
        }
    }
    out
}
