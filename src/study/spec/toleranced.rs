//! A toleranced parameter of the `[allocation]` section as a validated domain type: how it is
//! bought ([`ToleranceKind`]: a continuous half-width with its cost model, a catalogue of grades,
//! or processes), where its zone lies about the nominal ([`Zone`]), and the catalogue axes of the
//! grade enumeration (linked catalogues, e.g. one gear's ISO 1328 class, form one axis). A leaf:
//! [`super::allocation`] builds these from the study file and [`super::gear_class`] reads them.

use super::part_distribution::PartDistribution;
use crate::allocate::{Catalogue, CostModel, Process};
use serde::Serialize;

/// How a toleranced parameter is bought.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ToleranceKind {
    /// A continuous half-width `t` in `[t_min, t_max]` priced by a cost model.
    Continuous {
        /// Smallest half-width, in the key's unit.
        t_min: f64,
        /// Largest half-width, in the key's unit.
        t_max: f64,
        /// Cost of a half-width `t` (cost units).
        cost: CostModel,
    },
    /// Discrete grades, each with its interval and price.
    Catalogue(Catalogue),
    /// A continuous half-width made by one of several processes (each its own range and cost).
    Processes(Vec<Process>),
}

impl ToleranceKind {
    /// The tightest and loosest half-widths any choice of a continuous tolerance admits:
    /// `(t_min, t_max)`, or for processes `(min_q t_min,q, max_q t_max,q)` [key unit]; `None` for a
    /// catalogue.
    pub fn half_width_span(&self) -> Option<(f64, f64)> {
        match self {
            ToleranceKind::Continuous { t_min, t_max, .. } => Some((*t_min, *t_max)),
            ToleranceKind::Processes(ps) => Some(
                ps.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p.t_min), hi.max(p.t_max))
                    }),
            ),
            ToleranceKind::Catalogue(_) => None,
        }
    }

    /// The process with the smallest `t_min` (the easiest to make feasible: interval bounds grow
    /// with the box); `None` unless the tolerance has processes.
    pub fn tightest_process(&self) -> Option<&Process> {
        match self {
            ToleranceKind::Processes(ps) => ps.iter().min_by(|a, b| a.t_min.total_cmp(&b.t_min)),
            _ => None,
        }
    }
}

/// The catalogue tolerances as the axes of the grade enumeration: each axis the indices (into
/// `tolerances`) of one catalogue chosen on its own, or of the catalogues of one link, which take
/// the grade of the same index ([`Catalogue::link`], e.g. one gear's ISO 1328 class); in order of
/// their first member. The grade combinations are the product of the axes' grade counts.
pub fn catalogue_axes(tolerances: &[Toleranced]) -> Vec<Vec<usize>> {
    let link = |i: usize| match &tolerances[i].kind {
        ToleranceKind::Catalogue(c) => c.link.as_deref(),
        _ => None,
    };
    let mut axes: Vec<Vec<usize>> = Vec::new();
    for (i, t) in tolerances.iter().enumerate() {
        if !matches!(t.kind, ToleranceKind::Catalogue(_)) {
            continue;
        }
        match link(i).and_then(|l| axes.iter().position(|a| link(a[0]) == Some(l))) {
            Some(a) => axes[a].push(i),
            None => axes.push(vec![i]),
        }
    }
    axes
}

/// The axis of [`catalogue_axes`] holding tolerance `i` (its link's members, or `[i]`).
pub fn linked_with(tolerances: &[Toleranced], i: usize) -> Vec<usize> {
    catalogue_axes(tolerances)
        .into_iter()
        .find(|a| a.contains(&i))
        .unwrap_or_else(|| vec![i])
}

/// A toleranced parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Toleranced {
    /// Parameter key (its unit is in the name).
    pub key: String,
    /// The key's unit.
    pub unit: &'static str,
    /// Nominal value, in the key's unit.
    pub nominal: f64,
    /// How the tolerance is bought: a continuous range, a catalogue or a choice of processes.
    pub kind: ToleranceKind,
    /// The surrogate's box for this parameter (covers every admissible tolerance box) [key unit].
    pub box_lo: f64,
    /// Upper end of the surrogate's box for this parameter (see `box_lo`), in the key's unit.
    pub box_hi: f64,
    /// How the parts scatter inside the tolerance (yields and probability constraints).
    pub distribution: PartDistribution,
    /// Where the tolerance zone lies about the nominal (continuous tolerances and processes).
    pub zone: Zone,
    /// The drawing's label, precision and current tolerance (`label`, `round_to`, `current`).
    pub drawing: super::drawing::Drawing,
}

/// The tolerance zone of a continuous tolerance `t` as fractions of `t`: the box is
/// `[nominal + lower·t, nominal + upper·t]`, i.e. centre `nominal + m·t` and half-width `r·t` with
/// `m = (lower + upper)/2`, `r = (upper − lower)/2`. Symmetric `± t` is `[−1, 1]` (`m = 0`, `r = 1`);
/// `side = "plus"` is `[0, 1]`, `"minus"` `[−1, 0]`. The allocator's variable is `t` itself (the cost
/// models price `t`); the bound model maps it to the box (see [`boxes`](super::allocation::boxes)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Zone {
    /// Lower end of the zone, as a fraction of `t` (−1 ≤ lower ≤ 0).
    pub lower: f64,
    /// Upper end of the zone, as a fraction of `t` (0 ≤ upper ≤ 1).
    pub upper: f64,
}

impl Zone {
    /// The symmetric zone `± t`: `[−1, 1]`.
    pub const SYMMETRIC: Zone = Zone {
        lower: -1.0,
        upper: 1.0,
    };
    /// `m`: the box centre's shift per unit of `t`.
    pub fn shift(&self) -> f64 {
        0.5 * (self.lower + self.upper)
    }
    /// `r`: the box half-width per unit of `t`.
    pub fn radius(&self) -> f64 {
        0.5 * (self.upper - self.lower)
    }
    /// Whether the zone is the symmetric `± t`.
    pub fn is_symmetric(&self) -> bool {
        *self == Zone::SYMMETRIC
    }
    /// The drawing call-out of `nominal` with this zone at `t`, e.g. `0 +12/0 µm` or `50 ± 4 µm`.
    pub fn callout(&self, nominal: f64, t: f64, unit: &str) -> String {
        let n = crate::report::format_short(nominal, 6);
        if self.is_symmetric() {
            return format!("{n} ± {} {unit}", crate::report::format_short(t, 4));
        }
        let dev = |f: f64| {
            let v = f * t;
            if v == 0.0 {
                "0".to_string()
            } else {
                format!(
                    "{}{}",
                    if v > 0.0 { "+" } else { "−" },
                    crate::report::format_short(v.abs(), 4)
                )
            }
        };
        format!("{n} {}/{} {unit}", dev(self.upper), dev(self.lower))
    }
}
