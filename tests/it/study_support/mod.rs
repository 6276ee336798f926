//! Shipped studies (`studies/*.toml`) run once per test binary and shared by every test that reads
//! them, whichever module it is in: [`allocation`] runs a study's allocation in this process.
//!
//! Each study gets an evaluation cache of its own ([`cache`]), emptied when first opened, so its
//! run is always cold: a test that counts the run's true-model evaluations reads the same counts
//! whichever test asked first and whatever ran before. Tests may evaluate more points through that
//! cache after the run (refits, extra allocations); a cache hit returns the stored evaluation of the
//! same point, so that only saves time and never changes a result. A test that needs a cold cache
//! for a run of its own, or a changed study, keeps its own cache.
//!
//! Adopting it: replace a module's own `OnceLock` of a shipped study's
//! `run_allocation(&study, &allocation, &Evaluator::new(Some(&cache), &NoProgress))` with
//! `study_support::allocation("name.toml")`, and the module's cache of that run with
//! `study_support::cache("name.toml")`.

use geartol::interval::NoProgress;
use geartol::study::allocation::{run_allocation, AllocationOutcome};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::Study;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// One value per key, each computed once (see [`once_per_key`]).
type Slots<T> = OnceLock<Mutex<HashMap<String, &'static OnceLock<T>>>>;

/// The value of `init` for `key`, computed once per test binary on first use. A later call with the
/// same key, from any test thread, waits for the first one and shares its value; calls with
/// different keys run in parallel.
fn once_per_key<T: Send + Sync>(
    slots: &'static Slots<T>,
    key: &str,
    init: impl FnOnce() -> T,
) -> &'static T {
    let mut slots = slots
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let slot = match slots.get(key).copied() {
        Some(slot) => slot,
        None => {
            let slot: &'static OnceLock<T> = Box::leak(Box::new(OnceLock::new()));
            slots.insert(key.to_string(), slot);
            slot
        }
    };
    drop(slots);
    slot.get_or_init(init)
}

/// The shipped study `studies/<file>`, loaded (a load error fails the test with its message).
pub fn shipped(file: &str) -> Study {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(file);
    Study::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The evaluation cache of the shipped study `file`: one folder per study under
/// `CARGO_TARGET_TMPDIR`, emptied when first opened in this test binary, so the study's
/// [`allocation`] starts cold.
pub fn cache(file: &str) -> &'static Cache {
    static CACHES: Slots<Cache> = OnceLock::new();
    once_per_key(&CACHES, file, || {
        let dir =
            Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("study_support-{file}-cache"));
        let _ = std::fs::remove_dir_all(&dir);
        Cache::new(dir)
    })
}

/// The shipped study `file` and its allocation, run once per test binary through the study's own
/// cold [`cache`] (a study without an allocation, or a failed run, fails the test with its message).
pub fn allocation(file: &str) -> &'static (Study, AllocationOutcome) {
    static RUNS: Slots<(Study, AllocationOutcome)> = OnceLock::new();
    once_per_key(&RUNS, file, || {
        let s = shipped(file);
        let a = s
            .allocation
            .clone()
            .unwrap_or_else(|| panic!("{file} has no allocation"));
        let o = run_allocation(&s, &a, &Evaluator::new(Some(cache(file)), &NoProgress))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        (s, o)
    })
}
