//! Running the model at the design points: rayon-parallel, in input order, with a progress callback
//! and a cache hook.
//!
//! `values[p] = model(κ_p)` for every physical design point `κ_p`. Points are processed with
//! `par_iter().map().collect()`, which keeps input order, so the result (and every error, which is
//! the failure with the lowest point index) is identical for any `RAYON_NUM_THREADS`. Results are
//! validated serially after collection: a model error, a NaN/∞ output or an output vector of the
//! wrong length is a typed error naming the point by index and physical coordinates.
//!
//! A [`PointCache`] is asked first for every point; on a miss the model runs and the (finite)
//! result is offered back with [`PointCache::put`]. The cache needs interior mutability (it is
//! shared by the worker threads).

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::design::Design;
use super::error::{IntervalError, ModelError, Result};

/// A store of model results keyed by the point (and its index in the design).
pub trait PointCache: Sync {
    /// Values of the model at `point` if known.
    fn get(&self, index: usize, point: &[f64]) -> Option<Vec<f64>>;
    /// Offers a freshly computed, finite result. Default: ignore.
    fn put(&self, _index: usize, _point: &[f64], _values: &[f64]) {}
}

/// Progress report, sent after each point (from worker threads, in completion order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Points finished so far (model or cache).
    pub done: usize,
    /// Points in total.
    pub total: usize,
    /// Points answered by the cache so far.
    pub cached: usize,
}

/// Options of [`evaluate`].
#[derive(Default, Clone, Copy)]
pub struct EvalOptions<'a> {
    /// Called after every point.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    /// Asked before running the model.
    pub cache: Option<&'a dyn PointCache>,
}

impl std::fmt::Debug for EvalOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EvalOptions")
            .field("progress", &self.progress.is_some())
            .field("cache", &self.cache.is_some())
            .finish()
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
    let raw = evaluate_raw(points, model, options);
    validated(points, raw)
}

/// The model's answers at every point (from the cache where it has them; finite answers are put
/// into it), in parallel, in input order, reporting progress as each point completes.
fn evaluate_raw<F, E>(
    points: &[Vec<f64>],
    model: F,
    options: &EvalOptions<'_>,
) -> Vec<std::result::Result<Vec<f64>, ModelError>>
where
    F: Fn(&[f64]) -> std::result::Result<Vec<f64>, E> + Sync,
    E: Into<ModelError>,
{
    let total = points.len();
    let done = AtomicUsize::new(0);
    let cached = AtomicUsize::new(0);
    points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let hit = options.cache.and_then(|c| c.get(i, p));
            let from_cache = hit.is_some();
            let r = match hit {
                Some(v) => Ok(v),
                None => {
                    let r = model(p).map_err(Into::into);
                    if let (Ok(v), Some(c)) = (&r, options.cache) {
                        if v.iter().all(|x| x.is_finite()) {
                            c.put(i, p, v);
                        }
                    }
                    r
                }
            };
            let c = if from_cache {
                cached.fetch_add(1, Ordering::Relaxed) + 1
            } else {
                cached.load(Ordering::Relaxed)
            };
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(cb) = options.progress {
                cb(Progress {
                    done: d,
                    total,
                    cached: c,
                });
            }
            r
        })
        .collect()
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
