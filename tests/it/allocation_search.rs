//! The search from true-feasible designs (src/study/allocation/search.rs) on the rough-limit studies
//! of issue 23: each feasible one is verified and within 1 % of the cheapest design a true-model
//! grid search finds (tests/it/search_support), and the infeasible one is proven so on the true
//! model, per clearance group.

use crate::search_support::{grid_search, GridResult, TrueJudge};
use geartol::interval::NoProgress;
use geartol::study::allocation::{run_allocation, AllocationOutcome};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::presentation::allocation_report::status_word;
use geartol::study::spec::allocation::ToleranceKind;
use geartol::study::Study;
use std::path::{Path, PathBuf};

/// The grid's gear-mass half-widths [kg]: the cost table's break points.
const GEAR_MASS_LEVELS: [f64; 6] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.3];
/// The grid's half-backlash half-widths [µm].
const BACKLASH_LEVELS: [f64; 8] = [1.0, 2.0, 3.0, 4.5, 6.0, 8.0, 10.0, 12.0];
/// Sobol points per judged grid design (the studies' verification density).
const GRID_SOBOL: usize = 200;

fn study(name: &str) -> Study {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("studies/{name}.toml"));
    Study::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A cold cache per study, shared by its allocation and the grid search.
fn cold_cache(name: &str) -> Cache {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("allocation_search-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    Cache::new(dir)
}

fn run(s: &Study, cache: &Cache) -> AllocationOutcome {
    let a = s.allocation.as_ref().expect("allocates");
    run_allocation(s, a, &Evaluator::new(Some(cache), &NoProgress))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn grid(s: &Study, cache: &Cache) -> GridResult {
    let a = s.allocation.as_ref().expect("allocates");
    let mut judge = TrueJudge::new(s, a, cache, GRID_SOBOL);
    let g = grid_search(&mut judge, [&GEAR_MASS_LEVELS, &BACKLASH_LEVELS]);
    // the staircase judges at most 1 + 1 + 2·6 + 8 designs per group, 4 groups
    assert!(g.judged.len() <= 4 * (2 + 2 * 6 + 8), "{}", g.judged.len());
    let infeasible: Vec<_> = g.judged.iter().filter_map(|d| d.ruling.clone()).collect();
    eprintln!(
        "{}: grid judged {} designs ({} true-model points); best {:?}; violations {infeasible:?}",
        s.source.name,
        g.judged.len(),
        g.points,
        g.best()
    );
    g
}

/// The reported design is verified, and its cost is within 1 % of the grid's best.
fn assert_verified_and_tight(o: &AllocationOutcome, g: &GridResult) {
    let a = &o.verified.allocation;
    assert!(o.verified.feasible, "{}: {}", status_word(o), a.message);
    let v = &o.verified.verification;
    assert!(
        v.passed && v.max_violation.is_some_and(|x| x <= 0.0),
        "{}",
        v.message
    );
    let cost = a.total_cost.expect("verified cost");
    let best = g.best().expect("a feasible grid design");
    assert!(
        cost <= 1.01 * best.cost,
        "cost {cost} vs the true-model grid's best {} ({} {:?}), {} designs",
        best.cost,
        best.grade,
        best.half_widths,
        g.judged.len()
    );
}

#[test]
fn rough_limits_at_3000_and_4500_rpm_are_met_by_the_search() {
    let s = study("search-dte-3000-4500");
    let cache = cold_cache("search-dte-3000-4500");
    let o = run(&s, &cache);
    // the wide surrogates' first solve gave no verified design: the search found this one
    assert!(o.search.ran, "{}", o.search.message);
    assert_eq!(status_word(&o), "verified_local", "{}", o.search.message);
    assert_verified_and_tight(&o, &grid(&s, &cache));
}

#[test]
fn a_design_far_from_the_wide_surrogates_answer_is_found() {
    let s = study("search-dte-three-speeds");
    let cache = cold_cache("search-dte-three-speeds");
    let o = run(&s, &cache);
    assert!(o.search.ran, "{}", o.search.message);
    assert_eq!(status_word(&o), "verified_local", "{}", o.search.message);
    let g = grid(&s, &cache);
    assert_verified_and_tight(&o, &g);
    // only the widest group holds, and not at the loosest gear mass: the design is far from the
    // wide box's corner, where the first solve starts
    let best = g.best().expect("feasible");
    let grade = o.verified.allocation.tolerances[2].grade.clone();
    assert_eq!(grade.as_deref(), Some(best.grade.as_str()));
}

#[test]
fn an_infeasible_study_names_per_group_a_limit_the_true_model_violates_at_t_min() {
    let s = study("search-infeasible");
    let a = s.allocation.as_ref().expect("allocates");
    let cache = cold_cache("search-infeasible");
    let o = run(&s, &cache);
    assert_eq!(status_word(&o), "infeasible", "{}", o.search.message);
    assert!(o.search.proven_infeasible);
    let ToleranceKind::Catalogue(cat) = &a.tolerances[2].kind else {
        panic!("clearance groups")
    };
    let mut judge = TrueJudge::new(&s, a, &cache, GRID_SOBOL / 4);
    for g in &cat.grades {
        let label = format!("bearing_clearance_um {}", g.name);
        let c = o
            .search
            .candidates
            .iter()
            .find(|c| c.grades == label && c.design == "easiest")
            .unwrap_or_else(|| panic!("{label} not screened"));
        let limit = c.ruling_limit.as_deref().expect("a ruling limit");
        assert!(o.search.message.contains(&label) && o.search.message.contains(limit));
        // the test's own true-model evaluation of the easiest design of the group
        let (gc, gh) = g.centre_half_width(a.tolerances[2].nominal);
        let centre = [a.tolerances[0].nominal, a.tolerances[1].nominal, gc];
        let t = [c.half_widths[0], c.half_widths[1], gh];
        let worst = judge.worst(&centre, &t);
        let j = a
            .constraints
            .iter()
            .position(|d| d.name == limit)
            .expect("named limit");
        let d = &a.constraints[j];
        assert!(
            d.bound.sign() * (d.limit - worst[j]) < 0.0,
            "{label}: {limit} true worst {} against {}",
            worst[j],
            d.limit
        );
    }
}
