//! What one true-model evaluation returns: its [`PointRecord`] (the model's named outputs, and for
//! the gear model its natural frequencies and kept time series) or why it failed ([`EvalError`]).

use crate::model::ModelError;
use crate::simulate::metrics::Metric;
use crate::simulate::SimError;
use crate::study::spec::output::Output;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use thiserror::Error;

/// A point the model cannot even describe (a parameter outside its range, an unknown key).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidPoint(pub String);

/// The format of a stored record and of its cache key (the cache's entry format): a change of
/// [`PointRecord`]'s fields or of a model's key layout bumps it, and every cache entry is recomputed.
pub const RECORD_FORMAT: u32 = 2;

/// What is computed at each point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EvalKind {
    /// Static equilibrium and natural frequencies only.
    Modes,
    /// Natural frequencies plus the simulated steady response.
    Response,
}

/// The stored result of one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// Natural frequencies f1 … f5 at the static equilibrium, in Hz.
    pub natural_frequencies_hz: Vec<f64>,
    /// Metric values by name (response only); `None` where the metric does not apply.
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Window start \[s\], sample spacing \[s\] and the kept channels.
    pub series_t0_s: f64,
    /// Sample spacing of the kept series, in s.
    pub series_dt_s: f64,
    /// The kept channels' samples by channel name, each in its channel's unit.
    pub series: BTreeMap<String, Vec<f64>>,
    /// Largest residual force of the static equilibrium relative to the load scale.
    pub static_residual_rel: f64,
    /// Right-hand side evaluations of the integration (a deterministic cost figure; 0 without a
    /// simulation).
    pub rhs_evaluations: u64,
}

impl PointRecord {
    /// A metric's value, if defined.
    pub fn metric(&self, m: Metric) -> Option<f64> {
        self.metrics.get(m.name()).copied().flatten()
    }

    /// An output's value, if defined (a metric of a modes-only record is not).
    pub fn output(&self, o: Output) -> Option<f64> {
        match o {
            Output::NaturalFrequency(_) => o
                .mode_index()
                .and_then(|i| self.natural_frequencies_hz.get(i).copied()),
            Output::Metric(m) => self.metric(m),
            Output::External(e) => self.metrics.get(e.name).copied().flatten(),
        }
    }
}

/// Why one point could not be computed (each message as its source gives it).
#[derive(Debug, Error)]
pub enum EvalError {
    /// The model could not be built from the point's parameters.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The simulation failed (diverged, step budget, implausible result).
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// A kept channel the model does not define (the channel's name).
    #[error("channel {0} is not defined for this model (e.g. ball gaps with linear supports)")]
    ChannelUndefined(&'static str),
    /// The point's values could not be applied (unknown key, out of range).
    #[error(transparent)]
    Invalid(#[from] InvalidPoint),
    /// A command model's evaluation failed (see `crate::study::truth::command`).
    #[error("{0}")]
    Command(String),
}
