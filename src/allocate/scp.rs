//! Sequential convex programming over the continuous half-widths (catalogue grades held fixed).
//!
//! Variables: `s_i = t_i / t_max,i ∈ [s_min,i, 1]`. Constraints: `h_j(s) = σ_j (g_j(x̄, t(s)) − L_j)/scale_j
//! ≤ 0`, with gradients `a_j = ∇_s h_j` from the bound model. Iteration `k` (a trust-region Sℓ₁QP with an
//! exact convex objective; Fletcher, *Practical Methods of Optimization*, 2nd ed. 1987, ch. 14;
//! Nocedal & Wright, *Numerical Optimization*, 2nd ed. 2006, §18.5):
//!
//! 1. **Subproblem** (module `subproblem`) at `sᵏ` in the multiplicative trust region
//!    `|ln(s_i/sᵏ_i)| ≤ Δ`: exact costs (cones), linearised bounds with elastic slacks priced `ρ_sub`, and
//!    `½ dᵀB d` with `B` a damped-BFGS estimate of `Σ λ_j ∇²h_j` (Powell's damping keeps it positive
//!    definite). If the solution needs slack, phase 1 (`min Σ ξ`) finds the least linearised violation
//!    `ξ*` reachable, and phase 2 (`min cost s.t. ξ ≤ ξ*`) the cheapest step achieving it; clarabel then
//!    never sees a huge penalty coefficient (`ρ_sub ≤ penalty_cap·C̃(sᵏ)`, with `C̃` the part of the
//!    cost that depends on `t`: fixed costs move no multiplier, and the subproblem's objective is
//!    normalised by `C̃`).
//! 2. **Merit** `φ(s) = C(s) + ρ Σ max(0, h_j(s))` with `ρ ≥ 2 max λ` (exact penalty), raised when needed
//!    so that the predicted reduction `pred = φ(sᵏ) − [C(s⁺) + ½dᵀBd + ρ Σ max(0, h_j + a_j·d)]` is at
//!    least half the feasibility progress times `ρ` (steering; Byrd, Nocedal & Waltz, *Math. Program.*
//!    2008; only from an infeasible iterate, never on round-off). `ρ` starts at `penalty·C̃(s⁰)` and
//!    only decreases at a feasible iterate (where `φ = C` whatever `ρ` is), when it exceeds both
//!    `10·penalty·C̃(sᵏ)` and `20 max λ` (last duals): it is then re-referenced to the larger of
//!    `penalty·C̃(sᵏ)` and `2 max λ`, at most 8 times per solve. Without this, a start far more
//!    expensive than the optimum (the tightest design) leaves `ρ ≫ λ`, and the `ρ·O(d²)` curvature
//!    violation of trial points on a curved active bound rejects every step longer than `O(λ/ρ)`.
//! 3. **Acceptance**: `ared/pred ≥ 0.1` accepts; `≥ 0.75` at the region's edge doubles `Δ`; `< 0.25`
//!    halves it. Before rejecting, one second-order correction re-solves with the linearisation shifted
//!    by the observed curvature error `h(s⁺) − [h(sᵏ) + a·d]` (avoids the Maratos effect on curved
//!    bounds). A rejected step sets `Δ ← ¼ min(Δ, step)`; a failed clarabel solve is treated as a
//!    rejected step a few times before it becomes a numerical failure.
//! 4. **Stop** (optimal) when `sᵏ` is feasible (`max h ≤ ε_feas`), the region does not bind, and
//!    `pred ≤ ε_opt·|φ|` or the step is below `ε_step`. The subproblem's solution is then `sᵏ`
//!    itself and its duals are the KKT multipliers, which give the shadow prices.
//!
//! Infeasibility: the global test — some constraint violated with every tolerance at `t_min` — is made
//! first, with one bound evaluation. If the iteration later stalls at an infeasible point where no step
//! can reduce the linearised violation, the status is `infeasible` as well (local: the model is then not
//! monotone in `t`).

use super::bounds::{BoundModel, Evaluator};
use super::cost::CostModel;
use super::error::AllocError;
use super::problem::{ParameterKind, Problem};
use super::result::{IterationRecord, Status};
use super::settings::AllocSettings;
use super::subproblem::{self, ClarabelTolerances, Mode, SubproblemData};

/// Problem-level data of the continuous part.
pub(crate) struct ScpContext<'a> {
    pub problem: &'a Problem,
    /// Indices (in the problem) of the continuous parameters.
    pub cont: Vec<usize>,
    /// `(cost, t_max)` per continuous parameter.
    pub costs: Vec<(&'a CostModel, f64)>,
    /// `t_min/t_max` per continuous parameter.
    pub s_min: Vec<f64>,
    /// `t_max` per continuous parameter.
    pub t_max: Vec<f64>,
    /// `σ_j` per constraint.
    pub sign: Vec<f64>,
    /// `scale_j` per constraint.
    pub scale: Vec<f64>,
}

impl<'a> ScpContext<'a> {
    pub fn new(problem: &'a Problem) -> Self {
        let cont = problem.continuous_indices();
        let mut costs = Vec::new();
        let mut s_min = Vec::new();
        let mut t_max = Vec::new();
        for &i in &cont {
            if let ParameterKind::Continuous {
                t_min,
                t_max: tm,
                ref cost,
            } = problem.parameters()[i].kind
            {
                costs.push((cost, tm));
                s_min.push(t_min / tm);
                t_max.push(tm);
            }
        }
        let sign = problem
            .constraints()
            .iter()
            .map(|c| c.bound.sign())
            .collect();
        let scale = problem
            .constraints()
            .iter()
            .map(|c| c.effective_scale())
            .collect();
        ScpContext {
            problem,
            cont,
            costs,
            s_min,
            t_max,
            sign,
            scale,
        }
    }

    /// Continuous cost `Σ C_i(t_max,i s_i)`.
    pub fn cost(&self, s: &[f64]) -> f64 {
        self.costs
            .iter()
            .zip(s)
            .map(|((c, tm), &si)| c.value(tm * si))
            .sum()
    }

    /// The part of the continuous cost that depends on the half-widths, `Σ C_i − fixed_i` (what the
    /// subproblem's objective is normalised by).
    pub fn variable_cost(&self, s: &[f64]) -> f64 {
        self.costs
            .iter()
            .zip(s)
            .map(|((c, tm), &si)| c.value(tm * si) - c.fixed_part())
            .sum()
    }

    /// Normalised value of constraint `j` for the bound `g`.
    pub fn normalised(&self, j: usize, g: f64) -> f64 {
        self.problem.constraints()[j].normalised(g)
    }
}

/// The point of a bound evaluation.
#[derive(Debug, Clone)]
pub(crate) struct Point {
    pub s: Vec<f64>,
    /// Raw bounds `g_j`.
    pub g: Vec<f64>,
    /// Normalised `h_j`.
    pub h: Vec<f64>,
    /// `a[j][c] = ∂h_j/∂s_c`.
    pub a: Vec<Vec<f64>>,
}

impl Point {
    pub fn max_violation(&self) -> f64 {
        self.h.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Result of one continuous solve.
#[derive(Debug, Clone)]
pub(crate) struct ScpOutcome {
    pub status: Status,
    pub message: String,
    /// Constraint indices named as binding (infeasible status), most violated first.
    pub binding: Vec<usize>,
    /// The reported point.
    pub point: Point,
    /// Duals of the final subproblem's linearised rows (optimal status with a continuous part).
    pub duals: Option<Vec<f64>>,
    pub iterations: usize,
    pub clarabel_time_s: f64,
    pub clarabel_solves: usize,
    pub clarabel_iterations: u64,
    pub trace: Vec<IterationRecord>,
}

/// Evaluates the bounds at scaled half-widths `s` (continuous) with the fixed `centre` and
/// `half_width` entries of catalogue parameters taken from `base_hw`.
pub(crate) fn evaluate<M: BoundModel>(
    ctx: &ScpContext<'_>,
    ev: &Evaluator<'_, M>,
    centre: &[f64],
    base_hw: &[f64],
    s: &[f64],
) -> Result<Point, AllocError> {
    let n_par = centre.len();
    let m = ctx.sign.len();
    let mut hw = base_hw.to_vec();
    for (c, &i) in ctx.cont.iter().enumerate() {
        hw[i] = ctx.t_max[c] * s[c];
    }
    let mut g = vec![0.0; m];
    let mut grad = vec![vec![0.0; n_par]; m];
    ev.eval(centre, &hw, &mut g, &mut grad)?;
    let h = (0..m).map(|j| ctx.normalised(j, g[j])).collect();
    let a = (0..m)
        .map(|j| {
            ctx.cont
                .iter()
                .enumerate()
                .map(|(c, &i)| ctx.sign[j] * ctx.t_max[c] * grad[j][i] / ctx.scale[j])
                .collect()
        })
        .collect();
    Ok(Point {
        s: s.to_vec(),
        g,
        h,
        a,
    })
}

/// Constraint indices with `h_j > tol`, most violated first.
pub(crate) fn violated(h: &[f64], tol: f64) -> Vec<usize> {
    let mut v: Vec<usize> = (0..h.len()).filter(|&j| h[j] > tol).collect();
    v.sort_by(|&a, &b| h[b].total_cmp(&h[a]).then(a.cmp(&b)));
    v
}

fn merit(ctx: &ScpContext<'_>, s: &[f64], h: &[f64], rho: f64) -> f64 {
    ctx.cost(s) + rho * h.iter().map(|&x| x.max(0.0)).sum::<f64>()
}

/// Runs the SCP from `start` (scaled, clamped to the box) with catalogue grades fixed in
/// `centre`/`base_hw`. `tightest` is the already evaluated point at `s = s_min` if available.
pub(crate) fn run<M: BoundModel>(
    ctx: &ScpContext<'_>,
    ev: &Evaluator<'_, M>,
    centre: &[f64],
    base_hw: &[f64],
    start: &[f64],
    settings: &AllocSettings,
) -> Result<ScpOutcome, AllocError> {
    let n = ctx.cont.len();
    let mut out = ScpOutcome {
        status: Status::NumericalFailure,
        message: String::new(),
        binding: Vec::new(),
        point: Point {
            s: Vec::new(),
            g: Vec::new(),
            h: Vec::new(),
            a: Vec::new(),
        },
        duals: None,
        iterations: 0,
        clarabel_time_s: 0.0,
        clarabel_solves: 0,
        clarabel_iterations: 0,
        trace: Vec::new(),
    };
    let cons = ctx.problem.constraints();
    let feas = settings.feasibility_tol;

    // 1. global infeasibility test at the tightest tolerances
    let tight = evaluate(ctx, ev, centre, base_hw, &ctx.s_min)?;
    let bad = violated(&tight.h, feas);
    if !bad.is_empty() {
        out.status = Status::Infeasible;
        out.message = format!(
            "violated even with every tolerance at t_min: {}",
            bad.iter()
                .map(|&j| format!(
                    "'{}' bound {:.6e} vs limit {:.6e} ({})",
                    cons[j].name,
                    tight.g[j],
                    cons[j].limit,
                    if ctx.sign[j] > 0.0 { "≤" } else { "≥" }
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
        out.binding = bad;
        out.point = tight;
        return Ok(out);
    }
    if n == 0 {
        out.status = Status::Optimal;
        out.message = "no continuous parameters; grades feasible".into();
        out.point = tight;
        return Ok(out);
    }

    // 2. start point
    let s0: Vec<f64> = (0..n).map(|c| start[c].clamp(ctx.s_min[c], 1.0)).collect();
    let mut cur = if s0 == ctx.s_min {
        tight
    } else {
        evaluate(ctx, ev, centre, base_hw, &s0)?
    };
    // Cost reference for the penalty (unit-free: relative to the cost itself). Only the part that
    // depends on t: a fixed cost (the `a` of a + b/t, an exponential's offset) moves no multiplier,
    // and counted here it would price the slacks far above the multipliers, which both stalls the
    // merit (see the penalty re-referencing below) and makes the subproblem, normalised by the
    // variable part, badly scaled (slack price ≫ 1: clarabel then often stops `AlmostSolved`, and the
    // looser retry's duals are the shadow prices).
    let cost_ref = |s: &[f64]| {
        let c = ctx.variable_cost(s);
        if c > 0.0 && c.is_finite() {
            c
        } else {
            1.0
        }
    };
    let mut rho = settings.penalty * cost_ref(&cur.s);
    // largest dual of the last solved subproblem (the multiplier estimate behind ρ ≥ 2 max λ)
    let mut z_last = 0.0f64;
    let mut penalty_resets = 0usize;
    let mut delta = settings.trust_radius_initial;
    let mut hess: Option<Vec<Vec<f64>>> = None;
    let mut sub_failures = 0usize;
    let tol = ClarabelTolerances {
        gap: settings.clarabel_tol,
        feas: settings.clarabel_tol,
        max_iter: settings.clarabel_max_iter,
    };

    for iter in 1..=settings.max_iterations {
        out.iterations = iter;
        // Penalty re-referencing. The initial ρ is relative to the cost at the start, which from the
        // tightest start (or any expensive feasible one) can exceed the optimal cost by orders of
        // magnitude; a ρ far above what exactness needs turns the O(d²) curvature violation of every
        // trial point on a curved active bound into a merit increase larger than the O(d) predicted
        // cost decrease, so steps are rejected, the region shrinks and the iterate creeps along the
        // bound until the iteration limit. At a feasible iterate φ = C whatever ρ is, so ρ may be
        // lowered there without changing the merit of the iterate: back to the same rule relative to
        // the current cost, but never below twice the last multiplier estimate; only when ρ is over
        // 10× that target, and at most a few times per solve, so ρ is eventually non-decreasing.
        if cur.max_violation() <= feas && penalty_resets < MAX_PENALTY_RESETS {
            let target = (settings.penalty * cost_ref(&cur.s)).max(2.0 * z_last);
            if rho > PENALTY_RESET_FACTOR * target {
                rho = target;
                penalty_resets += 1;
            }
        }
        // multiplicative trust region: |ln(s/sᵏ)| ≤ Δ
        let lo: Vec<f64> = (0..n)
            .map(|c| (cur.s[c] * (-delta).exp()).max(ctx.s_min[c]))
            .collect();
        let hi: Vec<f64> = (0..n).map(|c| (cur.s[c] * delta.exp()).min(1.0)).collect();
        let data = SubproblemData {
            costs: &ctx.costs,
            lo: &lo,
            hi: &hi,
            s0: &cur.s,
            h: &cur.h,
            a: &cur.a,
            // the subproblem's own penalty is capped for conditioning: if the multipliers exceed it the
            // slack is used and phases 1–2 below take over
            mode: Mode::Elastic(rho.min(settings.penalty_cap * cost_ref(&cur.s))),
            hess: hess.as_deref(),
        };
        let solve = |data: &SubproblemData<'_>, out: &mut ScpOutcome| {
            let sub = subproblem::solve(data, tol);
            out.clarabel_time_s += sub.time_s;
            out.clarabel_solves += sub.solves;
            out.clarabel_iterations += u64::from(sub.iterations);
            sub.result
        };
        let fail = |status, phase: &str, out: &mut ScpOutcome| {
            out.status = Status::NumericalFailure;
            out.message = format!(
                "clarabel returned {status} for the {phase} subproblem in SCP iteration {iter} \
                 (after a retry at looser tolerances, and {sub_failures} retries in smaller trust \
                 regions)"
            );
        };
        let lin = |s_new: &[f64]| -> Vec<f64> {
            (0..cur.h.len())
                .map(|j| {
                    cur.h[j]
                        + (0..n)
                            .map(|c| cur.a[j][c] * (s_new[c] - cur.s[c]))
                            .sum::<f64>()
                })
                .collect()
        };
        let violation = |h: &[f64]| h.iter().map(|&x| x.max(0.0)).sum::<f64>();
        let mut sol = match solve(&data, &mut out) {
            Ok(sol) => sol,
            Err(status) => {
                if sub_failures < settings.subproblem_retries {
                    // a failed subproblem counts as a rejected step: retry in a smaller region
                    sub_failures += 1;
                    delta *= 0.25;
                    continue;
                }
                fail(status, "penalty", &mut out);
                out.point = cur;
                return Ok(out);
            }
        };
        let mut slack_used = violation(&lin(&sol.s)) > feas;
        let mut capped = false;
        if slack_used {
            // phase 1: the least linearised violation reachable in the trust region
            let fdata = SubproblemData {
                mode: Mode::Feasibility,
                ..data
            };
            let best = match solve(&fdata, &mut out) {
                Ok(f) => f,
                Err(status) => {
                    if sub_failures < settings.subproblem_retries {
                        // a failed subproblem counts as a rejected step: retry in a smaller region
                        sub_failures += 1;
                        delta *= 0.25;
                        continue;
                    }
                    fail(status, "feasibility", &mut out);
                    out.point = cur;
                    return Ok(out);
                }
            };
            let v_best = violation(&lin(&best.s));
            if violation(&lin(&sol.s)) > v_best + feas {
                // phase 2: cheapest step with that feasibility progress
                let caps: Vec<f64> = lin(&best.s)
                    .iter()
                    .map(|&x| x.max(0.0) + 0.01 * feas)
                    .collect();
                let cdata = SubproblemData {
                    mode: Mode::Capped(&caps),
                    ..data
                };
                capped = true;
                sol = match solve(&cdata, &mut out) {
                    Ok(s2) => s2,
                    Err(status) => {
                        if sub_failures < settings.subproblem_retries {
                            // a failed subproblem counts as a rejected step: retry in a smaller region
                            sub_failures += 1;
                            delta *= 0.25;
                            continue;
                        }
                        fail(status, "capped", &mut out);
                        out.point = cur;
                        return Ok(out);
                    }
                };
            }
            slack_used = violation(&lin(&sol.s)) > feas;
        }
        let sp = &sol.s;
        let d: Vec<f64> = (0..n).map(|c| sp[c] - cur.s[c]).collect();
        let log_step = |from: &[f64], to: &[f64]| {
            (0..n)
                .map(|c| (to[c] / from[c]).ln().abs())
                .fold(0.0f64, f64::max)
        };
        let step = log_step(&cur.s, sp);
        let tr_binds = (0..n).any(|c| {
            let r = (sp[c] / cur.s[c]).ln();
            (r >= 0.999 * delta && hi[c] < 1.0) || (-r >= 0.999 * delta && lo[c] > ctx.s_min[c])
        });
        let lin_h = lin(sp);
        let quad = hess.as_ref().map_or(0.0, |b| 0.5 * quad_form(b, &d));
        // Merit penalty: keep ρ ≥ 2 max λ (exactness of the ℓ₁ merit). A phase-2 step may still predict
        // no merit decrease at that ρ while it buys feasibility; then steer ρ up just enough that half
        // the feasibility progress pays for the cost rise (Byrd, Nocedal & Waltz 2008).
        let zmax = sol.duals.iter().copied().fold(0.0, f64::max);
        z_last = zmax;
        rho = rho.max(2.0 * zmax);
        // Only from an infeasible iterate: at a feasible one (max h ≤ ε_feas) the "progress" is
        // round-off (violations of 1e-13 were seen), and dividing a cost rise by it would raise ρ by
        // orders of magnitude for nothing.
        let progress = violation(&cur.h) - violation(&lin_h);
        let cost_rise = ctx.cost(sp) + quad - ctx.cost(&cur.s);
        if cost_rise >= 0.5 * rho * progress && progress > 0.0 && cur.max_violation() > feas {
            rho = 2.0 * cost_rise / progress;
        }
        let phi = merit(ctx, &cur.s, &cur.h, rho);
        let model_val = merit(ctx, sp, &lin_h, rho) + quad;
        let pred = phi - model_val;
        let feasible = cur.max_violation() <= feas;
        let tiny = settings.optimality_tol * phi.abs();
        let small = pred <= tiny || step <= settings.step_tol;
        if small && !tr_binds {
            if feasible {
                out.status = Status::Optimal;
                out.message = format!("converged in {iter} SCP iterations");
                out.duals = Some(sol.duals);
                out.point = cur;
                return Ok(out);
            }
            if slack_used {
                let bad = violated(&cur.h, feas);
                out.status = Status::Infeasible;
                out.message = format!(
                    "SCP stalled at a point where no step reduces the linearised violation (local \
                     infeasibility; the tightest design is feasible, so the bound model is not \
                     monotone in t): {}",
                    bad.iter()
                        .map(|&j| format!(
                            "'{}' normalised violation {:.3e}",
                            cons[j].name, cur.h[j]
                        ))
                        .collect::<Vec<_>>()
                        .join("; ")
                );
                out.binding = bad;
                out.point = cur;
                return Ok(out);
            }
        }
        let ratio_of = |phi_trial: f64| {
            if pred > tiny {
                (phi - phi_trial) / pred
            } else if phi_trial <= phi + tiny {
                // tiny predicted change: accept unless the merit gets worse beyond round-off
                1.0
            } else {
                -1.0
            }
        };
        let mut trial = evaluate(ctx, ev, centre, base_hw, sp)?;
        let mut ratio = ratio_of(merit(ctx, &trial.s, &trial.h, rho));
        let mut d = d;
        let mut duals = sol.duals;
        let mut soc_tried = false;
        // Second-order correction (Fletcher 1982; Nocedal & Wright §15.5): when the step is rejected
        // because the bounds' curvature makes the trial more infeasible than linearised, shift the
        // linearisation by the observed error h(s⁺) − [h(sᵏ) + a·d] and re-solve once.
        let curvature_error: Vec<f64> = (0..cur.h.len()).map(|j| trial.h[j] - lin_h[j]).collect();
        if ratio < settings.accept_ratio
            && settings.second_order_correction
            && curvature_error
                .iter()
                .zip(&trial.h)
                .any(|(&e, &h)| e > 0.0 && h > 0.0)
        {
            let h_soc: Vec<f64> = (0..cur.h.len())
                .map(|j| cur.h[j] + curvature_error[j])
                .collect();
            soc_tried = true;
            let data = SubproblemData { h: &h_soc, ..data };
            let sub = subproblem::solve(&data, tol);
            out.clarabel_time_s += sub.time_s;
            out.clarabel_solves += sub.solves;
            out.clarabel_iterations += u64::from(sub.iterations);
            if let Ok(soc) = sub.result {
                let t2 = evaluate(ctx, ev, centre, base_hw, &soc.s)?;
                let r2 = ratio_of(merit(ctx, &t2.s, &t2.h, rho));
                if r2 >= settings.accept_ratio {
                    d = (0..n).map(|c| soc.s[c] - cur.s[c]).collect();
                    duals = soc.duals;
                    trial = t2;
                    ratio = r2;
                }
            }
        }
        if settings.trace {
            out.trace.push(IterationRecord {
                iteration: iter,
                trust_radius: delta,
                penalty: rho,
                merit: phi,
                predicted_reduction: pred,
                ratio,
                step,
                max_violation: cur.max_violation(),
                trial_max_violation: trial.max_violation(),
                phase: if capped { "capped" } else { "penalty" },
                second_order_correction: soc_tried,
                accepted: ratio >= settings.accept_ratio,
            });
        }
        if ratio >= settings.accept_ratio {
            let step = log_step(&cur.s, &trial.s);
            if ratio >= settings.expand_ratio && step >= 0.9 * delta {
                delta = (2.0 * delta).min(settings.trust_radius_max);
            } else if ratio < 0.25 {
                delta *= 0.5;
            }
            if settings.quasi_newton && !slack_used {
                // y = ∇_s Σ λ_j h_j (s⁺) − ∇_s Σ λ_j h_j (s)
                let y: Vec<f64> = (0..n)
                    .map(|c| {
                        (0..cur.h.len())
                            .map(|j| duals[j] * (trial.a[j][c] - cur.a[j][c]))
                            .sum()
                    })
                    .collect();
                bfgs_update(&mut hess, &d, &y);
            }
            cur = trial;
            sub_failures = 0;
        } else {
            delta = 0.25 * step.min(delta);
        }
        if delta < settings.trust_radius_min {
            out.status = Status::NumericalFailure;
            out.message = format!(
                "trust region collapsed to {delta:.3e} in SCP iteration {iter} (merit {phi:.9e}, \
                 max normalised violation {:.3e})",
                cur.max_violation()
            );
            out.point = cur;
            return Ok(out);
        }
    }
    out.status = Status::IterationLimit;
    out.message = format!(
        "{} SCP iterations without convergence (max normalised violation {:.3e})",
        settings.max_iterations,
        cur.max_violation()
    );
    out.point = cur;
    Ok(out)
}

/// The merit penalty ρ is lowered at a feasible iterate only when it exceeds its target (the initial
/// rule relative to the current cost, or twice the last multiplier estimate) by this factor.
const PENALTY_RESET_FACTOR: f64 = 10.0;
/// At most this many penalty reductions per continuous solve.
const MAX_PENALTY_RESETS: usize = 8;

fn quad_form(b: &[Vec<f64>], d: &[f64]) -> f64 {
    b.iter()
        .zip(d)
        .map(|(row, &di)| di * row.iter().zip(d).map(|(x, &dj)| x * dj).sum::<f64>())
        .sum()
}

/// Damped BFGS update (Powell 1978; Nocedal & Wright, *Numerical Optimization*, 2nd ed., Procedure
/// 18.2) of the constraint curvature `B` with step `d` and gradient change `y`. The first update with
/// `dᵀy > 0` initialises `B = (yᵀy / dᵀy)·I`; until then the model is pure SLP (`B` absent). The damping
/// keeps `B` positive definite, so the subproblem stays convex even for non-convex bounds.
fn bfgs_update(b: &mut Option<Vec<Vec<f64>>>, d: &[f64], y: &[f64]) {
    let n = d.len();
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
    let dy = dot(d, y);
    let dd = dot(d, d);
    let yy = dot(y, y);
    if b.is_none() {
        if dd == 0.0 || dy <= 1e-12 * (dd * yy).sqrt() {
            return;
        }
        let gamma = yy / dy;
        *b = Some(
            (0..n)
                .map(|i| (0..n).map(|j| if i == j { gamma } else { 0.0 }).collect())
                .collect(),
        );
    }
    let Some(bm) = b.as_mut() else { return };
    let bd: Vec<f64> = bm.iter().map(|row| dot(row, d)).collect();
    let dbd = dot(d, &bd);
    if !(dbd > 0.0 && dbd.is_finite()) {
        return;
    }
    let theta = if dy >= 0.2 * dbd {
        1.0
    } else {
        0.8 * dbd / (dbd - dy)
    };
    let r: Vec<f64> = (0..n)
        .map(|i| theta * y[i] + (1.0 - theta) * bd[i])
        .collect();
    let dr = dot(d, &r);
    if !(dr > 0.0 && dr.is_finite()) {
        return;
    }
    for i in 0..n {
        for j in 0..n {
            bm[i][j] += -bd[i] * bd[j] / dbd + r[i] * r[j] / dr;
        }
    }
    // symmetrise against round-off
    #[allow(clippy::needless_range_loop)]
    for i in 0..n {
        for j in 0..i {
            let avg = 0.5 * (bm[i][j] + bm[j][i]);
            bm[i][j] = avg;
            bm[j][i] = avg;
        }
    }
}
