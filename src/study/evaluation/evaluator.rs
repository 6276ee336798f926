//! The run's one evaluator: created once per run (by the CLI, a test or a bench), it owns the
//! cache, the progress observer and the [`EvaluationLog`] of everything the run asked of the true
//! model. Every stage evaluates through it ([`Evaluator::evaluate`]), so a run's batches, excluded
//! points and warnings are collected in one place.
//!
//! The library never prints: a warning (for instance a cache entry that could not be written,
//! which loses time but never a result) goes to the log, and the caller decides how to show it
//! ([`EvaluationLog::warning_lines`] is what the CLI prints on stderr after the run).

use super::cache::Cache;
use super::evaluate::{evaluate_batch, BatchStats, EvalContext, PointError, PointRecord};
use crate::interval::Progress;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// The results of one batch, in input order, with how the batch was answered.
pub type BatchResults = (Vec<Result<PointRecord, PointError>>, BatchStats);

/// Everything a run asked of the true model, in the order it was asked.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EvaluationLog {
    /// Every batch: its label (`"<speed> rpm: <stage>"` for the study stages) and statistics.
    pub batches: Vec<(String, BatchStats)>,
    /// The failed points excluded under `on_failure = "exclude"`, each named by its batch.
    pub excluded: Vec<String>,
    /// Distinct warnings in first-reported order, each with how many times it was reported.
    pub warnings: Vec<(String, usize)>,
}

impl EvaluationLog {
    /// The warnings as the CLI prints them: `warning: <message>`, with `(reported N times)` when a
    /// warning came more than once (a cache folder that cannot be written fails every entry).
    pub fn warning_lines(&self) -> Vec<String> {
        self.warnings
            .iter()
            .map(|(message, n)| match n {
                1 => format!("warning: {message}"),
                _ => format!("warning: {message} (reported {n} times)"),
            })
            .collect()
    }

    fn warn(&mut self, message: String) {
        match self.warnings.iter_mut().find(|(m, _)| *m == message) {
            Some((_, n)) => *n += 1,
            None => self.warnings.push((message, 1)),
        }
    }
}

/// The true-model evaluator of one run: cache, progress and log (see the module docs).
pub struct Evaluator<'a> {
    cache: Option<&'a Cache>,
    progress: &'a dyn Progress,
    log: Mutex<EvaluationLog>,
}

impl<'a> Evaluator<'a> {
    /// An evaluator reading and writing `cache` (none: every point is computed) and telling
    /// `progress` as points finish.
    pub fn new(cache: Option<&'a Cache>, progress: &'a dyn Progress) -> Self {
        Self {
            cache,
            progress,
            log: Mutex::new(EvaluationLog::default()),
        }
    }

    /// The cache the evaluator reads and writes, if any.
    pub fn cache(&self) -> Option<&'a Cache> {
        self.cache
    }

    /// Evaluates `points` of `ctx` in parallel, in input order, through the cache (see
    /// [`super::evaluate`]); the batch is logged under `label`, and so are its warnings.
    pub fn evaluate(&self, ctx: &EvalContext, points: &[Vec<f64>], label: &str) -> BatchResults {
        let batch = evaluate_batch(ctx, points, self.cache, label, self.progress);
        let mut log = self.log();
        log.batches.push((label.to_string(), batch.stats));
        for w in batch.warnings {
            log.warn(w);
        }
        (batch.results, batch.stats)
    }

    /// Records a failed point excluded under `on_failure = "exclude"`.
    pub fn exclude(&self, failure: String) {
        self.log().excluded.push(failure);
    }

    /// A copy of the log so far.
    pub fn log_snapshot(&self) -> EvaluationLog {
        self.log().clone()
    }

    fn log(&self) -> MutexGuard<'_, EvaluationLog> {
        // a panic while the log was held leaves it consistent (every update is one push)
        self.log.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl std::fmt::Debug for Evaluator<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluator")
            .field("cache", &self.cache.map(Cache::dir))
            .field("log", &*self.log())
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_warnings_are_counted_once_in_first_seen_order() {
        let mut log = EvaluationLog::default();
        log.warn("b".into());
        log.warn("a".into());
        log.warn("b".into());
        assert_eq!(
            log.warning_lines(),
            vec!["warning: b (reported 2 times)", "warning: a"]
        );
    }
}
