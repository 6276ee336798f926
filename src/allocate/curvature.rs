//! The quasi-Newton estimate `B ≈ Σ_j λ_j ∇²_s h_j` of the bounds' curvature that the SCP adds to its
//! subproblem as `½ dᵀB d` (cost units; `d = s − sᵏ` in scaled half-widths, dimensionless).
//!
//! * **Dense damped BFGS** for `n ≤` [`DENSE_QUASI_NEWTON_MAX`] continuous half-widths (Powell 1978;
//!   Nocedal & Wright, *Numerical Optimization*, 2nd ed., Procedure 18.2): the full `n × n` matrix.
//! * **Diagonal damped weak-secant update** past that size (Zhu, Nocedal & Morales, *The quasi-Cauchy
//!   relation and diagonal updating*, SIAM J. Optim. 9, 1999; Dennis & Wolkowicz 1993): `B = diag(b)`
//!   is the least change in the Frobenius norm that satisfies the weak secant equation
//!   `dᵀB⁺d = dᵀr`,
//!
//!   ```text
//!     b⁺_i = max(b_i + (dᵀr − dᵀBd) d_i² / Σ_k d_k⁴,  θ_min b_i)
//!   ```
//!
//!   with Powell's damped target `dᵀr = max(dᵀy, 0.2 dᵀBd)` and the floor `θ_min =`
//!   [`DIAGONAL_FLOOR`] keeping `B` positive definite. The first update with `dᵀy > 0` starts from
//!   `(yᵀy / dᵀy)·I`, as the BFGS one does.
//!
//! Why a diagonal past a size: the dense `B` makes clarabel's `P` a dense `n × n` block, and its KKT
//! factorisation then costs `O(n³)` per interior-point iteration (n = 800: 103 s per allocation against
//! 2.6 s without quasi-Newton). A diagonal keeps `P` at `n` entries. It is exact for separable bounds
//! (`h_j = Σ_i f_ji(s_i)`, the usual stack-up form) and a scaled-gradient model otherwise. A
//! limited-memory BFGS (compact form `B = γI − W M Wᵀ`, 8 pairs) would model coupled curvature too, but
//! as `P` it needs `2m` auxiliary variables and a PSD splitting of its indefinite middle matrix: not
//! done. Up to the threshold the dense update runs as before (the default study has n = 3).

/// Largest number of continuous half-widths with the dense BFGS estimate.
pub(crate) const DENSE_QUASI_NEWTON_MAX: usize = 64;
/// A diagonal entry is not lowered below this fraction of its value in one update.
pub(crate) const DIAGONAL_FLOOR: f64 = 0.01;

/// The curvature estimate, absent until the first update with positive curvature (pure SLP model).
#[derive(Debug, Clone)]
pub(crate) enum QuasiNewton {
    Dense(Option<Vec<Vec<f64>>>),
    Diagonal(Option<Vec<f64>>),
}

/// The estimate as the subproblem sees it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Hessian<'a> {
    /// `n × n`, symmetric positive definite.
    Dense(&'a [Vec<f64>]),
    /// The diagonal, positive.
    Diagonal(&'a [f64]),
}

fn dot(u: &[f64], v: &[f64]) -> f64 {
    u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>()
}

impl QuasiNewton {
    /// The estimate for `n` continuous half-widths (dense up to [`DENSE_QUASI_NEWTON_MAX`]).
    pub fn for_size(n: usize) -> Self {
        if n <= DENSE_QUASI_NEWTON_MAX {
            QuasiNewton::Dense(None)
        } else {
            QuasiNewton::Diagonal(None)
        }
    }

    /// `B`, once there is one.
    pub fn hessian(&self) -> Option<Hessian<'_>> {
        match self {
            QuasiNewton::Dense(b) => b.as_deref().map(Hessian::Dense),
            QuasiNewton::Diagonal(b) => b.as_deref().map(Hessian::Diagonal),
        }
    }

    /// `½ dᵀB d` (0 without `B`).
    pub fn half_quad_form(&self, d: &[f64]) -> f64 {
        match self.hessian() {
            None => 0.0,
            Some(Hessian::Dense(b)) => 0.5 * quad_form(b, d),
            Some(Hessian::Diagonal(b)) => {
                0.5 * b.iter().zip(d).map(|(bi, di)| bi * di * di).sum::<f64>()
            }
        }
    }

    /// Updates `B` with the step `d` and the gradient change `y`.
    pub fn update(&mut self, d: &[f64], y: &[f64]) {
        match self {
            QuasiNewton::Dense(b) => bfgs_update(b, d, y),
            QuasiNewton::Diagonal(b) => diagonal_update(b, d, y),
        }
    }
}

fn quad_form(b: &[Vec<f64>], d: &[f64]) -> f64 {
    b.iter()
        .zip(d)
        .map(|(row, &di)| di * row.iter().zip(d).map(|(x, &dj)| x * dj).sum::<f64>())
        .sum()
}

/// Damped BFGS update (Powell 1978; Nocedal & Wright, *Numerical Optimization*, 2nd ed., Procedure
/// 18.2) of the constraint curvature `B` with step `d` and gradient change `y`. The first update with
/// `dᵀy > 0` initialises `B = (yᵀy / dᵀy)·I`; until then the model is pure SLP (`B` absent). The damping
/// keeps `B` positive definite, so the subproblem stays convex even for non-convex bounds.
fn bfgs_update(b: &mut Option<Vec<Vec<f64>>>, d: &[f64], y: &[f64]) {
    let n = d.len();
    let dy = dot(d, y);
    if b.is_none() {
        let Some(gamma) = initial_scale(d, y, dy) else {
            return;
        };
        *b = Some(
            (0..n)
                .map(|i| (0..n).map(|j| if i == j { gamma } else { 0.0 }).collect())
                .collect(),
        );
    }
    let Some(bm) = b.as_mut() else { return };
    let bd: Vec<f64> = bm.iter().map(|row| dot(row, d)).collect();
    let dbd = dot(d, &bd);
    if !(dbd > 0.0 && dbd.is_finite()) {
        return;
    }
    let theta = if dy >= 0.2 * dbd {
        1.0
    } else {
        0.8 * dbd / (dbd - dy)
    };
    let r: Vec<f64> = (0..n)
        .map(|i| theta * y[i] + (1.0 - theta) * bd[i])
        .collect();
    let dr = dot(d, &r);
    if !(dr > 0.0 && dr.is_finite()) {
        return;
    }
    for i in 0..n {
        for j in 0..n {
            bm[i][j] += -bd[i] * bd[j] / dbd + r[i] * r[j] / dr;
        }
    }
    // symmetrise against round-off
    #[allow(clippy::needless_range_loop)]
    for i in 0..n {
        for j in 0..i {
            let avg = 0.5 * (bm[i][j] + bm[j][i]);
            bm[i][j] = avg;
            bm[j][i] = avg;
        }
    }
}

/// The scale `yᵀy / dᵀy` that starts a curvature model, once a step has positive curvature
/// (`dᵀy > 10⁻¹²·|d|·|y|`); `None` before.
fn initial_scale(d: &[f64], y: &[f64], dy: f64) -> Option<f64> {
    let dd = dot(d, d);
    let yy = dot(y, y);
    (dd != 0.0 && dy > 1e-12 * (dd * yy).sqrt()).then(|| yy / dy)
}

/// Damped weak-secant update of a diagonal `B` (module docs).
fn diagonal_update(b: &mut Option<Vec<f64>>, d: &[f64], y: &[f64]) {
    let dy = dot(d, y);
    if b.is_none() {
        let Some(gamma) = initial_scale(d, y, dy) else {
            return;
        };
        *b = Some(vec![gamma; d.len()]);
    }
    let Some(bm) = b.as_mut() else { return };
    let dbd: f64 = bm.iter().zip(d).map(|(bi, di)| bi * di * di).sum();
    let d4: f64 = d.iter().map(|x| x.powi(4)).sum();
    if !(dbd > 0.0 && dbd.is_finite() && d4 > 0.0) {
        return;
    }
    let correction = (dy.max(0.2 * dbd) - dbd) / d4;
    if !correction.is_finite() {
        return;
    }
    for (bi, di) in bm.iter_mut().zip(d) {
        *bi = (*bi + correction * di * di).max(DIAGONAL_FLOOR * *bi);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_diagonal_update_meets_the_weak_secant_equation_and_stays_positive() {
        let mut qn = QuasiNewton::for_size(100);
        let d: Vec<f64> = (0..100).map(|i| 0.01 * (1.0 + (i % 3) as f64)).collect();
        // a separable curvature diag(h): y = h ⊙ d
        let h: Vec<f64> = (0..100).map(|i| 1.0 + (i % 5) as f64).collect();
        let y: Vec<f64> = d.iter().zip(&h).map(|(a, b)| a * b).collect();
        qn.update(&d, &y);
        qn.update(&d, &y);
        let Some(Hessian::Diagonal(b)) = qn.hessian() else {
            panic!("diagonal expected past the dense size")
        };
        let dbd: f64 = b.iter().zip(&d).map(|(bi, di)| bi * di * di).sum();
        assert!(
            (dbd - dot(&d, &y)).abs() <= 1e-12 * dbd,
            "{dbd} vs {}",
            dot(&d, &y)
        );
        assert!(b.iter().all(|&x| x > 0.0));
        assert!((qn.half_quad_form(&d) - 0.5 * dbd).abs() <= 1e-15 * dbd);
        // negative curvature is damped, never makes B indefinite
        let y_neg: Vec<f64> = y.iter().map(|x| -x).collect();
        qn.update(&d, &y_neg);
        let Some(Hessian::Diagonal(b)) = qn.hessian() else {
            unreachable!()
        };
        assert!(b.iter().all(|&x| x > 0.0));
        assert!(matches!(
            QuasiNewton::for_size(64),
            QuasiNewton::Dense(None)
        ));
    }
}
