//! Studies: the file schema, validation, true-model evaluation through the cache, and the runner.

pub mod analysis;
pub mod cache;
pub mod evaluate;
pub mod paper;
pub mod report_build;
pub mod run;
pub mod schema;
pub mod validate;

pub use validate::Study;
