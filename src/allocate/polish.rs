//! Newton polish of the KKT conditions at the SCP's optimum: puts the half-widths, not only the
//! cost, at the optimum.
//!
//! **Why.** The cost is flat at the optimum, `C(s) − C* = O(‖s − s*‖²)`, and the SCP's stop rule
//! and clarabel's interior-point solves are both tested on objective values (predicted reduction
//! `≤ 10⁻¹¹|φ|`, duality gap `10⁻¹⁰`): they leave the cost right to ~10⁻¹¹ but the half-widths only
//! to `O(√10⁻¹¹)` ≈ 10⁻⁶–10⁻⁵ relative (measured against the closed-form oracles).
//!
//! **What.** With the active set the SCP found — the constraints `J` with a positive multiplier and
//! `h_j ≥ −active_tol` (the *pieces* of module `kkt_pieces`), the variables `F` strictly inside their ranges (the others stay at their
//! bounds) — the KKT conditions are the square system
//!
//! ```text
//! r_F = ∂C/∂s_F + Σ_{j∈J} λ_j ∂h_j/∂s_F = 0,      h_J(s) = −η
//! ```
//!
//! (`η = 10⁻² ε_feas` = 10⁻¹⁰ of the constraint's scale: just inside the limit, so that a true model
//! equal to the bound model still holds it after rounding; it moves the half-widths by ~10⁻¹⁰
//! relative) solved by Newton steps on `[[H, A_Jᵀ], [A_J, 0]] [δs; δλ] = −[r_F; h_J + η]`,
//! `H = diag(∂²C/∂s²) + Σ_{j∈J} λ_j ∇²h_j` (the cost's exact curvature by a central difference of
//! its analytic derivative; `A_J` the bound model's gradients). The system is linear in `λ`, so
//! the multipliers are exact after every step. It stops when the step `max_i |δs_i|/s_i ≤
//! halfwidth_tol` (default 10⁻⁹). The constraints' curvature comes from, in this order:
//!
//! 1. **the SCP's quasi-Newton estimate** `B` (module `curvature`): no extra bound evaluation. The
//!    iteration then converges linearly, at a rate set by how far `B` is from the true curvature:
//!    fast for the dense BFGS estimate of a small problem, and not within [`MAX_STEPS`] for the
//!    diagonal estimate past 64 half-widths (measured on the separable 200-half-width problem of
//!    `tests/it/allocate_large.rs`: t₀ still 1.24·10⁻⁷ off);
//! 2. where that is not kept, **forward differences of the bound model's gradients**,
//!    `Σ_J λ_j (a_j(s + δ_q e_q) − a_j(s))/δ_q` for column `q`, `δ_q =` [`DIFF_STEP`]`·s_q`,
//!    symmetrised: `|F|` evaluations per step, an `O(δ)` ≈ 10⁻⁶ relative error in `H` (truncation;
//!    round-off in the analytic gradients adds `~10⁻¹⁶/δ` = 10⁻¹⁰), so Newton's iteration contracts
//!    by ~10⁻⁶ per step and two or three steps meet the step test from the SCP's 10⁻⁵. The KKT
//!    matrix is dense, `(|F| + |J|)²`, solved by LU: `O(|F|³)`, 3·10⁶ flops at |F| = 200 — small
//!    beside the `|F|` bound evaluations of each step.
//!
//! **When it is kept.** Only if it converged within [`MAX_STEPS`], the stationarity residual
//! `max_F |r_i|` is at most [`STATIONARITY`] of `max_F |∂C/∂s_i|` (the step test alone is also
//! met when `H` is far too large), every step stayed strictly inside the ranges of `F`, the result is feasible (`max h ≤ feasibility_tol`), every `λ_J ≥ 0`,
//! and the cost moved by at most [`COST_CHANGE`] relative (a polish, not a new optimum); otherwise
//! the SCP's point is reported unchanged and the message says why.
//!
//! **Kinks.** A kinked constraint whose optimum lies on its kink (module `bundle`) enters as one
//! equality per active smooth branch, each valued by probing the bound model on that branch
//! (module `kkt_pieces`), with the constraint's multiplier the sum of its branches'. Its
//! curvature is the differenced one only: the quasi-Newton `B` leaves the gradient jumps across
//! kinks out and is no branch's curvature. A constraint that showed a kink during the solve but
//! has no bundle cut in the last subproblem has its other branch found by probing along the free
//! half-widths (`Probe::other_branch` in module `kkt_pieces`); where no probe reaches one, it is
//! not polished.
//!
//! Reference: Nocedal & Wright, *Numerical Optimization*, 2nd ed. (2006), §18.1 (Newton's method on
//! the KKT system of equality-constrained problems).

use std::cell::Cell;

use nalgebra::{DMatrix, DVector};

use super::bundle::{is_kink, CutRow};
use super::curvature::{Hessian, QuasiNewton};
use super::iterate::Point;
pub(crate) use super::kkt_pieces::Eval;
use super::kkt_pieces::{active_pieces, others, with_branch, Piece, PieceValues, Probe};
use super::kkt_pieces::{CURVATURE_PROBE, PROBE_MIN};
use super::scp_context::ScpContext;

/// Most Newton steps of one polish (per curvature tried).
pub(crate) const MAX_STEPS: usize = 12;

/// The polish aims this fraction of the feasibility tolerance inside every active limit.
pub(crate) const INSIDE: f64 = 1e-2;

/// Largest relative change of the cost the polish may make.
pub(crate) const COST_CHANGE: f64 = 1e-7;

/// Largest KKT stationarity residual of a kept polish, relative to the cost gradient.
pub(crate) const STATIONARITY: f64 = 1e-6;

/// Relative forward-difference step `δ_q/s_q` of the differenced constraint curvature.
pub(crate) const DIFF_STEP: f64 = 1e-6;

/// The tolerances the polish works to.
pub(crate) struct PolishTolerances {
    pub halfwidth: f64,
    pub feasibility: f64,
    pub active: f64,
}

/// The SCP's optimum: its point, one multiplier per constraint, and the last subproblem's bundle
/// cuts with their duals (none for smooth bounds).
pub(crate) struct Optimum<'o> {
    pub point: &'o Point,
    pub duals: &'o [f64],
    pub cuts: &'o [CutRow],
    pub cut_duals: &'o [f64],
    /// Constraints that showed a kink during the solve (module `bundle`).
    pub kinked: &'o [usize],
}

/// A polished optimum: the point, one multiplier per constraint, the Newton steps taken, the
/// curvature they used and the bound evaluations made.
pub(crate) struct Polished {
    pub point: Point,
    pub duals: Vec<f64>,
    pub steps: usize,
    pub curvature: Curvature,
    /// Bound evaluations of the polish (Newton iterates, branch probes, difference points).
    pub evaluations: usize,
}

/// Where a Newton step takes the constraints' curvature `Σ_k λ_k ∇²h_k` from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Curvature {
    /// The SCP's quasi-Newton estimate `B`: no extra bound evaluation.
    QuasiNewton,
    /// Forward differences of the bound model's gradients, `|F|` evaluations per step and branch.
    Differenced,
}

impl Curvature {
    /// How a message names it.
    pub fn name(self) -> &'static str {
        match self {
            Curvature::QuasiNewton => "quasi-Newton curvature",
            Curvature::Differenced => "differenced curvature",
        }
    }
}

/// The KKT polish from the SCP's optimum (see the module docs); `Err(reason)` when it is not
/// kept.
pub(crate) fn polish(
    ctx: &ScpContext<'_>,
    eval: &Eval<'_>,
    qn: &QuasiNewton,
    opt: &Optimum<'_>,
    tol: &PolishTolerances,
) -> Result<Polished, String> {
    let start = opt.point;
    let n = start.s.len();
    let free: Vec<usize> = (0..n)
        .filter(|&i| start.s[i] > ctx.s_min[i] * (1.0 + 1e-9) && start.s[i] < 1.0 - 1e-9)
        .collect();
    let pieces = active_pieces(start, opt.duals, opt.cuts, opt.cut_duals, tol.active);
    if free.is_empty() || pieces.len() > free.len() {
        return Err("no free half-width to polish".into());
    }
    let probe = Probe {
        eval,
        s_min: &ctx.s_min,
        evaluations: Cell::new(0),
    };
    let unknown_branch =
        |j: usize| opt.kinked.contains(&j) && !opt.cuts.iter().any(|c| c.constraint == j);
    let mut pieces = pieces;
    let unknown: Vec<usize> = pieces
        .iter()
        .map(|p| p.constraint)
        .filter(|&j| unknown_branch(j))
        .collect();
    for j in unknown {
        let found = probe.other_branch(start, j, &free)?;
        pieces = with_branch(pieces, start, j, found);
    }
    if pieces.len() > free.len() {
        return Err("more active branches than free half-widths".into());
    }
    let newton = Newton {
        ctx,
        probe: &probe,
        qn,
        start,
        constraints: opt.duals.len(),
        tol,
        free: &free,
    };
    let kinked = pieces.iter().any(|p| p.anchor.is_some());
    let mut why = Vec::new();
    for curv in [Curvature::QuasiNewton, Curvature::Differenced] {
        if kinked && curv == Curvature::QuasiNewton {
            continue; // B leaves the kinks' gradient jumps out: it is no branch's curvature
        }
        match newton.run(curv, pieces.clone()) {
            Ok(p) => return Ok(p),
            Err(w) => why.push(format!("with the {}: {w}", curv.name())),
        }
    }
    Err(why.join("; "))
}

/// One polish: the problem, the SCP's optimum and its free half-widths.
struct Newton<'n> {
    ctx: &'n ScpContext<'n>,
    probe: &'n Probe<'n>,
    qn: &'n QuasiNewton,
    start: &'n Point,
    /// Number of constraints (the length of the duals).
    constraints: usize,
    tol: &'n PolishTolerances,
    free: &'n [usize],
}

impl Newton<'_> {
    /// Newton steps with the curvature `curv` until the step test holds, then [`Newton::accept`].
    fn run(&self, curv: Curvature, mut pieces: Vec<Piece>) -> Result<Polished, String> {
        let (ctx, free) = (self.ctx, self.free);
        let mut cur = self.probe.pieces(&pieces, self.start.clone(), PROBE_MIN)?;
        let mut lambda: Vec<f64> = pieces.iter().map(|p| p.dual).collect();
        for step in 1..=MAX_STEPS {
            let hess = self.hessian(curv, &pieces, &cur, &lambda)?;
            let (ds, dl) = newton_step(ctx, &cur, free, &lambda, &hess, self.inside())?;
            let mut s = cur.point.s.clone();
            let mut largest: f64 = 0.0;
            for (k, &i) in free.iter().enumerate() {
                s[i] += ds[k];
                largest = largest.max((ds[k] / cur.point.s[i]).abs());
                if s[i].is_nan() || s[i] <= ctx.s_min[i] || s[i] >= 1.0 {
                    return Err(format!("a Newton step left the range of half-width {i}"));
                }
            }
            for (l, d) in lambda.iter_mut().zip(&dl) {
                *l += d;
            }
            pieces = cur.reanchored(&pieces);
            cur = self
                .probe
                .pieces(&pieces, self.probe.point(&s)?, PROBE_MIN)?;
            if largest <= self.tol.halfwidth {
                self.stationary(&cur, &lambda)?;
                return self.accept(curv, &pieces, cur.point, &lambda, step);
            }
        }
        Err(format!("no convergence in {MAX_STEPS} Newton steps"))
    }

    /// `η = INSIDE·ε_feas`: how far inside its limit each active piece is aimed.
    fn inside(&self) -> f64 {
        INSIDE * self.tol.feasibility
    }

    /// `H = Σ_k λ_k ∇²h_k + diag(∂²C/∂s²)` over the free half-widths at `cur`.
    fn hessian(
        &self,
        curv: Curvature,
        pieces: &[Piece],
        cur: &PieceValues,
        lambda: &[f64],
    ) -> Result<DMatrix<f64>, String> {
        let mut k = match curv {
            Curvature::QuasiNewton => quasi_newton_block(self.qn, self.free),
            Curvature::Differenced => self.differenced_block(pieces, cur, lambda)?,
        };
        for (p, &i) in self.free.iter().enumerate() {
            let (cost, tm) = self.ctx.costs[i];
            let t = tm * cur.point.s[i];
            let h = 1e-4 * t;
            k[(p, p)] += tm * tm * (cost.derivative(t + h) - cost.derivative(t - h)) / (2.0 * h);
        }
        Ok(k)
    }

    /// `Σ_k λ_k ∇²h_k` over the free half-widths by forward differences of the bound model's
    /// gradients, symmetrised: about `cur` for the smooth pieces, about a curvature base on its
    /// branch for each anchored one (module `kkt_pieces`).
    fn differenced_block(
        &self,
        pieces: &[Piece],
        cur: &PieceValues,
        lambda: &[f64],
    ) -> Result<DMatrix<f64>, String> {
        let nf = self.free.len();
        let mut k = DMatrix::<f64>::zeros(nf, nf);
        let smooth: Vec<(usize, f64)> = (0..pieces.len())
            .filter(|&p| pieces[p].anchor.is_none())
            .map(|p| (pieces[p].constraint, lambda[p]))
            .collect();
        if !smooth.is_empty() {
            k += self.differences(&cur.point, &smooth, None)?;
        }
        for (p, piece) in pieces.iter().enumerate() {
            let Some(anchor) = &piece.anchor else {
                continue;
            };
            let j = piece.constraint;
            let r = CURVATURE_PROBE.max(8.0 * cur.radius[p]);
            let base = self
                .probe
                .branch(&cur.point, j, anchor, &others(pieces, p), r)?;
            k += self.differences(&base.point, &[(j, lambda[p])], Some(anchor))?;
        }
        Ok(0.5 * (&k + k.transpose()))
    }

    /// `Σ λ_j (a_j(y + δ_q e_q) − a_j(y))/δ_q` for the `(j, λ_j)` of `members` about `base`, column
    /// `q` per free half-width (`δ_q = DIFF_STEP·y_q`, backwards at the top of the range); with an
    /// `anchor`, every difference point must lie on its branch.
    fn differences(
        &self,
        base: &Point,
        members: &[(usize, f64)],
        anchor: Option<&[f64]>,
    ) -> Result<DMatrix<f64>, String> {
        let nf = self.free.len();
        let mut k = DMatrix::<f64>::zeros(nf, nf);
        for (q, &iq) in self.free.iter().enumerate() {
            let mut delta = DIFF_STEP * base.s[iq];
            if base.s[iq] + delta >= 1.0 {
                delta = -delta;
            }
            let mut s = base.s.clone();
            s[iq] += delta;
            let p = self.probe.point(&s)?;
            for &(j, _) in members {
                if anchor.is_some_and(|a| is_kink(a, &p.a[j], 0.0)) {
                    return Err(format!(
                        "a difference step crossed the kink of constraint {j}"
                    ));
                }
            }
            for (r, &ir) in self.free.iter().enumerate() {
                k[(r, q)] = members
                    .iter()
                    .map(|&(j, l)| l * (p.a[j][ir] - base.a[j][ir]))
                    .sum::<f64>()
                    / delta;
            }
        }
        Ok(k)
    }

    /// The stationarity test after the step test: `max_F |∂C/∂s_i + Σ_k λ_k ∂h_k/∂s_i|` at most
    /// [`STATIONARITY`] of `max_F |∂C/∂s_i|` (a step test alone is met by a far too large `H`).
    fn stationary(&self, cur: &PieceValues, lambda: &[f64]) -> Result<(), String> {
        let (mut worst, mut size) = (0.0f64, 0.0f64);
        for &i in self.free {
            let (cost, tm) = self.ctx.costs[i];
            let dc = tm * cost.derivative(tm * cur.point.s[i]);
            let r = dc
                + (0..lambda.len())
                    .map(|k| lambda[k] * cur.a[k][i])
                    .sum::<f64>();
            worst = worst.max(r.abs());
            size = size.max(dc.abs());
        }
        if worst > STATIONARITY * size {
            return Err(format!(
                "the KKT stationarity residual is {:.3e} of the cost gradient",
                worst / size
            ));
        }
        Ok(())
    }

    /// The converged polish if it is feasible, its multipliers are non-negative and the cost
    /// barely moved; a constraint's multiplier is the sum of its pieces'.
    fn accept(
        &self,
        curvature: Curvature,
        pieces: &[Piece],
        point: Point,
        lambda: &[f64],
        steps: usize,
    ) -> Result<Polished, String> {
        if point.max_violation() > self.tol.feasibility {
            return Err(format!(
                "the polished point violates a bound by {:.3e}",
                point.max_violation()
            ));
        }
        if lambda.iter().any(|l| l.is_nan() || *l < 0.0) {
            return Err("a multiplier changed sign".into());
        }
        let (c0, c1) = (self.ctx.cost(&self.start.s), self.ctx.cost(&point.s));
        if (c1 - c0).abs() > COST_CHANGE * c0.abs() {
            return Err(format!("the cost moved from {c0:.9e} to {c1:.9e}"));
        }
        let mut duals = vec![0.0; self.constraints];
        for (piece, &l) in pieces.iter().zip(lambda) {
            duals[piece.constraint] += l;
        }
        Ok(Polished {
            point,
            duals,
            steps,
            curvature,
            evaluations: self.probe.evaluations.get(),
        })
    }
}

/// The SCP's quasi-Newton estimate `B` over the free half-widths (zero before its first update).
fn quasi_newton_block(qn: &QuasiNewton, free: &[usize]) -> DMatrix<f64> {
    let nf = free.len();
    DMatrix::from_fn(nf, nf, |p, q| match qn.hessian() {
        Some(Hessian::Dense(b)) => b[free[p]][free[q]],
        Some(Hessian::Diagonal(b)) if p == q => b[free[p]],
        _ => 0.0,
    })
}

/// The Newton step `(δs_F, δλ)` of the KKT system of the pieces at `cur` with the Lagrangian's
/// Hessian `hess` over the free half-widths.
fn newton_step(
    ctx: &ScpContext<'_>,
    cur: &PieceValues,
    free: &[usize],
    lambda: &[f64],
    hess: &DMatrix<f64>,
    inside: f64,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (nf, na) = (free.len(), lambda.len());
    let mut k = DMatrix::<f64>::zeros(nf + na, nf + na);
    k.view_mut((0, 0), (nf, nf)).copy_from(hess);
    let mut rhs = DVector::<f64>::zeros(nf + na);
    for (p, &i) in free.iter().enumerate() {
        let (cost, tm) = ctx.costs[i];
        rhs[p] = -(tm * cost.derivative(tm * cur.point.s[i]));
        for a in 0..na {
            let aki = cur.a[a][i];
            rhs[p] -= lambda[a] * aki;
            k[(p, nf + a)] = aki;
            k[(nf + a, p)] = aki;
        }
    }
    for a in 0..na {
        rhs[nf + a] = -(cur.h[a] + inside);
    }
    let x = k
        .lu()
        .solve(&rhs)
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .ok_or_else(|| "singular KKT matrix".to_string())?;
    Ok((
        x.rows(0, nf).iter().copied().collect(),
        x.rows(nf, na).iter().copied().collect(),
    ))
}
