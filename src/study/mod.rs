//! Studies: the file schema, validation, true-model evaluation through the cache, and the runner.

pub mod allocation;
pub mod allocation_report;
pub mod allocation_run;
pub mod analysis;
pub mod cache;
pub mod evaluate;
pub mod job;
pub mod limits;
pub mod paper;
pub mod report_build;
pub mod run;
pub mod schema;
pub mod shard;
pub mod speed_range;
pub mod validate;

pub use validate::Study;

/// Every true-model evaluation a study's `run` will ask for before its optimiser starts, in a fixed
/// order: the unit of work for `plan` and `eval --shard` (the allocator's verification points depend
/// on its optimum and are evaluated by `run` itself).
pub fn planned_evaluations(
    study: &Study,
) -> Result<Vec<(evaluate::EvalContext, Vec<f64>)>, analysis::AnalysisError> {
    let mut out = Vec::new();
    if !study.uncertain.is_empty() {
        let plan = analysis::plan(study)?;
        out.extend(
            plan.evaluations()
                .into_iter()
                .map(|(c, p)| (c.clone(), p.clone())),
        );
    }
    if let Some(a) = &study.allocation {
        out.extend(allocation_run::planned(study, a)?);
    }
    Ok(out)
}
