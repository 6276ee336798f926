//! True-model evaluations at parameter points: parallel (rayon), in input order, through the cache.
//!
//! A *point* assigns values (in their keys' units) to the parameter keys of a batch's true model
//! ([`crate::study::truth::TrueModel`]). Its record holds the model's named outputs (for the gear
//! model: the natural frequencies and, for a response evaluation, every metric and the requested
//! time-series channels of the steady window). Results come back in input order, and each one is
//! computed from its own inputs alone, so they are identical for any thread count. Stages evaluate
//! through the run's [`super::evaluator::Evaluator`], which logs each batch and its warnings.

use super::cache::{Cache, Lookup};
use crate::interval::{parallel_map, Progress};
use crate::study::truth::{Condition, InvalidPoint, TrueModel};
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use thiserror::Error;

pub use crate::study::truth::record::{EvalError, EvalKind, PointRecord};

/// Everything shared by the points of one batch: the true model and the operating condition.
#[derive(Debug, Clone)]
pub struct EvalContext {
    /// The true model every point of the batch is evaluated on.
    pub model: Arc<dyn TrueModel>,
    /// The operating condition: pinion speed, in rpm.
    pub speed_rpm: f64,
}

/// Failure at one point, naming it.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("evaluation {index} at {} ({speed_rpm} rpm) failed: {message}", describe(.point))]
pub struct PointError {
    /// Position of the point in its batch (or plan).
    pub index: usize,
    /// The point: a value per parameter key, in the key's unit.
    pub point: Vec<(String, f64)>,
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// The model's error, in words.
    pub message: String,
}

fn describe(point: &[(String, f64)]) -> String {
    point
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl EvalContext {
    /// A context of `model` at `speed_rpm`.
    pub fn new(model: Arc<dyn TrueModel>, speed_rpm: f64) -> Self {
        Self { model, speed_rpm }
    }

    /// The operating condition of the batch.
    pub fn condition(&self) -> Condition {
        Condition {
            speed_rpm: self.speed_rpm,
        }
    }

    /// The parameter keys a point assigns, in point order.
    pub fn keys(&self) -> Vec<String> {
        self.model.keys()
    }

    /// The cache key of a point: everything its result depends on.
    pub fn cache_key(&self, point: &[f64]) -> Result<serde_json::Value, InvalidPoint> {
        self.model.cache_key(point, &self.condition())
    }

    /// Computes one point without the cache.
    pub fn compute(&self, point: &[f64]) -> Result<PointRecord, EvalError> {
        self.model.evaluate(point, &self.condition())
    }

    /// The same batch on the model's tightened twin (numerical resolution), if it has one.
    pub fn tightened(&self) -> Option<EvalContext> {
        self.model.tightened().map(|model| EvalContext {
            model,
            speed_rpm: self.speed_rpm,
        })
    }
}

/// Counts of how a batch was answered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct BatchStats {
    /// Points in the batch.
    pub points: usize,
    /// Points answered from the cache.
    pub cache_hits: usize,
    /// Points computed on the true model.
    pub computed: usize,
    /// Points identical to an earlier one in the same batch (answered by it).
    pub duplicates: usize,
    /// Cache entries that failed their checks and were recomputed.
    pub corrupt_entries_recomputed: usize,
    /// Points whose evaluation failed.
    pub failed: usize,
}

/// A point's cache key, or why the point is invalid.
type Prepared = Result<serde_json::Value, InvalidPoint>;

/// One evaluated batch: results in input order, how they were answered, and the warnings raised
/// (sorted, so they do not depend on the thread schedule).
#[derive(Debug, Clone)]
pub struct Batch {
    /// Each point's record or error, in input order.
    pub results: Vec<Result<PointRecord, PointError>>,
    /// How the batch was answered (computed, cached, failed).
    pub stats: BatchStats,
    /// Distinct warnings raised while evaluating (e.g. a cache entry not written), sorted.
    pub warnings: Vec<String>,
}

/// Evaluates `points` (each a value per key of `ctx.keys`) in parallel, in input order
/// ([`parallel_map`]), telling `progress` under `label` as distinct points finish.
pub fn evaluate_batch(
    ctx: &EvalContext,
    points: &[Vec<f64>],
    cache: Option<&Cache>,
    label: &str,
    progress: &dyn Progress,
) -> Batch {
    let (unique, owner) = distinct_points(ctx, points);
    let counts = CacheCounts::default();
    let keys = ctx.keys();
    let one = |(index, prepared): &(usize, Prepared)| {
        let at = At {
            ctx,
            keys: &keys,
            index: *index,
            point: &points[*index],
        };
        answer(&at, prepared, cache, &counts)
    };
    let unique_results: Vec<Result<PointRecord, PointError>> =
        parallel_map(&unique, one, label, progress);
    let results: Vec<Result<PointRecord, PointError>> =
        owner.iter().map(|&u| unique_results[u].clone()).collect();
    let cache_hits = counts.hits.into_inner();
    let stats = BatchStats {
        points: points.len(),
        cache_hits,
        computed: unique.len() - cache_hits,
        duplicates: points.len() - unique.len(),
        corrupt_entries_recomputed: counts.corrupt.into_inner(),
        failed: results.iter().filter(|r| r.is_err()).count(),
    };
    let mut warnings = counts
        .warnings
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner);
    warnings.sort();
    Batch {
        results,
        stats,
        warnings,
    }
}

/// The distinct points of a batch, each with its parameters and cache key built once (first
/// occurrence, its index), and per point the index of its distinct point. Identical points in one
/// batch (e.g. a design's centre and a validation point at the centre) are computed once:
/// otherwise which copy is computed and which found in the cache would depend on the thread
/// schedule. Points are matched by the hash of their full cache key.
fn distinct_points(ctx: &EvalContext, points: &[Vec<f64>]) -> (Vec<(usize, Prepared)>, Vec<usize>) {
    let mut first_of: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut owner = Vec::with_capacity(points.len());
    let mut unique: Vec<(usize, Prepared)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let prepared = ctx.cache_key(p);
        let tag = match &prepared {
            Ok(key) => Cache::hash_key(key),
            Err(_) => format!("invalid point {i}"),
        };
        let u = *first_of.entry(tag).or_insert_with(|| {
            unique.push((i, prepared));
            unique.len() - 1
        });
        owner.push(u);
    }
    (unique, owner)
}

/// Cache hits and corrupt entries of a batch, counted across threads, and its warnings.
#[derive(Default)]
struct CacheCounts {
    hits: AtomicUsize,
    corrupt: AtomicUsize,
    warnings: Mutex<Vec<String>>,
}

/// Where one distinct point sits: its batch, its keys, its index in the batch and its values.
struct At<'a> {
    ctx: &'a EvalContext,
    keys: &'a [String],
    index: usize,
    point: &'a [f64],
}

impl At<'_> {
    fn fail(&self, e: &dyn std::fmt::Display) -> PointError {
        PointError {
            index: self.index,
            point: self
                .keys
                .iter()
                .cloned()
                .zip(self.point.iter().copied())
                .collect(),
            speed_rpm: self.ctx.speed_rpm,
            message: e.to_string(),
        }
    }
}

/// One distinct point: from the cache, else computed and written to it.
fn answer(
    at: &At,
    prepared: &Prepared,
    cache: Option<&Cache>,
    counts: &CacheCounts,
) -> Result<PointRecord, PointError> {
    let key = prepared.as_ref().map_err(|e| at.fail(e))?;
    if let Some(cache) = cache {
        match cache.get::<PointRecord>(key) {
            Lookup::Hit(rec) => {
                counts.hits.fetch_add(1, Ordering::Relaxed);
                return Ok(rec);
            }
            Lookup::Corrupt(_) => {
                counts.corrupt.fetch_add(1, Ordering::Relaxed);
            }
            Lookup::Miss => {}
        }
    }
    let rec = at.ctx.compute(at.point).map_err(|e| at.fail(&e));
    if let (Some(cache), Ok(rec)) = (cache, &rec) {
        // A failed cache write loses only time, never a result: report it and go on.
        if let Err(e) = cache.put(key, rec) {
            let warning = format!("cannot write cache entry in {}: {e}", cache.dir().display());
            counts
                .warnings
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .push(warning);
        }
    }
    rec
}
