//! The entry point: continuous SCP, exact enumeration of catalogue grades and processes, result
//! assembly.
//!
//! Mixed problems: with discrete parameters — catalogue ones choosing a grade, process-selection ones
//! choosing a process — the problem is solved for every choice `γ` (one option per discrete
//! parameter) with the continuous half-widths (those of continuous parameters, and those of process
//! parameters in their process's range and priced by its curve) optimised by SCP. The choices are
//! visited in increasing order of the lower bound `LB(γ) = Σ_p c_p(γ_p) + Σ_i C_i(t_max,i)` (grade
//! prices plus every continuous cost at its loosest, `C_i` and `t_max,i` those of the chosen process
//! for a process parameter; valid since every cost is non-increasing), and the visit stops as soon as
//! that bound reaches the best total found (branch and bound with a single level, exact for the
//! enumerated problem). Ties keep the first choice in lexicographic option order, so the result is
//! deterministic. A choice is infeasible when some constraint is violated with every tolerance at its
//! `t_min` (for a process parameter, the chosen process's own `t_min`).

use std::time::Instant;

use super::bounds::{BoundModel, Evaluator};
use super::choice::{Discrete, Range};
use super::degeneracy::{self, Optimum};
use super::error::AllocError;
use super::problem::{ParameterKind, Problem};
use super::result::{Allocation, ConstraintResult, Status, ToleranceResult};
use super::scp::{self, ScpContext, ScpOutcome};
use super::settings::{AllocSettings, Start};

/// Solves `problem` with the bound functions of `model`.
///
/// Returns an [`Allocation`] whose [`Status`] must be read: only `Optimal` carries an optimum
/// (`total_cost` is `Some` only then). Errors are reserved for bad input (settings, a model whose
/// constraint count differs from the problem's, NaN bounds) and failing models.
///
/// ```
/// use geartol::allocate::*;
/// // min Σ b_i/t_i² s.t. t₁ + t₂ ≤ 0.1
/// let p = |name: &str, b: f64| {
///     Parameter::continuous(name, "mm", 0.0, 1e-4, 0.1, CostModel::Power { a: 0.0, b, k: 2.0 })
/// };
/// let problem = Problem::new(vec![p("x", 1e-4), p("y", 8e-4)], vec![Constraint::upper("stack", 0.1)])
///     .unwrap();
/// let stack = FnBounds::new(1, |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
///     v[0] = t[0] + t[1];
///     g[0][0] = 1.0;
///     g[0][1] = 1.0;
///     Ok::<(), std::convert::Infallible>(())
/// });
/// let a = allocate(&problem, &stack, &AllocSettings::default()).unwrap();
/// assert_eq!(a.status, Status::Optimal);
/// // closed form: t_i ∝ b_i^(1/3) → t = (1/3, 2/3)·0.1, C* = (Σ b^(1/3))³/T² = 0.27
/// assert!((a.total_cost.unwrap() - 0.27).abs() < 1e-8);
/// assert!((a.tolerances[1].half_width - 0.2 / 3.0).abs() < 1e-6);
/// ```
pub fn allocate<M: BoundModel>(
    problem: &Problem,
    model: &M,
    settings: &AllocSettings,
) -> Result<Allocation, AllocError> {
    settings.validate()?;
    let start = Instant::now();
    let ev = Evaluator::new(problem, model)?;
    let discrete = Discrete::new(problem);
    let combos = discrete.ordered(settings.max_combinations)?;

    let mut visit = Visit::new(problem.constraints().len());
    for (k, (lower_bound, choice)) in combos.iter().enumerate() {
        if let Some((best_total, _, _)) = &visit.best {
            if lower_bound >= best_total {
                visit.pruned = combos.len() - k;
                break;
            }
        }
        let ctx = ScpContext::new(problem, &discrete.ranges(choice));
        let s_start = scaled_start(problem, &ctx, &settings.start)?;
        let (centre, base_hw) = discrete.box_for(choice);
        let out = scp::run(&ctx, &ev, &centre, &base_hw, &s_start, settings)?;
        let total = (out.status == Status::Optimal)
            .then(|| discrete.grade_cost(choice) + ctx.cost(&out.point.s));
        visit.record(choice, out, total);
    }

    let (choice, out, mut message) = visit.outcome(problem, &discrete);
    if visit.failed > 0 && out.status == Status::Optimal {
        message.push_str(&format!(
            "; warning: {} {}(s) ended without convergence, so the optimum over them is not \
             certain",
            visit.failed,
            combination_noun(&discrete)
        ));
    }
    let mut alloc = assemble(problem, &discrete, &choice, &out, settings, message);
    one_sided_where_degenerate(
        &mut alloc, problem, model, &discrete, &choice, &out, settings,
    )?;
    alloc.iterations = visit.iterations;
    alloc.bound_evaluations = ev.count();
    alloc.clarabel_time_s = visit.cl_time;
    alloc.clarabel_solves = visit.cl_solves;
    alloc.clarabel_iterations = visit.cl_iters;
    alloc.combinations_solved = visit.solved;
    alloc.combinations_pruned = visit.pruned;
    alloc.combinations_failed = visit.failed;
    alloc.wall_time_s = start.elapsed().as_secs_f64();
    Ok(alloc)
}

/// What the visit of the combinations has found so far: the best feasible one, what to report
/// when none is, and the totals over the SCP runs.
struct Visit {
    /// `(total cost, choice, outcome)` of the cheapest optimal combination.
    best: Option<(f64, Vec<usize>, ScpOutcome)>,
    /// Least-violated infeasible combination (for the report when nothing is feasible).
    least_bad: Option<(f64, Vec<usize>, ScpOutcome)>,
    /// First combination that ended without convergence.
    first_failure: Option<(Vec<usize>, ScpOutcome)>,
    /// In how many infeasible combinations each constraint is violated.
    violated_in: Vec<usize>,
    infeasible_combos: usize,
    solved: usize,
    pruned: usize,
    failed: usize,
    iterations: usize,
    cl_time: f64,
    cl_solves: usize,
    cl_iters: u64,
}

impl Visit {
    fn new(constraints: usize) -> Self {
        Visit {
            best: None,
            least_bad: None,
            first_failure: None,
            violated_in: vec![0usize; constraints],
            infeasible_combos: 0,
            solved: 0,
            pruned: 0,
            failed: 0,
            iterations: 0,
            cl_time: 0.0,
            cl_solves: 0,
            cl_iters: 0,
        }
    }

    /// Adds one solved combination; `total` is its total cost when it is optimal.
    fn record(&mut self, choice: &[usize], out: ScpOutcome, total: Option<f64>) {
        self.solved += 1;
        self.iterations += out.iterations;
        self.cl_time += out.clarabel_time_s;
        self.cl_solves += out.clarabel_solves;
        self.cl_iters += out.clarabel_iterations;
        match out.status {
            Status::Optimal => {
                let total = total.expect("an optimal combination has a total cost");
                if self.best.as_ref().is_none_or(|(b, _, _)| total < *b) {
                    self.best = Some((total, choice.to_vec(), out));
                }
            }
            Status::Infeasible => {
                self.infeasible_combos += 1;
                for &j in &out.binding {
                    self.violated_in[j] += 1;
                }
                let v = out.point.max_violation();
                if self.least_bad.as_ref().is_none_or(|(b, _, _)| v < *b) {
                    self.least_bad = Some((v, choice.to_vec(), out));
                }
            }
            Status::NumericalFailure | Status::IterationLimit => {
                self.failed += 1;
                if self.first_failure.is_none() {
                    self.first_failure = Some((choice.to_vec(), out));
                }
            }
        }
    }

    /// The combination to report and its message: the best feasible one; else the first that
    /// could not be decided (infeasibility is then not claimed); else the least violated one.
    fn outcome(
        &mut self,
        problem: &Problem,
        discrete: &Discrete<'_>,
    ) -> (Vec<usize>, ScpOutcome, String) {
        if let Some((_, choice, out)) = self.best.take() {
            let msg = out.message.clone();
            (choice, out, msg)
        } else if let Some((choice, out)) = self.first_failure.take() {
            let msg = out.message.clone();
            (choice, out, msg)
        } else if let Some((_, choice, mut out)) = self.least_bad.take() {
            let msg = if discrete.indices.is_empty() {
                out.message.clone()
            } else {
                infeasible_message(
                    problem,
                    discrete,
                    &self.violated_in,
                    self.infeasible_combos,
                    &mut out,
                )
            };
            (choice, out, msg)
        } else {
            unreachable!("at least one combination is always solved")
        }
    }
}

/// The message when no combination is feasible: it names the constraints violated in every
/// combination (and makes them `out`'s binding ones); if none is, those of the least violated
/// combination `out`.
fn infeasible_message(
    problem: &Problem,
    discrete: &Discrete<'_>,
    violated_in: &[usize],
    infeasible_combos: usize,
    out: &mut ScpOutcome,
) -> String {
    let what = combination_noun(discrete);
    let everywhere: Vec<usize> = (0..violated_in.len())
        .filter(|&j| violated_in[j] == infeasible_combos)
        .collect();
    let names = |js: &[usize]| {
        js.iter()
            .map(|&j| format!("'{}'", problem.constraints()[j].name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if everywhere.is_empty() {
        return format!(
            "no {what} is feasible (no single constraint fails in all \
             {infeasible_combos}); least violated combination: {}",
            out.message
        );
    }
    let all = match infeasible_combos {
        1 => "in the only combination".to_string(),
        n => format!("in all {n} combinations"),
    };
    let at = if discrete.kinds().1 {
        "t_min (its process's own t_min for a tolerance with processes)"
    } else {
        "t_min"
    };
    let text = format!(
        "no {what} is feasible; {} violated with every tolerance at {at} {all}; least \
         violated combination: {}",
        names(&everywhere),
        out.message
    );
    out.binding = everywhere;
    text
}

/// [`allocate`] starting from the given half-widths (one per parameter; catalogue entries ignored),
/// e.g. a previous solution. Used by the Pareto sweep and the verification loop.
pub fn allocate_from<M: BoundModel>(
    problem: &Problem,
    model: &M,
    settings: &AllocSettings,
    half_widths: &[f64],
) -> Result<Allocation, AllocError> {
    let s = AllocSettings {
        start: Start::HalfWidths(half_widths.to_vec()),
        ..settings.clone()
    };
    allocate(problem, model, &s)
}

fn scaled_start(
    problem: &Problem,
    ctx: &ScpContext<'_>,
    start: &Start,
) -> Result<Vec<f64>, AllocError> {
    let n = ctx.cont.len();
    Ok(match start {
        Start::Loosest => vec![1.0; n],
        Start::Tightest => ctx.s_min.clone(),
        Start::Geometric(f) => ctx.s_min.iter().map(|&s| s.powf(1.0 - f)).collect(),
        Start::HalfWidths(v) => {
            if v.len() != problem.parameters().len() {
                return Err(AllocError::Settings {
                    field: "start",
                    value: v.len() as f64,
                    reason: "needs one half-width per parameter",
                });
            }
            ctx.cont
                .iter()
                .enumerate()
                .map(|(c, &i)| (v[i] / ctx.t_max[c]).clamp(ctx.s_min[c], 1.0))
                .collect()
        }
    })
}

/// Flags the constraints of an optimum whose multiplier is not unique and gives them one-sided
/// derivatives of the optimal cost (see [`degeneracy`]); the discrete choice is held.
fn one_sided_where_degenerate<M: BoundModel>(
    alloc: &mut Allocation,
    problem: &Problem,
    model: &M,
    discrete: &Discrete<'_>,
    choice: &[usize],
    out: &ScpOutcome,
    settings: &AllocSettings,
) -> Result<(), AllocError> {
    let (Status::Optimal, Some(duals)) = (out.status, &out.duals) else {
        return Ok(());
    };
    let ranges = discrete.ranges(choice);
    let ctx = ScpContext::new(problem, &ranges);
    let active: Vec<bool> = alloc.constraints.iter().map(|c| c.active).collect();
    let flags = degeneracy::degenerate(&out.point, &ctx.s_min, duals, &active);
    if !flags.contains(&true) {
        return Ok(());
    }
    let (centre, base_hw) = discrete.box_for(choice);
    let optimum = Optimum {
        problem,
        model,
        ranges: &ranges,
        centre: &centre,
        base_hw: &base_hw,
        s: &out.point.s,
        cost: ctx.cost(&out.point.s),
    };
    for (j, c) in alloc.constraints.iter_mut().enumerate() {
        if flags[j] {
            c.shadow_price_degenerate = true;
            c.shadow_price_one_sided = Some(optimum.one_sided(j, settings)?);
        }
    }
    Ok(())
}

/// What the enumeration runs over, for messages.
fn combination_noun(discrete: &Discrete<'_>) -> &'static str {
    match discrete.kinds() {
        (true, true) => "grade/process combination",
        (false, true) => "process combination",
        _ => "catalogue combination",
    }
}

/// The [`Allocation`] of the chosen combination's SCP outcome (run statistics left at 0 for the
/// caller to fill).
fn assemble(
    problem: &Problem,
    discrete: &Discrete<'_>,
    choice: &[usize],
    out: &ScpOutcome,
    settings: &AllocSettings,
    message: String,
) -> Allocation {
    let ranges = discrete.ranges(choice);
    let ctx = ScpContext::new(problem, &ranges);
    let mut tolerances = tolerance_results(problem, discrete, choice, &ranges, &ctx, out);
    let total: f64 = tolerances.iter().map(|t| t.cost).sum();
    for t in &mut tolerances {
        t.cost_share = if total != 0.0 { t.cost / total } else { 0.0 };
    }
    let names = |js: &[usize]| -> Vec<String> {
        js.iter()
            .map(|&j| problem.constraints()[j].name.clone())
            .collect()
    };
    Allocation {
        status: out.status,
        message,
        binding_constraints: names(&out.binding),
        total_cost: (out.status == Status::Optimal).then_some(total),
        design_cost: total,
        tolerances,
        constraints: constraint_results(problem, &ctx, out, settings),
        pareto: Vec::new(),
        iterations: 0,
        bound_evaluations: 0,
        clarabel_solves: 0,
        clarabel_iterations: 0,
        clarabel_time_s: 0.0,
        wall_time_s: 0.0,
        combinations_solved: 0,
        combinations_pruned: 0,
        combinations_failed: 0,
        nonsmooth_constraints: names(&out.nonsmooth),
        trace: out.trace.clone(),
    }
}

/// Each parameter's half-width, grade or process and cost at the outcome (cost shares left at 0).
fn tolerance_results(
    problem: &Problem,
    discrete: &Discrete<'_>,
    choice: &[usize],
    ranges: &[Range<'_>],
    ctx: &ScpContext<'_>,
    out: &ScpOutcome,
) -> Vec<ToleranceResult> {
    let (centre, mut hw) = discrete.box_for(choice);
    for (c, &i) in ctx.cont.iter().enumerate() {
        hw[i] = ctx.t_max[c] * out.point.s[c];
    }
    let mut tolerances = Vec::with_capacity(problem.parameters().len());
    for (i, p) in problem.parameters().iter().enumerate() {
        let mut t = ToleranceResult {
            parameter: p.name.clone(),
            nominal: centre[i],
            half_width: hw[i],
            unit: p.unit.clone(),
            grade: None,
            process: None,
            cost: 0.0,
            cost_share: 0.0,
            t_min: None,
            t_max: None,
            cost_derivative: None,
        };
        if let ParameterKind::Catalogue(catalogue) = &p.kind {
            let g = &catalogue.grades[discrete.option(i, choice)];
            t.grade = Some(g.name.clone());
            t.cost = g.cost;
        } else if let Some(r) = ranges.iter().find(|r| r.index == i) {
            if let ParameterKind::Processes(ps) = &p.kind {
                t.process = Some(ps[discrete.option(i, choice)].name.clone());
            }
            t.cost = r.cost.value(hw[i]);
            t.t_min = Some(r.t_min);
            t.t_max = Some(r.t_max);
            t.cost_derivative = Some(r.cost.derivative(hw[i]));
        }
        tolerances.push(t);
    }
    tolerances
}

/// Each constraint's value, margin, activity and shadow price at the outcome.
fn constraint_results(
    problem: &Problem,
    ctx: &ScpContext<'_>,
    out: &ScpOutcome,
    settings: &AllocSettings,
) -> Vec<ConstraintResult> {
    problem
        .constraints()
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let g = out.point.g[j];
            let active = out.point.h[j] >= -settings.active_tol;
            let shadow = match (&out.duals, out.status) {
                // Complementary slackness: an inactive constraint's multiplier is 0. The interior-point
                // dual of a nearly active row is ≈ μ/slack (clarabel's residual), not a multiplier,
                // and would otherwise show as a small price on a constraint reported inactive.
                (Some(z), Status::Optimal) if active && z[j] != 0.0 => {
                    Some(-ctx.sign[j] * z[j] / ctx.scale[j])
                }
                (Some(_), Status::Optimal) => Some(0.0),
                _ => None,
            };
            ConstraintResult {
                name: c.name.clone(),
                unit: c.unit.clone(),
                speed_rpm: c.speed_rpm,
                bound: c.bound,
                limit: c.limit,
                value: g,
                margin: ctx.sign[j] * (c.limit - g),
                active,
                shadow_price: shadow,
                shadow_price_degenerate: false,
                shadow_price_one_sided: None,
            }
        })
        .collect()
}
