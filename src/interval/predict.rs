//! Evaluating the surrogate at physical points (value, all outputs, physical gradient).
//!
//! `p(κ) = Σ_t c_t Π_l T_{i_tl}((κ_l − c_l)/r_l)`, `∂p/∂κ_l = (∂p/∂x_l)/r_l`. Points outside the
//! box are refused ([`IntervalError::OutsideBox`]): the surrogate is not an extrapolator.

use super::bounds::BoundsWorkspace;
use super::error::{IntervalError, Result};
use super::fit::Surrogate;

impl Surrogate {
    fn point_to_unit(&self, kappa: &[f64], ws: &mut BoundsWorkspace) -> Result<()> {
        self.bx.check_len("point", kappa.len())?;
        ws.check(&self.basis)?;
        for (l, p) in self.bx.params().iter().enumerate() {
            let v = kappa[l];
            let slack = 1e-9 * p.radius();
            if !(v >= p.lo - slack && v <= p.hi + slack) {
                return Err(IntervalError::OutsideBox {
                    param: p.name.clone(),
                    index: l,
                    value: v,
                    lo: p.lo,
                    hi: p.hi,
                });
            }
            ws.x[l] = ((v - self.bx.centre()[l]) / self.bx.radius()[l]).clamp(-1.0, 1.0);
        }
        Ok(())
    }

    /// Surrogate value of one output at a physical point, allocation-free with a reused `ws`.
    pub fn value_with(
        &self,
        output: usize,
        kappa: &[f64],
        ws: &mut BoundsWorkspace,
    ) -> Result<f64> {
        self.check_output(output)?;
        self.point_to_unit(kappa, ws)?;
        Ok(self.basis.eval(self.coeffs_of(output), &ws.x, &mut ws.s))
    }

    /// Surrogate value of one output at a physical point.
    pub fn value(&self, output: usize, kappa: &[f64]) -> Result<f64> {
        let mut ws = self.workspace();
        self.value_with(output, kappa, &mut ws)
    }

    /// Value of one output at a unit point `x ∈ [−1, 1]^m` (no checks beyond debug assertions;
    /// for inner loops).
    pub fn value_unit(&self, output: usize, x: &[f64], ws: &mut BoundsWorkspace) -> f64 {
        self.basis.eval(self.coeffs_of(output), x, &mut ws.s)
    }

    /// Values of every output at a physical point (one basis row, then one dot product per output).
    pub fn values(&self, kappa: &[f64]) -> Result<Vec<f64>> {
        let mut ws = self.workspace();
        self.point_to_unit(kappa, &mut ws)?;
        let mut row = vec![0.0; self.basis.len()];
        self.basis.eval_basis(&ws.x, &mut ws.s, &mut row);
        Ok((0..self.outputs)
            .map(|o| self.coeffs_of(o).iter().zip(&row).map(|(c, b)| c * b).sum())
            .collect())
    }

    /// Value and physical gradient `∂p/∂κ_l` of one output at a physical point.
    pub fn gradient_with(
        &self,
        output: usize,
        kappa: &[f64],
        ws: &mut BoundsWorkspace,
        grad: &mut [f64],
    ) -> Result<f64> {
        self.check_output(output)?;
        self.bx.check_len("gradient output", grad.len())?;
        self.point_to_unit(kappa, ws)?;
        let v = self
            .basis
            .eval_grad(self.coeffs_of(output), &ws.x, &mut ws.s, grad);
        for (g, r) in grad.iter_mut().zip(self.bx.radius()) {
            *g /= r;
        }
        Ok(v)
    }

    /// Value and physical gradient (allocating).
    pub fn gradient(&self, output: usize, kappa: &[f64]) -> Result<(f64, Vec<f64>)> {
        let mut ws = self.workspace();
        let mut g = vec![0.0; self.dim()];
        let v = self.gradient_with(output, kappa, &mut ws, &mut g)?;
        Ok((v, g))
    }
}
