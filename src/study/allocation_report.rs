//! The allocation's part of the report: results.json `"allocation"`, tables, figures and flags.

use super::allocation::AllocationStudy;
use super::allocation_run::AllocationOutcome;
use crate::allocate::{BoundSide, Status};
use crate::report::{
    AllocationData, BarSeries, Cell, ChosenDesign, Figure, FigureKind, Flag, ParetoData, Table,
    TornadoBar, TornadoData, ValidationData, ValidationPanel,
};
use serde_json::{json, Value};

/// Whether the allocation produced a verified, feasible design.
pub fn feasible(o: &AllocationOutcome) -> bool {
    o.verified.feasible
}

/// The status word of the allocation: the allocator's, or `unverified` when the surrogate optimum
/// failed its true-model verification.
pub fn status_word(o: &AllocationOutcome) -> &'static str {
    match o.verified.allocation.status {
        Status::Optimal if o.verified.verification.passed => "optimal",
        Status::Optimal => "unverified",
        Status::Infeasible => "infeasible",
        Status::NumericalFailure => "numerical_failure",
        Status::IterationLimit => "iteration_limit",
    }
}

/// results.json `"allocation"` (the required keys first).
pub fn json(alloc: &AllocationStudy, o: &AllocationOutcome) -> Value {
    let a = &o.verified.allocation;
    let v = &o.verified.verification;
    let samples_per_round = o.samples.iter().filter(|s| s.round == 1).count();
    json!({
        "status": status_word(o),
        "total_cost": if feasible(o) { json!(a.total_cost) } else { Value::Null },
        "design_cost": a.design_cost,
        "message": a.message,
        "binding_constraints": a.binding_constraints,
        "tolerances": a.tolerances,
        "constraints": a.constraints.iter().map(|c| {
            let vc = v.constraints.iter().find(|x| x.name == c.name);
            let def = alloc.constraints.iter().find(|d| d.name == c.name);
            json!({
                "name": c.name,
                "output": def.map(|d| d.output.clone()),
                "unit": c.unit,
                "speed_rpm": c.speed_rpm,
                "bound": c.bound,
                "limit": vc.map_or(c.limit, |x| x.limit),
                "surrogate_limit": c.limit,
                "surrogate_bound": c.value,
                "true_worst": vc.map(|x| x.true_value),
                "true_margin": vc.map(|x| x.true_margin),
                "active": c.active,
                "shadow_price": c.shadow_price,
                "reason": def.map(|d| d.reason.clone()),
            })
        }).collect::<Vec<_>>(),
        "verification": {
            "samples": o.samples.len(),
            "samples_per_round": samples_per_round,
            "max_violation": v.max_violation,
            "passed": v.passed,
            "rounds": v.rounds,
            "message": v.message,
            "constraints": v.constraints,
            "history": v.history,
            "refit_check": o.refit,
        },
        "pareto": o.pareto.as_ref().map_or(json!([]), |p| json!(p.points)),
        "pareto_constraint": alloc.pareto.as_ref().map(|p| p.0.clone()),
        "pareto_monotone_violations": o.pareto.as_ref().map(|p| json!(p.violations)),
        "method_comparison": o.comparison,
        "grid_search": o.grid,
        "tightest_uniform": o.tightest_uniform,
        "solver": {
            "iterations": a.iterations,
            "bound_evaluations": a.bound_evaluations,
            "clarabel_solves": a.clarabel_solves,
            "clarabel_iterations": a.clarabel_iterations,
            "clarabel_time_s": a.clarabel_time_s,
            "wall_time_s": a.wall_time_s,
        },
        "sensitivity": o.sensitivity,
        "surrogate_points_per_speed": o.surrogate_points_per_speed,
        "evaluations": o.evaluations.iter().map(|(l, s)| json!({"batch": l, "stats": s})).collect::<Vec<_>>(),
        "fit_warnings": o.fit_warnings,
    })
}

/// Flags for the top of the report.
pub fn flags(o: &AllocationOutcome) -> Vec<Flag> {
    let mut f = Vec::new();
    let a = &o.verified.allocation;
    match status_word(o) {
        "optimal" => {}
        "unverified" => f.push(Flag::warning(format!(
            "the surrogate optimum did not pass true-model verification after {} round(s): {} — no design is reported as feasible",
            o.verified.verification.rounds, o.verified.verification.message
        ))),
        s => f.push(Flag::warning(format!("allocation status {s}: {} {}", a.message, a.binding_constraints.join(", ")))),
    }
    for r in o.refit.iter().filter(|r| r.margin < 0.0) {
        f.push(Flag::warning(format!(
            "{}: the verification samples meet the limit, but a surrogate refitted on them bounds it at {:.6} against the limit {:.6}",
            r.constraint, r.refit_bound, r.limit
        )));
    }
    for w in &o.fit_warnings {
        f.push(Flag::warning(format!("allocation surrogate fit: {w}")));
    }
    if let Some(p) = &o.pareto {
        for v in &p.violations {
            f.push(Flag::warning(format!("Pareto front not monotone: {v:?}")));
        }
    }
    f
}

/// Tables: allocation, constraints, verification rounds, method comparison.
pub fn tables(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<Table> {
    let a = &o.verified.allocation;
    let v = &o.verified.verification;
    let mut t = vec![Table {
        caption: format!(
            "Tolerance allocation — status {}, total cost {}",
            status_word(o),
            a.total_cost.map_or("—".into(), |c| format!("{c:.4}"))
        ),
        headers: [
            "parameter",
            "nominal",
            "± half-width",
            "unit",
            "grade",
            "cost",
            "share of cost [%]",
            "t_min",
            "t_max",
        ]
        .map(String::from)
        .to_vec(),
        rows: a
            .tolerances
            .iter()
            .map(|x| {
                vec![
                    Cell::from(x.parameter.clone()),
                    Cell::from(x.nominal),
                    Cell::from(x.half_width),
                    Cell::from(x.unit.clone()),
                    Cell::from(x.grade.clone()),
                    Cell::from(x.cost),
                    Cell::from(x.cost_share * 100.0),
                    Cell::from(x.t_min),
                    Cell::from(x.t_max),
                ]
            })
            .collect(),
        precision: 5,
        note: Some(
            "Costs are the study's cost models (illustrative unless replaced by shop data).".into(),
        ),
    }];
    t.push(Table {
        caption: "Constraints: interval bound over the allocated box against its limit".into(),
        headers: ["constraint", "speed [rpm]", "bound", "limit", "surrogate bound", "true worst (verification)", "true margin", "active", "shadow price [cost per unit of limit]", "why"].map(String::from).to_vec(),
        rows: a
            .constraints
            .iter()
            .map(|c| {
                let vc = v.constraints.iter().find(|x| x.name == c.name);
                let def = alloc.constraints.iter().find(|d| d.name == c.name);
                vec![
                    Cell::from(c.name.clone()),
                    Cell::from(c.speed_rpm),
                    Cell::from(match c.bound {
                        BoundSide::Upper => "upper ≤",
                        BoundSide::Lower => "lower ≥",
                    }),
                    Cell::from(vc.map_or(c.limit, |x| x.limit)),
                    Cell::from(c.value),
                    Cell::from(vc.map(|x| x.true_value)),
                    Cell::from(vc.map(|x| x.true_margin)),
                    Cell::from(if c.active { "yes" } else { "no" }),
                    Cell::from(c.shadow_price),
                    Cell::from(def.map(|d| d.reason.clone())),
                ]
            })
            .collect(),
        precision: 6,
        note: Some("Shadow price: d(total cost)/d(limit) from the duals of the final convex subproblem (negative for an upper limit: loosening it saves cost).".into()),
    });
    t.push(Table {
        caption: format!(
            "Verification on the true model: {} samples in {} round(s); max normalised violation {}",
            o.samples.len(),
            v.rounds,
            v.max_violation.map_or("—".into(), |x| format!("{x:.3e}"))
        ),
        headers: ["round", "status", "cost", "max violation (≤ 0 holds)"].map(String::from).to_vec(),
        rows: v
            .history
            .iter()
            .map(|h| vec![Cell::from(h.round), Cell::from(format!("{:?}", h.status)), Cell::from(h.total_cost), Cell::from(h.max_violation)])
            .collect(),
        precision: 5,
        note: Some("Each round evaluates the true model at the 2^m vertices and the low-discrepancy points of the optimal box, at every speed; a violated limit is tightened by the observed surrogate error and the problem re-solved.".into()),
    });
    let mut rows = vec![vec![
        Cell::from("SCP (clarabel)"),
        Cell::from(a.total_cost),
        Cell::from(a.bound_evaluations),
        Cell::from(a.iterations),
        Cell::from(a.wall_time_s),
    ]];
    if let Some(c) = &o.comparison {
        rows = c
            .methods
            .iter()
            .map(|m| {
                vec![
                    Cell::from(m.method.clone()),
                    Cell::from(m.total_cost),
                    Cell::from(m.bound_evaluations),
                    Cell::from(m.iterations),
                    Cell::from(m.time_s),
                ]
            })
            .collect();
    }
    if let Some(g) = &o.grid {
        rows.push(vec![
            Cell::from(format!(
                "grid search {}^m ({} feasible of {})",
                g.points_per_parameter, g.feasible, g.combinations
            )),
            Cell::from(g.best_cost),
            Cell::from(g.combinations),
            Cell::Empty,
            Cell::Empty,
        ]);
    }
    rows.push(vec![
        Cell::from(format!(
            "tightest uniform design ({})",
            if o.tightest_uniform.feasible_on_surrogate {
                "feasible"
            } else {
                "infeasible"
            }
        )),
        Cell::from(o.tightest_uniform.cost),
        Cell::Empty,
        Cell::Empty,
        Cell::Empty,
    ]);
    t.push(Table {
        caption: "Optimiser comparison on the surrogate (original limits)".into(),
        headers: [
            "method",
            "cost",
            "bound evaluations",
            "iterations",
            "wall time [s]",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        precision: 6,
        note: None,
    });
    t
}

/// Figures: allocation bars, Pareto front, constraint sensitivity tornado, verification scatter.
pub fn figures(alloc: &AllocationStudy, o: &AllocationOutcome) -> Vec<Figure> {
    let a = &o.verified.allocation;
    let mut figs = vec![Figure::new(
        "allocation",
        "Allocated half-widths as a share of each parameter's admissible range, and each parameter's share of the total cost.",
        FigureKind::Allocation(AllocationData {
            title: "Tolerance allocation".into(),
            x_label: "[%]".into(),
            categories: a.tolerances.iter().map(|x| x.parameter.clone()).collect(),
            series: vec![
                BarSeries {
                    label: "half-width / t_max".into(),
                    values: a.tolerances.iter().map(|x| x.t_max.map_or(100.0, |m| x.half_width / m * 100.0)).collect(),
                },
                BarSeries {
                    label: "share of cost".into(),
                    values: a.tolerances.iter().map(|x| x.cost_share * 100.0).collect(),
                },
            ],
            reference: None,
            value_digits: Some(1),
        }),
    )];
    if let (Some(p), Some((name, _))) = (&o.pareto, &alloc.pareto) {
        let front: Vec<(f64, f64)> = p
            .points
            .iter()
            .filter_map(|q| q.total_cost.map(|c| (q.limit, c)))
            .collect();
        let chosen = alloc
            .constraints
            .iter()
            .find(|c| c.name == *name)
            .and_then(|c| {
                a.total_cost.map(|cost| ChosenDesign {
                    x: c.limit,
                    y: cost,
                    label: "allocated design".into(),
                })
            });
        if front.len() >= 2 {
            figs.push(Figure::new(
                "pareto",
                format!("Minimum cost against the limit of {name} (surrogate optima; only the allocated design is verified on the true model)."),
                FigureKind::Pareto(ParetoData {
                    title: format!("Cost vs limit of {name}"),
                    x_label: format!("limit of {name} [{}]", alloc.constraints.iter().find(|c| c.name == *name).map_or("", |c| c.unit.as_str())),
                    y_label: "total cost".into(),
                    front,
                    dominated: vec![],
                    chosen,
                    front_label: None,
                }),
            ));
        }
    }
    let active: Vec<_> = a.constraints.iter().filter(|c| c.active).collect();
    if let Some(first) = active.first() {
        // Shadow prices of the active constraints as a tornado-style ranking.
        figs.push(Figure::new(
            "shadow_prices",
            format!("Shadow prices of the constraints (cost change per unit of limit); largest |price| first. The binding one is {}.", first.name),
            FigureKind::Tornado(TornadoData {
                title: "Which limits drive the cost".into(),
                x_label: "d(total cost)/d(limit) per unit".into(),
                nominal: 0.0,
                bars: a
                    .constraints
                    .iter()
                    .filter_map(|c| c.shadow_price.map(|s| TornadoBar { name: c.name.clone(), low: s.min(0.0), high: s.max(0.0) }))
                    .collect(),
                max_bars: Some(12),
                low_label: Some("tighter limit costs more".into()),
                high_label: Some("looser limit costs more".into()),
            }),
        ));
    }
    // Tornado: the most expensive constraint's bound against each tolerance alone (t_min … t_max).
    if let Some(top) = a.constraints.iter().filter(|c| c.active).max_by(|x, y| {
        x.shadow_price
            .unwrap_or(0.0)
            .abs()
            .total_cmp(&y.shadow_price.unwrap_or(0.0).abs())
    }) {
        let bars: Vec<TornadoBar> = o
            .sensitivity
            .iter()
            .filter(|s| s.constraint == top.name)
            .map(|s| TornadoBar {
                name: s.parameter.clone(),
                low: s.at_tightest - s.at_optimum,
                high: s.at_loosest - s.at_optimum,
            })
            .collect();
        if !bars.is_empty() {
            figs.push(Figure::new(
                "tornado",
                format!("Sensitivity of the bound of {} (the constraint with the largest shadow price) to each tolerance alone, from its tightest to its loosest value, the others at the optimum.", top.name),
                FigureKind::Tornado(TornadoData {
                    title: format!("What moves the bound of {}", top.name),
                    x_label: format!("change of the bound [{}]", top.unit),
                    nominal: 0.0,
                    bars,
                    max_bars: Some(12),
                    low_label: Some("tolerance at t_min".into()),
                    high_label: Some("tolerance at t_max".into()),
                }),
            ));
        }
    }
    // Surrogate vs true at the verification samples, one panel per speed-output (first 6).
    let mut panels = Vec::new();
    for (speed, outputs) in &o.speed_outputs {
        let mine: Vec<_> = o.samples.iter().filter(|s| s.speed_rpm == *speed).collect();
        for (oi, name) in outputs.iter().enumerate() {
            if panels.len() < 6 {
                panels.push(ValidationPanel {
                    output: format!("{name} @ {speed:.0} rpm"),
                    unit: String::new(),
                    truth: mine.iter().map(|s| s.true_values[oi]).collect(),
                    surrogate: mine.iter().map(|s| s.surrogate_values[oi]).collect(),
                });
            }
        }
    }
    if !panels.is_empty() {
        figs.push(Figure::new(
            "allocation_validation",
            "Allocation surrogate against the true model at every verification sample.",
            FigureKind::Validation(ValidationData {
                title: "Surrogate vs true model at the verification samples".into(),
                panels,
            }),
        ));
    }
    figs
}
