//! True-model evaluations at parameter points: parallel (rayon), in input order, through the cache.
//!
//! A *point* assigns values (in their keys' units) to the toleranced parameter keys on top of a base
//! parameter set. Its record holds the natural frequencies and, for a response evaluation, every metric
//! and the requested time-series channels of the steady window. Results come back in input order, and
//! each one is computed from its own inputs alone, so they are identical for any thread count.

use super::cache::{Cache, Lookup};
use crate::interval::{parallel_map, Progress};
use crate::model::params::ParamError;
use crate::model::{GearBearing, ModelError, ModelParams};
use crate::simulate::metrics::Metric;
use crate::simulate::sanity::checked_modes;
use crate::simulate::series::Channel;
use crate::simulate::{simulate, SimError, SimSettings};
use crate::study::spec::output::Output;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

/// What is computed at each point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EvalKind {
    /// Static equilibrium and natural frequencies only.
    Modes,
    /// Natural frequencies plus the simulated steady response.
    Response,
}

/// Everything shared by the points of one batch.
#[derive(Debug, Clone)]
pub struct EvalContext {
    pub base: ModelParams,
    pub speed_rpm: f64,
    pub settings: SimSettings,
    /// The parameter keys a point assigns, in point order.
    pub keys: Vec<String>,
    pub kind: EvalKind,
    /// Channels to keep (response only), sampled every `series_stride`-th simulation sample.
    pub channels: Vec<Channel>,
    pub series_stride: usize,
}

/// The stored result of one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    pub natural_frequencies_hz: Vec<f64>,
    /// Metric values by name (response only); `None` where the metric does not apply.
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Window start [s], sample spacing [s] and the kept channels.
    pub series_t0_s: f64,
    pub series_dt_s: f64,
    pub series: BTreeMap<String, Vec<f64>>,
    pub static_residual_rel: f64,
    pub rhs_evaluations: u64,
}

impl PointRecord {
    /// A metric's value, if defined.
    pub fn metric(&self, m: Metric) -> Option<f64> {
        self.metrics.get(m.name()).copied().flatten()
    }

    /// An output's value, if defined (a metric of a modes-only record is not).
    pub fn output(&self, o: Output) -> Option<f64> {
        match o {
            Output::NaturalFrequency(_) => o
                .mode_index()
                .and_then(|i| self.natural_frequencies_hz.get(i).copied()),
            Output::Metric(m) => self.metric(m),
        }
    }
}

/// Why one point could not be computed (each message as its source gives it).
#[derive(Debug, Error)]
pub enum EvalError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Simulation(#[from] SimError),
    #[error("channel {0} is not defined for this model (e.g. ball gaps with linear supports)")]
    ChannelUndefined(&'static str),
}

/// Failure at one point, naming it.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("evaluation {index} at {} ({speed_rpm} rpm) failed: {message}", describe(.point))]
pub struct PointError {
    pub index: usize,
    pub point: Vec<(String, f64)>,
    pub speed_rpm: f64,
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
    /// The model parameters at a point.
    pub fn params_at(&self, point: &[f64]) -> Result<ModelParams, ParamError> {
        let mut p = self.base.clone();
        for (k, v) in self.keys.iter().zip(point) {
            p.set(k, *v)?;
        }
        Ok(p)
    }

    /// The cache key of a point: everything its result depends on.
    pub fn cache_key(&self, params: &ModelParams) -> serde_json::Value {
        json!({
            "format": super::cache::CACHE_FORMAT,
            "crate_version": env!("CARGO_PKG_VERSION"),
            // Fingerprint of the model/simulation source (build.rs): new physics, new entries.
            "model_source": env!("GEARTOL_MODEL_SOURCE_HASH"),
            "kind": self.kind,
            "params": params,
            "speed_rpm": self.speed_rpm,
            "settings": if self.kind == EvalKind::Response { json!(self.settings) } else { json!(null) },
            "channels": self.channels.iter().map(|c| c.spec().name).collect::<Vec<_>>(),
            "series_stride": self.series_stride,
        })
    }

    /// Computes one point without the cache.
    pub fn compute(&self, params: &ModelParams) -> Result<PointRecord, EvalError> {
        let model = GearBearing::new(params, self.speed_rpm)?;
        // Equilibrium and modes checked against the physical sanity bounds (the simulation checks
        // its own equilibrium and window): an absurd result is a failure naming the point.
        let modes = checked_modes(&model)?;
        let mut rec = PointRecord {
            natural_frequencies_hz: modes.natural_frequencies_hz,
            metrics: BTreeMap::new(),
            series_t0_s: 0.0,
            series_dt_s: 0.0,
            series: BTreeMap::new(),
            static_residual_rel: modes.static_residual_rel,
            rhs_evaluations: 0,
        };
        if self.kind == EvalKind::Response {
            let r = simulate(&model, &self.settings)?;
            for (m, v) in r.metrics.iter() {
                rec.metrics
                    .insert(m.name().to_string(), v.is_finite().then_some(v));
            }
            let stride = self.series_stride.max(1);
            rec.series_t0_s = r.window_s.0;
            rec.series_dt_s = r.sample_dt_s * stride as f64;
            for c in &self.channels {
                let v: Vec<f64> = r
                    .series
                    .channel(*c)
                    .iter()
                    .step_by(stride)
                    .copied()
                    .collect();
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(EvalError::ChannelUndefined(c.spec().name));
                }
                rec.series.insert(c.spec().name.to_string(), v);
            }
            rec.rhs_evaluations = r.stats.rhs_evaluations as u64;
        }
        Ok(rec)
    }
}

/// Counts of how a batch was answered.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct BatchStats {
    pub points: usize,
    pub cache_hits: usize,
    pub computed: usize,
    /// Points identical to an earlier one in the same batch (answered by it).
    pub duplicates: usize,
    pub corrupt_entries_recomputed: usize,
    pub failed: usize,
}

/// A point's parameters and cache key, or why the point is invalid.
type Prepared = Result<(ModelParams, serde_json::Value), ParamError>;

/// Evaluates `points` (each a value per key of `ctx.keys`) in parallel, in input order
/// ([`parallel_map`]), telling `progress` under `label` as distinct points finish.
pub fn evaluate_points(
    ctx: &EvalContext,
    points: &[Vec<f64>],
    cache: Option<&Cache>,
    label: &str,
    progress: &dyn Progress,
) -> (Vec<Result<PointRecord, PointError>>, BatchStats) {
    let (unique, owner) = distinct_points(ctx, points);
    let counts = CacheCounts::default();
    let one = |(index, prepared): &(usize, Prepared)| {
        answer(ctx, *index, &points[*index], prepared, cache, &counts)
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
    (results, stats)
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
        let prepared = ctx.params_at(p).map(|params| {
            let key = ctx.cache_key(&params);
            (params, key)
        });
        let tag = match &prepared {
            Ok((_, key)) => Cache::hash_key(key),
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

/// Cache hits and corrupt entries of a batch, counted across threads.
#[derive(Default)]
struct CacheCounts {
    hits: AtomicUsize,
    corrupt: AtomicUsize,
}

/// One distinct point (batch index `index`): from the cache, else computed and written to it.
fn answer(
    ctx: &EvalContext,
    index: usize,
    point: &[f64],
    prepared: &Prepared,
    cache: Option<&Cache>,
    counts: &CacheCounts,
) -> Result<PointRecord, PointError> {
    let fail = |e: &dyn std::fmt::Display| PointError {
        index,
        point: ctx
            .keys
            .iter()
            .cloned()
            .zip(point.iter().copied())
            .collect(),
        speed_rpm: ctx.speed_rpm,
        message: e.to_string(),
    };
    let (params, key) = prepared.as_ref().map_err(|e| fail(e))?;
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
    let rec = ctx.compute(params).map_err(|e| fail(&e));
    if let (Some(cache), Ok(rec)) = (cache, &rec) {
        // A failed cache write loses only time, never a result: report it and go on.
        if let Err(e) = cache.put(key, rec) {
            eprintln!(
                "warning: cannot write cache entry in {}: {e}",
                cache.dir().display()
            );
        }
    }
    rec
}
