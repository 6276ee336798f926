//! Shared helpers of the allocator tests (included with `#[path]`; no tests of its own).
// index loops mirror the formulas being checked
#![allow(clippy::needless_range_loop)]
#![allow(dead_code)]

use std::convert::Infallible;

use geartol::allocate::*;

/// Four-part problems of docs/costs.md §1.3.
pub fn params(costs: &[CostModel], t_min: f64, t_max: f64) -> Vec<Parameter> {
    costs
        .iter()
        .enumerate()
        .map(|(i, c)| Parameter::continuous(format!("x{i}"), "mm", 0.0, t_min, t_max, c.clone()))
        .collect()
}

/// Worst-case stack `Σ |S_i| t_i` (one upper constraint).
pub fn wc_stack(sens: Vec<f64>) -> impl BoundModel<Error = Infallible> {
    FnBounds::new(
        1,
        move |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
            v[0] = sens.iter().zip(t).map(|(s, t)| s.abs() * t).sum();
            for (i, s) in sens.iter().enumerate() {
                g[0][i] = s.abs();
            }
            Ok(())
        },
    )
}

/// Root-sum-square stack `√Σ S_i² t_i²` (one upper constraint).
pub fn rss_stack(sens: Vec<f64>) -> impl BoundModel<Error = Infallible> {
    FnBounds::new(
        1,
        move |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
            let r = sens
                .iter()
                .zip(t)
                .map(|(s, t)| (s * t).powi(2))
                .sum::<f64>()
                .sqrt();
            v[0] = r;
            for (i, s) in sens.iter().enumerate() {
                g[0][i] = s * s * t[i] / r;
            }
            Ok(())
        },
    )
}

/// Bisection for an increasing function on a log-spaced bracket.
pub fn bisect_log(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    for _ in 0..400 {
        let mid = (lo * hi).sqrt();
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo * hi).sqrt()
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

pub fn assert_rel(what: &str, got: f64, want: f64, tol: f64) {
    assert!(
        rel(got, want) <= tol,
        "{what}: got {got:.9e}, want {want:.9e} (relative error {:.2e} > {tol:.0e})",
        rel(got, want)
    );
}

/// A separable problem of `n` half-widths with a closed-form optimum:
/// `min Σ b_i/t_i` s.t. `Σ w_i t_i² ≤ L`, `t ∈ [1e-4, 0.1]`. Stationarity `b_i/t_i² = 2λ w_i t_i`
/// gives `t_i = (b_i/w_i)^(1/3) √(L/S)`, `S = Σ w_k^(1/3) b_k^(2/3)`; with `L = 0.01 S` every
/// `t_i = 0.1 (b_i/w_i)^(1/3) ∈ [0.005, 0.017]` is inside its range. Returns the problem, the bound,
/// the optimal half-widths and `C* = Σ b_i/t_i`.
pub fn separable_squares(
    n: usize,
) -> (Problem, impl BoundModel<Error = Infallible>, Vec<f64>, f64) {
    let w: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
    let b: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + (i % 5) as f64)).collect();
    let s: f64 = (0..n).map(|i| w[i].cbrt() * b[i].powf(2.0 / 3.0)).sum();
    let limit = 0.01 * s;
    let t: Vec<f64> = (0..n).map(|i| 0.1 * (b[i] / w[i]).cbrt()).collect();
    let cost = (0..n).map(|i| b[i] / t[i]).sum();
    let costs: Vec<CostModel> = b
        .iter()
        .map(|&b| CostModel::Reciprocal { a: 0.0, b })
        .collect();
    let problem = Problem::new(
        params(&costs, 1e-4, 0.1),
        vec![Constraint::upper("squares", limit)],
    )
    .unwrap();
    let bound = FnBounds::new(
        1,
        move |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
            v[0] = (0..t.len()).map(|i| w[i] * t[i] * t[i]).sum();
            for i in 0..t.len() {
                g[0][i] = 2.0 * w[i] * t[i];
            }
            Ok(())
        },
    );
    (problem, bound, t, cost)
}
