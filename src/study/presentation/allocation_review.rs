//! What a design review reads off an allocation, computed once for results.json, the tables, the CSV
//! files, the summary and the figures.
//!
//! - **Drawing call-out** of each tolerance: `nominal ± t unit` (with the chosen process where there
//!   are several), or the catalogue grade with its interval.
//! - **Variable cost**: the part of a tolerance's cost that the allocation chose, `C(t) − C(t_max)` for
//!   a continuous tolerance, `C_q(t) − min_q' C_q'(t_max,q')` for one with processes (`q` the chosen
//!   process), and `price − cheapest price` for a catalogue grade. The fixed part of a cost
//!   model is paid whatever the tolerance, so shares of the *variable* cost say what drives the cost.
//! - **Tightening cost per unit** of each limit, in cost per unit of its output: with the shadow price
//!   `s = dC*/dL` (see `docs/allocation-method.md`), tightening an upper limit lowers `L` and costs `−s`
//!   per unit, tightening a lower limit raises `L` and costs `+s`. Both read the same way: ≥ 0, larger
//!   means a more expensive limit. The price belongs to the limit the surrogate problem was solved with
//!   (the verified, possibly tightened `surrogate_limit`).
//! - **Cost of a 1 % stricter limit**: re-solved on the surrogate, or "unreachable" where the true
//!   model shows it (`crate::study::allocation::prices`).
//! - **Surrogate shift**: how far verification moved the surrogate's limit from the user's, in the
//!   output's unit (positive: stricter than the user's, where the surrogate was optimistic; negative:
//!   looser, where it was pessimistic).
//! - **Margin paid**: the true margin an *active* constraint leaves unused at the reported design
//!   (`σ (L − v)`, ≥ 0): what the design pays for the surrogate's error beyond the limit itself.

use crate::allocate::{BoundSide, ConstraintResult, ToleranceResult, Verification};
use crate::report::format_short;
use crate::study::allocation::{AllocationOutcome, StricterLimit};
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind, Toleranced};
use serde::Serialize;

/// One tolerance as the review reads it.
#[derive(Debug, Clone, Serialize)]
pub struct ToleranceReview {
    /// The tolerance's parameter key.
    pub parameter: String,
    /// The key's unit.
    pub unit: String,
    /// The drawing call-out, e.g. `6.57 ± 0.1765 kg`, `0 ± 4.2 µm (grinding)` or `CN (5 … 20 µm)`.
    pub callout: String,
    /// Cost above the loosest choice (cost unit).
    pub variable_cost: f64,
    /// `variable_cost / Σ variable_cost` (0 when nothing is variable).
    pub variable_cost_share: f64,
    /// `−dC/dt` at the design: cost saved per unit of loosening (continuous tolerances), cost per unit.
    pub marginal_cost_per_unit: Option<f64>,
    /// The cost model as a formula with units (every process's, the chosen one first), or the
    /// catalogue's prices.
    pub cost_formula: String,
    /// No constraint's bound moves (beyond 1e-9 of its magnitude) when this tolerance alone spans
    /// its whole range: the tolerance buys nothing and sits at its loosest choice.
    pub no_effect: bool,
}

/// One constraint as the review reads it. Serialised flattened into results.json
/// `allocation.constraints[]` (`results_wire::ConstraintJson`), which defines the fields the review
/// does not hold; the output's display name and the stricter-limit price are not serialised there
/// (the wire carries the output's key, and `allocation.stricter_limits` the prices).
#[derive(Debug, Clone, Serialize)]
pub struct ConstraintReview {
    /// The constraint's name.
    pub name: String,
    /// The constrained output's name (empty when the constraint is not in the study); not
    /// serialised (the wire carries the output's key).
    #[serde(skip)]
    pub output: String,
    /// The unit of the output and the limit.
    pub unit: String,
    /// Where the constraint is evaluated: `"1000 rpm"`, or the static equilibrium for modes.
    pub speed_label: String,
    /// Whether the limit is an upper or a lower one.
    pub bound: BoundSide,
    /// The user's limit.
    pub limit: f64,
    /// The limit the surrogate problem was solved with (tightened by verification where needed).
    pub surrogate_limit: f64,
    /// `σ (limit − surrogate_limit)`: > 0 when verification made the surrogate's limit stricter,
    /// < 0 when it loosened it (output unit).
    pub surrogate_shift: f64,
    /// The unused true margin of an active constraint (0 for an inactive one), output unit.
    pub margin_paid: f64,
    /// The surrogate's bound of the output over the allocated box, in the output's unit.
    pub surrogate_bound: f64,
    /// The true model's worst value over the verification samples, in the output's unit (`None`
    /// when not verified).
    pub true_worst: Option<f64>,
    /// `σ (limit − true_worst)`, in the output's unit: ≥ 0 when the limit holds on the true model.
    pub true_margin: Option<f64>,
    /// Whether the constraint is active (binding) at the surrogate optimum.
    pub active: bool,
    /// Cost of tightening the limit by one unit of its output (≥ 0); `None` without duals.
    pub tightening_cost_per_unit: Option<f64>,
    /// The probability target of a statistical constraint (its bound and true worst are then
    /// quantiles of the output over the parts).
    #[serde(rename = "probability_target")]
    pub probability: Option<f64>,
    /// The cost of this limit made 1 % stricter, by re-solving (active limits of a verified design).
    #[serde(skip)]
    pub stricter: Option<StricterLimit>,
}

/// The whole review of one allocation.
#[derive(Debug, Clone, Serialize)]
pub struct Review {
    /// One review per tolerance, in tolerance order.
    pub tolerances: Vec<ToleranceReview>,
    /// One review per constraint, in the allocator's constraint order.
    pub constraints: Vec<ConstraintReview>,
}

impl Review {
    /// The active constraints, most expensive first: by the cost of a limit made 1 % of its value
    /// stricter (re-solved; an unreachable limit first), which compares limits of different units.
    pub fn binding(&self) -> Vec<&ConstraintReview> {
        let mut b: Vec<_> = self.constraints.iter().filter(|c| c.active).collect();
        let expense = |c: &ConstraintReview| c.stricter.as_ref().map_or(0.0, |s| s.expense());
        b.sort_by(|x, y| expense(y).total_cmp(&expense(x)));
        b
    }
}

/// The cost of tightening a limit by one unit from its shadow price `s = dC*/dL`.
pub fn tightening_cost(bound: BoundSide, shadow_price: f64) -> f64 {
    let s = match bound {
        BoundSide::Upper => -shadow_price,
        BoundSide::Lower => shadow_price,
    };
    s.max(0.0)
}

/// Where a constraint on `output` at `speed_rpm` is evaluated, in words.
pub fn speed_label(speed_rpm: Option<f64>) -> String {
    match speed_rpm {
        Some(s) => format!("{} rpm", format_short(s, 6)),
        None => "static equilibrium (any speed)".into(),
    }
}

fn catalogue_prices(c: &crate::allocate::Catalogue, nominal: f64, unit: &str) -> String {
    c.grades
        .iter()
        .map(|g| {
            format!(
                "{} {}: {}",
                g.name,
                grade_range(g, nominal, unit),
                format_short(g.cost, 6)
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Every process's cost formula and range, the chosen one first, e.g. `process grinding (chosen):
/// C(t) = …, t in 2 … 10 µm; process hobbing: …`.
fn process_formulas(ps: &[crate::allocate::Process], chosen: Option<&str>, unit: &str) -> String {
    let is_chosen = |q: &&crate::allocate::Process| Some(q.name.as_str()) == chosen;
    ps.iter()
        .filter(is_chosen)
        .chain(ps.iter().filter(|q| !is_chosen(q)))
        .map(|q| {
            format!(
                "process {}{}: {}, t in {} … {} {unit}",
                q.name,
                if is_chosen(&q) { " (chosen)" } else { "" },
                q.cost.formula(unit),
                format_short(q.t_min, 6),
                format_short(q.t_max, 6)
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// A grade's interval in words, e.g. `5 … 20 µm`.
pub fn grade_range(g: &crate::allocate::Grade, nominal: f64, unit: &str) -> String {
    let (c, h) = g.centre_half_width(nominal);
    format!(
        "{} … {} {unit}",
        format_short(c - h, 6),
        format_short(c + h, 6)
    )
}

/// Builds the review from the study's allocation and its outcome.
pub fn review(alloc: &AllocationStudy, o: &AllocationOutcome) -> Review {
    let a = &o.verified.allocation;
    let mut tolerances: Vec<ToleranceReview> = a
        .tolerances
        .iter()
        .zip(&alloc.tolerances)
        .map(|(r, p)| tolerance_review(o, r, p))
        .collect();
    let variable: f64 = tolerances.iter().map(|t| t.variable_cost).sum();
    for t in &mut tolerances {
        t.variable_cost_share = if variable > 0.0 {
            t.variable_cost / variable
        } else {
            0.0
        };
    }
    let constraints = a
        .constraints
        .iter()
        .map(|c| ConstraintReview {
            stricter: o
                .stricter_limits
                .iter()
                .find(|s| s.constraint == c.name)
                .cloned(),
            ..constraint_review(alloc, &o.verified.verification, c)
        })
        .collect();
    Review {
        tolerances,
        constraints,
    }
}

/// One tolerance's review (its share of the variable cost is set by [`review`]).
fn tolerance_review(o: &AllocationOutcome, r: &ToleranceResult, p: &Toleranced) -> ToleranceReview {
    let (callout, loosest, marginal, formula) = cost_terms(r, p);
    // A process requirement rides on the call-out: `6.57 ± 0.17 kg (normal, Cp 1)`.
    let callout = if p.distribution.is_uniform() {
        callout
    } else {
        format!("{callout} ({})", p.distribution.label())
    };
    ToleranceReview {
        no_effect: no_effect(o, &r.parameter),
        parameter: r.parameter.clone(),
        unit: r.unit.clone(),
        callout,
        // Round-off of a cost evaluated at its own t_max is no variable cost.
        variable_cost: {
            let v = r.cost - loosest;
            if v > 1e-9 * r.cost.abs().max(1.0) {
                v
            } else {
                0.0
            }
        },
        variable_cost_share: 0.0,
        marginal_cost_per_unit: marginal,
        cost_formula: formula,
    }
}

/// A tolerance's call-out (without its distribution), the cost of its loosest choice, its marginal
/// cost per unit and its cost formula.
fn cost_terms(r: &ToleranceResult, p: &Toleranced) -> (String, f64, Option<f64>, String) {
    match &p.kind {
        ToleranceKind::Continuous { t_max, cost, .. } => (
            p.zone.callout(r.nominal, r.half_width, &r.unit),
            cost.value(*t_max),
            r.cost_derivative.map(|d| -d),
            cost.formula(&r.unit),
        ),
        ToleranceKind::Processes(ps) => (
            format!(
                "{} ({})",
                p.zone.callout(r.nominal, r.half_width, &r.unit),
                r.process.as_deref().unwrap_or("—")
            ),
            ps.iter()
                .map(|q| q.min_cost())
                .fold(f64::INFINITY, f64::min),
            r.cost_derivative.map(|d| -d),
            process_formulas(ps, r.process.as_deref(), &r.unit),
        ),
        ToleranceKind::Catalogue(c) => {
            let g = c.grades.iter().find(|g| Some(&g.name) == r.grade.as_ref());
            (
                match g {
                    Some(g) => {
                        format!("{} ({})", g.name, grade_range(g, p.nominal, &r.unit))
                    }
                    None => "—".into(),
                },
                c.grades
                    .iter()
                    .map(|g| g.cost)
                    .fold(f64::INFINITY, f64::min),
                None,
                format!(
                    "catalogue prices: {}",
                    catalogue_prices(c, p.nominal, &r.unit)
                ),
            )
        }
    }
}

/// Whether no constraint's bound moves (beyond 1e-9 of its magnitude) when `parameter` alone spans
/// its whole range (false without sensitivity).
fn no_effect(o: &AllocationOutcome, parameter: &str) -> bool {
    let moves: Vec<bool> = o
        .sensitivity
        .iter()
        .filter(|x| x.parameter == parameter)
        .map(|x| {
            let size = x
                .at_optimum
                .abs()
                .max(x.at_loosest.abs())
                .max(f64::MIN_POSITIVE);
            (x.at_loosest - x.at_tightest).abs() > 1e-9 * size
        })
        .collect();
    !moves.is_empty() && !moves.contains(&true)
}

/// One constraint's review against its verification.
fn constraint_review(
    alloc: &AllocationStudy,
    v: &Verification,
    c: &ConstraintResult,
) -> ConstraintReview {
    let vc = v.constraints.iter().find(|x| x.name == c.name);
    let def = alloc.constraints.iter().find(|d| d.name == c.name);
    let limit = vc.map_or(c.limit, |x| x.limit);
    let stricter = match c.bound {
        BoundSide::Upper => limit - c.limit,
        BoundSide::Lower => c.limit - limit,
    };
    let true_margin = vc.map(|x| x.true_margin);
    ConstraintReview {
        name: c.name.clone(),
        output: def.map_or(String::new(), |d| d.output.name()),
        unit: c.unit.clone(),
        speed_label: speed_label(c.speed_rpm),
        bound: c.bound,
        limit,
        surrogate_limit: c.limit,
        surrogate_shift: stricter,
        margin_paid: if c.active {
            true_margin.unwrap_or(0.0).max(0.0)
        } else {
            0.0
        },
        surrogate_bound: c.value,
        true_worst: vc.map(|x| x.true_value),
        true_margin,
        active: c.active,
        tightening_cost_per_unit: c.shadow_price.map(|s| {
            if c.active {
                tightening_cost(c.bound, s)
            } else {
                0.0
            }
        }),
        probability: def.and_then(|d| d.probability),
        stricter: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tightening_cost_reads_the_same_for_upper_and_lower_limits() {
        // Upper limit: lowering it by one unit raises the cost by −s.
        assert_eq!(tightening_cost(BoundSide::Upper, -0.57), 0.57);
        // Lower limit: raising it by one unit raises the cost by +s.
        assert_eq!(tightening_cost(BoundSide::Lower, 5.56), 5.56);
        // A dual of the wrong sign (solver noise) is no saving.
        assert_eq!(tightening_cost(BoundSide::Upper, 1e-12), 0.0);
    }

    #[test]
    fn speed_labels() {
        assert_eq!(speed_label(Some(1000.0)), "1000 rpm");
        assert!(speed_label(None).contains("equilibrium"));
    }
}
