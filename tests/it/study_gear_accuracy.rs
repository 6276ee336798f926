//! studies/gear-accuracy.toml: ISO 1328 flank and runout classes of pinion and gear, the ISO 5753
//! clearance group and the centre-distance allowance chosen together. The allocation is verified
//! on the true model, and a brute force over every class/group combination on the true model
//! confirms that no cheaper combination holds.
//!
//! The brute force judges every other combination at the easiest design that would be cheaper than
//! the chosen one: the centre-distance allowance `t` at the smallest value (≥ t_min) where grades +
//! C(t) ≤ the chosen total. Every cheaper design of that combination has a larger allowance and so
//! a box containing this one: if a limit is violated at this box's 2^6 vertices (both speeds), no
//! cheaper design with the combination exists. The evaluations go through a cache in
//! `CARGO_TARGET_TMPDIR` (keyed like every geartol cache, so never stale).

use geartol::allocate::Status;
use geartol::interval::NoProgress;
use geartol::study::allocation::grade_cells::GradeCells;
use geartol::study::allocation::{planned, run_allocation, AllocationOutcome};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluate::{EvalContext, EvalKind};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::job::JobSize;
use geartol::study::presentation::allocation_report::chosen_classes;
use geartol::study::presentation::allocation_review::review;
use geartol::study::presentation::report_summary::summary;
use geartol::study::spec::allocation::{AllocationStudy, ToleranceKind};
use geartol::study::truth::{study_model, Batch};
use geartol::study::Study;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn cache() -> &'static Cache {
    static C: OnceLock<Cache> = OnceLock::new();
    C.get_or_init(|| Cache::new(Path::new(env!("CARGO_TARGET_TMPDIR")).join("gear-accuracy-cache")))
}

fn outcome() -> &'static (Study, AllocationOutcome) {
    static O: OnceLock<(Study, AllocationOutcome)> = OnceLock::new();
    O.get_or_init(|| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/gear-accuracy.toml");
        let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let a = s.allocation.clone().unwrap();
        let o = run_allocation(&s, &a, &Evaluator::new(Some(cache()), &NoProgress))
            .unwrap_or_else(|e| panic!("{e}"));
        (s, o)
    })
}

/// Every combination of catalogue grades a drawing can state: one grade index per tolerance (0 for
/// the continuous one), the entries linked to one gear's class (`Catalogue::link`) at the same
/// index.
fn combinations(a: &AllocationStudy) -> Vec<Vec<usize>> {
    let link = |i: usize| match &a.tolerances[i].kind {
        ToleranceKind::Catalogue(c) => c.link.clone(),
        _ => None,
    };
    let sizes: Vec<usize> = a
        .tolerances
        .iter()
        .map(|t| match &t.kind {
            ToleranceKind::Catalogue(c) => c.grades.len(),
            _ => 1,
        })
        .collect();
    let mut all = vec![vec![]];
    for (i, n) in sizes.into_iter().enumerate() {
        // a linked entry after the first of its link repeats that one's index
        let first = link(i).and_then(|l| (0..i).find(|&k| link(k).as_ref() == Some(&l)));
        all = all
            .into_iter()
            .flat_map(|c: Vec<usize>| {
                let ks: Vec<usize> = match first {
                    Some(k) => vec![c[k]],
                    None => (0..n).collect(),
                };
                ks.into_iter().map(move |k| {
                    let mut c = c.clone();
                    c.push(k);
                    c
                })
            })
            .collect();
    }
    all
}

/// The combination's grade cost and its box `[lo, hi]` per tolerance, the continuous one at `t`.
fn box_at(a: &AllocationStudy, combo: &[usize], t_cd: f64) -> (f64, Vec<(f64, f64)>) {
    let mut cost = 0.0;
    let bx = a
        .tolerances
        .iter()
        .zip(combo)
        .map(|(t, &k)| match &t.kind {
            ToleranceKind::Catalogue(c) => {
                let g = &c.grades[k];
                cost += g.cost;
                (g.lower.unwrap(), g.upper.unwrap())
            }
            ToleranceKind::Continuous { .. } => {
                let c = t.nominal + t.zone.shift() * t_cd;
                (c - t.zone.radius() * t_cd, c + t.zone.radius() * t_cd)
            }
            ToleranceKind::Processes(_) => panic!("no processes in this study"),
        })
        .collect();
    (cost, bx)
}

fn vertices(bx: &[(f64, f64)]) -> Vec<Vec<f64>> {
    (0..1usize << bx.len())
        .map(|m| {
            bx.iter()
                .enumerate()
                .map(|(i, &(lo, hi))| if m >> i & 1 == 1 { hi } else { lo })
                .collect()
        })
        .collect()
}

/// Per constraint, the true worst value over the vertices of `bx`.
fn true_worst(s: &Study, a: &AllocationStudy, bx: &[(f64, f64)]) -> Vec<f64> {
    let points = vertices(bx);
    let speeds = &s.model.speeds_rpm;
    let per_speed: Vec<Vec<_>> = speeds
        .iter()
        .map(|&rpm| {
            let batch = Batch {
                keys: a.tolerances.iter().map(|t| t.key.clone()).collect(),
                kind: EvalKind::Response,
                channels: vec![],
                series_stride: 1,
            };
            let ctx = EvalContext::new(study_model(s, batch), rpm);
            let (recs, _) =
                Evaluator::new(Some(cache()), &NoProgress).evaluate(&ctx, &points, "brute force");
            recs.into_iter()
                .map(|r| r.unwrap_or_else(|e| panic!("{e}")))
                .collect()
        })
        .collect();
    a.constraints
        .iter()
        .map(|c| {
            let sign = c.bound.sign();
            per_speed[c.speed]
                .iter()
                .map(|r| r.output(c.output).expect("output defined"))
                .fold(f64::NEG_INFINITY, |w, v| w.max(sign * v))
                * sign
        })
        .collect()
}

#[test]
fn gear_classes_are_verified_and_no_cheaper_combination_holds() {
    let (s, o) = outcome();
    let a = s.allocation.as_ref().unwrap();
    let alloc = &o.verified.allocation;
    assert_eq!(alloc.status, Status::Optimal, "{}", alloc.message);
    assert!(
        o.verified.verification.passed,
        "{}",
        o.verified.verification.message
    );
    // One class per gear, named as a drawing calls it up, in results.json and the summary.
    let classes = chosen_classes(a, o);
    assert_eq!(classes.len(), 2);
    for (c, gear) in classes.iter().zip(["Pinion", "Gear"]) {
        let flank = format!("ISO 1328-1 class {}", c.class);
        let runout = format!("ISO 1328-2 class {}", c.class);
        assert_eq!(c.callout, format!("{gear}: {flank}"));
        assert_eq!(c.runout_callout.as_deref(), Some(runout.as_str()));
        for (key, grade) in c.parameters.iter().zip([&flank, &runout]) {
            let t = alloc
                .tolerances
                .iter()
                .find(|t| t.parameter == *key)
                .unwrap();
            assert_eq!(t.grade.as_deref(), Some(grade.as_str()), "{key}");
        }
        let price: f64 = c
            .parameters
            .iter()
            .map(|k| {
                alloc
                    .tolerances
                    .iter()
                    .find(|t| t.parameter == *k)
                    .unwrap()
                    .cost
            })
            .sum();
        assert_eq!(
            c.cost, price,
            "the class is priced once, on its flank entry"
        );
    }
    let summary = summary(s, None, Some((a, o, &review(a, o))), &[]);
    let text = summary.paragraphs.join("\n");
    for c in &classes {
        assert!(text.contains(&c.callout), "{text}");
    }
    let chosen_cost = alloc.total_cost.unwrap();
    let cd = a
        .tolerances
        .iter()
        .position(|t| t.key == "centre_distance_mm")
        .unwrap();
    let ToleranceKind::Continuous { t_min, t_max, cost } = &a.tolerances[cd].kind else {
        panic!("centre distance is continuous");
    };
    let chosen = geartol_choice(a, alloc);

    let combos = combinations(a);
    // 4 classes per gear (flanks and runout together), 2 clearance groups; the allocator visited
    // (solved or pruned) exactly these.
    assert_eq!(combos.len(), 4 * 4 * 2);
    assert_eq!(
        alloc.combinations_solved + alloc.combinations_pruned,
        combos.len()
    );
    let mut table = Vec::new();
    let mut holds_cheaper = Vec::new();
    let mut judged = 0;
    for combo in combos.iter().filter(|c| **c != chosen) {
        let grades = box_at(a, combo, *t_max).0;
        // Cheaper than the chosen design needs C(t) < chosen − grades, i.e. t > t*.
        let budget = chosen_cost - grades;
        if cost.value(*t_max) >= budget {
            table.push(format!("{combo:?} grades {grades}: never cheaper"));
            continue;
        }
        let t = (*t_min).max(bisect_cost(cost, budget, *t_min, *t_max));
        judged += 1;
        // The box at t_min lies inside the one at t (and its vertices are shared by many
        // combinations): a limit violated there rules the combination out at once.
        let (mut holds, mut worst) = judge(s, a, &box_at(a, combo, *t_min).1);
        if holds && t > *t_min {
            (holds, worst) = judge(s, a, &box_at(a, combo, t).1);
        }
        table.push(format!(
            "{combo:?} grades {grades} at t = {t:.5}: holds {holds}, worst {worst:.3?}"
        ));
        if holds {
            holds_cheaper.push(format!("{combo:?} at t = {t}"));
        }
    }
    println!(
        "chosen {chosen:?} at {chosen_cost}; {judged} judged\n{}",
        table.join("\n")
    );
    assert!(
        holds_cheaper.is_empty(),
        "cheaper combinations hold at their easiest design than the chosen ({chosen_cost}): {holds_cheaper:?}"
    );
}

#[test]
fn the_job_size_counts_the_linked_cells_the_surrogates_are_built_on() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/gear-accuracy.toml");
    let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let a = s.allocation.as_ref().unwrap();
    let cells = GradeCells::new(a).len();
    assert_eq!(cells, combinations(a).len());
    assert_eq!(cells, 4 * 4 * 2, "linked: not 4⁴ × 2 = 512");
    let built = planned(&s, a).unwrap_or_else(|e| panic!("{e}")).len() as u128;
    assert_eq!(JobSize::of(&s).unwrap().planned(), built);
}

/// Whether every limit holds at the vertices of `bx`, and the true worst values.
fn judge(s: &Study, a: &AllocationStudy, bx: &[(f64, f64)]) -> (bool, Vec<f64>) {
    let worst = true_worst(s, a, bx);
    let holds = a
        .constraints
        .iter()
        .zip(&worst)
        .all(|(c, w)| c.bound.sign() * (w - c.limit) <= 0.0);
    (holds, worst)
}

/// The grade indices the allocation chose (0 for the continuous tolerance).
fn geartol_choice(a: &AllocationStudy, alloc: &geartol::allocate::Allocation) -> Vec<usize> {
    a.tolerances
        .iter()
        .zip(&alloc.tolerances)
        .map(|(t, r)| match &t.kind {
            ToleranceKind::Catalogue(c) => {
                let name = r.grade.as_deref().expect("a grade");
                c.grades.iter().position(|g| g.name == name).unwrap()
            }
            _ => 0,
        })
        .collect()
}

/// The smallest t in [lo, hi] with C(t) ≤ budget (C decreasing), by bisection; `hi` if none smaller.
fn bisect_cost(cost: &geartol::allocate::CostModel, budget: f64, lo: f64, hi: f64) -> f64 {
    if cost.value(lo) <= budget {
        return lo;
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if cost.value(m) <= budget {
            b = m;
        } else {
            a = m;
        }
    }
    b
}
