//! Sequential convex programming over the continuous half-widths (catalogue grades and processes held
//! fixed): a trust-region Sℓ₁QP with an exact convex objective (Fletcher, *Practical Methods of
//! Optimization*, 2nd ed. 1987, ch. 14; Nocedal & Wright, *Numerical Optimization*, 2nd ed. 2006,
//! §18.5).
//!
//! **Quantities.** Variables `s_i = t_i/t_max,i ∈ [s_min,i, 1]` (dimensionless). Constraints
//! `h_j(s) = σ_j (g_j(x̄, t(s)) − L_j)/scale_j ≤ 0` (dimensionless: bound `g_j`, limit `L_j` and `scale_j`
//! share the metric's unit), gradients `a_j = ∇_s h_j` from the bound model. Cost
//! `C(s) = Σ_i C_i(t_max,i s_i)` and its `t`-dependent part `C̃ = C − fixed` are in cost units. The trust
//! radius `Δ` and the step length `‖ln(s⁺/sᵏ)‖_∞` are log-ratios (dimensionless).
//!
//! **Step** (iteration `k`, module `subproblem`). With `d = s − sᵏ`, in the multiplicative region
//! `|ln(s_i/sᵏ_i)| ≤ Δ` ∩ box: `min C(s) + ½dᵀBd + ρ_sub Σ ξ_j` s.t. `h_j(sᵏ) + a_j·d ≤ ξ_j`, `ξ ≥ 0`.
//! `B ≈ Σ λ_j ∇²h_j` (cost units) is a damped BFGS estimate (Powell; positive definite), diagonal past
//! 64 half-widths (module `curvature`), updated on accepted steps without slack from
//! `y = Σ_j λ_j (a_j(s⁺) − a_j(sᵏ))`. `ρ_sub = min(ρ, penalty_cap·C̃(sᵏ))`
//! keeps clarabel's slack price bounded. If the step leaves linearised violation
//! (`Σ max(0, h + a·d) > ε_feas`), phase 1 (`min Σ ξ`) finds the least reachable linearised violation
//! `h*`, and, if the penalty step is worse than `h*` by more than `ε_feas`, phase 2 (`min C + ½dᵀBd`,
//! `ξ_j ≤ max(0, h*_j) + 0.01 ε_feas`) the cheapest step achieving it. A failed clarabel solve counts
//! as a rejected step (`Δ ← Δ/4`) up to `subproblem_retries` times in a row, then is a numerical failure.
//!
//! **Merit and penalty.** `φ(s) = C(s) + ρ Σ_j max(0, h_j(s))`, `ρ` in cost units per unit of normalised
//! violation; predicted reduction `pred = φ(sᵏ) − [C(s⁺) + ½dᵀBd + ρ Σ_j max(0, h_j + a_j·d)]`.
//! `ρ⁰ = penalty·C̃(s⁰)`; each iteration, in this order:
//! 1. *re-reference*, only at a feasible iterate (where `φ = C` whatever `ρ`), at most 8 times per
//!    solve: if `ρ > 10·ρ_t` with `ρ_t = max(penalty·C̃(sᵏ), 2 z_last)`, then `ρ ← ρ_t`. Without this an
//!    expensive start (the tightest design) leaves `ρ ≫ λ`, and the `ρ·O(d²)` curvature violation of
//!    trial points on a curved active bound rejects every step longer than `O(λ/ρ)`;
//! 2. *exactness*: `ρ ← max(ρ, 2 max_j z_j)`, `z` the duals of the solved subproblem (`z_last` for 1.);
//! 3. *steering* (Byrd, Nocedal & Waltz, *Math. Program.* 2008), only from an infeasible iterate:
//!    with progress `p = Σ max(0, h) − Σ max(0, h + a·d) > 0` and cost rise
//!    `r = C(s⁺) + ½dᵀBd − C(sᵏ) ≥ ½ρp`, `ρ ← 2r/p`.
//!
//! **Acceptance and trust region.** `ratio = (φ(sᵏ) − φ(s⁺))/pred`; when `pred ≤ ε_opt|φ|` it is `1` if
//! `φ(s⁺) ≤ φ(sᵏ) + ε_opt|φ|` and `−1` otherwise. Before rejecting, one second-order correction
//! re-solves with `h` shifted by the observed curvature error `h(s⁺) − [h(sᵏ) + a·d]` (against the
//! Maratos effect on curved bounds), kept if its ratio accepts. `ratio ≥ accept_ratio` accepts, and then
//! `Δ ← min(2Δ, Δ_max)` if `ratio ≥ expand_ratio` and the step reached `0.9Δ`, `Δ ← Δ/2` if
//! `ratio < 0.25`; a rejected step sets `Δ ← ¼ min(Δ, step)`. `Δ < Δ_min` is a numerical failure.
//!
//! **Stop** (optimal) when `sᵏ` is feasible (`max h ≤ ε_feas`), the region does not bind, and
//! `pred ≤ ε_opt|φ|` or the step is below `ε_step`: the subproblem's solution is then `sᵏ` itself and
//! its duals are the KKT multipliers, which give the shadow prices. The cost is flat at the optimum,
//! `C(s) − C* = O(‖s − s*‖²)`, so this test (and clarabel's duality gap) leaves the half-widths only
//! `O(√ε_opt)` ≈ 10⁻⁶–10⁻⁵ from the optimum; Newton steps on the KKT system of the active set found
//! (module `polish`) then bring every half-width to `halfwidth_tol` (10⁻⁹ relative) of it, and the
//! multipliers with them.
//!
//! **Infeasibility.** The global test — some constraint violated with every tolerance at `t_min` — is
//! made first, with one bound evaluation. If the iteration later stops in the same way at an infeasible
//! point with slack in use (no step reduces the linearised violation), the status is `infeasible` as
//! well (local: the model is then not monotone in `t`).

use std::ops::ControlFlow;

use clarabel::solver::SolverStatus;

use super::bounds::{BoundModel, Evaluator};
use super::bundle::{self, Bundle, CutRow};
use super::curvature::QuasiNewton;
use super::error::AllocError;
use super::iterate::Point;
use super::polish::{polish, Curvature, Optimum, PolishTolerances};
use super::result::{IterationRecord, Status};
pub(crate) use super::scp_context::ScpContext;
use super::settings::AllocSettings;
use super::subproblem::{
    self, ClarabelTolerances, Mode, SubproblemData, SubproblemOutcome, SubproblemSolution,
};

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
    /// Constraints that showed a kink (and were linearised by a bundle), problem order.
    pub nonsmooth: Vec<usize>,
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

/// `Σ_j max(0, h_j)`: the ℓ₁ violation (normalised units).
fn violation(h: &[f64]) -> f64 {
    h.iter().map(|&x| x.max(0.0)).sum::<f64>()
}

fn merit(ctx: &ScpContext<'_>, s: &[f64], h: &[f64], rho: f64) -> f64 {
    ctx.cost(s) + rho * violation(h)
}

/// Step length `max_i |ln(to_i/from_i)|` (the trust region's norm).
fn log_step(from: &[f64], to: &[f64]) -> f64 {
    (0..from.len())
        .map(|c| (to[c] / from[c]).ln().abs())
        .fold(0.0f64, f64::max)
}

/// Runs the SCP from `start` (scaled, clamped to the box) with catalogue grades fixed in
/// `centre`/`base_hw`.
pub(crate) fn run<M: BoundModel>(
    ctx: &ScpContext<'_>,
    ev: &Evaluator<'_, M>,
    centre: &[f64],
    base_hw: &[f64],
    start: &[f64],
    settings: &AllocSettings,
) -> Result<ScpOutcome, AllocError> {
    // 1. global infeasibility test at the tightest tolerances
    let at = Evaluation {
        ctx,
        ev,
        centre,
        base_hw,
    };
    let tight = at.point(&ctx.s_min)?;
    let tight = match screen(ctx, tight, settings.feasibility_tol) {
        ControlFlow::Break(out) => return Ok(out),
        ControlFlow::Continue(tight) => tight,
    };
    // 2. start point
    let n = ctx.cont.len();
    let s0: Vec<f64> = (0..n).map(|c| start[c].clamp(ctx.s_min[c], 1.0)).collect();
    let cur = if s0 == ctx.s_min {
        tight
    } else {
        at.point(&s0)?
    };
    let mut st = ScpState::new(at, settings, cur);
    // 3. iterations
    for iter in 1..=settings.max_iterations {
        st.out.iterations = iter;
        st.rereference_penalty();
        let region = st.region();
        let step = match st.solve_phases(iter, &region) {
            Ok(step) => step,
            Err(Halt::Retry) => continue,
            Err(Halt::Stop) => return Ok(st.finish()),
        };
        let pred = st.predict(&region, &step);
        if st.stop_test(iter, &step, &pred) {
            st.polish(&region, &step.sol);
            return Ok(st.finish());
        }
        let trial = st.try_step(&region, step.sol, &pred)?;
        st.record(iter, &pred, &trial, step.capped);
        let kinks = st.kinks(&region, &trial);
        st.accept(trial, &pred, step.slack_used, &kinks);
        if st.region_collapsed(iter, &pred) {
            return Ok(st.finish());
        }
    }
    st.iteration_limit();
    Ok(st.finish())
}

/// The global test at `s = s_min` (`tight`): infeasible if any bound is violated there; with no
/// continuous parameter the verdict is already final. Otherwise hands `tight` back.
fn screen(ctx: &ScpContext<'_>, tight: Point, feas: f64) -> ControlFlow<ScpOutcome, Point> {
    let cons = ctx.problem.constraints();
    let mut out = ScpOutcome::unsolved();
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
        return ControlFlow::Break(out);
    }
    if ctx.cont.is_empty() {
        out.status = Status::Optimal;
        out.message = "no continuous parameters; grades feasible".into();
        out.point = tight;
        return ControlFlow::Break(out);
    }
    ControlFlow::Continue(tight)
}

impl ScpOutcome {
    /// Numerical failure with no point yet: the state every solve starts from.
    fn unsolved() -> Self {
        ScpOutcome {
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
            nonsmooth: Vec::new(),
            iterations: 0,
            clarabel_time_s: 0.0,
            clarabel_solves: 0,
            clarabel_iterations: 0,
            trace: Vec::new(),
        }
    }

    /// Adds one subproblem solve to the clarabel counters and returns its result.
    fn count(&mut self, sub: SubproblemOutcome) -> Result<SubproblemSolution, SolverStatus> {
        self.clarabel_time_s += sub.time_s;
        self.clarabel_solves += sub.solves;
        self.clarabel_iterations += u64::from(sub.iterations);
        sub.result
    }
}

impl Point {
    /// Linearised constraints `h_j + a_j·(s_new − s)` at this point.
    fn linearised(&self, s_new: &[f64]) -> Vec<f64> {
        (0..self.h.len())
            .map(|j| {
                self.h[j]
                    + (0..self.s.len())
                        .map(|c| self.a[j][c] * (s_new[c] - self.s[c]))
                        .sum::<f64>()
            })
            .collect()
    }
}

/// Why an iteration ended before its step was tried.
enum Halt {
    /// A subproblem failed and the region was shrunk: go to the next iteration.
    Retry,
    /// The solve is over; the outcome's status and message are set.
    Stop,
}

/// The subproblem's region at the iterate, with the slack price clarabel sees.
struct Region {
    /// Box ∩ trust region, scaled.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// `ρ_sub = min(ρ, penalty_cap·C̃(sᵏ))`, fixed when the region is drawn.
    price: f64,
    /// The bundle's cuts of kinked constraints at the iterate (none for smooth bounds).
    cuts: Vec<CutRow>,
}

/// The subproblem step of one iteration, after phases 1–2 where they ran.
struct Step {
    sol: SubproblemSolution,
    /// The step still leaves linearised violation.
    slack_used: bool,
    /// Phase 2 produced the step.
    capped: bool,
}

/// The model's verdict on a step.
struct Prediction {
    /// `d = s⁺ − sᵏ`.
    d: Vec<f64>,
    /// `max |ln(s⁺/sᵏ)|`.
    step: f64,
    /// Some component reached the trust region where the box did not stop it.
    tr_binds: bool,
    /// `h + a·d`.
    lin_h: Vec<f64>,
    /// `φ(sᵏ)`, cost units.
    phi: f64,
    /// Predicted merit reduction, cost units.
    pred: f64,
    /// `ε_opt|φ|`: a reduction below this is round-off.
    tiny: f64,
}

impl Prediction {
    /// Actual over predicted reduction for a trial merit `phi_trial`.
    fn ratio(&self, phi_trial: f64) -> f64 {
        if self.pred > self.tiny {
            (self.phi - phi_trial) / self.pred
        } else if phi_trial <= self.phi + self.tiny {
            // tiny predicted change: accept unless the merit gets worse beyond round-off
            1.0
        } else {
            -1.0
        }
    }
}

/// An evaluated trial point (after any second-order correction).
struct Trial {
    point: Point,
    ratio: f64,
    /// The step to `point`.
    d: Vec<f64>,
    /// Duals of the subproblem that gave `point`.
    duals: Vec<f64>,
    soc_tried: bool,
}

/// What a bound evaluation needs besides `s`: the problem and the catalogue grades held fixed.
struct Evaluation<'r, M> {
    ctx: &'r ScpContext<'r>,
    ev: &'r Evaluator<'r, M>,
    centre: &'r [f64],
    base_hw: &'r [f64],
}

impl<M: BoundModel> Evaluation<'_, M> {
    fn point(&self, s: &[f64]) -> Result<Point, AllocError> {
        evaluate(self.ctx, self.ev, self.centre, self.base_hw, s)
    }
}

/// Everything an SCP solve carries from one iteration to the next.
struct ScpState<'r, M> {
    at: Evaluation<'r, M>,
    ctx: &'r ScpContext<'r>,
    settings: &'r AllocSettings,
    tol: ClarabelTolerances,
    /// The iterate `sᵏ`.
    cur: Point,
    /// Merit penalty `ρ`.
    rho: f64,
    /// Largest dual of the last solved subproblem (the multiplier estimate behind `ρ ≥ 2 max λ`).
    z_last: f64,
    penalty_resets: usize,
    /// Trust radius `Δ`.
    delta: f64,
    /// Quasi-Newton curvature `B` (absent until the first update; dense or diagonal by size).
    qn: QuasiNewton,
    /// Further linearisations of constraints that showed a kink.
    bundle: Bundle,
    /// Consecutive failed subproblems.
    sub_failures: usize,
    /// Counters, trace and, at the end, the verdict.
    out: ScpOutcome,
}

impl<'r, M: BoundModel> ScpState<'r, M> {
    fn new(at: Evaluation<'r, M>, settings: &'r AllocSettings, cur: Point) -> Self {
        let rho = settings.penalty * at.ctx.cost_reference(&cur.s);
        let bundle = Bundle::new(cur.h.len());
        let qn = QuasiNewton::for_size(cur.s.len());
        ScpState {
            ctx: at.ctx,
            at,
            settings,
            tol: ClarabelTolerances {
                gap: settings.clarabel_tol,
                feas: settings.clarabel_tol,
                max_iter: settings.clarabel_max_iter,
            },
            cur,
            rho,
            z_last: 0.0,
            penalty_resets: 0,
            delta: settings.trust_radius_initial,
            qn,
            bundle,
            sub_failures: 0,
            out: ScpOutcome::unsolved(),
        }
    }

    /// At an optimal stop, the KKT polish of the iterate and its multipliers (module `polish`)
    /// with the final subproblem `sol` in `region` (whose bundle cuts name a kink's branches); the
    /// message says whether it was kept.
    fn polish(&mut self, region: &Region, sol: &SubproblemSolution) {
        let Some(duals) = self.out.duals.as_ref() else {
            return;
        };
        if self.out.status != Status::Optimal || duals.len() != self.cur.h.len() {
            return;
        }
        let tol = PolishTolerances {
            halfwidth: self.settings.halfwidth_tol,
            feasibility: self.settings.feasibility_tol,
            active: self.settings.active_tol,
        };
        let opt = Optimum {
            point: &self.cur,
            duals,
            cuts: &region.cuts,
            cut_duals: &sol.cut_duals,
            kinked: &self.bundle.kinked(),
        };
        let eval = |s: &[f64]| self.at.point(s);
        match polish(self.ctx, &eval, &self.qn, &opt, &tol) {
            Ok(p) => {
                self.out.message += &match p.curvature {
                    Curvature::QuasiNewton => format!(" and {} KKT Newton steps", p.steps),
                    Curvature::Differenced => format!(
                        " and {} KKT Newton steps with the {} ({} bound evaluations)",
                        p.steps,
                        p.curvature.name(),
                        p.evaluations
                    ),
                };
                self.cur = p.point;
                self.out.duals = Some(p.duals);
            }
            Err(why) => self.out.message += &format!(" (KKT polish not kept: {why})"),
        }
    }

    /// The outcome, reporting the iterate.
    fn finish(mut self) -> ScpOutcome {
        self.out.point = self.cur;
        self.out.nonsmooth = self.bundle.kinked();
        self.out
    }

    fn merit(&self, p: &Point) -> f64 {
        merit(self.ctx, &p.s, &p.h, self.rho)
    }

    fn feasible(&self) -> bool {
        self.cur.max_violation() <= self.settings.feasibility_tol
    }

    /// Penalty re-referencing (step 1 of the penalty rule in the module docs). The initial ρ is
    /// relative to the cost at the start, which from the tightest start (or any expensive feasible
    /// one) can exceed the optimal cost by orders of magnitude; a ρ far above what exactness needs
    /// turns the O(d²) curvature violation of every trial point on a curved active bound into a merit
    /// increase larger than the O(d) predicted cost decrease, so steps are rejected, the region
    /// shrinks and the iterate creeps along the bound until the iteration limit. At a feasible
    /// iterate φ = C whatever ρ is, so ρ may be lowered there without changing the merit of the
    /// iterate; only when ρ is over 10× the target, and at most a few times per solve, so ρ is
    /// eventually non-decreasing.
    fn rereference_penalty(&mut self) {
        if self.feasible() && self.penalty_resets < MAX_PENALTY_RESETS {
            let target = (self.settings.penalty * self.ctx.cost_reference(&self.cur.s))
                .max(2.0 * self.z_last);
            if self.rho > PENALTY_RESET_FACTOR * target {
                self.rho = target;
                self.penalty_resets += 1;
            }
        }
    }

    /// The multiplicative trust region `|ln(s/sᵏ)| ≤ Δ` within the box, and the subproblem's own
    /// penalty, capped for conditioning (if the multipliers exceed it the slack is used and phases
    /// 1–2 take over).
    fn region(&self) -> Region {
        let (s, s_min, delta) = (&self.cur.s, &self.ctx.s_min, self.delta);
        let n = s.len();
        Region {
            lo: (0..n)
                .map(|c| (s[c] * (-delta).exp()).max(s_min[c]))
                .collect(),
            hi: (0..n).map(|c| (s[c] * delta.exp()).min(1.0)).collect(),
            price: self
                .rho
                .min(self.settings.penalty_cap * self.ctx.cost_reference(s)),
            cuts: self.bundle.rows(&self.cur),
        }
    }

    /// The subproblem's model of the constraints at `s_new`: the linearisation at the iterate,
    /// raised to the bundle's cuts of kinked constraints.
    fn linearised(&self, region: &Region, s_new: &[f64]) -> Vec<f64> {
        let mut lin = self.cur.linearised(s_new);
        bundle::raise_to_cuts(&region.cuts, &self.cur.s, s_new, &mut lin);
        lin
    }

    /// The subproblem at the iterate in `region` with constraint values `h` (the iterate's, or
    /// shifted by a second-order correction).
    fn subproblem<'s>(
        &'s self,
        region: &'s Region,
        mode: Mode<'s>,
        h: &'s [f64],
    ) -> SubproblemData<'s> {
        SubproblemData {
            costs: &self.ctx.costs,
            lo: &region.lo,
            hi: &region.hi,
            s0: &self.cur.s,
            h,
            a: &self.cur.a,
            cuts: &region.cuts,
            mode,
            hess: self.qn.hessian(),
        }
    }

    /// Solves one phase's subproblem; a failure shrinks the region or ends the solve.
    fn solve_phase(
        &mut self,
        iter: usize,
        region: &Region,
        mode: Mode<'_>,
        phase: &str,
    ) -> Result<SubproblemSolution, Halt> {
        let sub = subproblem::solve(&self.subproblem(region, mode, &self.cur.h), self.tol);
        self.out
            .count(sub)
            .map_err(|status| self.retry_in_smaller_region(iter, status, phase))
    }

    /// A failed subproblem counts as a rejected step: retry in a 4× smaller region, up to
    /// `subproblem_retries` consecutive times; then the solve is a numerical failure.
    fn retry_in_smaller_region(&mut self, iter: usize, status: SolverStatus, phase: &str) -> Halt {
        if self.sub_failures < self.settings.subproblem_retries {
            self.sub_failures += 1;
            self.delta *= 0.25;
            return Halt::Retry;
        }
        self.out.status = Status::NumericalFailure;
        self.out.message = format!(
            "clarabel returned {status} for the {phase} subproblem in SCP iteration {iter} (after a \
             retry at looser tolerances, and {} retries in smaller trust regions)",
            self.sub_failures
        );
        Halt::Stop
    }

    /// The penalty step, and where it leaves linearised violation, phase 1 (least linearised
    /// violation reachable) and phase 2 (cheapest step with that progress).
    fn solve_phases(&mut self, iter: usize, region: &Region) -> Result<Step, Halt> {
        let feas = self.settings.feasibility_tol;
        let elastic = Mode::Elastic(region.price);
        let mut sol = self.solve_phase(iter, region, elastic, "penalty")?;
        let mut slack_used = violation(&self.linearised(region, &sol.s)) > feas;
        let mut capped = false;
        if slack_used {
            let best = self.solve_phase(iter, region, Mode::Feasibility, "feasibility")?;
            let v_best = violation(&self.linearised(region, &best.s));
            if violation(&self.linearised(region, &sol.s)) > v_best + feas {
                let caps: Vec<f64> = self
                    .linearised(region, &best.s)
                    .iter()
                    .map(|&x| x.max(0.0) + 0.01 * feas)
                    .collect();
                capped = true;
                sol = self.solve_phase(iter, region, Mode::Capped(&caps), "capped")?;
            }
            slack_used = violation(&self.linearised(region, &sol.s)) > feas;
        }
        Ok(Step {
            sol,
            slack_used,
            capped,
        })
    }

    /// The model's prediction for `step`, after updating ρ from its duals (steps 2–3 of the penalty
    /// rule in the module docs).
    fn predict(&mut self, region: &Region, step: &Step) -> Prediction {
        let (cur, delta, sp) = (&self.cur, self.delta, &step.sol.s);
        let n = cur.s.len();
        let d: Vec<f64> = (0..n).map(|c| sp[c] - cur.s[c]).collect();
        let step_len = log_step(&cur.s, sp);
        let tr_binds = (0..n).any(|c| {
            let r = (sp[c] / cur.s[c]).ln();
            (r >= 0.999 * delta && region.hi[c] < 1.0)
                || (-r >= 0.999 * delta && region.lo[c] > self.ctx.s_min[c])
        });
        let lin_h = self.linearised(region, sp);
        let quad = self.qn.half_quad_form(&d);
        self.steer_penalty(&step.sol, &lin_h, quad);
        let phi = self.merit(&self.cur);
        let model_val = merit(self.ctx, sp, &lin_h, self.rho) + quad;
        Prediction {
            d,
            step: step_len,
            tr_binds,
            lin_h,
            phi,
            pred: phi - model_val,
            tiny: self.settings.optimality_tol * phi.abs(),
        }
    }

    /// Merit penalty: keep ρ ≥ 2 max λ (exactness of the ℓ₁ merit). A phase-2 step may still predict
    /// no merit decrease at that ρ while it buys feasibility; then steer ρ up just enough that half
    /// the feasibility progress pays for the cost rise (Byrd, Nocedal & Waltz 2008). Only from an
    /// infeasible iterate: at a feasible one (max h ≤ ε_feas) the "progress" is round-off
    /// (violations of 1e-13 were seen), and dividing a cost rise by it would raise ρ by orders of
    /// magnitude for nothing.
    fn steer_penalty(&mut self, sol: &SubproblemSolution, lin_h: &[f64], quad: f64) {
        let zmax = sol.duals.iter().copied().fold(0.0, f64::max);
        self.z_last = zmax;
        self.rho = self.rho.max(2.0 * zmax);
        let progress = violation(&self.cur.h) - violation(lin_h);
        let cost_rise = self.ctx.cost(&sol.s) + quad - self.ctx.cost(&self.cur.s);
        if cost_rise >= 0.5 * self.rho * progress
            && progress > 0.0
            && self.cur.max_violation() > self.settings.feasibility_tol
        {
            self.rho = 2.0 * cost_rise / progress;
        }
    }

    /// Ends the solve when the step is negligible and the region does not bind: optimal at a
    /// feasible iterate, (locally) infeasible where even the slack-using phases make no progress.
    fn stop_test(&mut self, iter: usize, step: &Step, p: &Prediction) -> bool {
        let small = p.pred <= p.tiny || p.step <= self.settings.step_tol;
        if !small || p.tr_binds {
            return false;
        }
        if self.feasible() {
            self.out.status = Status::Optimal;
            self.out.message = format!("converged in {iter} SCP iterations");
            self.out.duals = Some(step.sol.duals.clone());
            return true;
        }
        if !step.slack_used {
            return false;
        }
        let cons = self.ctx.problem.constraints();
        let bad = violated(&self.cur.h, self.settings.feasibility_tol);
        self.out.status = Status::Infeasible;
        self.out.message = format!(
            "SCP stalled at a point where no step reduces the linearised violation (local \
             infeasibility; the tightest design is feasible, so the bound model is not monotone in \
             t): {}",
            bad.iter()
                .map(|&j| format!(
                    "'{}' normalised violation {:.3e}",
                    cons[j].name, self.cur.h[j]
                ))
                .collect::<Vec<_>>()
                .join("; ")
        );
        self.out.binding = bad;
        true
    }

    /// Evaluates the bounds at the step's end and rates it, with a second-order correction where
    /// that may save it.
    fn try_step(
        &mut self,
        region: &Region,
        sol: SubproblemSolution,
        p: &Prediction,
    ) -> Result<Trial, AllocError> {
        let point = match self.at.point(&sol.s) {
            Ok(point) => point,
            // A bound model that gives NaN or ∞ at a trial point rejects the step (the region
            // shrinks and the iterate stays), instead of ending the solve.
            Err(AllocError::NonFiniteValue { .. } | AllocError::NonFiniteGradient { .. }) => {
                return Ok(Trial {
                    point: self.cur.clone(),
                    ratio: f64::NEG_INFINITY,
                    d: p.d.clone(),
                    duals: sol.duals,
                    soc_tried: false,
                });
            }
            Err(e) => return Err(e),
        };
        let ratio = p.ratio(self.merit(&point));
        let mut trial = Trial {
            point,
            ratio,
            d: p.d.clone(),
            duals: sol.duals,
            soc_tried: false,
        };
        self.second_order_correction(region, p, &mut trial)?;
        Ok(trial)
    }

    /// Second-order correction (Fletcher 1982; Nocedal & Wright §15.5): when the step is rejected
    /// because the bounds' curvature makes the trial more infeasible than linearised, shift the
    /// linearisation by the observed error h(s⁺) − [h(sᵏ) + a·d] and re-solve once; the corrected
    /// step replaces the trial if it is accepted. A failed solve leaves the trial as it is.
    fn second_order_correction(
        &mut self,
        region: &Region,
        p: &Prediction,
        trial: &mut Trial,
    ) -> Result<(), AllocError> {
        let m = self.cur.h.len();
        let curvature_error: Vec<f64> = (0..m).map(|j| trial.point.h[j] - p.lin_h[j]).collect();
        if !(trial.ratio < self.settings.accept_ratio
            && self.settings.second_order_correction
            && curvature_error
                .iter()
                .zip(&trial.point.h)
                .any(|(&e, &h)| e > 0.0 && h > 0.0))
        {
            return Ok(());
        }
        let h_soc: Vec<f64> = (0..m).map(|j| self.cur.h[j] + curvature_error[j]).collect();
        trial.soc_tried = true;
        let data = self.subproblem(region, Mode::Elastic(region.price), &h_soc);
        let sub = subproblem::solve(&data, self.tol);
        if let Ok(soc) = self.out.count(sub) {
            let t2 = self.at.point(&soc.s)?;
            let r2 = p.ratio(self.merit(&t2));
            if r2 >= self.settings.accept_ratio {
                trial.d = (0..soc.s.len()).map(|c| soc.s[c] - self.cur.s[c]).collect();
                trial.duals = soc.duals;
                trial.point = t2;
                trial.ratio = r2;
            }
        }
        Ok(())
    }

    /// Appends the iteration to the trace (when tracing).
    fn record(&mut self, iter: usize, p: &Prediction, trial: &Trial, capped: bool) {
        if !self.settings.trace {
            return;
        }
        self.out.trace.push(IterationRecord {
            iteration: iter,
            trust_radius: self.delta,
            penalty: self.rho,
            merit: p.phi,
            predicted_reduction: p.pred,
            ratio: trial.ratio,
            step: p.step,
            max_violation: self.cur.max_violation(),
            trial_max_violation: trial.point.max_violation(),
            phase: if capped { "capped" } else { "penalty" },
            second_order_correction: trial.soc_tried,
            accepted: trial.ratio >= self.settings.accept_ratio,
        });
    }

    /// Step acceptance and trust-region update (module docs); an accepted step without slack also
    /// updates `B`.
    fn accept(&mut self, trial: Trial, p: &Prediction, slack_used: bool, kinks: &[usize]) {
        let settings = self.settings;
        if trial.ratio >= settings.accept_ratio {
            // the branch left behind stays in the model
            self.bundle.add(kinks, &self.cur);
            let step = log_step(&self.cur.s, &trial.point.s);
            if trial.ratio >= settings.expand_ratio && step >= 0.9 * self.delta {
                self.delta = (2.0 * self.delta).min(settings.trust_radius_max);
            } else if trial.ratio < 0.25 {
                self.delta *= 0.5;
            }
            if settings.quasi_newton && !slack_used {
                self.update_curvature(&trial, kinks);
            }
            self.cur = trial.point;
            self.sub_failures = 0;
        } else {
            // the branch the trial point found joins the model
            self.bundle.add(kinks, &trial.point);
            self.delta = 0.25 * p.step.min(self.delta);
        }
    }

    /// Constraints whose bound has a kink between the iterate and the trial point (see
    /// [`bundle`]).
    fn kinks(&self, region: &Region, trial: &Trial) -> Vec<usize> {
        let lin_h = self.linearised(region, &trial.point.s);
        let step = log_step(&self.cur.s, &trial.point.s);
        Bundle::kinks(&self.cur, &trial.point, &lin_h, step)
    }

    /// Damped BFGS update of `B` with the accepted step `d` and
    /// `y = ∇_s Σ λ_j h_j (s⁺) − ∇_s Σ λ_j h_j (sᵏ)`, the sum over constraints without a kink on the
    /// step (a gradient jump is not curvature).
    fn update_curvature(&mut self, trial: &Trial, kinks: &[usize]) {
        let (cur, next) = (&self.cur, &trial.point);
        let smooth: Vec<usize> = (0..cur.h.len()).filter(|j| !kinks.contains(j)).collect();
        let y: Vec<f64> = (0..cur.s.len())
            .map(|c| {
                smooth
                    .iter()
                    .map(|&j| trial.duals[j] * (next.a[j][c] - cur.a[j][c]))
                    .sum()
            })
            .collect();
        self.qn.update(&trial.d, &y);
    }

    /// A trust region below `trust_radius_min` ends the solve as a numerical failure.
    fn region_collapsed(&mut self, iter: usize, p: &Prediction) -> bool {
        if self.delta < self.settings.trust_radius_min {
            self.out.status = Status::NumericalFailure;
            self.out.message = format!(
                "trust region collapsed to {:.3e} in SCP iteration {iter} (merit {:.9e}, max \
                 normalised violation {:.3e})",
                self.delta,
                p.phi,
                self.cur.max_violation()
            );
            return true;
        }
        false
    }

    fn iteration_limit(&mut self) {
        self.out.status = Status::IterationLimit;
        self.out.message = format!(
            "{} SCP iterations without convergence (max normalised violation {:.3e})",
            self.settings.max_iterations,
            self.cur.max_violation()
        );
    }
}

/// The merit penalty ρ is lowered at a feasible iterate only when it exceeds its target (the initial
/// rule relative to the current cost, or twice the last multiplier estimate) by this factor.
const PENALTY_RESET_FACTOR: f64 = 10.0;
/// At most this many penalty reductions per continuous solve.
const MAX_PENALTY_RESETS: usize = 8;
