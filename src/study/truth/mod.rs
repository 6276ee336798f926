//! The true-model seam: "the model the study is about", seen by the evaluation service only through
//! [`TrueModel`].
//!
//! A true model maps a *point* (one value per toleranced or uncertain parameter, in the parameters'
//! units, in [`TrueModel::parameters`] order) and an operating [`Condition`] to a [`PointRecord`]
//! holding its named outputs. Everything a result depends on apart from the point and the condition
//! is the model's [`TrueModel::identity`]; the cache key of one evaluation is
//! [`TrueModel::cache_key`], so two models with equal identities share cache entries.
//!
//! Implementations: [`gear::GearModel`] (the 6-DOF spur pair on ball bearings, simulated by
//! `crate::simulate`) and [`command::CommandModel`] (a user's program, one process per evaluation,
//! JSON on standard input and output; see docs/external-models.md).

pub mod command;
pub mod gear;
pub mod record;

pub use record::InvalidPoint;
use record::{EvalError, EvalKind, PointRecord};
use serde::Serialize;
use std::fmt;
use std::sync::Arc;

/// The operating condition of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Condition {
    /// Pinion speed \[rpm\].
    pub speed_rpm: f64,
}

/// One parameter a point assigns: its key (unit suffix in the name), unit and admissible range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterInfo {
    /// Parameter key (its unit is in the name).
    pub key: String,
    /// The key's unit.
    pub unit: String,
    /// Admissible range in the key's unit (inclusive unless the model says otherwise).
    pub min: f64,
    /// Upper end of the admissible range, in the key's unit (see `min`).
    pub max: f64,
}

/// One output of the model: name, unit and the physical range it cannot leave (e.g. a
/// peak-to-peak value is ≥ 0), used to clamp nothing but to judge a bound's plausibility.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputInfo {
    /// Output name (with its unit for the gear model's, e.g. `dte_rms_um`).
    pub name: String,
    /// The output's unit.
    pub unit: String,
    /// Smallest physical value, in the output's unit (`None`: unbounded below).
    pub lower_limit: Option<f64>,
    /// Largest physical value, in the output's unit (`None`: unbounded above).
    pub upper_limit: Option<f64>,
}

/// The model a study is about. Implementations must be deterministic: the same point and condition
/// give the same record on any thread, so that results do not depend on the thread count and a
/// cached record stands for a recomputed one.
pub trait TrueModel: Send + Sync + fmt::Debug {
    /// Everything a result depends on apart from the point and the condition (cache identity).
    fn identity(&self) -> serde_json::Value;

    /// The parameters a point assigns, in point order.
    fn parameters(&self) -> Vec<ParameterInfo>;

    /// The outputs a record may hold.
    fn outputs(&self) -> Vec<OutputInfo>;

    /// The cache key of one evaluation: the identity, the point and the condition.
    fn cache_key(
        &self,
        point: &[f64],
        condition: &Condition,
    ) -> Result<serde_json::Value, InvalidPoint>;

    /// Evaluates the model at `point` under `condition` (no cache).
    fn evaluate(&self, point: &[f64], condition: &Condition) -> Result<PointRecord, EvalError>;

    /// The same model at a tighter numerical resolution (to measure the model's own numerical
    /// error), if it has one.
    fn tightened(&self) -> Option<Arc<dyn TrueModel>>;

    /// One or two sentences for the report's Method section.
    fn describe(&self) -> String;

    /// What a record holds (the gear model's modes-only records hold no response metric).
    fn kind(&self) -> EvalKind {
        EvalKind::Response
    }

    /// The parameter keys a point assigns, in point order.
    fn keys(&self) -> Vec<String> {
        self.parameters().into_iter().map(|p| p.key).collect()
    }
}

/// What one batch asks of the study's model: the keys a point sets and, for the gear model, what
/// its records keep.
#[derive(Debug, Clone)]
pub struct Batch {
    /// The parameter keys a point assigns, in point order.
    pub keys: Vec<String>,
    /// What is computed: modes only, or modes and the steady response (the gear model).
    pub kind: EvalKind,
    /// Channels each record keeps (response only; the gear model).
    pub channels: Vec<crate::simulate::series::Channel>,
    /// Keep every `series_stride`-th simulation sample of those channels.
    pub series_stride: usize,
}

/// The study's true model for one batch: its command model if `[model] command` is given, else the
/// gear model.
pub fn study_model(study: &crate::study::Study, batch: Batch) -> Arc<dyn TrueModel> {
    match &study.model.command {
        Some(spec) => Arc::new(command::CommandModel::new(spec.clone(), batch.keys)),
        None => Arc::new(gear::GearModel {
            base: study.model.params.clone(),
            settings: study.model.settings.clone(),
            keys: batch.keys,
            kind: batch.kind,
            channels: batch.channels,
            series_stride: batch.series_stride,
        }),
    }
}
