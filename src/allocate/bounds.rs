//! The interface to whatever bounds the metrics over a tolerance box.
//!
//! The allocator sees the constraint functions only through [`BoundModel`]: given the box centres `x̄`
//! and half-widths `t` of all parameters (problem order, parameter units), it returns the bound
//! `g_j(x̄, t)` of every constraint `j` (problem order) — the upper bound of the metric's range for an
//! `upper` constraint, the lower bound for a `lower` one — and the gradient `∂g_j/∂t_i`.
//!
//! For an interval surrogate the gradient of a sub-box bound follows from its arg-max point: if the
//! maximum of `f` over `x̄ ± t` is attained at `x* = x̄ + t ⊙ δ*` with `δ* ∈ [−1, 1]ⁿ`, then
//! `∂ max/∂t_i = δ*_i · ∂f/∂x_i(x*)` (envelope theorem; `δ*_i = ±1` on the box face).
//! Gradients with respect to catalogue parameters are not used (their grades are fixed while the
//! continuous half-widths are optimised) and may be left as written (zero).

use super::error::{AllocError, BoxedError};
use super::problem::Problem;

/// Bound functions `g_j(x̄, t)` with gradients in `t`.
pub trait BoundModel {
    /// The model's error type.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Number of constraints (must equal the problem's).
    fn n_constraints(&self) -> usize;

    /// Writes `values[j] = g_j(centre, half_width)` and `grad[j][i] = ∂g_j/∂t_i`.
    ///
    /// `centre` and `half_width` have one entry per parameter; `values` has `n_constraints()` entries;
    /// `grad` has `n_constraints()` rows of one entry per parameter, zeroed by the caller before each
    /// call. Must not return NaN/∞ (the allocator reports an error if it does).
    fn eval(
        &self,
        centre: &[f64],
        half_width: &[f64],
        values: &mut [f64],
        grad: &mut [Vec<f64>],
    ) -> Result<(), Self::Error>;
}

impl<M: BoundModel + ?Sized> BoundModel for &M {
    type Error = M::Error;
    fn n_constraints(&self) -> usize {
        (**self).n_constraints()
    }
    fn eval(
        &self,
        centre: &[f64],
        half_width: &[f64],
        values: &mut [f64],
        grad: &mut [Vec<f64>],
    ) -> Result<(), Self::Error> {
        (**self).eval(centre, half_width, values, grad)
    }
}

/// A [`BoundModel`] from a closure `f(centre, half_width, values, grad) -> Result<(), E>`.
///
/// ```
/// use geartol::allocate::{BoundModel, FnBounds};
/// // worst-case stack Σ t_i with unit sensitivities
/// let stack = FnBounds::new(1, |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
///     v[0] = t.iter().sum();
///     g[0].iter_mut().for_each(|x| *x = 1.0);
///     Ok::<(), std::convert::Infallible>(())
/// });
/// assert_eq!(stack.n_constraints(), 1);
/// ```
pub struct FnBounds<F> {
    m: usize,
    f: F,
}

impl<F> FnBounds<F> {
    /// Wraps `f`, which fills `m` constraint values.
    pub fn new(m: usize, f: F) -> Self {
        FnBounds { m, f }
    }
}

impl<F, E> BoundModel for FnBounds<F>
where
    F: Fn(&[f64], &[f64], &mut [f64], &mut [Vec<f64>]) -> Result<(), E>,
    E: std::error::Error + Send + Sync + 'static,
{
    type Error = E;
    fn n_constraints(&self) -> usize {
        self.m
    }
    fn eval(
        &self,
        centre: &[f64],
        half_width: &[f64],
        values: &mut [f64],
        grad: &mut [Vec<f64>],
    ) -> Result<(), E> {
        (self.f)(centre, half_width, values, grad)
    }
}

/// Calls a model, counts evaluations and checks the outputs for NaN/∞.
pub(crate) struct Evaluator<'a, M> {
    model: &'a M,
    problem: &'a Problem,
    continuous: Vec<usize>,
    count: std::cell::Cell<usize>,
}

impl<'a, M: BoundModel> Evaluator<'a, M> {
    pub fn new(problem: &'a Problem, model: &'a M) -> Result<Self, AllocError> {
        let got = model.n_constraints();
        let expected = problem.constraints().len();
        if got != expected {
            return Err(AllocError::ConstraintCount { expected, got });
        }
        Ok(Evaluator {
            model,
            problem,
            continuous: problem.continuous_indices(),
            count: std::cell::Cell::new(0),
        })
    }

    /// Number of model evaluations so far.
    pub fn count(&self) -> usize {
        self.count.get()
    }

    /// Evaluates bounds and gradients at the box `centre ± half_width`.
    pub fn eval(
        &self,
        centre: &[f64],
        half_width: &[f64],
        values: &mut [f64],
        grad: &mut [Vec<f64>],
    ) -> Result<(), AllocError> {
        let evaluation = self.count.get() + 1;
        self.count.set(evaluation);
        values.iter_mut().for_each(|v| *v = 0.0);
        for row in grad.iter_mut() {
            row.iter_mut().for_each(|x| *x = 0.0);
        }
        self.model
            .eval(centre, half_width, values, grad)
            .map_err(|e| AllocError::Model {
                evaluation,
                source: Box::new(e) as BoxedError,
            })?;
        let cons = self.problem.constraints();
        for (j, &v) in values.iter().enumerate() {
            if !v.is_finite() {
                return Err(AllocError::NonFiniteValue {
                    constraint: cons[j].name.clone(),
                    value: v,
                    evaluation,
                });
            }
        }
        for &i in &self.continuous {
            for (j, row) in grad.iter().enumerate() {
                let d = row.get(i).copied().unwrap_or(f64::NAN);
                if !d.is_finite() {
                    return Err(AllocError::NonFiniteGradient {
                        constraint: cons[j].name.clone(),
                        parameter: self.problem.parameters()[i].name.clone(),
                        value: d,
                        evaluation,
                    });
                }
            }
        }
        Ok(())
    }
}
