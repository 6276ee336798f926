//! Cluster shards: split a study's planned true-model evaluations over independent processes that
//! share one evaluation cache.
//!
//! The unit of work is [`planned_evaluations`](super::planned_evaluations): every `(context, point)`
//! pair a study's `run` will ask for, in a fixed order. Evaluation `i` belongs to shard `i mod N`, so
//! the shards are disjoint, cover everything, and have sizes that differ by at most one. Each shard
//! fills the shared cache (writes are atomic, see [`cache`](super::cache)); a final `geartol run`
//! then finds every evaluation in the cache and only fits, bounds and writes the report.
//!
//! ```text
//! geartol plan study.toml --shards 16            # what will run where (index, shard, point, hash)
//! geartol eval study.toml --shard 3/16           # one shard (or from SLURM_ARRAY_TASK_ID/COUNT)
//! geartol run  study.toml                        # assemble: all cache hits, writes the report
//! ```
//!
//! Nothing here changes a result: a point's record depends on its own inputs only, and its cache key
//! holds all of them, so the assembled report is the one a single uninterrupted run writes.

use super::analysis::AnalysisError;
use super::cache::{Cache, Lookup};
use super::evaluate::{evaluate_points, BatchStats, EvalContext, PointError, PointRecord};
use super::validate::Study;
use serde::Serialize;
use std::fmt;
use thiserror::Error;

/// Shard `index` of `count` (0 ≤ index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ShardSpec {
    pub index: usize,
    pub count: usize,
}

impl fmt::Display for ShardSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why a shard could not be set up or completed.
#[derive(Debug, Error)]
pub enum ShardError {
    /// A malformed `--shard` value or Slurm environment (bad input).
    #[error("{0}")]
    Spec(String),
    /// The study's evaluations could not be planned (bad input: the surrogate settings).
    #[error(transparent)]
    Plan(#[from] AnalysisError),
    /// A parameter point could not be applied to the model (bad input).
    #[error("evaluation {index}: {message}")]
    Point { index: usize, message: String },
    /// A simulation failed and the study says `on_failure = "fail"` (numerical failure). The other
    /// points of the shard were still evaluated and cached.
    #[error(
        "{failed} evaluation(s) of shard {shard} failed (the others are cached); first: {first}"
    )]
    Failed {
        shard: ShardSpec,
        failed: usize,
        first: PointError,
    },
}

impl ShardSpec {
    /// The whole plan as one shard.
    pub const ALL: ShardSpec = ShardSpec { index: 0, count: 1 };

    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 {
            return Err(ShardError::Spec(
                "the shard count must be at least 1".into(),
            ));
        }
        if index >= count {
            return Err(ShardError::Spec(format!(
                "shard index {index} is out of range for {count} shard(s): use 0..={}",
                count - 1
            )));
        }
        Ok(Self { index, count })
    }

    /// Parses `I/N` (0-based index I of N shards).
    pub fn parse(text: &str) -> Result<Self, ShardError> {
        let bad = || {
            ShardError::Spec(format!(
                "--shard '{text}': expected I/N with 0 <= I < N, e.g. 0/4 (shards are numbered from 0)"
            ))
        };
        let (i, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(i, n)
    }

    /// The shard of a Slurm job-array task: `SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT` and, when
    /// set, `SLURM_ARRAY_TASK_MIN` and `SLURM_ARRAY_TASK_STEP` (so `--array=1-16` and
    /// `--array=0-30:2` work too). `Ok(None)` outside a job array.
    pub fn from_env(get: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, ShardError> {
        let Some(id) = get("SLURM_ARRAY_TASK_ID") else {
            return Ok(None);
        };
        let num = |name: &str, text: &str| -> Result<usize, ShardError> {
            text.trim()
                .parse()
                .map_err(|_| ShardError::Spec(format!("{name} = '{text}' is not a whole number")))
        };
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let count = get("SLURM_ARRAY_TASK_COUNT").ok_or_else(|| {
            ShardError::Spec("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not".into())
        })?;
        let count = num("SLURM_ARRAY_TASK_COUNT", &count)?;
        let min = match get("SLURM_ARRAY_TASK_MIN") {
            Some(t) => num("SLURM_ARRAY_TASK_MIN", &t)?,
            None => 0,
        };
        let step = match get("SLURM_ARRAY_TASK_STEP") {
            Some(t) => num("SLURM_ARRAY_TASK_STEP", &t)?.max(1),
            None => 1,
        };
        let offset = id.checked_sub(min).ok_or_else(|| {
            ShardError::Spec(format!(
                "SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"
            ))
        })?;
        if offset % step != 0 {
            return Err(ShardError::Spec(format!(
                "SLURM_ARRAY_TASK_ID {id} is not on the array's step {step} from {min}"
            )));
        }
        Self::new(offset / step, count).map(Some)
    }

    /// Whether evaluation `i` of the plan belongs to this shard.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// One row of a study's evaluation plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannedEval {
    /// Position in [`planned_evaluations`](super::planned_evaluations).
    pub index: usize,
    /// The shard it belongs to (`index mod shards`).
    pub shard: usize,
    pub speed_rpm: f64,
    pub kind: super::evaluate::EvalKind,
    /// The point: a value per uncertain parameter key, in the key's unit.
    pub point: Vec<(String, f64)>,
    /// The cache hash of the evaluation (its file is `<cache>/<hash[..2]>/<hash>.json`).
    pub hash: String,
}

impl PlannedEval {
    /// The point as `key=value, …`.
    pub fn point_text(&self) -> String {
        self.point
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn point_of(ctx: &EvalContext, point: &[f64]) -> Vec<(String, f64)> {
    ctx.keys
        .iter()
        .cloned()
        .zip(point.iter().copied())
        .collect()
}

/// The evaluation plan of a study split into `shards` shards.
pub fn plan_table(study: &Study, shards: usize) -> Result<Vec<PlannedEval>, ShardError> {
    let spec = ShardSpec::new(0, shards)?;
    super::planned_evaluations(study)?
        .iter()
        .enumerate()
        .map(|(index, (ctx, point))| {
            let params = ctx
                .params_at(point)
                .map_err(|message| ShardError::Point { index, message })?;
            Ok(PlannedEval {
                index,
                shard: index % spec.count,
                speed_rpm: ctx.speed_rpm,
                kind: ctx.kind,
                point: point_of(ctx, point),
                hash: Cache::hash_key(&ctx.cache_key(&params)),
            })
        })
        .collect()
}

/// Whether each planned evaluation already has a valid (checksum-verified) cache entry.
pub fn cached(study: &Study, cache: &Cache) -> Result<Vec<bool>, ShardError> {
    super::planned_evaluations(study)?
        .iter()
        .enumerate()
        .map(|(index, (ctx, point))| {
            let params = ctx
                .params_at(point)
                .map_err(|message| ShardError::Point { index, message })?;
            Ok(matches!(
                cache.get::<PointRecord>(&ctx.cache_key(&params)),
                Lookup::Hit(_)
            ))
        })
        .collect()
}

/// What one shard did.
#[derive(Debug, Clone, Serialize)]
pub struct ShardSummary {
    pub shard: ShardSpec,
    /// Evaluations in the whole plan.
    pub planned: usize,
    /// Totals over the shard's batches (one batch per evaluation context, e.g. per speed).
    pub stats: BatchStats,
    /// Failed points (kept out of the cache; `run` will meet them again and apply `on_failure`).
    pub failures: Vec<String>,
}

/// Consecutive planned evaluations sharing one context: the context, its identity (the cache key of
/// its base parameters) and the (plan index, point) pairs.
type Group<'a> = (&'a EvalContext, serde_json::Value, Vec<(usize, Vec<f64>)>);

/// Evaluates shard `shard` of the study's plan through `cache`.
///
/// Every point of the shard is attempted, in parallel within each context. Failed points are not
/// cached. With `on_failure = "fail"` any failure makes the result an error (after all other points
/// were stored); with `"exclude"` the failures are listed in the summary. `progress(label, done,
/// total)` is called as points finish.
pub fn eval_shard(
    study: &Study,
    shard: ShardSpec,
    cache: &Cache,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<ShardSummary, ShardError> {
    let plan = super::planned_evaluations(study)?;
    let planned = plan.len();
    // Consecutive runs of the same context (the plan is ordered context by context).
    let mut groups: Vec<Group> = Vec::new();
    for (i, (ctx, point)) in plan.iter().enumerate() {
        if !shard.owns(i) {
            continue;
        }
        let identity = ctx.cache_key(&ctx.base);
        match groups.last_mut() {
            Some((_, id, pts)) if *id == identity => pts.push((i, point.clone())),
            _ => groups.push((ctx, identity, vec![(i, point.clone())])),
        }
    }
    let mut stats = BatchStats::default();
    let mut failures = Vec::new();
    let mut first_failure = None;
    let n_groups = groups.len();
    for (g, (ctx, _, pts)) in groups.into_iter().enumerate() {
        let label = if n_groups > 1 {
            format!(
                "shard {shard}: {} rpm ({}/{n_groups})",
                ctx.speed_rpm,
                g + 1
            )
        } else {
            format!("shard {shard}: {} rpm", ctx.speed_rpm)
        };
        let points: Vec<Vec<f64>> = pts.iter().map(|(_, p)| p.clone()).collect();
        let (results, st) =
            evaluate_points(ctx, &points, Some(cache), &|d, t| progress(&label, d, t));
        stats.points += st.points;
        stats.cache_hits += st.cache_hits;
        stats.computed += st.computed;
        stats.corrupt_entries_recomputed += st.corrupt_entries_recomputed;
        stats.failed += st.failed;
        for ((plan_index, _), r) in pts.iter().zip(results) {
            if let Err(mut e) = r {
                // Name the evaluation by its place in the whole plan (as `plan` lists it).
                e.index = *plan_index;
                failures.push(e.to_string());
                first_failure.get_or_insert(e);
            }
        }
    }
    if let Some(first) = first_failure {
        if study.on_failure == super::schema::OnFailure::Fail {
            return Err(ShardError::Failed {
                shard,
                failed: failures.len(),
                first,
            });
        }
    }
    Ok(ShardSummary {
        shard,
        planned,
        stats,
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn parse_shard_specs() {
        assert_eq!(
            ShardSpec::parse("3/8").unwrap(),
            ShardSpec::new(3, 8).unwrap()
        );
        assert_eq!(ShardSpec::parse(" 0 / 1 ").unwrap(), ShardSpec::ALL);
        for bad in ["8/8", "1/0", "-1/4", "a/4", "3", "3/4/5", "", "/", "1.5/4"] {
            assert!(ShardSpec::parse(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn slurm_environment() {
        assert_eq!(ShardSpec::from_env(env(&[])).unwrap(), None);
        let s = ShardSpec::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]))
        .unwrap();
        assert_eq!(s, Some(ShardSpec::new(2, 4).unwrap()));
        // --array=1-4
        let s = ShardSpec::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]))
        .unwrap();
        assert_eq!(s, Some(ShardSpec::new(3, 4).unwrap()));
        // --array=0-6:2 → 0, 2, 4, 6
        let s = ShardSpec::from_env(env(&[
            ("SLURM_ARRAY_TASK_ID", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]))
        .unwrap();
        assert_eq!(s, Some(ShardSpec::new(3, 4).unwrap()));
        for bad in [
            vec![("SLURM_ARRAY_TASK_ID", "2")],
            vec![
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            vec![
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ],
            vec![
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
            ],
        ] {
            assert!(ShardSpec::from_env(env(&bad)).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn shards_partition_the_plan() {
        for n in 1..6 {
            let mut seen = vec![0; 23];
            for i in 0..n {
                let s = ShardSpec::new(i, n).unwrap();
                for (j, c) in seen.iter_mut().enumerate() {
                    if s.owns(j) {
                        *c += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n = {n}: {seen:?}");
        }
    }
}
