//! The evaluation service: the run's one [`evaluator::Evaluator`] (cache, progress and the log of
//! batches, excluded points and warnings) over true-model evaluations at parameter points, in
//! parallel and in input order ([`evaluate`]), stored in a content-addressed cache ([`cache`]) and split over cluster
//! processes ([`shard`]). Generic: it takes points and contexts, and knows no analysis.

pub mod cache;
pub mod evaluate;
pub mod evaluator;
pub mod shard;
