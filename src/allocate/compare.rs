//! A derivative-free cross-check of the SCP with argmin's Nelder–Mead, and a side-by-side report.
//!
//! Nelder–Mead (Nelder & Mead, *Comput. J.* 7 (1965) 308–313; argmin's implementation) minimises the
//! exact-penalty function over the continuous half-widths, with the catalogue grades and processes
//! fixed at the SCP's choice:
//!
//! ```text
//!   f(y) = Σ_i C_i(t_i(y)) + ρ Σ_j max(0, h_j(t(y))),    t_i(y) = t_min,i^(1−y_i) · t_max,i^(y_i),
//! ```
//!
//! with `y` clamped to `[0, 1]ⁿ` (a logarithmic map that puts all parameters on one scale) and
//! `ρ = penalty × max(C(t_min) − C(t_max), C(t_max), C_SCP, 10 max_j |λ_j|)`, above every multiplier
//! of the normalised constraints so that the penalty is exact; `relative_cost_gap` is reported only
//! when both end points are feasible. It is run from several deterministic starts — `y = 1` (loosest), `y = ½`, `y = 0`
//! (tightest), then Sobol points — and the best feasible end point is kept. It needs no gradients, so it
//! also checks the bound model's gradients indirectly: a gradient error shows up as the SCP ending
//! dearer than Nelder–Mead.
//!
//! **Budget.** The starts share a budget of `max_evaluations` evaluations of `f` (each one bound-model
//! evaluation): Nelder–Mead needs of the order of `10³·n` of them to converge in `n` dimensions, and a
//! bound-model evaluation of ten parameters costs far more than one of three. A start that reaches
//! the budget ends at the best point it has evaluated, later starts are not run, and the report says
//! so (`stopped_by_budget`): its end point is then an upper bound on what Nelder–Mead would reach.

use std::cell::{Cell, RefCell};
use std::time::Instant;

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use serde::Serialize;

use super::allocator::allocate;
use super::bounds::{BoundModel, Evaluator};
use super::choice::Discrete;
use super::error::AllocError;
use super::problem::Problem;
use super::result::Status;
use super::scp::{self, ScpContext};
use super::settings::AllocSettings;

/// Settings of the Nelder–Mead cross-check.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NelderMeadSettings {
    /// Number of starts (default 4: loosest, middle, tightest, one Sobol point).
    pub starts: usize,
    /// Iterations per start (default 3000).
    pub max_iters: u64,
    /// Stop when the standard deviation of the simplex's values is below this (default 1e-12).
    pub sd_tolerance: f64,
    /// Edge of the initial simplex in `y` (default 0.1).
    pub simplex_size: f64,
    /// Penalty relative to the larger of the cost range (tightest − loosest design), the SCP cost and
    /// 10 × the largest normalised multiplier of the SCP (default 1e3).
    pub penalty: f64,
    /// Evaluations of the penalised function over all starts (default 10,000; the default study's
    /// three tolerances need about 1,800).
    pub max_evaluations: usize,
}

impl Default for NelderMeadSettings {
    fn default() -> Self {
        NelderMeadSettings {
            starts: 4,
            max_iters: 3000,
            sd_tolerance: 1e-12,
            simplex_size: 0.1,
            penalty: 1e3,
            max_evaluations: 10_000,
        }
    }
}

/// One method's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodReport {
    /// `"scp"` or `"nelder_mead"`.
    pub method: String,
    /// SCP status, or `"optimal"`/`"infeasible"` for Nelder–Mead's best point by its feasibility.
    pub status: String,
    /// Total cost of the method's design.
    pub total_cost: f64,
    /// Max normalised violation of its design (≤ feasibility tolerance: feasible).
    pub max_violation: f64,
    /// Half-widths of all parameters.
    pub half_widths: Vec<f64>,
    /// Bound-model evaluations.
    pub bound_evaluations: usize,
    /// Iterations (SCP iterations; Nelder–Mead iterations summed over starts).
    pub iterations: usize,
    /// Wall time, s.
    pub time_s: f64,
    /// Whether the method stopped at its evaluation budget before converging (Nelder–Mead only).
    pub stopped_by_budget: bool,
}

/// SCP beside Nelder–Mead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodComparison {
    /// `[scp, nelder_mead]`.
    pub methods: Vec<MethodReport>,
    /// `(cost_NM − cost_SCP)/|cost_SCP|`: ≥ 0 when the SCP is at least as good.
    pub relative_cost_gap: f64,
}

struct Penalised<'a, 'b, M: BoundModel> {
    ctx: &'a ScpContext<'b>,
    ev: &'a Evaluator<'b, M>,
    centre: &'a [f64],
    base_hw: &'a [f64],
    rho: f64,
    error: RefCell<Option<AllocError>>,
    iters: Cell<usize>,
    /// Evaluations left in the budget, and whether a start has asked for more.
    left: Cell<usize>,
    budget_hit: Cell<bool>,
    /// The best `(f, y)` evaluated in the current start (its end point if the budget ends it).
    start_best: RefCell<Option<(f64, Vec<f64>)>>,
}

impl<M: BoundModel> Penalised<'_, '_, M> {
    fn s_of(&self, y: &[f64]) -> Vec<f64> {
        y.iter()
            .zip(&self.ctx.s_min)
            .map(|(&yi, &smin)| smin.powf(1.0 - yi.clamp(0.0, 1.0)))
            .collect()
    }
}

impl<M: BoundModel> CostFunction for Penalised<'_, '_, M> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, y: &Vec<f64>) -> Result<f64, ArgminError> {
        if self.left.get() == 0 {
            self.budget_hit.set(true);
            return Err(ArgminError::msg(BUDGET_REACHED));
        }
        self.left.set(self.left.get() - 1);
        let s = self.s_of(y);
        match scp::evaluate(self.ctx, self.ev, self.centre, self.base_hw, &s) {
            Ok(pt) => {
                let v =
                    self.ctx.cost(&s) + self.rho * pt.h.iter().map(|&x| x.max(0.0)).sum::<f64>();
                let mut best = self.start_best.borrow_mut();
                if best.as_ref().is_none_or(|(b, _)| v < *b) {
                    *best = Some((v, y.clone()));
                }
                Ok(v)
            }
            Err(e) => {
                let msg = e.to_string();
                self.error.borrow_mut().get_or_insert(e);
                Err(ArgminError::msg(msg))
            }
        }
    }
}

/// A start's end point `(f, y)`.
type EndPoint = (f64, Vec<f64>);

/// The message of the error that ends a start at the evaluation budget.
const BUDGET_REACHED: &str = "Nelder–Mead evaluation budget reached";

/// argmin's executor takes its problem by value; this lends it the penalised function.
struct Lend<'r, T>(&'r T);

impl<T: CostFunction> CostFunction for Lend<'_, T> {
    type Param = T::Param;
    type Output = T::Output;
    fn cost(&self, p: &Self::Param) -> Result<Self::Output, ArgminError> {
        self.0.cost(p)
    }
}

/// Runs the SCP ([`allocate`]) and the Nelder–Mead cross-check on the same problem and reports cost,
/// feasibility, bound evaluations and iterations of both.
pub fn compare_methods<M: BoundModel>(
    problem: &Problem,
    model: &M,
    settings: &AllocSettings,
    nm: &NelderMeadSettings,
) -> Result<MethodComparison, AllocError> {
    nm.validate()?;
    let t0 = Instant::now();
    let a = allocate(problem, model, settings)?;
    let scp_time = t0.elapsed().as_secs_f64();
    let scale: Vec<f64> = problem
        .constraints()
        .iter()
        .map(|c| c.effective_scale())
        .collect();
    let scp_report = MethodReport {
        method: "scp".into(),
        status: format!("{:?}", a.status).to_lowercase(),
        total_cost: a.design_cost,
        max_violation: max_violation(&a.constraints, &scale),
        half_widths: a.half_widths(),
        bound_evaluations: a.bound_evaluations,
        iterations: a.iterations,
        time_s: scp_time,
        stopped_by_budget: false,
    };

    let nm_report = nelder_mead(problem, model, settings, nm, &a, &scale)?;
    // A cost gap against an infeasible end point would compare the SCP with a design that does
    // not meet the limits.
    let gap = if a.status == Status::Optimal && nm_report.status == "optimal" {
        (nm_report.total_cost - a.design_cost) / a.design_cost.abs().max(1e-300)
    } else {
        f64::NAN
    };
    Ok(MethodComparison {
        methods: vec![scp_report, nm_report],
        relative_cost_gap: gap,
    })
}

/// Nelder–Mead from every start with the grades and processes of the SCP's design `a` held, and its
/// best end point's report.
fn nelder_mead<M: BoundModel>(
    problem: &Problem,
    model: &M,
    settings: &AllocSettings,
    nm: &NelderMeadSettings,
    a: &super::result::Allocation,
    scale: &[f64],
) -> Result<MethodReport, AllocError> {
    let t1 = Instant::now();
    let ev = Evaluator::new(problem, model)?;
    let discrete = Discrete::new(problem);
    let choice = discrete
        .choice_of(&a.tolerances)
        .expect("an allocation names a grade or process for every discrete parameter");
    let ctx = ScpContext::new(problem, &discrete.ranges(&choice));
    let centre: Vec<f64> = a.tolerances.iter().map(|t| t.nominal).collect();
    let base_hw = a.half_widths();
    let n = ctx.cont.len();
    let grade_cost = discrete.grade_cost(&choice);
    let f = Penalised {
        ctx: &ctx,
        ev: &ev,
        centre: &centre,
        base_hw: &base_hw,
        rho: penalty_weight(nm, &ctx, a, scale),
        error: RefCell::new(None),
        iters: Cell::new(0),
        left: Cell::new(nm.max_evaluations),
        budget_hit: Cell::new(false),
        start_best: RefCell::new(None),
    };
    let (best, stopped_by_budget) = if n > 0 {
        f.best_of_starts(nm)?
    } else {
        (None, false)
    };
    let s = match &best {
        Some((_, y)) => f.s_of(y),
        None => vec![1.0; n],
    };
    let pt = scp::evaluate(&ctx, &ev, &centre, &base_hw, &s)?;
    let hw = half_widths_at(&ctx, &base_hw, &s);
    let nm_viol = pt.max_violation();
    Ok(MethodReport {
        method: "nelder_mead".into(),
        status: feasibility_status(nm_viol, settings),
        total_cost: grade_cost + ctx.cost(&s),
        max_violation: nm_viol,
        half_widths: hw,
        bound_evaluations: ev.count(),
        iterations: f.iters.get(),
        time_s: t1.elapsed().as_secs_f64(),
        stopped_by_budget,
    })
}

/// The half-widths of the design whose continuous parameters sit at relative sizes `s`
/// (`t_max · s`), the discrete ones at `base_hw`.
fn half_widths_at(ctx: &ScpContext<'_>, base_hw: &[f64], s: &[f64]) -> Vec<f64> {
    let mut hw = base_hw.to_vec();
    for (c, &i) in ctx.cont.iter().enumerate() {
        hw[i] = ctx.t_max[c] * s[c];
    }
    hw
}

/// `"optimal"` when the true-bound violation `viol` is within the feasibility tolerance (at least
/// 1e-6), `"infeasible"` otherwise.
fn feasibility_status(viol: f64, settings: &AllocSettings) -> String {
    if viol <= settings.feasibility_tol.max(1e-6) {
        "optimal".into()
    } else {
        "infeasible".into()
    }
}

impl NelderMeadSettings {
    /// Rejects settings under which Nelder–Mead cannot run (no starts, a degenerate simplex, a
    /// penalty that is not a positive number, no evaluation budget).
    fn validate(&self) -> Result<(), AllocError> {
        if self.starts == 0 {
            return Err(AllocError::Settings {
                field: "starts",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        if !(self.simplex_size > 0.0 && self.simplex_size <= 1.0) {
            return Err(AllocError::Settings {
                field: "simplex_size",
                value: self.simplex_size,
                reason: "must be in (0, 1]",
            });
        }
        if !(self.penalty.is_finite() && self.penalty > 0.0) {
            return Err(AllocError::Settings {
                field: "penalty",
                value: self.penalty,
                reason: "must be finite and > 0",
            });
        }
        if self.max_evaluations == 0 {
            return Err(AllocError::Settings {
                field: "max_evaluations",
                value: 0.0,
                reason: "must be ≥ 1",
            });
        }
        Ok(())
    }
}

/// The largest normalised violation `max_j (−margin_j / scale_j)` of an allocation's constraints.
fn max_violation(cons: &[super::result::ConstraintResult], scale: &[f64]) -> f64 {
    cons.iter()
        .zip(scale)
        .map(|(c, s)| -c.margin / s)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The exact-penalty weight `ρ`.
///
/// The exact penalty must exceed every multiplier of the normalised constraints (|∂C*/∂h_j| =
/// |shadow price| × scale): scale ρ by the cost range the tolerances span (tightest against
/// loosest design) and by the SCP's multipliers, never by the loosest cost alone (tiny for
/// b/t² or exponential costs).
fn penalty_weight(
    nm: &NelderMeadSettings,
    ctx: &ScpContext<'_>,
    a: &super::result::Allocation,
    scale: &[f64],
) -> f64 {
    let n = ctx.cont.len();
    let (loosest, tightest) = (ctx.cost(&vec![1.0; n]), ctx.cost(&ctx.s_min));
    let multipliers = a
        .constraints
        .iter()
        .zip(scale)
        .filter_map(|(c, s)| c.shadow_price.map(|p| p.abs() * s))
        .fold(0.0, f64::max);
    let magnitude = (tightest - loosest)
        .abs()
        .max(loosest.abs())
        .max(a.design_cost.abs())
        .max(10.0 * multipliers);
    nm.penalty * if magnitude > 0.0 { magnitude } else { 1.0 }
}

/// The start points in `y`: loosest (`y = 1`), middle, tightest (`y = 0`), then Sobol points, `nm.starts`
/// in all.
fn start_points(n: usize, nm: &NelderMeadSettings) -> Vec<Vec<f64>> {
    let mut starts: Vec<Vec<f64>> = vec![vec![1.0; n], vec![0.5; n], vec![0.0; n]];
    let params = sobol::params::JoeKuoD6::minimal();
    // further starts from a Sobol sequence (Joe–Kuo D6 directions support up to 100 dimensions;
    // beyond that only the three deterministic starts are used)
    if n.max(2) <= sobol::SobolParams::max_dims(&params) {
        let mut sob = sobol::Sobol::<f64>::new(n.max(2), &params);
        while starts.len() < nm.starts {
            match sob.next() {
                Some(p) => starts.push(p[..n].to_vec()),
                None => break,
            }
        }
    }
    starts.truncate(nm.starts);
    starts
}

/// The initial simplex at `y0`: `y0` and one vertex per coordinate, stepped by `size` upwards, or
/// downwards where that would leave `[0, 1]`.
fn initial_simplex(y0: &[f64], size: f64) -> Vec<Vec<f64>> {
    let mut simplex = vec![y0.to_vec()];
    for c in 0..y0.len() {
        let mut v = y0.to_vec();
        v[c] = if v[c] + size <= 1.0 {
            v[c] + size
        } else {
            v[c] - size
        };
        simplex.push(v);
    }
    simplex
}

impl<M: BoundModel> Penalised<'_, '_, M> {
    /// Runs Nelder–Mead from every start until the budget ends one, and returns the best end point
    /// `(f, y)` and whether the budget stopped the runs.
    fn best_of_starts(
        &self,
        nm: &NelderMeadSettings,
    ) -> Result<(Option<EndPoint>, bool), AllocError> {
        let mut best: Option<EndPoint> = None;
        for y0 in start_points(self.ctx.cont.len(), nm) {
            let (end, stopped_by_budget) = self.run_start(&y0, nm)?;
            if let Some((c, y)) = end {
                if best.as_ref().is_none_or(|(b, _)| c < *b) {
                    best = Some((c, y));
                }
            }
            if stopped_by_budget {
                return Ok((best, true));
            }
        }
        Ok((best, false))
    }

    /// One Nelder–Mead run from `y0`: its end point `(f, y)` (the best point evaluated when the
    /// budget ends it) and whether the budget ended it.
    fn run_start(
        &self,
        y0: &[f64],
        nm: &NelderMeadSettings,
    ) -> Result<(Option<EndPoint>, bool), AllocError> {
        let solver = NelderMead::new(initial_simplex(y0, nm.simplex_size))
            .with_sd_tolerance(nm.sd_tolerance)
            .map_err(|e| AllocError::Argmin {
                message: e.to_string(),
            })?;
        self.start_best.replace(None);
        let res = Executor::new(Lend(self), solver)
            .configure(|st| st.max_iters(nm.max_iters))
            .run();
        if let Some(e) = self.error.borrow_mut().take() {
            return Err(e);
        }
        match res {
            Ok(res) => {
                let st = res.state();
                self.iters.set(self.iters.get() + st.get_iter() as usize);
                Ok((
                    st.get_best_param().map(|y| (st.get_best_cost(), y.clone())),
                    false,
                ))
            }
            Err(_) if self.budget_hit.get() => Ok((self.start_best.take(), true)),
            Err(e) => Err(AllocError::Argmin {
                message: e.to_string(),
            }),
        }
    }
}
