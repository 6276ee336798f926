//! The default allocation study (studies/default.toml, embedded in the binary): optimal and verified
//! on the true model, cheaper than the tightest uniform design and a 5³ grid search, shadow prices
//! equal to finite differences of the optimal cost, and unreachable limits reported as infeasible.

use geartol::allocate::{allocate, AllocSettings, BoundModel, Status};
use geartol::interval::NoProgress;
use geartol::study::allocation::StricterVerdict;
use geartol::study::allocation::{
    fit_surrogates, run_allocation, AllocationOutcome, AllocationSurrogates, SurrogateBounds,
};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::Study;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The default study's evaluation cache ([`crate::study_support::cache`]), emptied when first
/// opened, so the default allocation starts cold: it fills it and everything after reads the same
/// true-model evaluations from it instead of simulating them again. A failed or missed cache read
/// only costs time (the point is simulated), never changes a result.
fn cache() -> &'static Cache {
    crate::study_support::cache("default.toml")
}

/// The default allocation, run once per test binary (with a cold [`cache`]) and shared with the
/// other modules that read it ([`crate::study_support::allocation`]).
fn outcome() -> &'static (Study, AllocationOutcome) {
    crate::study_support::allocation("default.toml")
}

/// The default allocation's surrogates, fitted once per test binary to the design evaluations that
/// [`outcome`] left in the [`cache`].
fn surrogates() -> &'static AllocationSurrogates {
    static S: OnceLock<AllocationSurrogates> = OnceLock::new();
    S.get_or_init(|| {
        let (s, _) = outcome();
        let a = s.allocation.as_ref().unwrap();
        fit_surrogates(
            s,
            a,
            &Evaluator::new(Some(cache()), &NoProgress),
            &mut Vec::new(),
        )
        .unwrap()
    })
}

#[test]
fn default_study_is_optimal_verified_and_cheaper_than_the_alternatives() {
    let (_, o) = outcome();
    let a = &o.verified.allocation;
    assert_eq!(a.status, Status::Optimal, "{}", a.message);
    let v = &o.verified.verification;
    assert!(v.passed, "{}", v.message);
    let max_violation = v.max_violation.expect("verified");
    assert!(max_violation <= 0.0, "max violation {max_violation}");
    // Vertices + 200 Sobol points per speed per round.
    assert!(o.samples.len() >= 2 * (8 + 200));
    assert!(
        a.constraints.iter().any(|c| c.active),
        "no active constraint"
    );
    let cost = a.total_cost.expect("optimal");
    assert!(
        cost < o.tightest_uniform.cost,
        "{cost} vs uniform {}",
        o.tightest_uniform.cost
    );
    let grid = o.grid.as_ref().expect("grid search");
    let best = grid.best_cost.expect("a feasible grid point");
    assert!(cost <= best, "{cost} vs 5^3 grid best {best}");
    // The derivative-free cross-check agrees to 0.1 %.
    let cmp = o.comparison.as_ref().expect("comparison");
    assert!(
        cmp.relative_cost_gap.abs() < 1e-3,
        "SCP vs Nelder–Mead gap {}",
        cmp.relative_cost_gap
    );
}

#[test]
fn loosest_tolerances_are_infeasible() {
    let (s, _) = outcome();
    let a = s.allocation.as_ref().unwrap();
    let b = SurrogateBounds::new(a, surrogates()).unwrap();
    let centre: Vec<f64> = a.tolerances.iter().map(|t| t.nominal).collect();
    let tmax: Vec<f64> = a
        .problem
        .parameters()
        .iter()
        .map(|p| match &p.kind {
            geartol::allocate::ParameterKind::Continuous { t_max, .. } => *t_max,
            _ => unreachable!(),
        })
        .collect();
    let n = a.constraints.len();
    let (mut v, mut g) = (vec![0.0; n], vec![vec![0.0; tmax.len()]; n]);
    b.eval(&centre, &tmax, &mut v, &mut g).unwrap();
    let violated = a
        .constraints
        .iter()
        .zip(&v)
        .filter(|(c, x)| c.bound.sign() * (*x - c.limit) > 0.0)
        .count();
    assert!(
        violated >= 1,
        "the loosest tolerances should violate a limit: {v:?}"
    );
}

#[test]
fn pareto_front_is_monotone_and_shadow_prices_match_finite_differences() {
    let (s, o) = outcome();
    let p = o.pareto.as_ref().expect("pareto");
    assert!(p.points.len() >= 10);
    let costs: Vec<f64> = p
        .points
        .iter()
        .map(|q| q.total_cost.expect("feasible front"))
        .collect();
    for w in costs.windows(2) {
        assert!(
            w[1] <= w[0] + 1e-9 * w[0],
            "a looser limit costs more: {costs:?}"
        );
    }
    // Shadow prices on the surrogate problem: re-solve with each active limit moved by ±2e-5 relative
    // (small enough that no nearly-active constraint, e.g. the 1000 rpm centre-distance growth 0.007 µm
    // inside its limit, changes the active set: the price is a derivative at a fixed active set).
    let a = s.allocation.as_ref().unwrap();
    let b = SurrogateBounds::new(a, surrogates()).unwrap();
    let settings = AllocSettings::default();
    let base = allocate(&a.problem, &b, &settings).unwrap();
    for c in base.constraints.iter().filter(|c| c.active) {
        let h = 2e-5 * c.limit.abs();
        let up = allocate(
            &a.problem.with_limit(&c.name, c.limit + h).unwrap(),
            &b,
            &settings,
        )
        .unwrap();
        let dn = allocate(
            &a.problem.with_limit(&c.name, c.limit - h).unwrap(),
            &b,
            &settings,
        )
        .unwrap();
        let fd = (up.total_cost.unwrap() - dn.total_cost.unwrap()) / (2.0 * h);
        let sp = c.shadow_price.unwrap();
        assert!(
            (fd - sp).abs() <= 0.05 * sp.abs(),
            "{}: shadow price {sp} vs finite difference {fd}",
            c.name
        );
    }
}

#[test]
fn a_stricter_limit_is_priced_by_re_solving_or_shown_unreachable_on_the_true_model() {
    let (s, o) = outcome();
    let a = s.allocation.as_ref().unwrap();
    let active = o
        .verified
        .allocation
        .constraints
        .iter()
        .filter(|c| c.active);
    assert_eq!(o.stricter_limits.len(), active.count());
    // f5 1 % stricter (2534.4 Hz) is below the nominal design's own f5 (2541.75 Hz): unreachable,
    // shown by the true model at the easiest design, whose box every design's box contains.
    let f5 = o
        .stricter_limits
        .iter()
        .find(|p| p.constraint == "f5_below_2nd_mesh_harmonic_4000rpm")
        .expect("f5 binds");
    assert_eq!(f5.verdict, StricterVerdict::Unreachable, "{}", f5.statement);
    assert!((f5.stricter_limit - 2534.4).abs() < 1e-9);
    let best = f5.easiest_true_worst.expect("judged on the true model");
    assert!(best > f5.stricter_limit && f5.price.is_none(), "{f5:?}");
    assert!(f5
        .statement
        .starts_with("unreachable: every design reaches"));
    // the check stops at its first batch past the stricter limit: one batch at one speed
    assert_eq!(
        f5.easiest_samples,
        Some(geartol::study::allocation::SETTINGS.first_violation_batch)
    );
    let easiest: usize = o
        .evaluations
        .iter()
        .filter(|(l, _)| l.contains("easiest design (cost of a stricter limit)"))
        .map(|(_, b)| b.points)
        .sum();
    assert_eq!(Some(easiest), f5.easiest_samples);
    // The others are priced by a re-solve: the same surrogate problem, solved here from the default
    // start, at the verified limits and with the one limit 1 % stricter.
    let b = SurrogateBounds::new(a, surrogates()).unwrap();
    let settings = AllocSettings::default();
    let solved = o
        .verified
        .allocation
        .constraints
        .iter()
        .enumerate()
        .fold(a.problem.clone(), |p, (j, c)| {
            p.with_limit_at(j, c.limit).unwrap()
        });
    let base = allocate(&solved, &b, &settings)
        .unwrap()
        .total_cost
        .unwrap();
    let priced: Vec<_> = o
        .stricter_limits
        .iter()
        .filter(|p| p.verdict == StricterVerdict::Priced)
        .collect();
    assert_eq!(priced.len(), 2, "{:?}", o.stricter_limits);
    for p in priced {
        let j = a.problem.constraint_index(&p.constraint).unwrap();
        let c = &o.verified.allocation.constraints[j];
        let step = c.bound.sign() * 0.01 * p.limit.abs();
        let stricter = allocate(
            &solved.with_limit_at(j, c.limit - step).unwrap(),
            &b,
            &settings,
        )
        .unwrap()
        .total_cost
        .unwrap();
        let price = p.price.unwrap();
        assert!(price > 0.0, "{p:?}");
        assert!(
            (price - (stricter - base)).abs() <= 1e-6 * base,
            "{}: price {price} vs re-solve {}",
            p.constraint,
            stricter - base
        );
    }
}

#[test]
fn the_verified_design_is_not_below_its_fronts() {
    let (s, o) = outcome();
    let a = s.allocation.as_ref().unwrap();
    let cost = o.verified.allocation.total_cost.unwrap();
    let fronts: Vec<_> = o.pareto.iter().chain(&o.active_fronts).collect();
    assert!(
        fronts.len() >= 3,
        "the study's front and those of its active limits"
    );
    for f in fronts {
        let def = a
            .constraints
            .iter()
            .find(|d| d.name == f.constraint)
            .unwrap();
        assert!(f.monotone, "{}: {:?}", f.constraint, f.violations);
        // Every point at a limit at least as loose as the design's own costs no more than the
        // design (the design meets it on the true model): the design is on or above its front.
        for q in &f.points {
            let looser = def.bound.sign() * (q.limit - def.limit) >= 0.0;
            if looser {
                let c = q
                    .total_cost
                    .expect("a looser limit than a verified design's has a design");
                assert!(
                    c <= cost * (1.0 + 1e-9),
                    "{}: {q:?} above the design's {cost}",
                    f.constraint
                );
            }
        }
        // The active fronts hold a point at the design's own limit.
        if o.pareto
            .as_ref()
            .is_none_or(|p| p.constraint != f.constraint)
        {
            assert!(
                f.points.iter().any(|q| q.limit == def.limit),
                "{}",
                f.constraint
            );
        }
    }
}

#[test]
fn unreachable_limits_exit_3_naming_the_binding_constraint() {
    // f5 ≤ 2000 Hz cannot hold even at the tightest tolerances (nominal f5 ≈ 2542 Hz).
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/default.toml"))
            .unwrap();
    let text = text
        .replace("limit = 2560.0", "limit = 2000.0")
        .replace("name = \"default\"", "name = \"unreachable\"");
    let dir = std::env::temp_dir().join(format!("geartol-unreachable-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.toml"), text).unwrap();
    // Only a limit differs from the default study, so its surrogate design is the default one: the
    // shared cache, filled by the default allocation, spares the binary those simulations.
    let _ = outcome();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_geartol"))
        .current_dir(&dir)
        .arg("run")
        .arg("s.toml")
        .arg("--quiet")
        .arg("--cache-dir")
        .arg(cache().dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("infeasible") && err.contains("f5_below_2nd_mesh_harmonic_4000rpm"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("reports/unreachable/results.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(results["allocation"]["status"], "infeasible");
    assert!(results["allocation"]["total_cost"].is_null());
}

/// The ISO 5753 catalogue study's allocation, run once per test binary (through the [`cache`]).
fn catalogue_outcome() -> &'static (Study, AllocationOutcome) {
    static O: OnceLock<(Study, AllocationOutcome)> = OnceLock::new();
    O.get_or_init(|| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/catalogue-iso5753.toml");
        let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let a = s.allocation.clone().unwrap();
        let o = run_allocation(&s, &a, &Evaluator::new(Some(cache()), &NoProgress))
            .unwrap_or_else(|e| panic!("{e}"));
        (s, o)
    })
}

#[test]
fn catalogue_surrogates_are_fitted_per_grade() {
    // One surrogate per clearance group, each over its group's interval only
    // (src/study/allocation/grade_cells.rs): the union 0–36 µm spans the contact-loss regime change.
    let (s, o) = catalogue_outcome();
    let a = s.allocation.as_ref().unwrap();
    let sur = fit_surrogates(
        s,
        a,
        &Evaluator::new(Some(cache()), &NoProgress),
        &mut Vec::new(),
    )
    .unwrap();
    let geartol::study::spec::allocation::ToleranceKind::Catalogue(cat) = &a.tolerances[2].kind
    else {
        panic!("bearing clearance is a catalogue");
    };
    assert_eq!(sur.cells.len(), cat.grades.len());
    for (cell, g) in cat.grades.iter().enumerate() {
        assert_eq!(
            sur.cells.label(cell),
            format!("bearing_clearance_um {}", g.name)
        );
        for sp in &sur.speeds {
            let bx = sp.surrogate(cell).param_box();
            assert_eq!(
                (bx.lower()[2], bx.upper()[2]),
                (g.lower.unwrap(), g.upper.unwrap()),
                "{}",
                g.name
            );
            for l in 0..2 {
                let t = &a.tolerances[l];
                assert_eq!((bx.lower()[l], bx.upper()[l]), (t.box_lo, t.box_hi));
            }
        }
    }
    assert_eq!(
        o.surrogate_points_per_speed, sur.speeds[0].design_size,
        "every cell's design is counted"
    );
    // On the true model f1 does not depend on the backlash (`geartol modes` gives the same f1 at
    // 44, 50 and 56 µm). Fitted over one group, neither does the surrogate's bound: the backlash
    // tolerance from tightest to loosest moves it by less than 0.01 Hz, against several Hz for the
    // mass and the clearance group.
    let moved = |param: &str| {
        let x = o
            .sensitivity
            .iter()
            .find(|x| x.constraint == "f1_above_mesh_frequency" && x.parameter == param)
            .unwrap();
        (x.at_tightest - x.at_loosest).abs()
    };
    assert!(
        moved("half_backlash_um") < 0.01,
        "{}",
        moved("half_backlash_um")
    );
    assert!(moved("pinion_mass_kg") > 1.0, "{}", moved("pinion_mass_kg"));
    assert!(moved("bearing_clearance_um") > 1.0);
    // docs/allocation-method.md §8 quotes the chosen cell's f1 bound, its true worst, C2's
    // unfittable f1 and the local refit's costs of this study.
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/allocation-method.md"),
    )
    .unwrap();
    let f1 = o
        .verified
        .verification
        .constraints
        .iter()
        .find(|c| c.name == "f1_above_mesh_frequency")
        .unwrap();
    let c2 = o
        .conservative_bounds
        .iter()
        .find(|c| c.grades.ends_with("C2") && c.output == "f1_hz")
        .expect("C2's f1 falls back to a conservative bound");
    for text in [
        format!("f1 at {:.3} Hz", f1.surrogate_value),
        format!("true worst {:.3} Hz", f1.true_value),
        format!("is {:.0} % of f1's range", 100.0 * c2.relative_error),
        format!(
            "it goes from {:.5} to {:.5}",
            o.local_refit.global_cost.unwrap(),
            o.verified.allocation.total_cost.unwrap()
        ),
    ] {
        assert!(doc.contains(&text), "docs lack '{text}'");
    }
}

/// Whether the reported design of `o`, every continuous tolerance loosened by `factor`, still meets
/// every limit on the true model at its box's vertices and Sobol points (every constrained speed).
fn holds_loosened(s: &Study, o: &AllocationOutcome, factor: f64) -> (bool, Option<String>) {
    use geartol::study::allocation::alternatives::judge;
    use geartol::study::fitting::TrueModel;
    let a = s.allocation.as_ref().unwrap();
    let sur = fit_surrogates(
        s,
        a,
        &Evaluator::new(Some(cache()), &NoProgress),
        &mut Vec::new(),
    )
    .unwrap();
    let centre: Vec<f64> = o
        .verified
        .allocation
        .tolerances
        .iter()
        .map(|t| t.nominal)
        .collect();
    let t: Vec<f64> = o
        .verified
        .allocation
        .tolerances
        .iter()
        .zip(&a.tolerances)
        .map(|(r, p)| match p.kind.half_width_span() {
            Some(_) => r.half_width * factor,
            None => r.half_width,
        })
        .collect();
    let evaluator = Evaluator::new(Some(cache()), &NoProgress);
    let mut truth = TrueModel::new(&evaluator, geartol::study::spec::schema::OnFailure::Fail);
    let j = judge(a, &sur, &centre, &t, "loosened", &mut truth).unwrap();
    (j.feasible, j.ruling_limit)
}

#[test]
fn the_reported_designs_are_tight_on_the_true_model() {
    // The two-sided verification leaves no margin to give away: loosening every continuous
    // tolerance by 3 % breaks some limit on the true model, for the default and the catalogue study;
    // the reported design itself holds there.
    for (s, o) in [outcome(), catalogue_outcome()] {
        assert!(holds_loosened(s, o, 1.0).0, "{}", s.source.name);
        let (holds, ruling) = holds_loosened(s, o, 1.03);
        assert!(!holds, "{}: 3 % looser still holds", s.source.name);
        assert!(ruling.is_some());
    }
}

#[test]
fn the_local_refit_solves_in_a_trust_box_about_the_first_design() {
    // docs/allocation-method.md §8: half-widths in [max(t_min, t*/1.5), min(t_max, 1.5 t*)] about
    // the first solve's design t*, the grade fixed; reported only when verified, inside its trust
    // box and cheaper.
    let (s, o) = catalogue_outcome();
    let a = s.allocation.as_ref().unwrap();
    let l = &o.local_refit;
    assert!(!l.steps.is_empty(), "{}", l.message);
    for step in &l.steps {
        for (i, p) in a.tolerances.iter().enumerate() {
            let Some((t_min, t_max)) = p.kind.half_width_span() else {
                // the catalogue: its grade's half-width, fixed
                assert_eq!(step.t_lower[i], step.t_upper[i]);
                continue;
            };
            let c = step.centre_half_widths[i];
            assert!(
                (step.t_lower[i] - t_min.max(c / 1.5)).abs() <= 1e-12 * c,
                "{step:?}"
            );
            assert!(
                (step.t_upper[i] - t_max.min(c * 1.5)).abs() <= 1e-12 * c,
                "{step:?}"
            );
            let t = step.half_widths[i];
            assert!(t >= step.t_lower[i] * (1.0 - 1e-9) && t <= step.t_upper[i] * (1.0 + 1e-9));
        }
    }
    let reported = o.verified.allocation.total_cost.unwrap();
    if l.accepted {
        let step = &l.steps[l.reported_step - 1];
        assert!(step.at_trust_bound.is_empty(), "{step:?}");
        assert_eq!(step.total_cost, Some(reported));
        assert!(reported < l.global_cost.unwrap());
        // the reported tolerances carry the study's own ranges, not the trust box's
        for (t, p) in o.verified.allocation.tolerances.iter().zip(&a.tolerances) {
            assert_eq!(t.t_max, p.kind.half_width_span().map(|r| r.1));
        }
    } else {
        assert_eq!(Some(reported), l.global_cost, "{}", l.message);
    }
    // Off: the first solve's design is reported, the same as the refit's first solve.
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/catalogue-iso5753.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "grid_points = 5",
        "grid_points = 0\nlocal_refit = false\ncompare_methods = false",
    );
    let off = Study::from_text(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let oa = off.allocation.clone().unwrap();
    let oo = run_allocation(&off, &oa, &Evaluator::new(Some(cache()), &NoProgress)).unwrap();
    assert!(oo.local_refit.steps.is_empty());
    assert_eq!(oo.verified.allocation.total_cost, l.global_cost);
}

#[test]
fn catalogue_study_picks_a_clearance_group_and_verifies_it() {
    // Mixed problem: ISO 5753 clearance groups (discrete, exact enumeration) + two continuous tolerances.
    let (s, o) = catalogue_outcome();
    let a = s.allocation.clone().unwrap();
    let alloc = &o.verified.allocation;
    assert_eq!(alloc.status, Status::Optimal, "{}", alloc.message);
    assert!(
        o.verified.verification.passed,
        "{}",
        o.verified.verification.message
    );
    let grade = alloc.tolerances[2]
        .grade
        .clone()
        .expect("a clearance group");
    assert!(["C2", "CN", "C3", "C4"].contains(&grade.as_str()));
    // The grid search enumerates every group with 5 values of each continuous tolerance.
    let best = o
        .grid
        .as_ref()
        .and_then(|g| g.best_cost)
        .expect("feasible grid point");
    assert!(
        alloc.total_cost.unwrap() <= best + 1e-9,
        "{:?} vs grid {best}",
        alloc.total_cost
    );
    // Every group judged on the true model at its easiest design (docs/allocation-method.md §5.2).
    let alt = &o.alternatives;
    assert_eq!(
        alt.iter().map(|g| g.grade.as_str()).collect::<Vec<_>>(),
        ["C2", "CN", "C3", "C4"]
    );
    let chosen: Vec<_> = alt.iter().filter(|g| g.chosen).collect();
    assert_eq!(chosen.len(), 1);
    assert_eq!(chosen[0].grade, grade);
    assert!(chosen[0].feasible, "the chosen group must be feasible");
    for g in alt {
        // A ruled-out group names a limit, and its true worst value is on the wrong side of it.
        assert_eq!(g.feasible, g.ruling_limit.is_none(), "{g:?}");
        if let (Some(name), Some(worst)) = (&g.ruling_limit, g.ruling_true_worst) {
            let c = a.constraints.iter().find(|c| c.name == *name).unwrap();
            let violated = match c.bound {
                geartol::allocate::BoundSide::Upper => worst > c.limit,
                geartol::allocate::BoundSide::Lower => worst < c.limit,
            };
            assert!(violated, "{g:?} against {c:?}");
        }
    }
    // The tightest group leaves the least backlash, the loosest the most centre-distance growth.
    assert_eq!(alt[0].ruling_limit.as_deref(), Some("min_backlash"));
    assert_eq!(
        alt[3].ruling_limit.as_deref(),
        Some("centre_distance_growth")
    );
    // docs/allocation-method.md §5.2 quotes both true worst values.
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/allocation-method.md"),
    )
    .unwrap();
    for g in [&alt[0], &alt[3]] {
        let text = format!("{:.2}", g.ruling_true_worst.unwrap());
        assert!(doc.contains(&text), "docs lack {text} for {}", g.grade);
    }
}

#[test]
fn the_readme_shows_this_allocation() {
    // The README's table is the output of `cargo run --release`: its cost and half-widths must be ours.
    let (_, o) = outcome();
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let a = &o.verified.allocation;
    // formatted as the command line prints it (7 significant digits, trailing zeros dropped)
    let cost = format!(
        "total cost {}",
        geartol::report::format_short(a.total_cost.unwrap(), 7)
    );
    assert!(readme.contains(&cost), "README lacks '{cost}'");
    // The two-sided verification paragraph (the first solve): the first round's cost and true
    // backlash, the loosened surrogate limit of the second, and the samples of both rounds; then the
    // local refit's step, its cost against the first solve's, and its samples.
    let l = &o.local_refit;
    let h = &l.first_solve.history;
    assert!(h.len() >= 2, "{h:?}");
    let j = a
        .constraints
        .iter()
        .position(|c| c.name == "min_backlash_4000rpm")
        .unwrap();
    let first = l.global_cost.unwrap();
    assert!(l.accepted, "{}", l.message);
    for text in [
        format!("{first:.4} instead of"),
        format!("instead of {:.4}", h[0].total_cost.unwrap()),
        format!("was {:.3} µm", h[0].true_values[j]),
        format!("limit to {:.3} µm", h[1].limits[j]),
        format!(
            "then {} for the first solve's verification",
            l.first_solve_samples
        ),
        format!("{:.5} instead of {first:.5}", a.total_cost.unwrap()),
        format!("{} for its verification", o.samples.len()),
    ] {
        assert!(readme.contains(&text), "README lacks '{text}'");
    }
    // docs/allocation-method.md §8 quotes the same local refit.
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/allocation-method.md"),
    )
    .unwrap();
    let text = format!(
        "first solve's {first:.5} becomes {:.5}",
        a.total_cost.unwrap()
    );
    assert!(doc.contains(&text), "docs lack '{text}'");
    let uniform = format!(
        "tightest uniform design costs {:.1}",
        o.tightest_uniform.cost
    );
    assert!(readme.contains(&uniform), "README lacks '{uniform}'");
    let grid = format!(
        "5³ grid search costs {:.1}",
        o.grid.as_ref().unwrap().best_cost.unwrap()
    );
    assert!(readme.contains(&grid), "README lacks '{grid}'");
    let (study, _) = outcome();
    let alloc = study.allocation.as_ref().unwrap();
    for (t, p) in a.tolerances.iter().zip(&alloc.tolerances) {
        // the call-out column, as the command line prints it
        let hw = p.zone.callout(t.nominal, t.half_width, p.unit);
        let line = readme
            .lines()
            .find(|l| l.trim_start().starts_with(&t.parameter))
            .unwrap_or_else(|| panic!("no README row for {}", t.parameter));
        assert!(
            line.contains(&hw),
            "README row '{line}' lacks half-width {hw}"
        );
    }
}

#[test]
fn the_default_allocation_spends_at_most_its_budget_and_its_job_size() {
    // Issue 30: at most 800 true-model evaluations cold (the outcome's cache starts empty), for the
    // same verified design (151.93126 ± 1e-6 relative, or cheaper); and (issue 23 item 6) no more
    // than the job size `check` announces, the allocation surrogates' designs exactly as counted.
    // The allocation's own stages (surrogates, verification rounds, local refit) are held to the
    // 800; the stages issue 26 and 23 added after it — the drawn design's re-verification and the
    // easiest design judged for an "unreachable" price — are counted apart and reported.
    let (s, o) = outcome();
    let after_allocation =
        |l: &str| l.contains("drawing: ") || l.contains("cost of a stricter limit");
    let computed: usize = o
        .evaluations
        .iter()
        .filter(|(l, _)| !after_allocation(l))
        .map(|(_, b)| b.computed)
        .sum();
    let total: usize = o.evaluations.iter().map(|(_, b)| b.computed).sum();
    eprintln!("default study: {computed} evaluations for the allocation, {total} in all");
    // the README and docs/operations.md quote these counts
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(&format!(
            "{total} true-model simulations cold. {computed} are the allocation's"
        )),
        "README's default-run count"
    );
    let ops = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/operations.md"))
        .unwrap();
    assert!(
        ops.contains(&format!("the default study: {total} cold")),
        "docs/operations.md's count"
    );
    assert!(
        computed <= 800,
        "{computed} evaluations: {:?}",
        o.evaluations
    );
    let cost = o.verified.allocation.total_cost.unwrap();
    assert!(cost <= 151.93126 * (1.0 + 1e-6), "{cost}");
    assert!(o.verified.feasible && o.verified.verification.converged);
    let size = geartol::study::job::JobSize::of(s).unwrap();
    let points: usize = o.evaluations.iter().map(|(_, b)| b.points).sum();
    assert!(
        points as u128 <= size.total(),
        "{points} > {}",
        size.total()
    );
    let designs: usize = o
        .evaluations
        .iter()
        .filter(|(name, _)| name.ends_with(": allocation surrogate"))
        .map(|(_, b)| b.points)
        .sum();
    let per_speed = o.surrogate_points_per_speed;
    // the first solve's surrogates and the local refit's, two speeds each
    assert_eq!(designs, 2 * 2 * per_speed);
    let planned: u128 = size.speeds.iter().map(|l| l.response + l.modal).sum();
    assert_eq!(planned, (2 * per_speed) as u128);
    // the reported design was checked on its full set: vertices and 200 Sobol points per speed
    let reported = o.verified.verification.reported_round;
    let full = o
        .samples
        .iter()
        .filter(|x| x.round == reported && !x.monte_carlo_part)
        .count();
    assert!(full >= 2 * (8 + 200) - 2, "{full}");
    // issue 30 item 1: every batch belongs to one stage of the spending ledger, and the local
    // refit's row says what it bought (the cost change of the reported design)
    let spent: usize = o.spending.iter().map(|st| st.computed).sum();
    assert_eq!(spent, total, "{:?}", o.spending);
    let refit = o
        .spending
        .iter()
        .find(|st| st.stage.starts_with("local refit"))
        .expect("a local refit row");
    assert!(
        refit.computed > 0 && refit.bought.contains("cost 151.931974 → 151.931261"),
        "{refit:?}"
    );
    let prices = o
        .spending
        .iter()
        .find(|st| st.stage == "cost of a stricter limit")
        .expect("a prices row");
    assert!(
        prices.bought.contains("1 limit(s) shown unreachable"),
        "{prices:?}"
    );
}
