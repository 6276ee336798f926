//! Cost–tolerance models: value, derivative, validation and exact conic epigraphs.
//!
//! Each model gives the manufacturing cost `C(t)` of holding a parameter to the half-width `t` (in the
//! parameter's unit; the cost unit is the user's, e.g. a relative price). All models are convex and
//! non-increasing on `t > 0`:
//!
//! | `model =`          | `C(t)`                         | coefficients                     |
//! |--------------------|--------------------------------|----------------------------------|
//! | `reciprocal`       | `a + b/t`                      | `a ≥ 0`, `b > 0`                 |
//! | `power`            | `a + b·t^(−k)`                 | `a ≥ 0`, `b > 0`, `k > 0`        |
//! | `exponential`      | `offset + a·e^(−b·t)`          | `a > 0`, `b > 0`, `offset ≥ 0`   |
//! | `michael_siddall`  | `a·t^(−k)·e^(−b·t)`            | `a > 0`, `k ≥ 0`, `b ≥ 0`, `k+b > 0` |
//! | `tabulated`        | piecewise-linear through `(tⱼ, cⱼ)` | `tⱼ` increasing, `cⱼ` non-increasing, slopes non-decreasing |
//!
//! References: Chase, Greenwood, Loosli & Hauglund, *Manuf. Rev.* 3 (1990) 49–59 (`A + B/t^k`);
//! Speckhart, *J. Eng. Ind.* 94 (1972) 447–453 (exponential); Michael & Siddall, *J. Mech. Des.* 104
//! (1982) 855–860; Wu, ElMaraghy & ElMaraghy, *Manuf. Rev.* 1 (1988) 168–179.
//!
//! ## Conic epigraphs (used by the clarabel subproblem)
//!
//! The subproblem works in the relative variable `u = t/t_ref`, where `t_ref` is the current iterate
//! (so `u = 1` there and every cone entry is `O(1)` near it), and each cost enters the objective through
//! an epigraph variable `v` that is exact at the optimum (cones as in clarabel:
//! `K_exp = cl{(x,y,z): y·e^(x/y) ≤ z, y > 0}`, `K_pow(α) = {(x,y,z): x^α y^(1−α) ≥ |z|, x, y ≥ 0}`):
//!
//! * power / reciprocal (`k = 1`): `b·t^(−k) = b·t_ref^(−k)·u^(−k)` and
//!   `v ≥ u^(−k)  ⇔  (v, u, 1) ∈ K_pow(1/(1+k))` (since `v^(1/(1+k))·u^(k/(1+k)) ≥ 1 ⇔ v·u^k ≥ 1`);
//!   objective `a + b·t_ref^(−k)·v`.
//! * exponential: with `β = b·t_ref`, `a·e^(−bt) = a·e^(−β)·e^(−β(u−1))` and
//!   `v ≥ e^(−β(u−1))  ⇔  (−β u + β, 1, v) ∈ K_exp`; objective `offset + a·e^(−β)·v`.
//! * Michael–Siddall: `ln C = ln a − k ln t − b t` is convex; with `w ≤ ln u ⇔ (w, 1, u) ∈ K_exp` and
//!   `v ≥ e^(−k w − β(u−1)) ⇔ (−k w − β u + β, 1, v) ∈ K_exp` the objective `a·t_ref^(−k)·e^(−β)·v`
//!   equals the cost at the optimum (the cost decreases in `w`, so `w = ln u` there). `k = 0` or `b = 0`
//!   fall back to the single-cone forms above.
//! * tabulated: `v ≥ cⱼ + mⱼ·(t_ref·u − tⱼ)` for every segment `j` (a convex piecewise-linear function is
//!   the maximum of its segment lines); objective `v`.

use serde::{Deserialize, Serialize};

use super::conic::{Affine, ConicBuilder};
use super::error::SpecError;

/// A cost–tolerance model `C(t)`; `t` is the half-width in the parameter's unit.
///
/// Deserialised from a table tagged by `model`, e.g. `{ model = "power", a = 1.0, b = 0.015, k = 1.5 }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum CostModel {
    /// `C = a + b/t` (Chase & Greenwood 1988).
    Reciprocal {
        /// Fixed cost per part, `a ≥ 0`.
        a: f64,
        /// Tolerance-dependent coefficient, `b > 0` (cost × unit of t).
        b: f64,
    },
    /// `C = a + b·t^(−k)` (Sutherland & Roth 1975; Chase et al. 1990). `k = 2` is Spotts' reciprocal
    /// squared model.
    Power {
        /// Fixed cost per part, `a ≥ 0`.
        a: f64,
        /// Coefficient, `b > 0` (cost × unit^k).
        b: f64,
        /// Exponent, `k > 0`.
        k: f64,
    },
    /// `C = offset + a·e^(−b·t)` (Speckhart 1972).
    Exponential {
        /// Amplitude, `a > 0` (cost).
        a: f64,
        /// Rate, `b > 0` (1/unit of t).
        b: f64,
        /// Constant cost, `offset ≥ 0` (default 0).
        #[serde(default)]
        offset: f64,
    },
    /// `C = a·t^(−k)·e^(−b·t)` (Michael & Siddall 1982).
    MichaelSiddall {
        /// Amplitude, `a > 0`.
        a: f64,
        /// Power exponent, `k ≥ 0`.
        k: f64,
        /// Exponential rate, `b ≥ 0` (1/unit of t); `k + b > 0`.
        b: f64,
    },
    /// Convex piecewise-linear interpolation of tabulated points; must cover `[t_min, t_max]`.
    Tabulated {
        /// Half-widths `tⱼ`, strictly increasing, `> 0` (unit of the parameter).
        half_width: Vec<f64>,
        /// Costs `cⱼ`, non-increasing, `≥ 0`, with non-decreasing segment slopes (convexity).
        cost: Vec<f64>,
    },
}

fn check(
    field: &str,
    key: &str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), SpecError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SpecError::InvalidValue {
            field: format!("{field}.{key}"),
            value,
            reason,
        })
    }
}

impl CostModel {
    /// Cost at half-width `t` (`t > 0`; tabulated curves extrapolate linearly outside the table). Call
    /// on a validated model: an unusable table (fewer than two points) gives NaN.
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            CostModel::Reciprocal { a, b } => a + b / t,
            CostModel::Power { a, b, k } => a + b * t.powf(-k),
            CostModel::Exponential { a, b, offset } => offset + a * (-b * t).exp(),
            CostModel::MichaelSiddall { a, k, b } => a * t.powf(-k) * (-b * t).exp(),
            CostModel::Tabulated {
                ref half_width,
                ref cost,
            } => {
                if !table_usable(half_width, cost) {
                    return f64::NAN;
                }
                let j = segment(half_width, t);
                let m = (cost[j + 1] - cost[j]) / (half_width[j + 1] - half_width[j]);
                cost[j] + m * (t - half_width[j])
            }
        }
    }

    /// Derivative `dC/dt` (≤ 0). For a tabulated curve this is the slope of the segment containing `t`
    /// (at an interior knot, the segment to its right): a subgradient.
    pub fn derivative(&self, t: f64) -> f64 {
        match *self {
            CostModel::Reciprocal { b, .. } => -b / (t * t),
            CostModel::Power { b, k, .. } => -k * b * t.powf(-k - 1.0),
            CostModel::Exponential { a, b, .. } => -a * b * (-b * t).exp(),
            CostModel::MichaelSiddall { a, k, b } => -a * t.powf(-k) * (-b * t).exp() * (k / t + b),
            CostModel::Tabulated {
                ref half_width,
                ref cost,
            } => {
                if !table_usable(half_width, cost) {
                    return f64::NAN;
                }
                let j = segment(half_width, t);
                (cost[j + 1] - cost[j]) / (half_width[j + 1] - half_width[j])
            }
        }
    }

    /// The part of the cost that does not depend on `t` (`a` of `a + b/t` and `a + b·t^(−k)`, the
    /// `offset` of an exponential, 0 otherwise): the constant [`CostModel::encode`] leaves out of the
    /// conic objective.
    pub(crate) fn fixed_part(&self) -> f64 {
        match *self {
            CostModel::Reciprocal { a, .. } | CostModel::Power { a, .. } => a,
            CostModel::Exponential { offset, .. } => offset,
            CostModel::MichaelSiddall { .. } | CostModel::Tabulated { .. } => 0.0,
        }
    }

    /// The model as a formula in the half-width `t` (in `unit`), e.g.
    /// `C(t) = 30 + 1.2·t^(−1.5)  (t in µm)`; a tabulated curve lists its points.
    pub fn formula(&self, unit: &str) -> String {
        let n = |x: f64| crate::report::format_short(x, 6);
        let body = match self {
            CostModel::Reciprocal { a, b } => format!("{} + {}/t", n(*a), n(*b)),
            CostModel::Power { a, b, k } => format!("{} + {}·t^(−{})", n(*a), n(*b), n(*k)),
            CostModel::Exponential { a, b, offset } => {
                format!("{} + {}·e^(−{}·t)", n(*offset), n(*a), n(*b))
            }
            CostModel::MichaelSiddall { a, k, b } => {
                format!("{}·t^(−{})·e^(−{}·t)", n(*a), n(*k), n(*b))
            }
            CostModel::Tabulated { half_width, cost } => format!(
                "piecewise linear through (t, C) = {}",
                half_width
                    .iter()
                    .zip(cost)
                    .map(|(t, c)| format!("({}, {})", n(*t), n(*c)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        format!("C(t) = {body}  (t = half-width in {unit})")
    }

    /// Short model name as used in the `model` tag.
    pub fn name(&self) -> &'static str {
        match self {
            CostModel::Reciprocal { .. } => "reciprocal",
            CostModel::Power { .. } => "power",
            CostModel::Exponential { .. } => "exponential",
            CostModel::MichaelSiddall { .. } => "michael_siddall",
            CostModel::Tabulated { .. } => "tabulated",
        }
    }

    /// Checks the coefficients and, for a tabulated curve, sortedness, monotonicity, convexity and that
    /// the table covers `[t_min, t_max]`. `field` is the path used in error messages
    /// (e.g. `parameters[0].cost`).
    pub fn validate(&self, field: &str, t_min: f64, t_max: f64) -> Result<(), SpecError> {
        match *self {
            CostModel::Reciprocal { a, b } => {
                check(field, "a", a, a >= 0.0, "must be finite and ≥ 0")?;
                check(field, "b", b, b > 0.0, "must be finite and > 0")
            }
            CostModel::Power { a, b, k } => {
                check(field, "a", a, a >= 0.0, "must be finite and ≥ 0")?;
                check(field, "b", b, b > 0.0, "must be finite and > 0")?;
                check(field, "k", k, k > 0.0, "must be finite and > 0")
            }
            CostModel::Exponential { a, b, offset } => {
                check(field, "a", a, a > 0.0, "must be finite and > 0")?;
                check(field, "b", b, b > 0.0, "must be finite and > 0")?;
                check(
                    field,
                    "offset",
                    offset,
                    offset >= 0.0,
                    "must be finite and ≥ 0",
                )
            }
            CostModel::MichaelSiddall { a, k, b } => {
                check(field, "a", a, a > 0.0, "must be finite and > 0")?;
                check(field, "k", k, k >= 0.0, "must be finite and ≥ 0")?;
                check(field, "b", b, b >= 0.0, "must be finite and ≥ 0")?;
                check(
                    field,
                    "k",
                    k,
                    k + b > 0.0,
                    "k and b cannot both be 0 (constant cost)",
                )
            }
            CostModel::Tabulated {
                ref half_width,
                ref cost,
            } => validate_table(field, half_width, cost, t_min, t_max),
        }
    }

    /// Adds the exact epigraph of this cost in the relative variable `u = t/t_ref` (column `u_var`) to
    /// the builder and returns the constant part of the cost. The epigraph variable is normalised at
    /// `u = 1` (see the module docs), so a subproblem centred on its iterate sees `O(1)` cone entries.
    pub(crate) fn encode(&self, u_var: usize, t_ref: f64, bld: &mut ConicBuilder) -> f64 {
        match *self {
            CostModel::Reciprocal { a, b } => {
                encode_power(u_var, 1.0, b / t_ref, bld);
                a
            }
            CostModel::Power { a, b, k } => {
                encode_power(u_var, k, b * t_ref.powf(-k), bld);
                a
            }
            CostModel::Exponential { a, b, offset } => {
                encode_exp(u_var, b * t_ref, a * (-b * t_ref).exp(), bld);
                offset
            }
            CostModel::MichaelSiddall { a, k, b } => {
                let beta = b * t_ref;
                let coef = a * t_ref.powf(-k) * (-beta).exp();
                if k == 0.0 {
                    encode_exp(u_var, beta, coef, bld);
                } else if b == 0.0 {
                    encode_power(u_var, k, coef, bld);
                } else {
                    let w = bld.new_var(0.0);
                    let v = bld.new_var(coef);
                    // w ≤ ln u
                    bld.exp_cone([
                        Affine::var(w, 1.0),
                        Affine::constant(1.0),
                        Affine::var(u_var, 1.0),
                    ]);
                    // v ≥ exp(−k w − β (u − 1))
                    bld.exp_cone([
                        Affine::var(w, -k).plus(u_var, -beta).plus_const(beta),
                        Affine::constant(1.0),
                        Affine::var(v, 1.0),
                    ]);
                }
                0.0
            }
            CostModel::Tabulated {
                ref half_width,
                ref cost,
            } => {
                let v = bld.new_var(1.0);
                for j in 0..half_width.len() - 1 {
                    let m = (cost[j + 1] - cost[j]) / (half_width[j + 1] - half_width[j]);
                    // v − m·t_ref·u − (c_j − m t_j) ≥ 0
                    bld.nonneg(
                        Affine::var(v, 1.0)
                            .plus(u_var, -m * t_ref)
                            .plus_const(-(cost[j] - m * half_width[j])),
                    );
                }
                0.0
            }
        }
    }
}

/// `coef·v` with `v ≥ u^(−k)` as `(v, u, 1) ∈ K_pow(1/(1+k))`.
fn encode_power(u_var: usize, k: f64, coef: f64, bld: &mut ConicBuilder) {
    let v = bld.new_var(coef);
    bld.pow_cone(
        1.0 / (1.0 + k),
        [
            Affine::var(v, 1.0),
            Affine::var(u_var, 1.0),
            Affine::constant(1.0),
        ],
    );
}

/// `coef·v` with `v ≥ e^(−β (u − 1))` as `(−β u + β, 1, v) ∈ K_exp`.
fn encode_exp(u_var: usize, beta: f64, coef: f64, bld: &mut ConicBuilder) {
    let v = bld.new_var(coef);
    bld.exp_cone([
        Affine::var(u_var, -beta).plus_const(beta),
        Affine::constant(1.0),
        Affine::var(v, 1.0),
    ]);
}

/// At least two points and as many costs as half-widths (an unvalidated table evaluates to NaN
/// instead of panicking).
fn table_usable(ts: &[f64], cs: &[f64]) -> bool {
    ts.len() >= 2 && cs.len() == ts.len()
}

/// Index `j` of the segment `[t_j, t_{j+1}]` used for `t` (clamped to the first/last segment).
fn segment(ts: &[f64], t: f64) -> usize {
    let n = ts.len();
    // first knot strictly greater than t, minus one, clamped to [0, n-2]
    let upper = ts.partition_point(|&x| x <= t);
    upper.saturating_sub(1).min(n - 2)
}

/// Checks a piecewise-linear cost table for the parameter `field` with range `[t_min, t_max]`: its
/// entries, order, convexity and range, in that order (the first failure is reported).
fn validate_table(
    field: &str,
    ts: &[f64],
    cs: &[f64],
    t_min: f64,
    t_max: f64,
) -> Result<(), SpecError> {
    table_entries(field, ts, cs)?;
    table_order(field, ts, cs)?;
    table_convexity(field, ts, cs)?;
    let (first, last) = (ts[0], ts[ts.len() - 1]);
    if first > t_min || last < t_max {
        return Err(SpecError::TableRange {
            field: format!("{field}.half_width"),
            table_min: first,
            table_max: last,
            t_min,
            t_max,
        });
    }
    Ok(())
}

/// At least two points, as many costs as half-widths, half-widths finite and > 0, costs finite
/// and ≥ 0.
fn table_entries(field: &str, ts: &[f64], cs: &[f64]) -> Result<(), SpecError> {
    if ts.len() < 2 {
        return Err(SpecError::TooFew {
            field: format!("{field}.half_width"),
            min: 2,
            got: ts.len(),
        });
    }
    if cs.len() != ts.len() {
        return Err(SpecError::LengthMismatch {
            field: format!("{field}.cost"),
            expected: ts.len(),
            got: cs.len(),
        });
    }
    for (j, (&t, &c)) in ts.iter().zip(cs).enumerate() {
        check(
            field,
            &format!("half_width[{j}]"),
            t,
            t > 0.0,
            "must be finite and > 0",
        )?;
        check(
            field,
            &format!("cost[{j}]"),
            c,
            c >= 0.0,
            "must be finite and ≥ 0",
        )?;
    }
    Ok(())
}

/// Half-widths strictly increasing, costs non-increasing.
fn table_order(field: &str, ts: &[f64], cs: &[f64]) -> Result<(), SpecError> {
    for j in 1..ts.len() {
        if ts[j] <= ts[j - 1] {
            return Err(SpecError::NotSorted {
                field: format!("{field}.half_width"),
                index: j,
                t_before: ts[j - 1],
                t_after: ts[j],
            });
        }
        if cs[j] > cs[j - 1] {
            return Err(SpecError::NotDecreasing {
                field: format!("{field}.cost"),
                index: j,
                cost_before: cs[j - 1],
                cost_after: cs[j],
            });
        }
    }
    Ok(())
}

/// Segment slopes non-decreasing (convex), up to round-off.
fn table_convexity(field: &str, ts: &[f64], cs: &[f64]) -> Result<(), SpecError> {
    let slope = |j: usize| (cs[j + 1] - cs[j]) / (ts[j + 1] - ts[j]);
    for j in 1..ts.len() - 1 {
        let (before, after) = (slope(j - 1), slope(j));
        // relative tolerance for round-off in tabulated data that is exactly linear
        let tol = 1e-12 * before.abs().max(after.abs());
        if after < before - tol {
            return Err(SpecError::NotConvex {
                field: format!("{field}.cost"),
                index: j,
                slope_before: before,
                slope_after: after,
            });
        }
    }
    Ok(())
}
