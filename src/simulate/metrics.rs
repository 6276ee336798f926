//! Scalar response metrics over the steady window (a whole number of pinion and gear revolutions).
//!
//! The names (with units) are a contract used by study files, constraints and results.json.
//! Means are sample means over the uniformly sampled window (t_0 + i·Δt, i = 0 … n − 1, which covers the
//! window exactly once, so they equal time averages to the sampling accuracy); peak-to-peak values and
//! extremes are taken over the samples. A metric that does not apply to the model (ball gaps with linear
//! supports) is NaN, written as `null` in JSON.

use super::series::{Channel, TimeSeries};
use serde::ser::{Serialize, SerializeMap, Serializer};

/// A response metric. Its name (with the unit) is the contract; see [`Metric::name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    /// `dte_mean_um` \[µm\]: mean dynamic transmission error.
    DteMean,
    /// `dte_p2p_um` \[µm\]: peak-to-peak dynamic transmission error.
    DteP2p,
    /// `dte_rms_um` \[µm\]: RMS of the DTE about its mean.
    DteRms,
    /// `half_backlash_mean_um` \[µm\]: mean dynamic half backlash b (gear clearance).
    HalfBacklashMean,
    /// `half_backlash_min_um` \[µm\]: minimum dynamic half backlash.
    HalfBacklashMin,
    /// `half_backlash_max_um` \[µm\]: maximum dynamic half backlash.
    HalfBacklashMax,
    /// `mesh_force_mean_n` \[N\]: mean mesh force.
    MeshForceMean,
    /// `mesh_force_max_n` \[N\]: maximum mesh force.
    MeshForceMax,
    /// `dynamic_factor` [-]: maximum / mean mesh force.
    DynamicFactor,
    /// `mesh_stiffness_mean_n_per_m` \[N/m\]: mean mesh stiffness.
    MeshStiffnessMean,
    /// `centre_distance_mean_mm` \[mm\]: mean centre distance L.
    CentreDistanceMean,
    /// `centre_distance_change_mean_um` \[µm\]: mean of L − L0.
    CentreDistanceChangeMean,
    /// `pressure_angle_mean_deg` \[deg\]: mean operating pressure angle α.
    PressureAngleMean,
    /// `deflection_angle_mean_deg` \[deg\]: mean deflection angle β.
    DeflectionAngleMean,
    /// `contact_ratio_mean` [-]: mean contact ratio ε(L).
    ContactRatioMean,
    /// `bearing_clearance_mean_um` \[µm\]: mean ball-1 gap, pinion bearing.
    BearingClearanceMean,
    /// `bearing_clearance_max_um` \[µm\]: maximum ball-1 gap, pinion bearing.
    BearingClearanceMax,
    /// `gear_bearing_clearance_mean_um` \[µm\]: mean ball-1 gap, gear bearing.
    GearBearingClearanceMean,
    /// `bearing_clearance_all_balls_mean_um` \[µm\]: mean gap over all balls and the window, pinion bearing (ball 1 over whole cage revolutions).
    BearingClearanceAllBallsMean,
    /// `pinion_x_mean_um` \[µm\]: mean pinion x displacement.
    PinionXMean,
    /// `pinion_y_mean_um` \[µm\]: mean pinion y displacement.
    PinionYMean,
    /// `pinion_x_p2p_um` \[µm\]: peak-to-peak pinion x displacement.
    PinionXP2p,
    /// `pinion_y_p2p_um` \[µm\]: peak-to-peak pinion y displacement.
    PinionYP2p,
    /// `bearing_force_max_n` \[N\]: maximum elastic bearing reaction, both bearings.
    BearingForceMax,
    /// `contact_loss_fraction` [-]: time share with |δ| ≤ b (teeth separated).
    ContactLossFraction,
    /// `backside_contact_fraction` [-]: time share with δ < −b (back flanks).
    BacksideContactFraction,
}

impl Metric {
    /// Every metric, in declaration order (`Metric::ALL[m as usize] == m`).
    pub const ALL: [Metric; 26] = [
        Metric::DteMean,
        Metric::DteP2p,
        Metric::DteRms,
        Metric::HalfBacklashMean,
        Metric::HalfBacklashMin,
        Metric::HalfBacklashMax,
        Metric::MeshForceMean,
        Metric::MeshForceMax,
        Metric::DynamicFactor,
        Metric::MeshStiffnessMean,
        Metric::CentreDistanceMean,
        Metric::CentreDistanceChangeMean,
        Metric::PressureAngleMean,
        Metric::DeflectionAngleMean,
        Metric::ContactRatioMean,
        Metric::BearingClearanceMean,
        Metric::BearingClearanceMax,
        Metric::GearBearingClearanceMean,
        Metric::BearingClearanceAllBallsMean,
        Metric::PinionXMean,
        Metric::PinionYMean,
        Metric::PinionXP2p,
        Metric::PinionYP2p,
        Metric::BearingForceMax,
        Metric::ContactLossFraction,
        Metric::BacksideContactFraction,
    ];

    /// Name, unit and definition.
    const fn spec(self) -> (&'static str, &'static str, &'static str) {
        match self {
            Metric::DteMean => ("dte_mean_um", "µm", "mean dynamic transmission error"),
            Metric::DteP2p => ("dte_p2p_um", "µm", "peak-to-peak dynamic transmission error"),
            Metric::DteRms => ("dte_rms_um", "µm", "RMS of the DTE about its mean"),
            Metric::HalfBacklashMean => ("half_backlash_mean_um", "µm", "mean dynamic half backlash b (gear clearance)"),
            Metric::HalfBacklashMin => ("half_backlash_min_um", "µm", "minimum dynamic half backlash"),
            Metric::HalfBacklashMax => ("half_backlash_max_um", "µm", "maximum dynamic half backlash"),
            Metric::MeshForceMean => ("mesh_force_mean_n", "N", "mean mesh force"),
            Metric::MeshForceMax => ("mesh_force_max_n", "N", "maximum mesh force"),
            Metric::DynamicFactor => ("dynamic_factor", "-", "maximum / mean mesh force"),
            Metric::MeshStiffnessMean => ("mesh_stiffness_mean_n_per_m", "N/m", "mean mesh stiffness"),
            Metric::CentreDistanceMean => ("centre_distance_mean_mm", "mm", "mean centre distance L"),
            Metric::CentreDistanceChangeMean => ("centre_distance_change_mean_um", "µm", "mean of L − L0"),
            Metric::PressureAngleMean => ("pressure_angle_mean_deg", "deg", "mean operating pressure angle α"),
            Metric::DeflectionAngleMean => ("deflection_angle_mean_deg", "deg", "mean deflection angle β"),
            Metric::ContactRatioMean => ("contact_ratio_mean", "-", "mean contact ratio ε(L)"),
            Metric::BearingClearanceMean => ("bearing_clearance_mean_um", "µm", "mean ball-1 gap, pinion bearing"),
            Metric::BearingClearanceMax => ("bearing_clearance_max_um", "µm", "maximum ball-1 gap, pinion bearing"),
            Metric::GearBearingClearanceMean => ("gear_bearing_clearance_mean_um", "µm", "mean ball-1 gap, gear bearing"),
            Metric::BearingClearanceAllBallsMean => ("bearing_clearance_all_balls_mean_um", "µm", "mean gap over all balls and the window, pinion bearing (ball 1 over whole cage revolutions)"),
            Metric::PinionXMean => ("pinion_x_mean_um", "µm", "mean pinion x displacement"),
            Metric::PinionYMean => ("pinion_y_mean_um", "µm", "mean pinion y displacement"),
            Metric::PinionXP2p => ("pinion_x_p2p_um", "µm", "peak-to-peak pinion x displacement"),
            Metric::PinionYP2p => ("pinion_y_p2p_um", "µm", "peak-to-peak pinion y displacement"),
            Metric::BearingForceMax => ("bearing_force_max_n", "N", "maximum elastic bearing reaction, both bearings"),
            Metric::ContactLossFraction => ("contact_loss_fraction", "-", "time share with |δ| ≤ b (teeth separated)"),
            Metric::BacksideContactFraction => ("backside_contact_fraction", "-", "time share with δ < −b (back flanks)"),
        }
    }

    /// The name used by study files, constraints and results.json, e.g. `dte_p2p_um`.
    pub const fn name(self) -> &'static str {
        self.spec().0
    }

    /// The unit, e.g. `µm` (`-` for a ratio).
    pub const fn unit(self) -> &'static str {
        self.spec().1
    }

    /// What the metric is, in words.
    pub const fn doc(self) -> &'static str {
        self.spec().2
    }

    /// The metric of a name.
    pub fn parse(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }
}

// `ALL` lists every variant once, in declaration order (so `m as usize` indexes it).
const _: () = {
    let mut i = 0;
    while i < Metric::ALL.len() {
        assert!(Metric::ALL[i] as usize == i);
        i += 1;
    }
    assert!(Metric::BacksideContactFraction as usize + 1 == Metric::ALL.len());
};

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Metric {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// One value per metric; written to JSON as a name → value map in name order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics([f64; Metric::ALL.len()]);

impl Metrics {
    /// The value of every metric, from `value(metric)`.
    pub fn from_fn(mut value: impl FnMut(Metric) -> f64) -> Self {
        Metrics(Metric::ALL.map(&mut value))
    }

    /// The value of one metric, in its unit.
    pub fn get(&self, m: Metric) -> f64 {
        self.0[m as usize]
    }

    /// (metric, value) in [`Metric::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (Metric, f64)> + '_ {
        Metric::ALL.into_iter().zip(self.0.iter().copied())
    }
}

impl std::ops::Index<Metric> for Metrics {
    type Output = f64;
    fn index(&self, m: Metric) -> &f64 {
        &self.0[m as usize]
    }
}

impl Serialize for Metrics {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut by_name: Vec<(Metric, f64)> = self.iter().collect();
        by_name.sort_by_key(|(m, _)| m.name());
        let mut map = s.serialize_map(Some(by_name.len()))?;
        for (m, v) in by_name {
            map.serialize_entry(m.name(), &v)?;
        }
        map.end()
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

/// Computes every [`Metric`] from the steady-window series. `centre_distance0_mm` is L0.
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
    Metrics::from_fn(|m| match m {
        Metric::DteMean => dte.mean,
        Metric::DteP2p => dte.max - dte.min,
        Metric::DteRms => dte.rms,
        Metric::HalfBacklashMean => b.mean,
        Metric::HalfBacklashMin => b.min,
        Metric::HalfBacklashMax => b.max,
        Metric::MeshForceMean => f.mean,
        Metric::MeshForceMax => f.max,
        Metric::DynamicFactor => {
            if f.mean != 0.0 {
                f.max / f.mean
            } else {
                f64::NAN
            }
        }
        Metric::MeshStiffnessMean => s(Channel::MeshStiffness).mean,
        Metric::CentreDistanceMean => l.mean,
        Metric::CentreDistanceChangeMean => (l.mean - centre_distance0_mm) * 1e3,
        Metric::PressureAngleMean => s(Channel::PressureAngle).mean,
        Metric::DeflectionAngleMean => s(Channel::DeflectionAngle).mean,
        Metric::ContactRatioMean => s(Channel::ContactRatio).mean,
        Metric::BearingClearanceMean => gap.mean,
        Metric::BearingClearanceMax => gap.max,
        Metric::GearBearingClearanceMean => s(Channel::GearBall1Gap).mean,
        Metric::BearingClearanceAllBallsMean => s(Channel::PinionMeanBallGap).mean,
        Metric::PinionXMean => px.mean,
        Metric::PinionYMean => py.mean,
        Metric::PinionXP2p => px.max - px.min,
        Metric::PinionYP2p => py.max - py.min,
        Metric::BearingForceMax => bf,
        Metric::ContactLossFraction => share(0.0),
        Metric::BacksideContactFraction => share(-1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_are_distinct() {
        for m in Metric::ALL {
            assert_eq!(Metric::parse(m.name()), Some(m));
        }
        assert_eq!(Metric::parse("nope"), None);
    }

    #[test]
    fn json_is_a_name_map_in_name_order() {
        let v = Metrics::from_fn(|m| m as usize as f64);
        let json = serde_json::to_string(&v).unwrap();
        // keys in name order, as the map of names it replaces wrote them
        let mut names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
        names.sort();
        let expected: Vec<String> = names
            .iter()
            .map(|n| format!("\"{n}\":{:?}", Metric::parse(n).unwrap() as usize as f64))
            .collect();
        assert_eq!(json, format!("{{{}}}", expected.join(",")));
    }
}
