//! A true-model grid search of a catalogue allocation, independent of the allocator: the reference
//! the search from true-feasible designs (src/study/allocation/search.rs) is held to.
//!
//! The grid is every combination of the given half-width levels of the continuous tolerances and
//! every grade of the catalogue. A design is *feasible* when every worst-case limit holds at its
//! box's 2^m vertices and `sobol` Sobol points (the allocator's verification points,
//! [`verification_points`]) at every constrained speed — the verification's own test, so a design
//! feasible here is one verification would pass.
//!
//! The search exploits two monotonicities instead of evaluating the whole grid: the cost falls as
//! each half-width grows, and a wider box contains a narrower one, so its worst case is no better.
//! First every grade's cheapest design (every tolerance loosest) is judged, cheapest grade first,
//! while it costs less than the best feasible design found so far. Then, per grade whose cheapest
//! design failed: the grade is skipped when that design costs no less than the best so far, or when
//! its easiest design (every tolerance tightest) is infeasible; otherwise, for two continuous tolerances, the feasible frontier is
//! walked as a staircase (for each level of the first tolerance from loose to tight, the loosest
//! feasible level of the second, which can only grow as the first tightens), at most
//! `n1 + n2` designs per grade. Every design's cost, feasibility and point count is recorded.

use geartol::allocate::BoundSide;
use geartol::interval::NoProgress;
use geartol::study::allocation::verification_points;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluate::{EvalContext, EvalKind};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::spec::allocation::{boxes, AllocationStudy, ToleranceKind};
use geartol::study::spec::output::Output;
use geartol::study::truth::{study_model, Batch};
use geartol::study::Study;

/// One judged design of the grid.
#[derive(Debug, Clone)]
pub struct GridDesign {
    /// Per tolerance (problem order): the half-width of a continuous one, the grade's of a catalogue.
    pub half_widths: Vec<f64>,
    pub grade: String,
    pub cost: f64,
    pub feasible: bool,
    /// The most violated limit and its true worst value (infeasible designs).
    pub ruling: Option<(String, f64)>,
}

/// The grid search's result.
#[derive(Debug, Clone)]
pub struct GridResult {
    pub judged: Vec<GridDesign>,
    /// True-model points evaluated (every speed, every judged design).
    pub points: usize,
}

impl GridResult {
    /// The cheapest feasible design.
    pub fn best(&self) -> Option<&GridDesign> {
        self.judged
            .iter()
            .filter(|d| d.feasible)
            .min_by(|a, b| a.cost.total_cmp(&b.cost))
    }
}

/// The true model at the constrained speeds of a study, as the allocation evaluates it (same
/// contexts, so the cache answers points the allocation already evaluated).
pub struct TrueJudge<'a> {
    alloc: &'a AllocationStudy,
    /// Per constrained speed: its context and outputs; per constraint: (speed slot, output index).
    speeds: Vec<(EvalContext, Vec<Output>)>,
    sites: Vec<(usize, usize)>,
    cache: &'a Cache,
    sobol: usize,
    pub points: usize,
}

impl<'a> TrueJudge<'a> {
    pub fn new(
        study: &'a Study,
        alloc: &'a AllocationStudy,
        cache: &'a Cache,
        sobol: usize,
    ) -> Self {
        let mut speeds: Vec<(usize, Vec<Output>)> = Vec::new();
        let mut sites = Vec::new();
        for c in &alloc.constraints {
            assert!(c.probability.is_none(), "worst-case limits only");
            let slot = speeds
                .iter()
                .position(|s| s.0 == c.speed)
                .unwrap_or_else(|| {
                    speeds.push((c.speed, Vec::new()));
                    speeds.len() - 1
                });
            let outs = &mut speeds[slot].1;
            let k = outs.iter().position(|o| *o == c.output).unwrap_or_else(|| {
                outs.push(c.output);
                outs.len() - 1
            });
            sites.push((slot, k));
        }
        let speeds = speeds
            .into_iter()
            .map(|(i, outputs)| {
                let batch = Batch {
                    keys: alloc.tolerances.iter().map(|t| t.key.clone()).collect(),
                    kind: if outputs.iter().all(Output::is_natural_frequency) {
                        EvalKind::Modes
                    } else {
                        EvalKind::Response
                    },
                    channels: vec![],
                    series_stride: 1,
                };
                let ctx = EvalContext::new(study_model(study, batch), study.model.speeds_rpm[i]);
                (ctx, outputs)
            })
            .collect();
        TrueJudge {
            alloc,
            speeds,
            sites,
            cache,
            sobol,
            points: 0,
        }
    }

    /// Per constraint, the true worst value over the design's verification points.
    pub fn worst(&mut self, centre: &[f64], t: &[f64]) -> Vec<f64> {
        let (c, h) = boxes(self.alloc, centre, t);
        let pts = verification_points(&c, &h, self.sobol).expect("points");
        let mut values = Vec::new();
        for (ctx, outputs) in &self.speeds {
            let (recs, _) =
                Evaluator::new(Some(self.cache), &NoProgress).evaluate(ctx, &pts, "grid");
            self.points += pts.len();
            let v: Vec<Vec<f64>> = recs
                .into_iter()
                .map(|r| {
                    let r = r.unwrap_or_else(|e| panic!("{e}"));
                    outputs
                        .iter()
                        .map(|&o| r.output(o).expect("output"))
                        .collect()
                })
                .collect();
            values.push(v);
        }
        self.alloc
            .constraints
            .iter()
            .zip(&self.sites)
            .map(|(c, &(slot, k))| {
                let ys = values[slot].iter().map(|v| v[k]);
                match c.bound {
                    BoundSide::Upper => ys.fold(f64::NEG_INFINITY, f64::max),
                    BoundSide::Lower => ys.fold(f64::INFINITY, f64::min),
                }
            })
            .collect()
    }

    /// The design judged: feasible, and its most violated limit (normalised by the limit).
    pub fn judge(&mut self, centre: &[f64], t: &[f64]) -> (bool, Option<(String, f64)>) {
        let w = self.worst(centre, t);
        let ruling = self
            .alloc
            .constraints
            .iter()
            .zip(&w)
            .map(|(c, &w)| (c, w, c.bound.sign() * (c.limit - w) / c.limit.abs()))
            .filter(|x| x.2 < 0.0)
            .min_by(|a, b| a.2.total_cmp(&b.2))
            .map(|(c, w, _)| (c.name.clone(), w));
        (ruling.is_none(), ruling)
    }
}

/// The grid search of a study with two continuous tolerances and one catalogue (see the module
/// docs): `levels[i]` are the half-width levels of continuous tolerance `i`, increasing.
pub fn grid_search(judge: &mut TrueJudge, levels: [&[f64]; 2]) -> GridResult {
    let alloc = judge.alloc;
    let cont: Vec<usize> = (0..alloc.tolerances.len())
        .filter(|&i| matches!(alloc.tolerances[i].kind, ToleranceKind::Continuous { .. }))
        .collect();
    let cat = (0..alloc.tolerances.len())
        .find(|&i| matches!(alloc.tolerances[i].kind, ToleranceKind::Catalogue(_)))
        .expect("one catalogue");
    assert_eq!(cont.len(), 2, "two continuous tolerances");
    let ToleranceKind::Catalogue(catalogue) = &alloc.tolerances[cat].kind else {
        unreachable!()
    };
    let cost_of = |i: usize, t: f64| match &alloc.tolerances[i].kind {
        ToleranceKind::Continuous { cost, .. } => cost.value(t),
        _ => unreachable!(),
    };
    let (n1, n2) = (levels[0].len(), levels[1].len());
    let mut judged: Vec<GridDesign> = Vec::new();
    let mut one = |g: &geartol::allocate::Grade, i1: usize, i2: usize, judge: &mut TrueJudge| {
        let (gc, gh) = g.centre_half_width(alloc.tolerances[cat].nominal);
        let mut centre: Vec<f64> = alloc.tolerances.iter().map(|t| t.nominal).collect();
        let mut t = vec![0.0; centre.len()];
        (centre[cat], t[cat]) = (gc, gh);
        t[cont[0]] = levels[0][i1];
        t[cont[1]] = levels[1][i2];
        let cost = g.cost + cost_of(cont[0], t[cont[0]]) + cost_of(cont[1], t[cont[1]]);
        let (feasible, ruling) = judge.judge(&centre, &t);
        let d = GridDesign {
            half_widths: t,
            grade: g.name.clone(),
            cost,
            feasible,
            ruling,
        };
        judged.push(d.clone());
        d
    };
    // each grade's cheapest design (every continuous tolerance loosest), cheapest grades first
    let cheapest = |g: &geartol::allocate::Grade| {
        g.cost + cost_of(cont[0], levels[0][n1 - 1]) + cost_of(cont[1], levels[1][n2 - 1])
    };
    let mut grades: Vec<_> = catalogue.grades.iter().collect();
    grades.sort_by(|a, b| cheapest(a).total_cmp(&cheapest(b)));
    let mut best = f64::INFINITY;
    let mut open = Vec::new();
    for g in &grades {
        if cheapest(g) >= best {
            continue;
        }
        let d = one(g, n1 - 1, n2 - 1, judge);
        if d.feasible {
            best = best.min(d.cost); // no design of this grade is cheaper
        } else {
            open.push(*g);
        }
    }
    for g in open {
        if cheapest(g) >= best || !one(g, 0, 0, judge).feasible {
            continue; // no cheaper than the best, or ruled out at its easiest design
        }
        // staircase: i1 from loose to tight; `loosest` the loosest feasible level of the second
        // tolerance found so far, which a tighter first tolerance keeps (judged again all the same)
        let mut loosest: Option<usize> = None;
        for i1 in (0..n1).rev() {
            if let Some(k) = loosest {
                let d = one(g, i1, k, judge);
                if d.feasible {
                    best = best.min(d.cost);
                }
            }
            let mut next = loosest.map_or(0, |k| k + 1);
            while next < n2 {
                let d = one(g, i1, next, judge);
                if !d.feasible {
                    break;
                }
                best = best.min(d.cost);
                loosest = Some(next);
                next += 1;
            }
            if loosest == Some(n2 - 1) {
                break; // a tighter first tolerance at the same second one only costs more
            }
        }
    }
    GridResult {
        judged,
        points: judge.points,
    }
}
