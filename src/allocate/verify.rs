//! Verification on the true model, generic over a caller's verifier.
//!
//! The surrogate's bounds `g_j` may err. After each solve the verifier returns the true model's worst
//! value `v_j` of every constraint over the optimal box (the caller evaluates the real model at the box
//! vertices and at low-discrepancy points). With `σ_j = ±1` (upper/lower) and the original limit `L_j`:
//!
//! ```text
//!   violation_j = σ_j (v_j − L_j) / scale_j          (≤ 0: the constraint holds on the true model)
//!   max_violation = max_j violation_j
//! ```
//!
//! If `max_violation > 0`, every violated limit is tightened by the observed shortfall plus a margin,
//! `L_j^(r+1) = L_j^(r) − σ_j (σ_j (v_j − L_j) + δ·scale_j)` — when the constraint was active this is
//! `L_j − σ_j (e_j + δ·scale_j)` with `e_j = σ_j (v_j − g_j)` the surrogate's error — and the problem is
//! re-solved from the previous optimum, for at most `max_rounds` solves. The tightening is cumulative, so
//! limits only move inward and the rounds cannot cycle. A design is feasible only if a round ends
//! with `max_violation ≤ 0` on the true model.

use serde::Serialize;

use super::allocator::{allocate, allocate_from};
use super::bounds::BoundModel;
use super::error::{AllocError, BoxedError};
use super::problem::{BoundSide, Problem};
use super::result::{Allocation, Status};
use super::settings::AllocSettings;

/// Settings of [`allocate_verified`].
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerifySettings {
    /// Maximum number of solve-and-verify rounds (default 4).
    pub max_rounds: usize,
    /// Extra tightening `δ` relative to each constraint's scale (default 1e-3).
    pub margin: f64,
}

impl Default for VerifySettings {
    fn default() -> Self {
        VerifySettings {
            max_rounds: 4,
            margin: 1e-3,
        }
    }
}

/// One constraint after verification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifiedConstraint {
    /// Constraint name.
    pub name: String,
    /// Side.
    pub bound: BoundSide,
    /// The original limit.
    pub limit: f64,
    /// The (possibly tightened) limit the surrogate problem was solved with in the last round.
    pub surrogate_limit: f64,
    /// Surrogate bound at the design.
    pub surrogate_value: f64,
    /// True-model worst value at the design.
    pub true_value: f64,
    /// `σ (true − surrogate)`: > 0 when the surrogate was optimistic (metric unit).
    pub surrogate_error: f64,
    /// `σ (limit − true)`: ≥ 0 when the constraint holds (metric unit).
    pub true_margin: f64,
    /// `σ (true − limit)/scale`.
    pub normalised_violation: f64,
    /// `true_margin ≥ 0`.
    pub holds: bool,
}

/// Summary of one round.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerificationRound {
    /// 1-based round.
    pub round: usize,
    /// Status of the surrogate solve.
    pub status: Status,
    /// Its optimal cost.
    pub total_cost: Option<f64>,
    /// Limits used in this round.
    pub limits: Vec<f64>,
    /// True-model values (empty if the solve was not optimal).
    pub true_values: Vec<f64>,
    /// Max normalised violation on the true model (`null` if not verified).
    pub max_violation: Option<f64>,
}

/// The verification record (for `results.json`'s `verification`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// `true` when the final design satisfies every constraint on the true model.
    pub passed: bool,
    /// Rounds run.
    pub rounds: usize,
    /// Final `max_j σ_j (v_j − L_j)/scale_j` (≤ 0: all hold); `null` if no design was verified.
    pub max_violation: Option<f64>,
    /// Per-constraint final record (empty if no design was verified).
    pub constraints: Vec<VerifiedConstraint>,
    /// Every round.
    pub history: Vec<VerificationRound>,
    /// Why verification did not pass, if it did not.
    pub message: String,
}

/// An allocation with its true-model verification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifiedAllocation {
    /// The last round's allocation (its limits are the tightened ones).
    pub allocation: Allocation,
    /// The verification record.
    pub verification: Verification,
    /// `allocation.status == Optimal && verification.passed`.
    pub feasible: bool,
}

/// Allocates, verifies the design with `verifier(centre, half_width) -> true worst values` (one per
/// constraint, in problem order: the maximum for an upper constraint, the minimum for a lower one),
/// tightens violated limits and re-solves (see the module docs).
pub fn allocate_verified<M, V, E>(
    problem: &Problem,
    model: &M,
    mut verifier: V,
    settings: &AllocSettings,
    verify: &VerifySettings,
) -> Result<VerifiedAllocation, AllocError>
where
    M: BoundModel,
    V: FnMut(&[f64], &[f64]) -> Result<Vec<f64>, E>,
    E: Into<BoxedError>,
{
    if verify.max_rounds == 0 {
        return Err(AllocError::Settings {
            field: "max_rounds",
            value: 0.0,
            reason: "must be ≥ 1",
        });
    }
    if !(verify.margin.is_finite() && verify.margin >= 0.0) {
        return Err(AllocError::Settings {
            field: "margin",
            value: verify.margin,
            reason: "must be finite and ≥ 0",
        });
    }
    let cons = problem.constraints();
    let m = cons.len();
    let sign: Vec<f64> = cons.iter().map(|c| c.bound.sign()).collect();
    let scale: Vec<f64> = cons.iter().map(|c| c.effective_scale()).collect();
    let mut limits: Vec<f64> = cons.iter().map(|c| c.limit).collect();
    let mut history = Vec::new();
    let mut warm: Option<Vec<f64>> = None;
    let mut last: Option<Allocation> = None;
    let mut record = Vec::new();
    let mut max_violation = None;
    let mut message = String::new();
    let mut passed = false;

    for round in 1..=verify.max_rounds {
        let mut p = problem.clone();
        for (j, &l) in limits.iter().enumerate() {
            p = p.with_limit_at(j, l)?;
        }
        let a = match &warm {
            Some(hw) => allocate_from(&p, model, settings, hw)?,
            None => allocate(&p, model, settings)?,
        };
        if a.status != Status::Optimal {
            message = format!(
                "round {round}: surrogate solve ended {:?} with limits {limits:?}: {}",
                a.status, a.message
            );
            history.push(VerificationRound {
                round,
                status: a.status,
                total_cost: None,
                limits: limits.clone(),
                true_values: Vec::new(),
                max_violation: None,
            });
            last = Some(a);
            break;
        }
        let centre: Vec<f64> = a.tolerances.iter().map(|t| t.nominal).collect();
        let hw = a.half_widths();
        let v = verifier(&centre, &hw).map_err(|e| AllocError::Verifier {
            round,
            source: e.into(),
        })?;
        if v.len() != m {
            return Err(AllocError::VerifierCount {
                expected: m,
                got: v.len(),
            });
        }
        for (j, &x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(AllocError::VerifierNonFinite {
                    constraint: cons[j].name.clone(),
                    value: x,
                    round,
                });
            }
        }
        let viol: Vec<f64> = (0..m)
            .map(|j| sign[j] * (v[j] - cons[j].limit) / scale[j])
            .collect();
        let worst = viol.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let worst = if m == 0 { 0.0 } else { worst };
        record = (0..m)
            .map(|j| VerifiedConstraint {
                name: cons[j].name.clone(),
                bound: cons[j].bound,
                limit: cons[j].limit,
                surrogate_limit: limits[j],
                surrogate_value: a.constraints[j].value,
                true_value: v[j],
                surrogate_error: sign[j] * (v[j] - a.constraints[j].value),
                true_margin: sign[j] * (cons[j].limit - v[j]),
                normalised_violation: viol[j],
                holds: viol[j] <= 0.0,
            })
            .collect();
        max_violation = Some(worst);
        history.push(VerificationRound {
            round,
            status: a.status,
            total_cost: a.total_cost,
            limits: limits.clone(),
            true_values: v.clone(),
            max_violation: Some(worst),
        });
        warm = Some(hw);
        last = Some(a);
        if worst <= 0.0 {
            passed = true;
            message.clear();
            break;
        }
        message =
            format!("true-model violation {worst:.3e} (normalised) remains after {round} round(s)");
        for j in 0..m {
            if viol[j] > 0.0 {
                let shortfall = sign[j] * (v[j] - cons[j].limit);
                limits[j] -= sign[j] * (shortfall + verify.margin * scale[j]);
            }
        }
    }
    let allocation = last.expect("at least one round runs");
    let rounds = history.len();
    let feasible = passed && allocation.status == Status::Optimal;
    Ok(VerifiedAllocation {
        allocation,
        verification: Verification {
            passed,
            rounds,
            max_violation,
            constraints: record,
            history,
            message,
        },
        feasible,
    })
}
