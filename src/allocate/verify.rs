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
//! The surrogate limit `L_j^(r)` of each round is moved by what the true model shows, in **both**
//! directions:
//!
//! - **Tightening.** If `max_violation > 0`, every violated limit is moved inward by the observed
//!   shortfall plus a margin, `L_j^(r+1) = L_j^(r) − σ_j (σ_j (v_j − L_j) + δ·scale_j)` — when the
//!   constraint was active this is `L_j − σ_j (e_j + δ·scale_j)` with `e_j = σ_j (v_j − g_j)` the
//!   surrogate's error.
//! - **Loosening.** If the round holds on the true model but an *active* constraint leaves an unused
//!   true margin `m_j = σ_j (L_j − v_j) > τ·scale_j` (the surrogate was pessimistic there), the design
//!   pays for margin it does not need: its limit is moved outward by that margin,
//!   `L_j^(r+1) = L_j^(r) + σ_j m_j`, and the problem re-solved.
//! - **Bracketing.** A surrogate limit at which the design held and one at which it failed bracket
//!   the right one; a step that would leave the bracket goes to its midpoint instead, so the rounds
//!   close in on the limit and cannot cycle.
//!
//! **Staged rounds** ([`allocate_staged`]). A verifier may answer a round in two depths: a cheap
//! [`Depth::Screen`] (e.g. the box's vertices and the surrogate's arg-extremes) that drives the
//! tightening and loosening above, and the [`Depth::Full`] sample set. A round's design is asked
//! for its full set only when the screening holds and would end the rounds (no limit moves, or the
//! last round); a screened design that held is checked on its full set after the rounds when no
//! fully checked design is cheaper. A design is reported only after its full set holds: a screening
//! that holds is never taken for a verified design. [`allocate_verified`] is the one-depth case.
//!
//! Each solve starts from the previous optimum, for at most `max_rounds` solves. The result is the
//! cheapest round that held on the true model (a later, looser round that failed is not reported); a
//! design is feasible only if some round ends with `max_violation ≤ 0`. `converged` says whether
//! every active constraint of the reported design meets its limit within `τ·scale_j`.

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
    /// Unused true margin `τ` of an active constraint, relative to its scale, above which its limit
    /// is loosened and the problem re-solved (default 1e-5; `∞` verifies one-sided, tightening only).
    pub tightness: f64,
    /// Whether designs are checked on their full sample set (default `true`). `false`: screening
    /// only, for a caller that replaces the design by a later stage's and checks in full only the
    /// design it reports; the result is then never `passed`, and [`Verification::screened`] says
    /// whether its design held at its screening.
    pub confirm: bool,
}

impl Default for VerifySettings {
    fn default() -> Self {
        VerifySettings {
            max_rounds: 4,
            margin: 1e-3,
            tightness: 1e-5,
            confirm: true,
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
    /// Whether `true_values` cover the design's full sample set (`false`: a screening, or a full
    /// set stopped at its first violation).
    pub complete: bool,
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
    /// The round whose design is reported (1-based; 0 if none held).
    pub reported_round: usize,
    /// Every active constraint of the reported design meets its limit on the true model within
    /// `tightness × scale` (no margin left unused beyond that).
    pub converged: bool,
    /// The reported design held at its screening points, and its full sample set was not
    /// evaluated (`confirm = false`): not a verified design (`passed` is `false`).
    pub screened: bool,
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
/// tightens violated limits and re-solves (see the module docs). Every call covers the design's
/// full sample set.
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
    let whole = |p: &Probe| {
        verifier(p.centre, p.half_width).map(|values| TrueWorst {
            values,
            complete: true,
        })
    };
    allocate_staged(problem, model, whole, settings, verify)
}

/// How much of a design's sample set a [`Probe`] asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depth {
    /// The screening points (cheap; they drive the limit search).
    Screen,
    /// The full sample set (a design is reported only after it holds).
    Full,
}

/// One question to a staged verifier: the design of `round` at `centre ± half_width`, to `depth`.
#[derive(Debug, Clone, Copy)]
pub struct Probe<'a> {
    /// The verification round asking (1 = the first).
    pub round: usize,
    /// The design's box centre per parameter, in each parameter's unit.
    pub centre: &'a [f64],
    /// The design's half-width per parameter, in each parameter's unit.
    pub half_width: &'a [f64],
    /// Screening points only, or the full sample set.
    pub depth: Depth,
}

/// A staged verifier's answer: the true worst value per constraint over the points evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueWorst {
    /// True worst value of each constraint's output over the points evaluated, in its unit (problem
    /// order).
    pub values: Vec<f64>,
    /// Whether the points were the design's full sample set.
    pub complete: bool,
}

/// [`allocate_verified`] with a staged verifier (module docs, *Staged rounds*).
pub fn allocate_staged<M, V, E>(
    problem: &Problem,
    model: &M,
    mut verifier: V,
    settings: &AllocSettings,
    verify: &VerifySettings,
) -> Result<VerifiedAllocation, AllocError>
where
    M: BoundModel,
    V: FnMut(&Probe) -> Result<TrueWorst, E>,
    E: Into<BoxedError>,
{
    verify.check()?;
    let mut search = LimitSearch::new(problem);
    let mut rounds = Rounds::default();
    for round in 1..=verify.max_rounds {
        let p = search.problem()?;
        let a = match &rounds.warm {
            Some(hw) => allocate_from(&p, model, settings, hw)?,
            None => allocate(&p, model, settings)?,
        };
        if a.status != Status::Optimal {
            rounds.unsolved(round, a, &search.limits);
            break;
        }
        let mut w = true_values(&mut verifier, problem, &a, round, Depth::Screen)?;
        if verify.confirm
            && !w.complete
            && search.ends_rounds(&a, &w.values, verify, round == verify.max_rounds)
        {
            w = true_values(&mut verifier, problem, &a, round, Depth::Full)?;
        }
        match rounds.verified(round, a, w, &mut search, verify) {
            Some(next) => search.limits = next,
            None => break,
        }
    }
    rounds.confirm_screened(&mut verifier, problem, &search, verify)?;
    let screened = rounds.cheapest_screened();
    let last = (
        rounds.last.expect("at least one round runs"),
        rounds.last_record,
        rounds.last_violation,
    );
    Ok(report(
        rounds.best,
        screened,
        last,
        rounds.history,
        rounds.message,
        verify,
    ))
}

/// What the rounds have found so far.
#[derive(Default)]
struct Rounds {
    history: Vec<VerificationRound>,
    /// Half-widths of the last verified design, the next round's start.
    warm: Option<Vec<f64>>,
    /// The last round's allocation, record and violation (if it was verified).
    last: Option<Allocation>,
    last_record: Vec<VerifiedConstraint>,
    last_violation: Option<f64>,
    /// The cheapest round that held on the true model over its full sample set.
    best: Option<Held>,
    /// Rounds whose screening held but whose full set was not evaluated.
    screened: Vec<Held>,
    message: String,
}

impl Rounds {
    /// Records a round whose surrogate solve was not optimal (the rounds end there).
    fn unsolved(&mut self, round: usize, a: Allocation, limits: &[f64]) {
        self.message = format!(
            "round {round}: surrogate solve ended {:?} with limits {:?}: {}",
            a.status, limits, a.message
        );
        self.history.push(VerificationRound {
            round,
            status: a.status,
            total_cost: None,
            limits: limits.to_vec(),
            true_values: Vec::new(),
            max_violation: None,
            complete: false,
        });
        self.last = Some(a);
    }

    /// Records a round whose design `a` has the true worst values `v`, and returns the next
    /// round's limits, or `None` when the rounds end (converged, or the limits did not move).
    fn verified(
        &mut self,
        round: usize,
        a: Allocation,
        w: TrueWorst,
        search: &mut LimitSearch<'_>,
        verify: &VerifySettings,
    ) -> Option<Vec<f64>> {
        let (v, complete) = (w.values, w.complete);
        let hw = a.half_widths();
        let viol = search.violations(&v);
        let worst = max_violation(&viol);
        let record = search.record(&a, &v, &viol);
        self.history.push(VerificationRound {
            round,
            status: a.status,
            total_cost: a.total_cost,
            limits: search.limits.clone(),
            true_values: v.clone(),
            max_violation: Some(worst),
            complete,
        });
        self.warm = Some(hw);
        let next = search.next_limits(&a, &v, &viol, worst, verify);
        let moved = next != search.limits;
        let converged = worst <= 0.0 && !moved;
        let held = Held {
            round,
            allocation: a.clone(),
            record: record.clone(),
            max_violation: worst,
            converged,
        };
        if worst <= 0.0 && !complete {
            self.screened.push(held);
        } else if worst <= 0.0 && self.best.as_ref().is_none_or(|b| held.cheaper_than(b)) {
            self.best = Some(held);
        }
        self.last_record = record;
        self.last_violation = Some(worst);
        self.last = Some(a);
        if worst > 0.0 {
            self.message = format!(
                "true-model violation {worst:.3e} (normalised) remains after {round} round(s)"
            );
        }
        (!converged && moved).then_some(next)
    }
}

impl Rounds {
    /// After the rounds: the cheapest screened design that held and is cheaper than every fully
    /// checked one is checked on its full sample set, cheapest first, until one holds.
    fn confirm_screened<V, E>(
        &mut self,
        verifier: &mut V,
        problem: &Problem,
        search: &LimitSearch<'_>,
        verify: &VerifySettings,
    ) -> Result<(), AllocError>
    where
        V: FnMut(&Probe) -> Result<TrueWorst, E>,
        E: Into<BoxedError>,
    {
        if !verify.confirm {
            return Ok(());
        }
        let mut screened = std::mem::take(&mut self.screened);
        screened.sort_by(|a, b| {
            a.allocation
                .total_cost
                .partial_cmp(&b.allocation.total_cost)
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        for h in screened {
            if self.best.as_ref().is_some_and(|b| !h.cheaper_than(b)) {
                break;
            }
            let w = true_values(verifier, problem, &h.allocation, h.round, Depth::Full)?;
            let viol = search.violations(&w.values);
            let worst = max_violation(&viol);
            if let Some(r) = self.history.iter_mut().find(|r| r.round == h.round) {
                (r.true_values, r.max_violation, r.complete) =
                    (w.values.clone(), Some(worst), w.complete);
            }
            if worst <= 0.0 && w.complete {
                let tight = h
                    .allocation
                    .constraints
                    .iter()
                    .zip(&viol)
                    .all(|(c, &x)| !c.active || -x <= verify.tightness);
                self.best = Some(Held {
                    record: search.record(&h.allocation, &w.values, &viol),
                    max_violation: worst,
                    converged: tight,
                    ..h
                });
                break;
            }
        }
        Ok(())
    }
}

/// `max_j violation_j` (0 without constraints).
fn max_violation(viol: &[f64]) -> f64 {
    if viol.is_empty() {
        0.0
    } else {
        viol.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

impl Rounds {
    /// The cheapest round whose screening held (without `confirm`, the design to hand on).
    fn cheapest_screened(&mut self) -> Option<Held> {
        let mut screened = std::mem::take(&mut self.screened);
        screened.sort_by(|a, b| {
            a.allocation
                .total_cost
                .partial_cmp(&b.allocation.total_cost)
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        screened.into_iter().next()
    }
}

impl Held {
    fn cheaper_than(&self, other: &Held) -> bool {
        self.allocation.total_cost < other.allocation.total_cost
    }
}

impl VerifySettings {
    /// Checks every field.
    fn check(&self) -> Result<(), AllocError> {
        if self.max_rounds == 0 {
            return Err(AllocError::Settings {
                field: "max_rounds",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(AllocError::Settings {
                field: "margin",
                value: self.margin,
                reason: "must be finite and ≥ 0",
            });
        }
        if self.tightness.is_nan() || self.tightness <= 0.0 {
            return Err(AllocError::Settings {
                field: "tightness",
                value: self.tightness,
                reason: "must be > 0 (∞ for one-sided verification)",
            });
        }
        Ok(())
    }
}

/// The verifier's true worst values of the design `a`, checked: one per constraint, finite.
fn true_values<V, E>(
    verifier: &mut V,
    problem: &Problem,
    a: &Allocation,
    round: usize,
    depth: Depth,
) -> Result<TrueWorst, AllocError>
where
    V: FnMut(&Probe) -> Result<TrueWorst, E>,
    E: Into<BoxedError>,
{
    let cons = problem.constraints();
    let centre: Vec<f64> = a.tolerances.iter().map(|t| t.nominal).collect();
    let half_width = a.half_widths();
    let probe = Probe {
        round,
        centre: &centre,
        half_width: &half_width,
        depth,
    };
    let w = verifier(&probe).map_err(|e| AllocError::Verifier {
        round,
        source: e.into(),
    })?;
    let v = &w.values;
    if v.len() != cons.len() {
        return Err(AllocError::VerifierCount {
            expected: cons.len(),
            got: v.len(),
        });
    }
    if let Some((j, &x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(AllocError::VerifierNonFinite {
            constraint: cons[j].name.clone(),
            value: x,
            round,
        });
    }
    Ok(w)
}

/// The surrogate limits of the rounds and, per constraint, the surrogate limits at which the
/// design last held / failed on the true model (with the true worst value there).
#[derive(Clone)]
struct LimitSearch<'p> {
    problem: &'p Problem,
    sign: Vec<f64>,
    scale: Vec<f64>,
    limits: Vec<f64>,
    held_at: Vec<Option<(f64, f64)>>,
    failed_at: Vec<Option<(f64, f64)>>,
}

impl<'p> LimitSearch<'p> {
    fn new(problem: &'p Problem) -> Self {
        let cons = problem.constraints();
        let m = cons.len();
        LimitSearch {
            problem,
            sign: cons.iter().map(|c| c.bound.sign()).collect(),
            scale: cons.iter().map(|c| c.effective_scale()).collect(),
            limits: cons.iter().map(|c| c.limit).collect(),
            held_at: vec![None; m],
            failed_at: vec![None; m],
        }
    }

    /// Whether a round whose screening gave `v` would end the rounds: it holds, and no limit would
    /// move or it is the `last` round (then its full sample set is wanted).
    fn ends_rounds(&self, a: &Allocation, v: &[f64], verify: &VerifySettings, last: bool) -> bool {
        let viol = self.violations(v);
        let worst = max_violation(&viol);
        if worst > 0.0 {
            return false;
        }
        last || self.clone().next_limits(a, v, &viol, worst, verify) == self.limits
    }

    /// The problem with the current surrogate limits.
    fn problem(&self) -> Result<Problem, AllocError> {
        let mut p = self.problem.clone();
        for (j, &l) in self.limits.iter().enumerate() {
            p = p.with_limit_at(j, l)?;
        }
        Ok(p)
    }

    /// Normalised true-model violations `σ_j (v_j − L_j)/scale_j` of the true limits.
    fn violations(&self, v: &[f64]) -> Vec<f64> {
        let cons = self.problem.constraints();
        (0..cons.len())
            .map(|j| self.sign[j] * (v[j] - cons[j].limit) / self.scale[j])
            .collect()
    }

    /// The per-constraint record of a verified round.
    fn record(&self, a: &Allocation, v: &[f64], viol: &[f64]) -> Vec<VerifiedConstraint> {
        let (cons, sign) = (self.problem.constraints(), &self.sign);
        (0..cons.len())
            .map(|j| VerifiedConstraint {
                name: cons[j].name.clone(),
                bound: cons[j].bound,
                limit: cons[j].limit,
                surrogate_limit: self.limits[j],
                surrogate_value: a.constraints[j].value,
                true_value: v[j],
                surrogate_error: sign[j] * (v[j] - a.constraints[j].value),
                true_margin: sign[j] * (cons[j].limit - v[j]),
                normalised_violation: viol[j],
                holds: viol[j] <= 0.0,
            })
            .collect()
    }

    /// The next limit of each constraint: the observed correction, kept inside its bracket once
    /// the design has both held and failed.
    fn next_limits(
        &mut self,
        a: &Allocation,
        v: &[f64],
        viol: &[f64],
        worst: f64,
        verify: &VerifySettings,
    ) -> Vec<f64> {
        let (cons, sign, scale) = (self.problem.constraints(), &self.sign, &self.scale);
        let limits = &self.limits;
        let mut next = limits.clone();
        for j in 0..cons.len() {
            let unused = -viol[j];
            let step = if viol[j] > 0.0 {
                self.failed_at[j] = Some((limits[j], v[j]));
                let shortfall = sign[j] * (v[j] - cons[j].limit);
                -sign[j] * (shortfall + verify.margin * scale[j])
            } else if worst <= 0.0 && a.constraints[j].active && unused > verify.tightness {
                self.held_at[j] = Some((limits[j], v[j]));
                // Aim at half the tolerance inside the limit.
                sign[j] * (unused - 0.5 * verify.tightness) * scale[j]
            } else {
                continue;
            };
            next[j] = match (self.held_at[j], self.failed_at[j]) {
                (Some(h), Some(f)) => {
                    let target = cons[j].limit - sign[j] * 0.5 * verify.tightness * scale[j];
                    bracketed(h, f, target)
                }
                _ => limits[j] + step,
            };
        }
        next
    }
}

/// The verified allocation: the cheapest round that held on the true model, or else the last
/// round's (`last`: its allocation, record and violation if it was verified).
fn report(
    best: Option<Held>,
    screened: Option<Held>,
    last: (Allocation, Vec<VerifiedConstraint>, Option<f64>),
    history: Vec<VerificationRound>,
    mut message: String,
    verify: &VerifySettings,
) -> VerifiedAllocation {
    let rounds = history.len();
    if let (None, Some(s)) = (&best, screened) {
        return screened_report(s, history);
    }
    let (allocation, record, max_violation, reported_round, converged, passed) = match best {
        Some(b) => {
            message = if b.converged {
                String::new()
            } else {
                format!(
                    "the design of round {} holds on the true model, but an active limit keeps an unused true margin above {:e} of its scale after {rounds} round(s)",
                    b.round, verify.tightness
                )
            };
            (
                b.allocation,
                b.record,
                Some(b.max_violation),
                b.round,
                b.converged,
                true,
            )
        }
        None => (last.0, last.1, last.2, 0, false, false),
    };
    let feasible = passed && allocation.status == Status::Optimal;
    VerifiedAllocation {
        allocation,
        verification: Verification {
            passed,
            rounds,
            max_violation,
            constraints: record,
            history,
            message,
            reported_round,
            converged,
            screened: false,
        },
        feasible,
    }
}

/// The report when no round held on its full sample set but round `s.round` held at its
/// screening points: not feasible, not passed, flagged as screened.
fn screened_report(s: Held, history: Vec<VerificationRound>) -> VerifiedAllocation {
    let rounds = history.len();
    VerifiedAllocation {
        feasible: false,
        verification: Verification {
            passed: false,
            rounds,
            max_violation: Some(s.max_violation),
            constraints: s.record,
            history,
            message: format!("the design of round {} held at its screening points; its full sample set was not evaluated", s.round),
            reported_round: s.round,
            converged: s.converged,
            screened: true,
        },
        allocation: s.allocation,
    }
}

/// The surrogate limit between `held` and `failed` (each a surrogate limit and the true worst value
/// it gave) at which the true value is predicted to be `target`: the secant through the two points
/// (regula falsi), or the midpoint when the secant leaves the bracket or is undefined.
fn bracketed(held: (f64, f64), failed: (f64, f64), target: f64) -> f64 {
    let (lo, hi) = (held.0.min(failed.0), held.0.max(failed.0));
    let slope = (failed.1 - held.1) / (failed.0 - held.0);
    let secant = held.0 + (target - held.1) / slope;
    if secant.is_finite() && secant > lo && secant < hi {
        secant
    } else {
        0.5 * (held.0 + failed.0)
    }
}

/// A round whose design held on the true model.
struct Held {
    round: usize,
    allocation: Allocation,
    record: Vec<VerifiedConstraint>,
    max_violation: f64,
    converged: bool,
}
