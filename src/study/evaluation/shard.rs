//! Cluster shards: split a study's planned true-model evaluations over independent processes that
//! share one evaluation cache.
//!
//! The unit of work is the study's plan ([`crate::study::plan`]): every `(context, point)`
//! pair a study's `run` will ask for, in a fixed order. Nothing here knows what an analysis is: the
//! functions take the plan as a list. Evaluation `i` belongs to shard `i mod N`, so
//! the shards are disjoint, cover everything, and have sizes that differ by at most one. Each shard
//! fills the shared cache (writes are atomic, see [`cache`](super::cache)); a final `geartol run`
//! then finds every evaluation in the cache and only fits, bounds and writes the report.
//!
//! ```text
//! geartol plan study.toml --shards 16            # what will run where (index, shard, point, hash)
//! geartol eval study.toml --shard 3/16           # one shard (or --shards 16: index from SLURM_ARRAY_TASK_ID)
//! geartol run  study.toml                        # assemble: all cache hits, writes the report
//! ```
//!
//! Nothing here changes a result: a point's record depends on its own inputs only, and its cache key
//! holds all of them, so the assembled report is the one a single uninterrupted run writes.

use super::cache::{Cache, Lookup};
use super::evaluate::{BatchStats, EvalContext, PointError, PointRecord};
use super::evaluator::Evaluator;
use crate::error_kind::ErrorKind;
use crate::study::truth::InvalidPoint;
use serde::Serialize;
use std::fmt;
use thiserror::Error;

/// Shard `index` of `count` (0 ≤ index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ShardSpec {
    /// Which shard, 0-based.
    pub index: usize,
    /// Number of shards.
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
    /// A parameter point could not be applied to the model (bad input).
    #[error("evaluation {index}: {error}")]
    Point {
        /// Position of the evaluation in the plan.
        index: usize,
        /// Why the point could not be applied.
        error: InvalidPoint,
    },
    /// A simulation failed and the study says `on_failure = "fail"` (numerical failure). The other
    /// points of the shard were still evaluated and cached.
    #[error(
        "{failed} evaluation(s) of shard {shard} failed (the others are cached); first: {first}"
    )]
    Failed {
        /// The shard.
        shard: ShardSpec,
        /// Number of its evaluations that failed.
        failed: usize,
        /// The first failure, naming its point.
        first: PointError,
    },
}

impl ShardError {
    /// The class of the failure (bad input or numerical), which decides the exit code.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ShardError::Spec(_) | ShardError::Point { .. } => ErrorKind::BadInput,
            ShardError::Failed { .. } => ErrorKind::Numerical,
        }
    }
}

/// The largest shard count accepted (`--shards`, `--shard I/N`). A shard is at least one evaluation
/// to be useful, and a study plans hundreds to a few thousand (the default study 556); Slurm's
/// default `MaxArraySize` is 1001. Checked before anything is loaded or allocated.
pub const MAX_SHARDS: usize = 100_000;

impl ShardSpec {
    /// The whole plan as one shard.
    pub const ALL: ShardSpec = ShardSpec { index: 0, count: 1 };

    /// Shard `index` of `count`; `count` must be in 1..=[`MAX_SHARDS`].
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        Self::check_count(count)?;
        if index >= count {
            return Err(ShardError::Spec(format!(
                "shard index {index} is out of range for {count} shard(s): use 0..={}",
                count - 1
            )));
        }
        Ok(Self { index, count })
    }

    /// Checks a shard count (1..=[`MAX_SHARDS`]).
    pub fn check_count(count: usize) -> Result<(), ShardError> {
        if count == 0 {
            return Err(ShardError::Spec(
                "the shard count must be at least 1".into(),
            ));
        }
        if count > MAX_SHARDS {
            return Err(ShardError::Spec(format!(
                "the shard count {count} exceeds the limit of {MAX_SHARDS} shards \
                 (a Slurm array of more tasks is refused by most clusters; geartol's limit)"
            )));
        }
        Ok(())
    }

    /// Parses `I/N` (0-based index I of N shards).
    pub fn parse(text: &str) -> Result<Self, ShardError> {
        let bad = || {
            ShardError::Spec(format!(
                "--shard '{text}': expected I/N with 0 <= I < N <= {MAX_SHARDS}, e.g. 0/4 (shards are numbered from 0)"
            ))
        };
        let (i, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(i, n)
    }

    /// The shard of a Slurm job-array task: index `SLURM_ARRAY_TASK_ID`, count `count` (from
    /// `--shards N`). `Ok(None)` outside a job array when no count is given.
    ///
    /// The count is never taken from the array itself: resubmitting one task
    /// (`sbatch --array=2 …`) makes a one-task array (`SLURM_ARRAY_TASK_COUNT=1`,
    /// `SLURM_ARRAY_TASK_MIN=2`), whose own size and offset say nothing about the study's split.
    /// For the same reason the index is the task id itself, not its offset from
    /// `SLURM_ARRAY_TASK_MIN`: submit the array as `--array=0-(N-1)` (or any subset of it).
    ///
    /// Errors (bad input): inside a job array without a count (it says how to pass one), a count
    /// without a job array, a task id that is not a whole number or not below the count.
    pub fn from_env(
        get: impl Fn(&str) -> Option<String>,
        count: Option<usize>,
    ) -> Result<Option<Self>, ShardError> {
        let id = get("SLURM_ARRAY_TASK_ID").filter(|t| !t.trim().is_empty());
        let (id, count) = match (id, count) {
            (None, None) => return Ok(None),
            (None, Some(n)) => {
                Self::check_count(n)?;
                return Err(ShardError::Spec(format!(
                    "--shards {n} takes the shard index from SLURM_ARRAY_TASK_ID, which is not set \
                     (not a Slurm job-array task): outside Slurm use --shard I/{n}"
                )));
            }
            (Some(id), None) => {
                return Err(ShardError::Spec(format!(
                    "inside a Slurm job array (SLURM_ARRAY_TASK_ID = {id}) the shard count must be \
                     given: geartol eval FILE --shards N (or --shard I/N). The array's own task \
                     count is not used, because resubmitting one task (sbatch --array={id} …) makes \
                     a one-task array; scripts/slurm-array.sh STUDY CACHE N passes --shards N"
                )))
            }
            (Some(id), Some(n)) => (id, n),
        };
        Self::check_count(count)?;
        let id: usize = id.trim().parse().map_err(|_| {
            ShardError::Spec(format!(
                "SLURM_ARRAY_TASK_ID = '{id}' is not a whole number"
            ))
        })?;
        if id >= count {
            return Err(ShardError::Spec(format!(
                "SLURM_ARRAY_TASK_ID {id} is out of range for --shards {count}: the task id is the \
                 shard index, so submit the array as --array=0-{}",
                count - 1
            )));
        }
        Self::new(id, count).map(Some)
    }

    /// Number of the plan's `total` evaluations that belong to this shard (`⌈(total − index)/count⌉`).
    pub fn size_of(&self, total: usize) -> usize {
        total / self.count + usize::from(self.index < total % self.count)
    }

    /// Whether evaluation `i` of the plan belongs to this shard.
    pub fn owns(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// One row of a study's evaluation plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannedEval {
    /// Position in the plan.
    pub index: usize,
    /// The shard it belongs to (`index mod shards`).
    pub shard: usize,
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// What is computed: modes only, or modes and the steady response.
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
    ctx.keys().into_iter().zip(point.iter().copied()).collect()
}

/// One evaluation of a plan: its context and its point (a value per key, in the keys' units).
pub type Planned = (EvalContext, Vec<f64>);

/// The evaluation plan split into `shards` shards.
pub fn plan_table(plan: &[Planned], shards: usize) -> Result<Vec<PlannedEval>, ShardError> {
    let spec = ShardSpec::new(0, shards)?;
    plan.iter()
        .enumerate()
        .map(|(index, (ctx, point))| {
            let key = ctx
                .cache_key(point)
                .map_err(|error| ShardError::Point { index, error })?;
            Ok(PlannedEval {
                index,
                shard: index % spec.count,
                speed_rpm: ctx.speed_rpm,
                kind: ctx.model.kind(),
                point: point_of(ctx, point),
                hash: Cache::hash_key(&key),
            })
        })
        .collect()
}

/// Whether each planned evaluation already has a valid (checksum-verified) cache entry.
pub fn cached(plan: &[Planned], cache: &Cache) -> Result<Vec<bool>, ShardError> {
    plan.iter()
        .enumerate()
        .map(|(index, (ctx, point))| {
            let key = ctx
                .cache_key(point)
                .map_err(|error| ShardError::Point { index, error })?;
            Ok(matches!(cache.get::<PointRecord>(&key), Lookup::Hit(_)))
        })
        .collect()
}

/// What one shard did.
#[derive(Debug, Clone, Serialize)]
pub struct ShardSummary {
    /// The shard that ran.
    pub shard: ShardSpec,
    /// Evaluations in the whole plan.
    pub planned: usize,
    /// Totals over the shard's batches (one batch per evaluation context, e.g. per speed).
    pub stats: BatchStats,
    /// Failed points (kept out of the cache; `run` will meet them again and apply `on_failure`).
    pub failures: Vec<String>,
}

/// Consecutive planned evaluations sharing one context: the context, its identity (the model's
/// identity, the speed and the keys) and the (plan index, point) pairs.
type Group<'a> = (&'a EvalContext, serde_json::Value, Vec<(usize, Vec<f64>)>);

/// The shard's planned evaluations in consecutive runs of the same context (the plan is ordered
/// context by context).
fn groups(plan: &[Planned], shard: ShardSpec) -> Vec<Group<'_>> {
    let mut groups: Vec<Group> = Vec::new();
    for (i, (ctx, point)) in plan.iter().enumerate() {
        if !shard.owns(i) {
            continue;
        }
        let identity = serde_json::json!([ctx.model.identity(), ctx.speed_rpm, ctx.keys()]);
        match groups.last_mut() {
            Some((_, id, pts)) if *id == identity => pts.push((i, point.clone())),
            _ => groups.push((ctx, identity, vec![(i, point.clone())])),
        }
    }
    groups
}

/// Evaluates shard `shard` of the plan through `evaluator` (and its cache, where the results go).
///
/// Every point of the shard is attempted, in parallel within each context. Failed points are not
/// cached. With `stop_on_failure` (a study's `on_failure = "fail"`) any failure makes the result an
/// error (after all other points were stored); otherwise the failures are listed in the summary.
/// The evaluator's progress is told as points finish.
pub fn eval_shard(
    plan: &[Planned],
    stop_on_failure: bool,
    shard: ShardSpec,
    evaluator: &Evaluator,
) -> Result<ShardSummary, ShardError> {
    let planned = plan.len();
    let groups = groups(plan, shard);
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
        let (results, st) = evaluator.evaluate(ctx, &points, &label);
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
        if stop_on_failure {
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
    fn shard_counts_are_limited() {
        assert!(ShardSpec::new(0, MAX_SHARDS).is_ok());
        for n in [MAX_SHARDS + 1, usize::MAX] {
            let e = ShardSpec::new(0, n).unwrap_err().to_string();
            assert!(e.contains("limit of 100000"), "{e}");
        }
        let e = ShardSpec::parse("0/18446744073709551615")
            .unwrap_err()
            .to_string();
        assert!(e.contains("limit of 100000"), "{e}");
        let e = ShardSpec::from_env(env(&[("SLURM_ARRAY_TASK_ID", "0")]), Some(usize::MAX))
            .unwrap_err()
            .to_string();
        assert!(e.contains("limit of 100000"), "{e}");
    }

    #[test]
    fn slurm_environment() {
        // Outside an array and no count: nothing.
        assert_eq!(ShardSpec::from_env(env(&[]), None).unwrap(), None);
        let s = ShardSpec::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            Some(4),
        )
        .unwrap();
        assert_eq!(s, Some(ShardSpec::new(2, 4).unwrap()));
        // A resubmitted single task (sbatch --array=2): a one-task array whose size, minimum and
        // maximum say nothing about the split. The count comes from --shards, the index is the id.
        let resubmitted = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_STEP", "1"),
        ]);
        assert_eq!(
            ShardSpec::from_env(&resubmitted, Some(16)).unwrap(),
            Some(ShardSpec::new(2, 16).unwrap())
        );
        // ... and without a count it is refused, saying how to give one.
        let e = ShardSpec::from_env(&resubmitted, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--shards N"), "{e}");
        // A count without an array: refused (the index would be a guess).
        let e = ShardSpec::from_env(env(&[]), Some(4))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--shard I/4"), "{e}");
        for (bad, count) in [
            (vec![("SLURM_ARRAY_TASK_ID", "x")], Some(4)),
            (vec![("SLURM_ARRAY_TASK_ID", "4")], Some(4)),
            (vec![("SLURM_ARRAY_TASK_ID", "-1")], Some(4)),
            (vec![("SLURM_ARRAY_TASK_ID", "0")], Some(0)),
            (
                vec![
                    ("SLURM_ARRAY_TASK_ID", "0"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                ],
                None,
            ),
        ] {
            assert!(
                ShardSpec::from_env(env(&bad), count).is_err(),
                "{bad:?} {count:?} accepted"
            );
        }
    }

    #[test]
    fn shard_sizes() {
        for total in 0..30 {
            for n in 1..8 {
                let mut sum = 0;
                for i in 0..n {
                    let s = ShardSpec::new(i, n).unwrap();
                    let counted = (0..total).filter(|&j| s.owns(j)).count();
                    assert_eq!(s.size_of(total), counted, "{total} in {i}/{n}");
                    sum += counted;
                }
                assert_eq!(sum, total);
            }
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
