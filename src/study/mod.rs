//! Studies: the file schema, validation, true-model evaluation through the cache, and the runner.

pub mod cache;
pub mod evaluate;
