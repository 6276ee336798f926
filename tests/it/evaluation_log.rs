//! The run's one evaluator logs what the library must not print: a cache entry that cannot be
//! written is a warning in the log (each distinct one once, with its count), the batch is logged
//! under its label, and the results are those of an evaluation without a cache.

use geartol::interval::NoProgress;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluate::{EvalContext, EvalKind};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::truth::{study_model, Batch};
use geartol::study::Study;
use std::path::Path;

fn modal_context() -> EvalContext {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/default.toml");
    let study = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let batch = Batch {
        keys: vec!["pinion_mass_kg".into()],
        kind: EvalKind::Modes,
        channels: vec![],
        series_stride: 1,
    };
    EvalContext::new(study_model(&study, batch), 1000.0)
}

#[test]
fn an_unwritable_cache_is_a_logged_warning_not_a_lost_result() {
    // a cache "folder" that is a file: every entry's write fails
    let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join("evaluation_log-not-a-folder");
    std::fs::write(&file, b"a file, not a cache folder").unwrap();
    let cache = Cache::new(file.clone());
    let ctx = modal_context();
    let points = vec![vec![6.4], vec![6.6], vec![6.4]];
    let evaluator = Evaluator::new(Some(&cache), &NoProgress);
    let (results, stats) = evaluator.evaluate(&ctx, &points, "1000 rpm: test");
    let log = evaluator.log_snapshot();

    assert_eq!((stats.points, stats.computed, stats.duplicates), (3, 2, 1));
    assert_eq!(log.batches, vec![("1000 rpm: test".to_string(), stats)]);
    // one distinct warning, reported once per computed point, naming the folder
    assert_eq!(log.warnings.len(), 1, "{:?}", log.warnings);
    let (message, count) = &log.warnings[0];
    assert_eq!(*count, 2);
    assert!(
        message.starts_with("cannot write cache entry in "),
        "{message}"
    );
    assert!(message.contains(&file.display().to_string()), "{message}");
    assert_eq!(
        log.warning_lines(),
        vec![format!("warning: {message} (reported 2 times)")]
    );

    // the results are those computed without a cache
    let (plain, _) = Evaluator::new(None, &NoProgress).evaluate(&ctx, &points, "no cache");
    for (with, without) in results.iter().zip(&plain) {
        let (with, without) = (with.as_ref().unwrap(), without.as_ref().unwrap());
        assert_eq!(with.natural_frequencies_hz, without.natural_frequencies_hz);
    }
    assert_ne!(
        results[0].as_ref().unwrap().natural_frequencies_hz,
        results[1].as_ref().unwrap().natural_frequencies_hz
    );
}
