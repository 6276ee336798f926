//! The convex subproblem of one SCP iteration, solved by clarabel.
//!
//! At the iterate `s⁰` (scaled half-widths `s = t/t_max` of the continuous parameters) with normalised
//! constraint values `h_j(s⁰)` and gradients `a_j = ∇_s h_j(s⁰)`:
//!
//! ```text
//!   minimise   Σ_i C_i(t_max,i · s_i)  +  ½ (s − s⁰)ᵀ B (s − s⁰)  +  ρ Σ_j ξ_j
//!   subject to h_j(s⁰) + a_j·(s − s⁰) ≤ ξ_j,   ξ_j ≥ 0                (linearised bounds, elastic)
//!              max(s_min,i, s⁰_i − Δ) ≤ s_i ≤ min(1, s⁰_i + Δ)         (box ∩ trust region)
//! ```
//!
//! `B` is a damped-BFGS estimate of the curvature `Σ_j λ_j ∇²h_j` that the linearisation leaves out
//! (the costs' own curvature is exact). The costs enter exactly through their exponential/power-cone epigraphs (see
//! [`crate::allocate::CostModel`]); the elastic slacks `ξ` keep the subproblem feasible when the
//! linearisation is not, at the price `ρ` per unit of normalised violation (an exact ℓ₁ penalty).
//!
//! A constraint with a kink may bring further linearisations (bundle cuts, see
//! [`super::bundle`]) `c_p + a_p·(s − s⁰) ≤ ξ_j` that share its slack; its dual is then the sum of
//! its rows' duals.
//!
//! The duals `z_j ≥ 0` of the linearised rows are the sensitivities of the subproblem's optimum to
//! their right-hand sides: `∂(optimum)/∂b_j = −z_j` with `b_j = a_j·s⁰ − h_j(s⁰)`. Since
//! `h_j = σ_j(g_j − L_j)/scale_j`, `∂b_j/∂L_j = σ_j/scale_j` and the shadow price of a limit is
//! `∂C*/∂L_j = −σ_j z_j / scale_j` (cost per unit of the metric).
//!
//! Conditioning: clarabel sees the relative variables `u_i = s_i/s⁰_i` (so `u = 1` at the iterate and,
//! with the multiplicative trust region of the SCP, `u ∈ [e^(−Δ), e^Δ]`), and every cost epigraph is
//! normalised at `u = 1` (see [`crate::allocate::CostModel`]). Cone entries therefore stay `O(1)` however
//! small `t_min/t_max` is.
//!
//! Every clarabel status is mapped: only `Solved` is used; `AlmostSolved`, `MaxIterations`,
//! `InsufficientProgress`, `NumericalError` are retried once at clarabel's default (looser)
//! tolerances and, if still not `Solved`, returned as a failure carrying the status.

use clarabel::solver::{DefaultSettings, DefaultSolution, DefaultSolver, IPSolver, SolverStatus};

use super::bundle::CutRow;
use super::conic::{Affine, ConicBuilder};
use super::cost::CostModel;
use super::curvature::Hessian;

/// How the elastic slacks `ξ` enter.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mode<'a> {
    /// Minimise cost + ρ Σ ξ (the ℓ₁ penalty subproblem).
    Elastic(f64),
    /// Minimise Σ ξ alone (phase 1: the least linearised violation reachable in the trust region).
    Feasibility,
    /// Minimise the cost with `ξ_j ≤ cap_j` (phase 2 after phase 1; the duals are then multipliers).
    Capped(&'a [f64]),
}

/// Data of one subproblem.
pub(crate) struct SubproblemData<'a> {
    /// `(cost model, t_max)` of each continuous variable.
    pub costs: &'a [(&'a CostModel, f64)],
    /// Lower end of the box ∩ trust region, scaled.
    pub lo: &'a [f64],
    /// Upper end of the box ∩ trust region, scaled.
    pub hi: &'a [f64],
    /// Linearisation point `s⁰`.
    pub s0: &'a [f64],
    /// Normalised constraint values `h_j(s⁰)`.
    pub h: &'a [f64],
    /// Normalised gradients `a[j][c] = ∂h_j/∂s_c`.
    pub a: &'a [Vec<f64>],
    /// Further linearisations of kinked constraints (bundle cuts), sharing their constraint's slack.
    pub cuts: &'a [CutRow],
    /// Objective of the slacks.
    pub mode: Mode<'a>,
    /// Quasi-Newton curvature `B` of the constraints' part of the Lagrangian (n × n or diagonal,
    /// PSD), adding `½ (s − s⁰)ᵀ B (s − s⁰)` to the objective; `None` for a pure SLP model.
    pub hess: Option<Hessian<'a>>,
}

/// A solved subproblem.
#[derive(Debug, Clone)]
pub(crate) struct SubproblemSolution {
    /// Scaled half-widths.
    pub s: Vec<f64>,
    /// Duals `z_j` of the linearised rows (a kinked constraint's with its cuts' added).
    pub duals: Vec<f64>,
    /// Duals of the bundle cuts, one per row of `SubproblemData::cuts`, in its order (cost
    /// units; included in their constraint's `duals` entry).
    pub cut_duals: Vec<f64>,
}

/// Outcome of one subproblem solve (including any retry).
#[derive(Debug, Clone)]
pub(crate) struct SubproblemOutcome {
    /// `Ok` with the solution when clarabel returned `Solved`; otherwise the last status.
    pub result: Result<SubproblemSolution, SolverStatus>,
    /// Clarabel's solve time summed over attempts, s.
    pub time_s: f64,
    /// Clarabel iterations summed over attempts.
    pub iterations: u32,
    /// Number of clarabel solves (1, or 2 with a retry).
    pub solves: usize,
}

/// Clarabel tolerances of the first attempt.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ClarabelTolerances {
    pub gap: f64,
    pub feas: f64,
    pub max_iter: u32,
}

/// Solves the subproblem of `data` with clarabel, retrying once at clarabel's default tolerances
/// when the first attempt ends without a certificate (see the module docs).
pub(crate) fn solve(data: &SubproblemData<'_>, tol: ClarabelTolerances) -> SubproblemOutcome {
    let mut bld = ConicBuilder::default();
    let xi0 = add_variables(&mut bld, data);
    let rows = add_linearised_rows(&mut bld, data, xi0);
    add_slack_and_box_rows(&mut bld, data, xi0);
    let obj_at_iterate = add_objective(&mut bld, data);
    let mut prog = bld.build();
    // Divide the objective by its value at the iterate so that clarabel's absolute gap tolerance acts
    // as a relative one whatever the cost unit (duals are scaled back below).
    let scale = if obj_at_iterate > 0.0 && obj_at_iterate.is_finite() {
        obj_at_iterate
    } else {
        1.0
    };
    prog.q.iter_mut().for_each(|x| *x /= scale);
    prog.p.nzval.iter_mut().for_each(|x| *x /= scale);
    solve_with_retry(&prog, tol, |sol| rows.solution(data, sol, scale))
}

/// Runs clarabel on `prog` at `tol`, then once more at clarabel's defaults if the first attempt ends
/// without a certificate; `solution` reads a `Solved` result.
fn solve_with_retry(
    prog: &super::conic::ConicProgram,
    tol: ClarabelTolerances,
    solution: impl Fn(&DefaultSolution<f64>) -> SubproblemSolution,
) -> SubproblemOutcome {
    let mut outcome = SubproblemOutcome {
        result: Err(SolverStatus::Unsolved),
        time_s: 0.0,
        iterations: 0,
        solves: 0,
    };
    let attempts = [
        (tol.gap, tol.feas, tol.max_iter),
        // clarabel's defaults (1e-8), more iterations
        (1e-8, 1e-8, tol.max_iter.max(400)),
    ];
    for (gap, feas, max_iter) in attempts {
        let settings = attempt_settings(gap, feas, max_iter);
        let mut solver =
            match DefaultSolver::new(&prog.p, &prog.q, &prog.a, &prog.b, &prog.cones, settings) {
                Ok(s) => s,
                Err(_) => {
                    // malformed data cannot become well-formed on retry
                    outcome.result = Err(SolverStatus::NumericalError);
                    return outcome;
                }
            };
        solver.solve();
        let sol = &solver.solution;
        outcome.time_s += sol.solve_time;
        outcome.iterations += sol.iterations;
        outcome.solves += 1;
        match sol.status {
            SolverStatus::Solved => {
                outcome.result = Ok(solution(sol));
                return outcome;
            }
            status if worth_retrying(status) => outcome.result = Err(status),
            status => {
                outcome.result = Err(status);
                return outcome;
            }
        }
    }
    outcome
}

/// Clarabel's settings for one attempt: quiet, absolute and relative gap tolerance `gap`,
/// feasibility tolerance `feas`, at most `max_iter` iterations, clarabel's defaults otherwise.
fn attempt_settings(gap: f64, feas: f64, max_iter: u32) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        tol_gap_abs: gap,
        tol_gap_rel: gap,
        tol_feas: feas,
        max_iter,
        ..DefaultSettings::default()
    }
}

/// Whether an attempt that ended with `status` (not `Solved`) is worth retrying at clarabel's
/// defaults: yes when it stopped short of a certificate, no otherwise.
fn worth_retrying(status: SolverStatus) -> bool {
    match status {
        SolverStatus::AlmostSolved
        | SolverStatus::MaxIterations
        | SolverStatus::InsufficientProgress
        | SolverStatus::NumericalError
        | SolverStatus::MaxTime => true,
        // the elastic subproblem is always feasible and bounded: these are numerical failures,
        // not certificates about the allocation problem; do not retry
        SolverStatus::PrimalInfeasible
        | SolverStatus::DualInfeasible
        | SolverStatus::AlmostPrimalInfeasible
        | SolverStatus::AlmostDualInfeasible
        | SolverStatus::Unsolved
        | SolverStatus::CallbackTerminated
        | SolverStatus::Solved => false,
    }
}

/// Adds the variables: `0..n` the relative half-widths `u = s/s⁰` (no direct objective term), then
/// `n..n+m` the elastic slacks priced by the mode. Returns the index of the first slack.
fn add_variables(bld: &mut ConicBuilder, data: &SubproblemData<'_>) -> usize {
    for _ in 0..data.costs.len() {
        bld.new_var(0.0);
    }
    let xi0 = bld.n_vars();
    let xi_obj = match data.mode {
        Mode::Elastic(rho) => rho,
        Mode::Feasibility => 1.0,
        Mode::Capped(_) => 0.0,
    };
    for _ in 0..data.h.len() {
        bld.new_var(xi_obj);
    }
    xi0
}

/// Where the linearised rows and the bundle cuts sit in the non-negative block, to read their duals.
struct DualRows {
    /// Row of each constraint's linearisation (`None` when it is left out).
    rows: Vec<Option<usize>>,
    /// `(constraint, row)` of each bundle cut.
    cuts: Vec<(usize, usize)>,
}

/// Adds the linearised rows first, so their row index in A is their index in the non-negative block:
/// `ξ_j − h_j − Σ_c a_jc s⁰_c (u_c − 1) ≥ 0`, then the bundle cuts of kinked constraints
/// `ξ_j − c − Σ_c a_c s⁰_c (u_c − 1) ≥ 0` (duals added to row j's).
///
/// A bound that does not depend on the continuous half-widths (a_j = 0) and holds (h_j ≤ 0) gives
/// the row ξ_j ≥ h_j, implied by ξ_j ≥ 0 (identical to it when h_j = 0). It is left out: kept, it
/// would make the dual split between two copies of one constraint arbitrary (an interior-point
/// solver returns half the slack price), and that artefact would surface as a shadow price and in
/// the merit penalty's ρ ≥ 2 max λ. Its dual is 0: loosening the limit changes nothing.
fn add_linearised_rows(bld: &mut ConicBuilder, data: &SubproblemData<'_>, xi0: usize) -> DualRows {
    let s0 = data.s0;
    let m = data.h.len();
    let mut rows = Vec::with_capacity(m);
    for j in 0..m {
        if data.h[j] <= 0.0 && data.a[j].iter().all(|&x| x == 0.0) {
            rows.push(None);
            continue;
        }
        let mut e = Affine::constant(-data.h[j]);
        for (c, &s0c) in s0.iter().enumerate() {
            let ajc = data.a[j][c] * s0c;
            e.constant += ajc;
            e.terms.push((c, -ajc));
        }
        e.terms.push((xi0 + j, 1.0));
        rows.push(Some(bld.nonneg(e)));
    }
    let cuts: Vec<(usize, usize)> = data
        .cuts
        .iter()
        .map(|cut| {
            let mut e = Affine::constant(-cut.value);
            for (c, &s0c) in s0.iter().enumerate() {
                let ac = cut.grad[c] * s0c;
                e.constant += ac;
                e.terms.push((c, -ac));
            }
            e.terms.push((xi0 + cut.constraint, 1.0));
            (cut.constraint, bld.nonneg(e))
        })
        .collect();
    DualRows { rows, cuts }
}

/// Adds `ξ_j ≥ 0` (and `ξ_j ≤ cap_j` when capped), then the box ∩ trust region in `u`:
/// `lo_c/s⁰_c ≤ u_c ≤ hi_c/s⁰_c`.
fn add_slack_and_box_rows(bld: &mut ConicBuilder, data: &SubproblemData<'_>, xi0: usize) {
    for j in 0..data.h.len() {
        bld.nonneg(Affine::var(xi0 + j, 1.0));
        if let Mode::Capped(cap) = data.mode {
            bld.nonneg(Affine::var(xi0 + j, -1.0).plus_const(cap[j]));
        }
    }
    for (c, &s0c) in data.s0.iter().enumerate() {
        bld.nonneg(Affine::var(c, 1.0).plus_const(-data.lo[c] / s0c));
        bld.nonneg(Affine::var(c, -1.0).plus_const(data.hi[c] / s0c));
    }
}

/// Adds the cost epigraphs and the quasi-Newton term (neither in phase 1) and returns the
/// objective's variable part at the iterate (constants such as `a` of a + b/t dropped).
fn add_objective(bld: &mut ConicBuilder, data: &SubproblemData<'_>) -> f64 {
    let s0 = data.s0;
    let n = data.costs.len();
    let with_cost = !matches!(data.mode, Mode::Feasibility);
    let mut obj_at_iterate = 0.0;
    if with_cost {
        for (c, (cost, t_max)) in data.costs.iter().enumerate() {
            let t_ref = t_max * s0[c];
            let constant = cost.encode(c, t_ref, bld);
            debug_assert_eq!(constant, cost.fixed_part());
            obj_at_iterate += cost.value(t_ref) - constant;
        }
        if let Mode::Elastic(rho) = data.mode {
            obj_at_iterate += rho * data.h.iter().map(|&x| x.max(0.0)).sum::<f64>();
        }
    }
    match (data.hess, with_cost) {
        (Some(Hessian::Dense(b)), true) => {
            // with D = diag(s⁰): ½ (s − s⁰)ᵀB(s − s⁰) = ½ (u − 1)ᵀ DBD (u − 1)
            //                   = ½ uᵀ(DBD)u − (DBD·1)ᵀu + const
            let h: Vec<Vec<f64>> = (0..n)
                .map(|r| (0..n).map(|c| s0[r] * b[r][c] * s0[c]).collect())
                .collect();
            let vars: Vec<usize> = (0..n).collect();
            bld.add_quadratic(&vars, &h);
            for (c, row) in h.iter().enumerate() {
                bld.add_linear(c, -row.iter().sum::<f64>());
            }
        }
        (Some(Hessian::Diagonal(b)), true) => {
            // the same with B diagonal: n entries of P
            for (c, &s0c) in s0.iter().enumerate() {
                let hc = s0c * b[c] * s0c;
                bld.add_quadratic(&[c], &[vec![hc]]);
                bld.add_linear(c, -hc);
            }
        }
        _ => {}
    }
    obj_at_iterate
}

impl DualRows {
    /// The scaled half-widths `s = s⁰ u` (clamped to the box ∩ trust region) and the duals of the
    /// linearised rows, scaled back to the cost unit, cut duals added to their constraint's.
    fn solution(
        &self,
        data: &SubproblemData<'_>,
        sol: &DefaultSolution<f64>,
        scale: f64,
    ) -> SubproblemSolution {
        let s: Vec<f64> = (0..data.costs.len())
            .map(|c| (data.s0[c] * sol.x[c]).clamp(data.lo[c], data.hi[c]))
            .collect();
        let mut duals: Vec<f64> = self
            .rows
            .iter()
            .map(|r| r.map_or(0.0, |r| scale * sol.z[r].max(0.0)))
            .collect();
        let cut_duals: Vec<f64> = self
            .cuts
            .iter()
            .map(|&(_, r)| scale * sol.z[r].max(0.0))
            .collect();
        for (&(j, _), z) in self.cuts.iter().zip(&cut_duals) {
            duals[j] += z;
        }
        SubproblemSolution {
            s,
            duals,
            cut_duals,
        }
    }
}
