//! Every catalogue grade and every process priced: the cheapest design that holds it, verified on
//! the true model, beside the chosen one.
//!
//! For choice `g` (a grade of a catalogue parameter, or a process of a process-selection one) the
//! allocation problem is solved again on the same surrogate bounds with that parameter restricted
//! to `g` (every other parameter free, catalogues enumerated as usual) and with the limits of the
//! verified solve's last round (the observed surrogate errors already taken out), warm-free. Its
//! optimum is checked by one verification round of the allocator's own
//! (`verify::verify_design`). The price of `g` is that optimum's cost when it holds on
//! the true model; otherwise the limit it breaks is named (its cheapest verified design would need
//! more rounds: not priced). The chosen choice's price is the verified allocation's cost.
//!
//! A grade the easiest-design judgement already rules out on the true model
//! ([`super::alternatives`]) is not solved again (no design with it meets the limits).
//!
//! True-model evaluations: at most [`priced_choices`] verification rounds.

use super::drawing::DrawingContext;
use super::outcome::{GradeAlternative, PricedChoice};
use crate::allocate::{
    allocate, AllocSettings, BoundSide, Catalogue, ParameterKind, Problem, Status,
    VerifiedAllocation,
};
use crate::study::error::AllocationError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind};

/// Choices priced per run at most: every grade and process but the chosen one of each parameter.
pub fn priced_choices(alloc: &AllocationStudy) -> u128 {
    alloc
        .tolerances
        .iter()
        .map(|p| match &p.kind {
            ToleranceKind::Catalogue(c) => c.grades.len().saturating_sub(1) as u128,
            ToleranceKind::Processes(ps) => ps.len().saturating_sub(1) as u128,
            ToleranceKind::Continuous { .. } => 0,
        })
        .sum()
}

/// The problem with parameter `i` restricted to choice `k` and the last round's limits.
fn restricted(
    problem: &Problem,
    verified: &VerifiedAllocation,
    i: usize,
    k: usize,
) -> Result<Problem, crate::allocate::SpecError> {
    let mut params = problem.parameters().to_vec();
    // a linked catalogue (one class per gear) is restricted with every member of its link
    if let ParameterKind::Catalogue(Catalogue { link: Some(l), .. }) = &params[i].kind {
        let l = l.clone();
        for q in params.iter_mut() {
            if let ParameterKind::Catalogue(c) = &mut q.kind {
                if c.link.as_deref() == Some(l.as_str()) {
                    c.grades = vec![c.grades[k].clone()];
                }
            }
        }
        let mut p = Problem::new(params, problem.constraints().to_vec())?;
        for (j, c) in verified.allocation.constraints.iter().enumerate() {
            p = p.with_limit_at(j, c.limit)?;
        }
        return Ok(p);
    }
    params[i].kind = match &params[i].kind {
        ParameterKind::Catalogue(c) => ParameterKind::Catalogue(Catalogue {
            grades: vec![c.grades[k].clone()],
            link: None,
        }),
        ParameterKind::Processes(ps) => ParameterKind::Processes(vec![ps[k].clone()]),
        // only choices are priced; a continuous parameter stays as it is
        k @ ParameterKind::Continuous { .. } => k.clone(),
    };
    let mut p = Problem::new(params, problem.constraints().to_vec())?;
    for (j, c) in verified.allocation.constraints.iter().enumerate() {
        p = p.with_limit_at(j, c.limit)?;
    }
    Ok(p)
}

/// The names of parameter `p`'s choices and the chosen one (`None` for a continuous parameter).
fn choices(
    p: &crate::study::spec::allocation::Toleranced,
    r: &crate::allocate::ToleranceResult,
) -> Option<(&'static str, Vec<String>, Option<String>)> {
    match &p.kind {
        ToleranceKind::Catalogue(c) => Some((
            "grade",
            c.grades.iter().map(|g| g.name.clone()).collect(),
            r.grade.clone(),
        )),
        ToleranceKind::Processes(ps) => Some((
            "process",
            ps.iter().map(|q| q.name.clone()).collect(),
            r.process.clone(),
        )),
        ToleranceKind::Continuous { .. } => None,
    }
}

/// Prices every choice (see the module docs); the true-model batches go to `evaluations`.
pub(crate) fn priced_alternatives(
    cx: &DrawingContext,
    settings: &AllocSettings,
    verified: &VerifiedAllocation,
    judged: &[GradeAlternative],
    evaluations: &mut Vec<(String, BatchStats)>,
) -> Result<Vec<PricedChoice>, AllocationError> {
    let mut out = Vec::new();
    if !verified.feasible {
        return Ok(out);
    }
    let chosen_cost = verified.allocation.design_cost;
    for (i, (p, r)) in cx
        .alloc
        .tolerances
        .iter()
        .zip(&verified.allocation.tolerances)
        .enumerate()
    {
        let Some((kind, names, chosen)) = choices(p, r) else {
            continue;
        };
        for (k, name) in names.iter().enumerate() {
            let mut priced = PricedChoice {
                parameter: p.key.clone(),
                kind,
                choice: name.clone(),
                chosen: chosen.as_ref() == Some(name),
                surrogate_cost: None,
                verified_cost: None,
                breaks: None,
                why: String::new(),
            };
            if priced.chosen {
                priced.verified_cost = Some(chosen_cost);
                priced.why = "the allocation's choice".into();
            } else if let Some(g) = judged
                .iter()
                .find(|g| g.parameter == p.key && &g.grade == name && !g.feasible)
            {
                priced.why = format!(
                    "ruled out: its easiest design breaks {} on the true model",
                    g.ruling_limit.as_deref().unwrap_or("a limit")
                );
            } else {
                price_one(cx, settings, verified, (i, k), &mut priced, evaluations)?;
            }
            out.push(priced);
        }
    }
    Ok(out)
}

/// Solves the problem restricted to choice `k` of parameter `i` and verifies its optimum.
fn price_one(
    cx: &DrawingContext,
    settings: &AllocSettings,
    verified: &VerifiedAllocation,
    (i, k): (usize, usize),
    priced: &mut PricedChoice,
    evaluations: &mut Vec<(String, BatchStats)>,
) -> Result<(), AllocationError> {
    let during = "pricing a catalogue grade or process";
    let problem =
        restricted(&cx.alloc.problem, verified, i, k).map_err(|e| AllocationError::Allocator {
            during,
            source: e.into(),
        })?;
    let a = allocate(&problem, cx.bounds, settings)
        .map_err(|source| AllocationError::Allocator { during, source })?;
    if a.status != Status::Optimal {
        priced.why = format!(
            "no design on the surrogate meets the limits ({:?})",
            a.status
        );
        return Ok(());
    }
    priced.surrogate_cost = Some(a.design_cost);
    let (centre, t): (Vec<f64>, Vec<f64>) = a
        .tolerances
        .iter()
        .map(|r| (r.nominal, r.half_width))
        .unzip();
    let stage = format!("price of {} {}", priced.kind, priced.choice);
    let found = super::verify::verify_design(
        cx.alloc,
        cx.surrogates,
        cx.bounds,
        &stage,
        &centre,
        &t,
        cx.evaluator,
        None,
    )
    .map_err(AllocationError::from)?;
    evaluations.extend(found.stats);
    priced.why = verdict(cx.alloc, &found.worst, a.design_cost, verified, priced);
    Ok(())
}

/// Why choice `priced` wins or loses against the allocation's design `verified`: the limit its
/// cheapest surrogate design (cost `cost`) breaks at the true-model worst values `worst`, or the
/// cost difference; records the broken limit or the verified cost in `priced`.
fn verdict(
    alloc: &AllocationStudy,
    worst: &[f64],
    cost: f64,
    verified: &VerifiedAllocation,
    priced: &mut PricedChoice,
) -> String {
    let short = crate::report::format_short;
    let broken = alloc
        .constraints
        .iter()
        .zip(worst)
        .find(|(c, &w)| match c.bound {
            BoundSide::Upper => w > c.limit,
            BoundSide::Lower => w < c.limit,
        });
    let chosen = verified.allocation.design_cost;
    match broken {
        Some((c, w)) => {
            priced.breaks = Some(c.name.clone());
            format!(
                "its cheapest surrogate design ({}) breaks {} on the true model (true worst {} vs limit {})",
                short(cost, 6),
                c.name,
                short(*w, 6),
                short(c.limit, 6)
            )
        }
        None => {
            priced.verified_cost = Some(cost);
            let d = cost - chosen;
            if d >= 0.0 {
                format!("costs {} more", short(d, 4))
            } else {
                format!(
                    "cheaper by {}: the allocation's choice is not the cheapest verified one",
                    short(-d, 4)
                )
            }
        }
    }
}
