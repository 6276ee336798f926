//! Studies: the file schema, validation, true-model evaluation through the cache, and the runner.

pub mod cache;
pub mod evaluate;
pub mod schema;
pub mod validate;

pub use validate::Study;
