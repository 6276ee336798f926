//! Running the model at the design points: rayon-parallel, in input order, with a progress
//! observer.
//!
//! `values[p] = model(κ_p)` for every physical design point `κ_p`. Points are processed by
//! [`parallel_map`] (`par_iter().map().collect()`, which keeps input order), so the result (and
//! every error, which is the failure with the lowest point index) is identical for any
//! `RAYON_NUM_THREADS`. Results are validated serially after collection: a model error, a NaN/∞
//! output or an output vector of the wrong length is a typed error naming the point by index and
//! physical coordinates. To cache or distribute the model runs, wrap the model (the study's
//! evaluation service does), or evaluate elsewhere and call [`crate::interval::fit()`] directly.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::design::Design;
use super::error::{IntervalError, ModelError, Result};

/// An observer of a long loop: told, as items finish (from worker threads, in completion order),
/// how many of how many are done, under a label naming the stage.
pub trait Progress: Sync {
    /// Called after each finished item: `done` of `total` items under the stage named by `label`
    /// are finished.
    fn update(&self, label: &str, done: usize, total: usize);
}

/// The observer that ignores every update.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn update(&self, _label: &str, _done: usize, _total: usize) {}
}

/// `f` at every item, in parallel, in input order, telling `progress` under `label` after each one.
pub fn parallel_map<T, R, F>(items: &[T], f: F, label: &str, progress: &dyn Progress) -> Vec<R>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> R + Sync,
{
    let total = items.len();
    let done = AtomicUsize::new(0);
    items
        .par_iter()
        .map(|item| {
            let r = f(item);
            progress.update(label, done.fetch_add(1, Ordering::Relaxed) + 1, total);
            r
        })
        .collect()
}

/// Options of [`evaluate`]: who is told of the progress, under which label.
#[derive(Clone, Copy)]
pub struct EvalOptions<'a> {
    /// Observer told of each finished point.
    pub progress: &'a dyn Progress,
    /// Stage label passed to the observer.
    pub label: &'a str,
}

impl Default for EvalOptions<'_> {
    fn default() -> Self {
        Self {
            progress: &NoProgress,
            label: "model evaluations",
        }
    }
}

impl std::fmt::Debug for EvalOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EvalOptions")
            .field("label", &self.label)
            .finish_non_exhaustive()
    }
}

/// Evaluates `model` at every design point (physical coordinates), in parallel, in design order.
pub fn evaluate<F, E>(design: &Design, model: F, options: &EvalOptions<'_>) -> Result<Vec<Vec<f64>>>
where
    F: Fn(&[f64]) -> std::result::Result<Vec<f64>, E> + Sync,
    E: Into<ModelError>,
{
    evaluate_points(&design.physical_points(), model, options)
}

/// Evaluates `model` at given physical points, in parallel, in input order.
pub fn evaluate_points<F, E>(
    points: &[Vec<f64>],
    model: F,
    options: &EvalOptions<'_>,
) -> Result<Vec<Vec<f64>>>
where
    F: Fn(&[f64]) -> std::result::Result<Vec<f64>, E> + Sync,
    E: Into<ModelError>,
{
    let raw = parallel_map(
        points,
        |p| model(p).map_err(Into::into),
        options.label,
        options.progress,
    );
    validated(points, raw)
}

/// Serial validation in input order: the first failure, empty answer, answer of another length
/// than the first, or non-finite value is the error, naming its point.
fn validated(
    points: &[Vec<f64>],
    raw: Vec<std::result::Result<Vec<f64>, ModelError>>,
) -> Result<Vec<Vec<f64>>> {
    let failures = raw.iter().filter(|r| r.is_err()).count();
    let mut out = Vec::with_capacity(points.len());
    let mut q = None;
    for (i, r) in raw.into_iter().enumerate() {
        let v = r.map_err(|source| IntervalError::ModelFailed {
            index: i,
            point: points[i].clone(),
            failures,
            source,
        })?;
        if v.is_empty() {
            return Err(IntervalError::NoOutputs {
                index: i,
                point: points[i].clone(),
            });
        }
        let expected = *q.get_or_insert(v.len());
        if v.len() != expected {
            return Err(IntervalError::OutputLengthMismatch {
                index: i,
                point: points[i].clone(),
                expected,
                got: v.len(),
            });
        }
        if let Some((o, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(IntervalError::NonFiniteValue {
                index: i,
                point: points[i].clone(),
                output: o,
                value,
            });
        }
        out.push(v);
    }
    Ok(out)
}

/// Evaluates an infallible model (`Fn(&[f64]) -> Vec<f64>`); NaN outputs are still errors.
pub fn evaluate_fn<F>(design: &Design, model: F, options: &EvalOptions<'_>) -> Result<Vec<Vec<f64>>>
where
    F: Fn(&[f64]) -> Vec<f64> + Sync,
{
    evaluate(
        design,
        |p: &[f64]| Ok::<_, std::convert::Infallible>(model(p)),
        options,
    )
}

impl super::fit::Surrogate {
    /// Convenience: [`evaluate`] then [`crate::interval::fit()`] (evaluation and fitting stay
    /// separable: use those two directly to cache or distribute the model runs).
    pub fn from_model<F, E>(
        design: &Design,
        basis: &super::basis::Basis,
        model: F,
        options: &EvalOptions<'_>,
        settings: &super::fit::FitSettings,
    ) -> Result<Self>
    where
        F: Fn(&[f64]) -> std::result::Result<Vec<f64>, E> + Sync,
        E: Into<ModelError>,
    {
        let values = evaluate(design, model, options)?;
        super::fit::fit(design, basis, &values, settings)
    }
}
