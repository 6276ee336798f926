//! `plan` and `eval`: a study's evaluations listed and split into cluster shards (see
//! `geartol::study::evaluation::shard`).
//!
//! ```text
//! geartol plan FILE [--shards N] [--json] [--cache-dir DIR | --no-cache]
//! geartol eval FILE [--shard I/N | --shards N] [--cache-dir DIR] [--quiet] [--json]
//! ```
//!
//! `eval --shards N` takes the shard index from a Slurm job array (`SLURM_ARRAY_TASK_ID`); the
//! count always comes from the command line, never from the array (see
//! [`ShardSpec::from_env`]). Without either option `eval` evaluates the whole plan, and refuses
//! inside a job array. Tables and JSON go to stdout, messages and progress to stderr.

use super::study_cmds::{announce_job, load, print_warnings, Bars, CacheArgs, JobArgs, JobPart};
use super::CliError;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::evaluation::shard::{self, ShardError, ShardSpec};
use geartol::study::plan::planned_evaluations;
use geartol::study::spec::schema::OnFailure;
use geartol::study::Study;
use serde_json::json;
use std::path::Path;

impl From<ShardError> for CliError {
    fn from(e: ShardError) -> Self {
        CliError::new(e.kind(), e)
    }
}

/// Writes to stdout; a closed pipe (`geartol plan … | head`) is not an error.
fn emit(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::bad_input(format!("cannot write to stdout: {e}"))),
    }
}

/// The study's plan of true-model evaluations. Planning builds designs and bases only (no
/// numerics): a failure there is a setting the study asks for (e.g. a tensor basis too large), i.e.
/// bad input.
fn study_plan(study: &Study) -> Result<Vec<shard::Planned>, CliError> {
    planned_evaluations(study).map_err(CliError::bad_input)
}

/// `geartol plan`: every planned evaluation with its shard, point and cache hash.
pub fn plan(
    path: &Path,
    shards: usize,
    cache_args: &CacheArgs,
    json_out: bool,
) -> Result<(), CliError> {
    // Checked first: nothing is loaded or allocated for a bad count.
    ShardSpec::check_count(shards)?;
    let cache = cache_args.cache()?;
    let study = load(path)?;
    announce_job(
        &study,
        cache.as_ref(),
        cache_args.quiet,
        true,
        JobPart::Listing,
    )?;
    let plan = study_plan(&study)?;
    let listing = Listing {
        rows: shard::plan_table(&plan, shards)?,
        cached: match &cache {
            Some(c) => Some(shard::cached(&plan, c)?),
            None => None,
        },
        shards,
    };
    if json_out {
        let v = listing.json(&study, cache.as_ref());
        emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&v).expect("JSON")
        ))?;
    } else {
        emit(&listing.text())?;
    }
    if !cache_args.quiet {
        eprintln!("{}", listing.summary(&study, cache.as_ref()));
    }
    Ok(())
}

/// A study's plan as `plan` lists it: its rows, which of them the cache holds, the shard count.
struct Listing {
    rows: Vec<shard::PlannedEval>,
    /// Per row, whether the cache holds it (`None` without a cache).
    cached: Option<Vec<bool>>,
    shards: usize,
}

impl Listing {
    /// The size of shard `s` (no table of `shards` entries: the count may far exceed the plan).
    fn size_of(&self, s: usize) -> usize {
        ShardSpec {
            index: s,
            count: self.shards,
        }
        .size_of(self.rows.len())
    }

    /// Rows the cache lacks, per shard (only shards that have any).
    fn missing(&self) -> std::collections::BTreeMap<usize, usize> {
        let mut missing = std::collections::BTreeMap::new();
        for (i, r) in self.rows.iter().enumerate() {
            if self.cached.as_ref().is_some_and(|c| !c[i]) {
                *missing.entry(r.shard).or_default() += 1;
            }
        }
        missing
    }

    fn n_cached(&self) -> Option<usize> {
        self.cached
            .as_ref()
            .map(|c| c.iter().filter(|&&b| b).count())
    }

    /// `plan --json`.
    fn json(&self, study: &Study, cache: Option<&Cache>) -> serde_json::Value {
        let evaluations: Vec<serde_json::Value> = self
            .rows
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let point: serde_json::Map<String, serde_json::Value> =
                    r.point.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
                json!({
                    "index": r.index,
                    "shard": r.shard,
                    "speed_rpm": r.speed_rpm,
                    "kind": r.kind,
                    "point": point,
                    "hash": r.hash,
                    "cached": self.cached.as_ref().map(|c| c[i]),
                })
            })
            .collect();
        let missing = self.missing();
        json!({
            "study": study.source.name,
            "shards": self.shards,
            "total": self.rows.len(),
            "per_shard": (0..self.shards).map(|s| self.size_of(s)).collect::<Vec<_>>(),
            "cache_dir": cache.map(|c| c.dir().display().to_string()),
            "cached": self.n_cached(),
            "missing_per_shard": self.cached.as_ref().map(|_| {
                (0..self.shards)
                    .map(|s| missing.get(&s).copied().unwrap_or(0))
                    .collect::<Vec<_>>()
            }),
            "evaluations": evaluations,
        })
    }

    /// The plan as a text table, one row per evaluation.
    fn text(&self) -> String {
        let mut table = format!(
            "{:>6}  {:>5}  {:>9}  {:<8}  {:<6}  {:<64}  point\n",
            "index", "shard", "speed_rpm", "kind", "cached", "hash"
        );
        for (i, r) in self.rows.iter().enumerate() {
            let c = match &self.cached {
                Some(c) if c[i] => "yes",
                Some(_) => "no",
                None => "-",
            };
            let kind = match r.kind {
                geartol::study::evaluation::evaluate::EvalKind::Modes => "modes",
                geartol::study::evaluation::evaluate::EvalKind::Response => "response",
            };
            table.push_str(&format!(
                "{:>6}  {:>5}  {:>9}  {:<8}  {:<6}  {:<64}  {}\n",
                r.index,
                r.shard,
                r.speed_rpm,
                kind,
                c,
                r.hash,
                r.point_text()
            ));
        }
        table
    }

    /// The one-line summary on stderr: the count, the shard sizes (they differ by at most one: the
    /// two sizes and how many shards have each) and what the cache already holds.
    fn summary(&self, study: &Study, cache: Option<&Cache>) -> String {
        let shards = self.shards;
        let (big, small) = (self.size_of(0), self.size_of(shards - 1));
        let n_big = self.rows.len() % shards;
        let sizes = if big == small {
            format!("{big} each")
        } else {
            format!("{big} ({n_big} shard(s)) or {small} ({})", shards - n_big)
        };
        let status = match (cache, self.n_cached()) {
            (Some(c), Some(k)) => format!(
                "; {k} already in the cache {} ({} to compute)",
                c.dir().display(),
                self.rows.len() - k
            ),
            _ => String::new(),
        };
        format!(
            "plan: {} evaluation(s) of study '{}' in {shards} shard(s) of {sizes}{status}",
            self.rows.len(),
            study.source.name
        )
    }
}

/// The shard to evaluate: `--shard I/N`; else `--shards N` with the index from the Slurm job
/// array; else everything (refused inside a job array: see [`ShardSpec::from_env`]).
fn resolve_shard(
    arg: Option<&str>,
    shards: Option<usize>,
    quiet: bool,
) -> Result<ShardSpec, CliError> {
    if let Some(a) = arg {
        return Ok(ShardSpec::parse(a)?);
    }
    if let Some(s) = ShardSpec::from_env(|k| std::env::var(k).ok(), shards)? {
        return Ok(s);
    }
    if !quiet {
        eprintln!("eval: no --shard and no Slurm job array: evaluating the whole plan (shard 0/1)");
    }
    Ok(ShardSpec::ALL)
}

/// `geartol eval`: fills the cache with one shard's evaluations.
pub fn eval(
    path: &Path,
    shard_arg: Option<&str>,
    shards: Option<usize>,
    cache_args: &CacheArgs,
    job: &JobArgs,
    json_out: bool,
) -> Result<(), CliError> {
    // The shard and the cache are checked before the study is loaded or anything evaluated.
    let spec = resolve_shard(shard_arg, shards, cache_args.quiet)?;
    let cache = cache_args.cache()?.ok_or_else(|| {
        CliError::bad_input(
            "eval stores its results in the evaluation cache: --no-cache makes it do nothing",
        )
    })?;
    let study = load(path)?;
    super::study_cmds::refuse_overlap(&study, Some(&cache))?;
    announce_job(
        &study,
        Some(&cache),
        cache_args.quiet,
        job.yes,
        JobPart::Shard(spec.count),
    )?;
    let bars = Bars::new(cache_args.quiet);
    let plan = study_plan(&study)?;
    let stop_on_failure = study.on_failure == OnFailure::Fail;
    let evaluator = Evaluator::new(Some(&cache), &bars);
    let result = shard::eval_shard(&plan, stop_on_failure, spec, &evaluator);
    bars.finish();
    print_warnings(&evaluator);
    let summary = result?;
    for f in &summary.failures {
        eprintln!("warning: excluded (on_failure = \"exclude\"): {f}");
    }
    if json_out {
        let v = eval_json(&study, &summary, &cache);
        emit(&format!(
            "{}\n",
            serde_json::to_string_pretty(&v).expect("JSON")
        ))?;
    } else if !cache_args.quiet {
        eprintln!("{}", eval_line(&summary, &cache));
    }
    Ok(())
}

/// `eval --json`: what one shard evaluated.
fn eval_json(study: &Study, summary: &shard::ShardSummary, cache: &Cache) -> serde_json::Value {
    let st = &summary.stats;
    json!({
        "study": study.source.name,
        "shard": summary.shard.index,
        "shards": summary.shard.count,
        "planned": summary.planned,
        "evaluations": st.points,
        "cache_hits": st.cache_hits,
        "computed": st.computed,
        "corrupt_entries_recomputed": st.corrupt_entries_recomputed,
        "failed": st.failed,
        "failures": summary.failures,
        "cache_dir": cache.dir().display().to_string(),
        "stale_tmp_removed": cache.stale_tmp_removed(),
    })
}

/// The one-line summary of `eval` on stderr.
fn eval_line(summary: &shard::ShardSummary, cache: &Cache) -> String {
    let st = &summary.stats;
    format!(
        "shard {}: {} of {} planned evaluation(s): {} computed, {} from the cache{}{}; cache {}{}",
        summary.shard,
        st.points,
        summary.planned,
        st.computed - st.failed,
        st.cache_hits,
        if st.corrupt_entries_recomputed > 0 {
            format!(
                ", {} corrupt entr(ies) recomputed",
                st.corrupt_entries_recomputed
            )
        } else {
            String::new()
        },
        if st.failed > 0 {
            format!(", {} failed", st.failed)
        } else {
            String::new()
        },
        cache.dir().display(),
        match cache.stale_tmp_removed() {
            0 => String::new(),
            n => format!(" ({n} stale temporary file(s) removed)"),
        }
    )
}
