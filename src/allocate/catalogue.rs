//! Discrete catalogues: grades with a half-width (or an interval) and a price.
//!
//! A catalogue parameter is not a continuous variable: the optimiser picks one grade `g` from a list,
//! and the grade fixes both the box centre and the half-width the bound model sees:
//!
//! * `half_width = h` → the box is `nominal ± h` (e.g. a gear accuracy class with its backlash
//!   tolerance, the nominal backlash unchanged);
//! * `lower = l, upper = u` → the box is `[l, u]`, i.e. centre `(l+u)/2`, half-width `(u−l)/2` (e.g. the
//!   ISO 5753-1 radial internal clearance groups, which shift as well as widen).
//!
//! Mixed problems (continuous half-widths plus catalogues) are solved exactly by enumeration of the
//! grade combinations with a bound (see [`crate::allocate::allocate`]).
//!
//! ISO 5753-1 radial internal clearance of deep groove ball bearings (µm, min–max; docs/costs.md
//! §2.3, checked against three vendor tables): for a 20 mm bore (`d` in 18–24 mm) C2 0–10, CN 5–20,
//! C3 13–28, C4 20–36, C5 28–48. The relative prices are heuristics (no public source): CN and C3 are stock items
//! at the same price, C2 and C4 cost about 5–20 % more; keep them user-editable.

use serde::{Deserialize, Serialize};

use super::error::SpecError;

/// One catalogue entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grade {
    /// Grade name, unique within the catalogue (e.g. `"C3"`, `"ISO 1328 class 6"`).
    pub name: String,
    /// Half-width about the parameter's nominal (unit of the parameter). Exclusive with `lower`/`upper`.
    #[serde(default)]
    pub half_width: Option<f64>,
    /// Lower end of the grade's interval (unit of the parameter). Needs `upper`.
    #[serde(default)]
    pub lower: Option<f64>,
    /// Upper end of the grade's interval (unit of the parameter). Needs `lower`.
    #[serde(default)]
    pub upper: Option<f64>,
    /// Price of the grade (cost unit), `≥ 0`.
    pub cost: f64,
}

impl Grade {
    /// A grade `nominal ± half_width`.
    pub fn with_half_width(name: impl Into<String>, half_width: f64, cost: f64) -> Self {
        Grade {
            name: name.into(),
            half_width: Some(half_width),
            lower: None,
            upper: None,
            cost,
        }
    }
    /// A grade covering `[lower, upper]`.
    pub fn with_interval(name: impl Into<String>, lower: f64, upper: f64, cost: f64) -> Self {
        Grade {
            name: name.into(),
            half_width: None,
            lower: Some(lower),
            upper: Some(upper),
            cost,
        }
    }
    /// Box centre and half-width of this grade for a parameter with the given nominal. Call on a
    /// validated grade.
    pub fn centre_half_width(&self, nominal: f64) -> (f64, f64) {
        match (self.half_width, self.lower, self.upper) {
            (Some(h), _, _) => (nominal, h),
            (None, Some(l), Some(u)) => (0.5 * (l + u), 0.5 * (u - l)),
            _ => (nominal, f64::NAN),
        }
    }

    fn validate(&self, field: &str) -> Result<(), SpecError> {
        if self.name.trim().is_empty() {
            return Err(SpecError::Invalid {
                field: format!("{field}.name"),
                reason: "grade name is empty".into(),
            });
        }
        if !(self.cost.is_finite() && self.cost >= 0.0) {
            return Err(SpecError::InvalidValue {
                field: format!("{field}.cost"),
                value: self.cost,
                reason: "must be finite and ≥ 0",
            });
        }
        match (self.half_width, self.lower, self.upper) {
            (Some(h), None, None) => {
                if !(h.is_finite() && h > 0.0) {
                    return Err(SpecError::InvalidValue {
                        field: format!("{field}.half_width"),
                        value: h,
                        reason: "must be finite and > 0",
                    });
                }
            }
            (None, Some(l), Some(u)) => {
                if !l.is_finite() {
                    return Err(SpecError::InvalidValue {
                        field: format!("{field}.lower"),
                        value: l,
                        reason: "must be finite",
                    });
                }
                if !(u.is_finite() && u > l) {
                    return Err(SpecError::InvalidValue {
                        field: format!("{field}.upper"),
                        value: u,
                        reason: "must be finite and greater than lower",
                    });
                }
            }
            _ => {
                return Err(SpecError::Invalid {
                    field: field.to_string(),
                    reason: "give either half_width, or both lower and upper".into(),
                })
            }
        }
        Ok(())
    }
}

/// A list of grades for one parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Catalogue {
    /// The grades (at least one), names unique.
    pub grades: Vec<Grade>,
}

impl Catalogue {
    /// Checks every grade, non-emptiness and unique names; `field` is the path for messages.
    pub fn validate(&self, field: &str) -> Result<(), SpecError> {
        if self.grades.is_empty() {
            return Err(SpecError::EmptyCatalogue {
                field: format!("{field}.grades"),
            });
        }
        for (g, grade) in self.grades.iter().enumerate() {
            grade.validate(&format!("{field}.grades[{g}]"))?;
            if self.grades[..g].iter().any(|o| o.name == grade.name) {
                return Err(SpecError::Duplicate {
                    field: format!("{field}.grades"),
                    name: grade.name.clone(),
                });
            }
        }
        Ok(())
    }

    /// Cheapest grade price.
    pub fn min_cost(&self) -> f64 {
        self.grades
            .iter()
            .map(|g| g.cost)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Radial internal clearance groups of ISO 5753-1.
pub const ISO5753_GROUPS: [&str; 5] = ["C2", "CN", "C3", "C4", "C5"];

/// ISO 5753-1 deep groove ball bearing radial clearance, µm: `(d_over, d_to, [(min, max); 5])` for
/// C2, CN, C3, C4, C5 (docs/costs.md §2.3).
/// One row of the table: bore range `(over, to]` in mm and `(min, max)` clearance per group, µm.
type ClearanceRow = (f64, f64, [(f64, f64); 5]);

const ISO5753_DEEP_GROOVE: [ClearanceRow; 8] = [
    (
        10.0,
        18.0,
        [(0., 9.), (3., 18.), (11., 25.), (18., 33.), (25., 45.)],
    ),
    (
        18.0,
        24.0,
        [(0., 10.), (5., 20.), (13., 28.), (20., 36.), (28., 48.)],
    ),
    (
        24.0,
        30.0,
        [(1., 11.), (5., 20.), (13., 28.), (23., 41.), (30., 53.)],
    ),
    (
        30.0,
        40.0,
        [(1., 11.), (6., 20.), (15., 33.), (28., 46.), (40., 64.)],
    ),
    (
        40.0,
        50.0,
        [(1., 11.), (6., 23.), (18., 36.), (30., 51.), (45., 73.)],
    ),
    (
        50.0,
        65.0,
        [(1., 15.), (8., 28.), (23., 43.), (38., 61.), (55., 90.)],
    ),
    (
        65.0,
        80.0,
        [(1., 15.), (10., 30.), (25., 51.), (46., 71.), (65., 105.)],
    ),
    (
        80.0,
        100.0,
        [(1., 18.), (12., 36.), (30., 58.), (53., 84.), (75., 120.)],
    ),
];

/// Heuristic relative prices of C2, CN, C3, C4, C5 (CN = C3 = 1; C2, C4 +10 %; C5 +20 %). Not from a
/// standard: replace with the supplier's prices.
pub const ISO5753_DEFAULT_PRICES: [f64; 5] = [1.10, 1.0, 1.0, 1.10, 1.20];

/// The ISO 5753-1 radial clearance catalogue (µm) of a deep groove ball bearing with bore `bore_mm`
/// (10 < d ≤ 100 mm), with one price per group C2, CN, C3, C4, C5 (e.g. [`ISO5753_DEFAULT_PRICES`]
/// times the bearing price). Groups whose price is `None` are left out.
pub fn iso5753_deep_groove(bore_mm: f64, prices: [Option<f64>; 5]) -> Result<Catalogue, SpecError> {
    let row = ISO5753_DEEP_GROOVE
        .iter()
        .find(|(lo, hi, _)| bore_mm > *lo && bore_mm <= *hi)
        .ok_or(SpecError::InvalidValue {
            field: "bore_mm".into(),
            value: bore_mm,
            reason: "ISO 5753-1 table held here covers 10 < d ≤ 100 mm",
        })?;
    let grades = ISO5753_GROUPS
        .iter()
        .zip(row.2.iter())
        .zip(prices.iter())
        .filter_map(|((name, &(lo, hi)), price)| {
            price.map(|p| Grade::with_interval(*name, lo, hi, p))
        })
        .collect();
    let cat = Catalogue { grades };
    cat.validate("iso5753")?;
    Ok(cat)
}
