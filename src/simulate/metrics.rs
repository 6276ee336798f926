//! Scalar response metrics over the steady window (a whole number of pinion and gear revolutions).
//!
//! The names (with units) are a contract used by study files, constraints and results.json.
//! Means are sample means over the uniformly sampled window (t_0 + i·Δt, i = 0 … n − 1, which covers the
//! window exactly once, so they equal time averages to the sampling accuracy); peak-to-peak values and
//! extremes are taken over the samples. A metric that does not apply to the model (ball gaps with linear
//! supports) is NaN, written as `null` in JSON.

use super::series::{Channel, TimeSeries};
use serde::Serialize;
use std::collections::BTreeMap;

/// One metric: name, unit and definition.
pub struct MetricSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
}

/// Every metric, in the order [`compute`] fills them.
pub static METRICS: &[MetricSpec] = &[
    MetricSpec {
        name: "dte_mean_um",
        unit: "µm",
        doc: "mean dynamic transmission error",
    },
    MetricSpec {
        name: "dte_p2p_um",
        unit: "µm",
        doc: "peak-to-peak dynamic transmission error",
    },
    MetricSpec {
        name: "dte_rms_um",
        unit: "µm",
        doc: "RMS of the DTE about its mean",
    },
    MetricSpec {
        name: "half_backlash_mean_um",
        unit: "µm",
        doc: "mean dynamic half backlash b (gear clearance)",
    },
    MetricSpec {
        name: "half_backlash_min_um",
        unit: "µm",
        doc: "minimum dynamic half backlash",
    },
    MetricSpec {
        name: "half_backlash_max_um",
        unit: "µm",
        doc: "maximum dynamic half backlash",
    },
    MetricSpec {
        name: "mesh_force_mean_n",
        unit: "N",
        doc: "mean mesh force",
    },
    MetricSpec {
        name: "mesh_force_max_n",
        unit: "N",
        doc: "maximum mesh force",
    },
    MetricSpec {
        name: "dynamic_factor",
        unit: "-",
        doc: "maximum / mean mesh force",
    },
    MetricSpec {
        name: "mesh_stiffness_mean_n_per_m",
        unit: "N/m",
        doc: "mean mesh stiffness",
    },
    MetricSpec {
        name: "centre_distance_mean_mm",
        unit: "mm",
        doc: "mean centre distance L",
    },
    MetricSpec {
        name: "centre_distance_change_mean_um",
        unit: "µm",
        doc: "mean of L − L0",
    },
    MetricSpec {
        name: "pressure_angle_mean_deg",
        unit: "deg",
        doc: "mean operating pressure angle α",
    },
    MetricSpec {
        name: "deflection_angle_mean_deg",
        unit: "deg",
        doc: "mean deflection angle β",
    },
    MetricSpec {
        name: "contact_ratio_mean",
        unit: "-",
        doc: "mean contact ratio ε(L)",
    },
    MetricSpec {
        name: "bearing_clearance_mean_um",
        unit: "µm",
        doc: "mean ball-1 gap, pinion bearing",
    },
    MetricSpec {
        name: "bearing_clearance_max_um",
        unit: "µm",
        doc: "maximum ball-1 gap, pinion bearing",
    },
    MetricSpec {
        name: "gear_bearing_clearance_mean_um",
        unit: "µm",
        doc: "mean ball-1 gap, gear bearing",
    },
    MetricSpec {
        name: "bearing_clearance_all_balls_mean_um",
        unit: "µm",
        doc: "mean gap over all balls and the window, pinion bearing (ball 1 over whole cage revolutions)",
    },
    MetricSpec {
        name: "pinion_x_mean_um",
        unit: "µm",
        doc: "mean pinion x displacement",
    },
    MetricSpec {
        name: "pinion_y_mean_um",
        unit: "µm",
        doc: "mean pinion y displacement",
    },
    MetricSpec {
        name: "pinion_x_p2p_um",
        unit: "µm",
        doc: "peak-to-peak pinion x displacement",
    },
    MetricSpec {
        name: "pinion_y_p2p_um",
        unit: "µm",
        doc: "peak-to-peak pinion y displacement",
    },
    MetricSpec {
        name: "bearing_force_max_n",
        unit: "N",
        doc: "maximum elastic bearing reaction, both bearings",
    },
    MetricSpec {
        name: "contact_loss_fraction",
        unit: "-",
        doc: "time share with |δ| ≤ b (teeth separated)",
    },
    MetricSpec {
        name: "backside_contact_fraction",
        unit: "-",
        doc: "time share with δ < −b (back flanks)",
    },
];

/// Looks a metric up by name.
pub fn metric_spec(name: &str) -> Option<&'static MetricSpec> {
    METRICS.iter().find(|m| m.name == name)
}

/// Metric values, keyed by name (ordered, so JSON output is stable).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Metrics(pub BTreeMap<&'static str, f64>);

impl Metrics {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.get(name).copied()
    }

    /// Values in [`METRICS`] order.
    pub fn to_vec(&self) -> Vec<f64> {
        METRICS.iter().map(|m| self.0[m.name]).collect()
    }
}

struct Stats {
    mean: f64,
    min: f64,
    max: f64,
    rms: f64,
}

/// Statistics of a channel; all NaN if the channel is not defined (e.g. ball gaps of a linear support).
fn stats(x: &[f64]) -> Stats {
    if x.iter().any(|v| v.is_nan()) {
        return Stats {
            mean: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
            rms: f64::NAN,
        };
    }
    let n = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / n;
    let min = x.iter().copied().fold(f64::INFINITY, f64::min);
    let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let rms = (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    Stats {
        mean,
        min,
        max,
        rms,
    }
}

/// Computes every metric of [`METRICS`] from the steady-window series. `centre_distance0_mm` is L0.
pub fn compute(series: &TimeSeries, centre_distance0_mm: f64) -> Metrics {
    let s = |c| stats(series.channel(c));
    let dte = s(Channel::Dte);
    let b = s(Channel::HalfBacklash);
    let f = s(Channel::MeshForce);
    let l = s(Channel::CentreDistance);
    let gap = s(Channel::PinionBall1Gap);
    let px = s(Channel::PinionX);
    let py = s(Channel::PinionY);
    let bf = s(Channel::PinionBearingForce)
        .max
        .max(s(Channel::GearBearingForce).max);
    let n = series.len().max(1) as f64;
    let share = |v: f64| {
        series
            .channel(Channel::ContactState)
            .iter()
            .filter(|&&c| c == v)
            .count() as f64
            / n
    };
    let values = [
        dte.mean,
        dte.max - dte.min,
        dte.rms,
        b.mean,
        b.min,
        b.max,
        f.mean,
        f.max,
        if f.mean != 0.0 {
            f.max / f.mean
        } else {
            f64::NAN
        },
        s(Channel::MeshStiffness).mean,
        l.mean,
        (l.mean - centre_distance0_mm) * 1e3,
        s(Channel::PressureAngle).mean,
        s(Channel::DeflectionAngle).mean,
        s(Channel::ContactRatio).mean,
        gap.mean,
        gap.max,
        s(Channel::GearBall1Gap).mean,
        s(Channel::PinionMeanBallGap).mean,
        px.mean,
        py.mean,
        px.max - px.min,
        py.max - py.min,
        bf,
        share(0.0),
        share(-1.0),
    ];
    assert_eq!(values.len(), METRICS.len(), "one value per metric");
    Metrics(METRICS.iter().map(|m| m.name).zip(values).collect())
}
