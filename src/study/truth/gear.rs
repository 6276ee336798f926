//! The built-in true model: the 6-DOF spur gear pair on ball bearings (`crate::model`), its static
//! equilibrium and natural frequencies, and for a response evaluation the simulated steady window
//! (`crate::simulate`) with every response metric and the requested time-series channels.
//!
//! Cache identity: the cache format, the crate version, the fingerprint of the model and simulation
//! source (`GEARTOL_MODEL_SOURCE_HASH`, build.rs), what is computed (modes or response), the full
//! model parameters at the point (SI), the speed, the integrator settings (response only) and the
//! kept channels with their stride. The tightened twin divides the integrator's `rtol` and `atol`
//! by [`RESOLUTION_TIGHTENING`] and allows 4× the steps.

use super::record::{EvalError, EvalKind, PointRecord};
use super::{Condition, InvalidPoint, OutputInfo, ParameterInfo, TrueModel};
use crate::model::params::{ParamError, ParamSpec};
use crate::model::{GearBearing, ModelParams};
use crate::simulate::metrics::Metric;
use crate::simulate::sanity::checked_modes;
use crate::simulate::series::Channel;
use crate::simulate::{simulate, SimSettings};
use crate::study::spec::output::Output;
use serde_json::json;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Factor by which the resolution reference tightens the integrator's tolerances.
pub const RESOLUTION_TIGHTENING: f64 = 100.0;

/// The gear model as evaluated in one batch: base parameters, the keys a point sets, integrator
/// settings, and what each record keeps.
#[derive(Debug, Clone)]
pub struct GearModel {
    /// The model's parameters before a point's values are applied (SI units).
    pub base: ModelParams,
    /// Integrator and window settings.
    pub settings: SimSettings,
    /// The parameter keys a point assigns, in point order.
    pub keys: Vec<String>,
    /// What is computed: modes only, or modes and the steady response.
    pub kind: EvalKind,
    /// Channels to keep (response only), sampled every `series_stride`-th simulation sample.
    pub channels: Vec<Channel>,
    /// Keep every `series_stride`-th simulation sample of `channels`.
    pub series_stride: usize,
}

impl GearModel {
    /// The model parameters at a point.
    pub fn params_at(&self, point: &[f64]) -> Result<ModelParams, ParamError> {
        let mut p = self.base.clone();
        for (k, v) in self.keys.iter().zip(point) {
            p.set(k, *v)?;
        }
        Ok(p)
    }

    /// The cache key of the parameters `params` at `speed_rpm`: everything a result depends on.
    pub fn key_of(&self, params: &ModelParams, speed_rpm: f64) -> serde_json::Value {
        json!({
            "format": super::record::RECORD_FORMAT,
            "crate_version": env!("CARGO_PKG_VERSION"),
            // Fingerprint of the model/simulation source (build.rs): new physics, new entries.
            "model_source": env!("GEARTOL_MODEL_SOURCE_HASH"),
            "kind": self.kind,
            "params": params,
            "speed_rpm": speed_rpm,
            "settings": if self.kind == EvalKind::Response { json!(self.settings) } else { json!(null) },
            "channels": self.channels.iter().map(|c| c.spec().name).collect::<Vec<_>>(),
            "series_stride": self.series_stride,
        })
    }

    /// Computes the record of `params` at `speed_rpm` without the cache.
    pub fn compute(&self, params: &ModelParams, speed_rpm: f64) -> Result<PointRecord, EvalError> {
        let model = GearBearing::new(params, speed_rpm)?;
        // Equilibrium and modes checked against the physical sanity bounds (the simulation checks
        // its own equilibrium and window): an absurd result is a failure naming the point.
        let modes = checked_modes(&model)?;
        let mut rec = PointRecord {
            natural_frequencies_hz: modes.natural_frequencies_hz,
            metrics: BTreeMap::new(),
            series_t0_s: 0.0,
            series_dt_s: 0.0,
            series: BTreeMap::new(),
            static_residual_rel: modes.static_residual_rel,
            rhs_evaluations: 0,
        };
        if self.kind == EvalKind::Response {
            self.add_response(&model, &mut rec)?;
        }
        Ok(rec)
    }

    /// The simulated steady window's metrics and kept channels, added to `rec`.
    fn add_response(&self, model: &GearBearing, rec: &mut PointRecord) -> Result<(), EvalError> {
        let r = simulate(model, &self.settings)?;
        for (m, v) in r.metrics.iter() {
            rec.metrics
                .insert(m.name().to_string(), v.is_finite().then_some(v));
        }
        let stride = self.series_stride.max(1);
        rec.series_t0_s = r.window_s.0;
        rec.series_dt_s = r.sample_dt_s * stride as f64;
        for c in &self.channels {
            let v: Vec<f64> = r
                .series
                .channel(*c)
                .iter()
                .step_by(stride)
                .copied()
                .collect();
            if v.iter().any(|x| !x.is_finite()) {
                return Err(EvalError::ChannelUndefined(c.spec().name));
            }
            rec.series.insert(c.spec().name.to_string(), v);
        }
        rec.rhs_evaluations = r.stats.rhs_evaluations as u64;
        Ok(())
    }
}

/// Simulation settings [`RESOLUTION_TIGHTENING`]× tighter: the reference of the numerical resolution.
pub fn tightened_settings(settings: &SimSettings) -> SimSettings {
    SimSettings {
        rtol: settings.rtol / RESOLUTION_TIGHTENING,
        atol: settings.atol / RESOLUTION_TIGHTENING,
        max_steps: settings.max_steps.saturating_mul(4),
        ..settings.clone()
    }
}

impl TrueModel for GearModel {
    fn identity(&self) -> serde_json::Value {
        // The key of the base parameters at speed 0 stands for everything but point and speed.
        self.key_of(&self.base, 0.0)
    }

    fn parameters(&self) -> Vec<ParameterInfo> {
        self.keys
            .iter()
            .map(|k| {
                let (unit, min, max) = ParamSpec::find(k)
                    .map_or(("", f64::NEG_INFINITY, f64::INFINITY), |s| {
                        (s.unit, s.min, s.max)
                    });
                ParameterInfo {
                    key: k.clone(),
                    unit: unit.to_string(),
                    min,
                    max,
                }
            })
            .collect()
    }

    fn outputs(&self) -> Vec<OutputInfo> {
        Output::all()
            .filter(|o| self.kind == EvalKind::Response || o.is_natural_frequency())
            .map(|o| OutputInfo {
                name: o.name(),
                unit: o.unit().to_string(),
                lower_limit: gear_lower_limit(o),
                upper_limit: None,
            })
            .collect()
    }

    fn cache_key(
        &self,
        point: &[f64],
        condition: &Condition,
    ) -> Result<serde_json::Value, InvalidPoint> {
        let params = self
            .params_at(point)
            .map_err(|e| InvalidPoint(e.to_string()))?;
        Ok(self.key_of(&params, condition.speed_rpm))
    }

    fn evaluate(&self, point: &[f64], condition: &Condition) -> Result<PointRecord, EvalError> {
        let params = self
            .params_at(point)
            .map_err(|e| EvalError::Invalid(InvalidPoint(e.to_string())))?;
        self.compute(&params, condition.speed_rpm)
    }

    fn tightened(&self) -> Option<Arc<dyn TrueModel>> {
        Some(Arc::new(GearModel {
            settings: tightened_settings(&self.settings),
            ..self.clone()
        }))
    }

    fn describe(&self) -> String {
        let what = match self.kind {
            EvalKind::Modes => "static equilibrium and natural frequencies",
            EvalKind::Response => {
                "static equilibrium, natural frequencies and the simulated steady response"
            }
        };
        format!(
            "the 6-DOF spur gear pair on ball bearings (geartol {}, model source {}): {what}",
            env!("CARGO_PKG_VERSION"),
            &env!("GEARTOL_MODEL_SOURCE_HASH")[..12.min(env!("GEARTOL_MODEL_SOURCE_HASH").len())]
        )
    }

    fn kind(&self) -> EvalKind {
        self.kind
    }
}

/// The physical floor of a gear output: natural frequencies and peak-to-peak, RMS and maximum
/// values are ≥ 0.
fn gear_lower_limit(o: Output) -> Option<f64> {
    match o {
        Output::NaturalFrequency(_) => Some(0.0),
        Output::Metric(m) => is_magnitude(m).then_some(0.0),
        Output::External(_) => None,
    }
}

/// Whether a metric is a magnitude (peak-to-peak, RMS, amplitude), by its name.
fn is_magnitude(m: Metric) -> bool {
    let n = m.name();
    n.contains("p2p") || n.contains("rms") || n.contains("amplitude")
}
