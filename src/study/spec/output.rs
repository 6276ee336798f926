//! The outputs a study can bound: the natural frequencies `f1_hz` … `f5_hz` and the response
//! [`Metric`]s, with their names, units and the labels the report gives them.

use crate::model::params::did_you_mean;
use crate::simulate::metrics::Metric;
use serde::{Serialize, Serializer};
use std::fmt;

/// One output of the model at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Output {
    /// The natural frequency of a mode, 1-based (`f1_hz` is mode 1), at most [`Output::MODES`].
    NaturalFrequency(u32),
    /// A steady-window metric of the simulated response.
    Metric(Metric),
    /// An output of a command model, named by the study file's `[[model.outputs]]`.
    External(&'static ExternalOutput),
}

/// A command model's output: its name and unit as the study file gives them. Interned
/// ([`ExternalOutput::intern`]) so that [`Output`] stays `Copy`: each distinct (name, unit) pair is
/// allocated once per process.
#[derive(Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct ExternalOutput {
    /// The output's name, as the command prints it.
    pub name: &'static str,
    /// The output's unit.
    pub unit: &'static str,
}

impl ExternalOutput {
    /// The one instance of (name, unit) in this process.
    pub fn intern(name: &str, unit: &str) -> &'static ExternalOutput {
        static TABLE: std::sync::Mutex<Vec<&'static ExternalOutput>> =
            std::sync::Mutex::new(Vec::new());
        let mut table = TABLE.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(e) = table.iter().find(|e| e.name == name && e.unit == unit) {
            return e;
        }
        let e: &'static ExternalOutput = Box::leak(Box::new(ExternalOutput {
            name: Box::leak(name.to_string().into_boxed_str()),
            unit: Box::leak(unit.to_string().into_boxed_str()),
        }));
        table.push(e);
        e
    }
}

impl Output {
    /// The natural frequencies a study can bound: modes 1 to `MODES`.
    pub const MODES: u32 = 5;

    /// The output of a name: `f1_hz` … `f5_hz` or a metric name.
    pub fn parse(name: &str) -> Option<Output> {
        if let Some(i) = name.strip_prefix('f').and_then(|s| s.strip_suffix("_hz")) {
            let mode: u32 = i.parse().ok()?;
            return (1..=Self::MODES)
                .contains(&mode)
                .then_some(Output::NaturalFrequency(mode));
        }
        Metric::parse(name).map(Output::Metric)
    }

    /// Every output: the metrics, then the natural frequencies.
    pub fn all() -> impl Iterator<Item = Output> {
        Metric::ALL
            .into_iter()
            .map(Output::Metric)
            .chain((1..=Self::MODES).map(Output::NaturalFrequency))
    }

    /// The output name nearest to a misspelt one, if any is near.
    pub fn suggest(name: &str) -> Option<String> {
        let names: Vec<String> = Self::all().map(|o| o.name()).collect();
        did_you_mean(name, names.iter().map(String::as_str)).map(str::to_string)
    }

    /// The name used by study files and results.json, e.g. `f1_hz` or `dte_p2p_um`.
    pub fn name(&self) -> String {
        match self {
            Output::NaturalFrequency(mode) => format!("f{mode}_hz"),
            Output::Metric(m) => m.name().to_string(),
            Output::External(e) => e.name.to_string(),
        }
    }

    /// The output's unit (`Hz` for a natural frequency).
    pub fn unit(&self) -> &'static str {
        match self {
            Output::NaturalFrequency(_) => "Hz",
            Output::Metric(m) => m.unit(),
            Output::External(e) => e.unit,
        }
    }

    /// Human label, e.g. `natural frequency f2` or a metric's definition.
    pub fn label(&self) -> String {
        match self {
            Output::NaturalFrequency(mode) => format!("natural frequency f{mode}"),
            Output::Metric(m) => m.doc().to_string(),
            Output::External(e) => format!("{} (command model output)", e.name),
        }
    }

    /// The 0-based mode of a natural frequency; `None` for a metric.
    pub fn mode_index(&self) -> Option<usize> {
        match self {
            Output::NaturalFrequency(mode) => Some(*mode as usize - 1),
            Output::Metric(_) | Output::External(_) => None,
        }
    }

    /// Whether the output is a natural frequency (speed-independent, from the linearised modes).
    pub fn is_natural_frequency(&self) -> bool {
        matches!(self, Output::NaturalFrequency(_))
    }

    /// The values the output can take by its definition; see [`PhysicalRange`].
    pub fn physical_range(&self) -> PhysicalRange {
        let (lower, upper, reason) = match self {
            Output::NaturalFrequency(_) => (Some(0.0), None, "a natural frequency is ≥ 0"),
            Output::Metric(m) => metric_range(*m),
            // The command model checks its declared range on every evaluation (truth/command.rs);
            // a command model runs no interval analysis, so nothing is clipped to it here.
            Output::External(_) => (
                None,
                None,
                "a command model's output (range declared in [[model.outputs]])",
            ),
        };
        PhysicalRange {
            lower,
            upper,
            reason,
        }
    }
}

/// The range of values an output can take by its definition (`None`: unbounded on that side), and
/// why. An estimate or an outer bound of an interval surrogate can leave it (a polynomial fitted to a
/// rough response does not know that a peak-to-peak value is ≥ 0); the report clips them to it and
/// says so.
///
/// - peak-to-peak values `max − min`, RMS values and time shares are ≥ 0 (shares ≤ 1);
/// - the peak mesh force is ≥ 0 for a positive mean driving torque: over a steady window the mean
///   mesh force balances the torque on the base circle (`F̄ ≈ T̄/r_bp > 0`, docs/model.md §3, §6)
///   and the peak is at least the mean; the report applies it only to studies with `T̄ > 0`;
/// - the peak elastic bearing reaction, the mean mesh stiffness, the contact ratio and the centre
///   distance are ≥ 0 by their definitions;
/// - clearances and backlash are signed gaps in the model (negative in contact) and keep no range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhysicalRange {
    /// Smallest physical value, in the output's unit (`None`: unbounded below).
    pub lower: Option<f64>,
    /// Largest physical value, in the output's unit (`None`: unbounded above).
    pub upper: Option<f64>,
    /// Why the output cannot leave the range, for the report.
    pub reason: &'static str,
}

impl PhysicalRange {
    /// `x` clipped into the range.
    pub fn clip(&self, x: f64) -> f64 {
        let x = self.lower.map_or(x, |lo| x.max(lo));
        self.upper.map_or(x, |hi| x.min(hi))
    }

    /// Whether `x` lies outside the range (NaN does not).
    pub fn excludes(&self, x: f64) -> bool {
        self.lower.is_some_and(|lo| x < lo) || self.upper.is_some_and(|hi| x > hi)
    }

    /// Whether the range depends on a positive mean driving torque (see the type's docs).
    pub fn needs_positive_torque(&self) -> bool {
        self.reason == MESH_FORCE_REASON
    }
}

const MESH_FORCE_REASON: &str =
    "the peak mesh force is ≥ its mean, which balances a positive driving torque";

/// The physical range of a metric: (lower, upper, why).
fn metric_range(m: Metric) -> (Option<f64>, Option<f64>, &'static str) {
    use Metric::*;
    match m {
        DteP2p | PinionXP2p | PinionYP2p => (Some(0.0), None, "a peak-to-peak value is ≥ 0"),
        DteRms => (Some(0.0), None, "an RMS value is ≥ 0"),
        ContactLossFraction | BacksideContactFraction => {
            (Some(0.0), Some(1.0), "a share of time lies in 0 … 1")
        }
        MeshForceMax | MeshForceMean => (Some(0.0), None, MESH_FORCE_REASON),
        BearingForceMax => (Some(0.0), None, "an elastic contact reaction is ≥ 0"),
        MeshStiffnessMean => (Some(0.0), None, "a stiffness is ≥ 0"),
        ContactRatioMean => (Some(0.0), None, "a contact ratio is ≥ 0"),
        CentreDistanceMean => (Some(0.0), None, "a centre distance is ≥ 0"),
        _ => (None, None, "no bound by definition"),
    }
}

impl fmt::Display for Output {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl Serialize for Output {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

/// Human label of an output name (the name itself when it is no output, e.g. a channel sample).
pub fn output_label(name: &str) -> String {
    Output::parse(name).map_or_else(|| name.to_string(), |o| o.label())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back() {
        for o in Output::all() {
            assert_eq!(Output::parse(&o.name()), Some(o));
        }
        assert_eq!(Output::suggest("f1_hzz").as_deref(), Some("f1_hz"));
        assert_eq!(Output::parse("f6_hz"), None);
        assert_eq!(Output::parse("f0_hz"), None);
        assert_eq!(Output::parse("nope"), None);
    }

    #[test]
    fn physical_ranges() {
        let p2p = Output::Metric(Metric::DteP2p).physical_range();
        assert_eq!((p2p.lower, p2p.upper), (Some(0.0), None));
        assert_eq!(p2p.clip(-4.28), 0.0);
        assert!(p2p.excludes(-1e-9) && !p2p.excludes(0.0) && !p2p.excludes(f64::NAN));
        let share = Output::Metric(Metric::ContactLossFraction).physical_range();
        assert_eq!(share.clip(1.2), 1.0);
        assert!(Output::Metric(Metric::MeshForceMax)
            .physical_range()
            .needs_positive_torque());
        let gap = Output::Metric(Metric::HalfBacklashMin).physical_range();
        assert_eq!((gap.lower, gap.upper), (None, None));
        assert_eq!(gap.clip(-3.0), -3.0);
        assert_eq!(
            Output::NaturalFrequency(1).physical_range().lower,
            Some(0.0)
        );
    }

    #[test]
    fn labels_and_units() {
        assert_eq!(output_label("f2_hz"), "natural frequency f2");
        assert_eq!(
            output_label("dte_p2p_um"),
            "peak-to-peak dynamic transmission error"
        );
        assert_eq!(output_label("dte[3]"), "dte[3]");
        assert_eq!(Output::NaturalFrequency(1).unit(), "Hz");
        assert_eq!(Output::Metric(Metric::MeshForceMax).unit(), "N");
    }
}
