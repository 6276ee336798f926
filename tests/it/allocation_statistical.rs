//! The statistical variant of the default study (studies/default-statistical.toml): normal parts
//! with Cp = 1, P ≥ 0.99 on the backlash and centre-distance limits, the frequency limits worst
//! case. It must be optimal, verified, cheaper than the worst-case default study, and hold its
//! probability targets in an independent Monte Carlo on the true model (parts drawn here with a seed
//! of this test's own, not the allocator's).

use geartol::allocate::{BoundSide, Status};
use geartol::interval::NoProgress;
use geartol::study::allocation::comparisons::grid_search;
use geartol::study::allocation::probability::wilson95;
use geartol::study::allocation::{
    fit_surrogates, run_allocation, AllocationOutcome, SurrogateBounds,
};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::spec::allocation::AllocationStudy;
use geartol::study::spec::output::Output;
use geartol::study::spec::part_distribution::{physical_parts, random_parts};
use geartol::study::Study;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn load(name: &str) -> Study {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(name);
    Study::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// One cold cache per test binary, for the statistical study's runs.
fn cache() -> &'static Cache {
    static C: OnceLock<Cache> = OnceLock::new();
    C.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("allocation_statistical-cache");
        let _ = std::fs::remove_dir_all(&dir);
        Cache::new(dir)
    })
}

fn run(name: &str) -> (Study, AllocationOutcome) {
    let s = load(name);
    let a = s.allocation.clone().expect("the study allocates");
    let o = run_allocation(&s, &a, &Evaluator::new(Some(cache()), &NoProgress))
        .unwrap_or_else(|e| panic!("{e}"));
    (s, o)
}

fn statistical() -> &'static (Study, AllocationOutcome) {
    static O: OnceLock<(Study, AllocationOutcome)> = OnceLock::new();
    O.get_or_init(|| run("default-statistical.toml"))
}

#[test]
fn statistical_default_is_optimal_verified_and_cheaper_than_the_worst_case() {
    let (_, o) = statistical();
    let a = &o.verified.allocation;
    assert_eq!(a.status, Status::Optimal, "{}", a.message);
    assert!(o.verified.feasible, "{}", o.verified.verification.message);
    let (_, worst_case) = crate::study_support::allocation("default.toml");
    let wc = &worst_case.verified.allocation;
    let (cost, wc_cost) = (a.total_cost.unwrap(), wc.total_cost.unwrap());
    assert!(cost < wc_cost, "statistical {cost} vs worst case {wc_cost}");
    // what the statistics buy: the backlash and clearance tolerances open up
    for k in [1, 2] {
        assert!(
            a.tolerances[k].half_width > wc.tolerances[k].half_width,
            "{}: {} vs {}",
            a.tolerances[k].parameter,
            a.tolerances[k].half_width,
            wc.tolerances[k].half_width
        );
    }
    // some probability constraint binds, and the surrogate's probability there is the target
    let (s, _) = statistical();
    let alloc = s.allocation.as_ref().unwrap();
    let mut binding = 0;
    for (j, def) in alloc.constraints.iter().enumerate() {
        let Some(p0) = def.probability else {
            assert!(o.surrogate_probabilities[j].is_none());
            continue;
        };
        let ps = o.surrogate_probabilities[j].as_ref().expect("estimated");
        let se = ps.standard_error.unwrap();
        assert!(
            ps.value >= p0 - 3.0 * se,
            "{}: P {} ± {se}",
            def.name,
            ps.value
        );
        if a.constraints[j].active {
            binding += 1;
            assert!(
                ps.value <= p0 + 3.0 * se,
                "{}: P {} ± {se}",
                def.name,
                ps.value
            );
        }
    }
    assert!(binding > 0, "no probability constraint binds");
}

#[test]
fn probability_targets_hold_in_an_independent_true_model_monte_carlo() {
    let (s, o) = statistical();
    let alloc = s.allocation.as_ref().unwrap();
    let a = &o.verified.allocation;
    let centre: Vec<f64> = a.tolerances.iter().map(|t| t.nominal).collect();
    let t = a.half_widths();
    let dists: Vec<_> = alloc.tolerances.iter().map(|t| t.distribution).collect();
    let surrogates = fit_surrogates(
        s,
        alloc,
        &Evaluator::new(Some(cache()), &NoProgress),
        &mut Vec::new(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut checked = 0;
    for sp in &surrogates.speeds {
        let here: Vec<_> = alloc
            .constraints
            .iter()
            .filter(|c| c.probability.is_some() && c.speed_rpm == Some(sp.ctx.speed_rpm))
            .collect();
        if here.is_empty() {
            continue;
        }
        let parts = physical_parts(&centre, &t, &random_parts(&dists, 400, 20261218));
        let (recs, _) = Evaluator::new(Some(cache()), &NoProgress).evaluate(&sp.ctx, &parts, "");
        let recs: Vec<_> = recs.into_iter().map(|r| r.unwrap()).collect();
        for c in here {
            let p0 = c.probability.unwrap();
            let Output::Metric(m) = c.output else {
                panic!("{}: a metric constraint", c.name)
            };
            let y: Vec<f64> = recs.iter().map(|r| r.metric(m).unwrap()).collect();
            let ok = y
                .iter()
                .filter(|&&v| match c.bound {
                    BoundSide::Upper => v <= c.limit,
                    BoundSide::Lower => v >= c.limit,
                })
                .count();
            let (_, hi) = wilson95(ok, y.len());
            assert!(
                hi >= p0,
                "{}: {ok} of {} parts meet the limit, the 95 % interval ends at {hi} < {p0}",
                c.name,
                y.len()
            );
            // and the allocator's own Monte Carlo was consistent with the target too
            let m = o
                .monte_carlo
                .iter()
                .filter(|m| m.constraint == c.name)
                .find(|m| m.round == o.verified.verification.reported_round)
                .expect("a Monte Carlo at the reported round");
            assert!(m.probability.ci95.unwrap().1 >= p0, "{}: {m:?}", c.name);
            assert!(m.probability.samples >= 299);
            checked += 1;
        }
    }
    assert_eq!(checked, 4);
}

#[test]
fn results_carry_the_probability_keys() {
    let (s, o) = statistical();
    let alloc = s.allocation.as_ref().unwrap();
    let review = geartol::study::presentation::allocation_review::review(alloc, o);
    let v = serde_json::to_value(geartol::study::presentation::allocation_report::json(
        alloc, o, &review,
    ))
    .unwrap();
    for c in v["constraints"].as_array().unwrap() {
        let prob = c["probability_target"].as_f64();
        assert_eq!(
            prob.is_some(),
            c["probability_surrogate"].is_object(),
            "{c}"
        );
        assert_eq!(prob.is_some(), c["probability_true"].is_object(), "{c}");
        if prob.is_some() {
            assert!(
                c["probability_surrogate"]["standard_error"]
                    .as_f64()
                    .unwrap()
                    > 0.0
            );
            let ci = c["probability_true"]["probability"]["ci95"]
                .as_array()
                .unwrap();
            assert_eq!(ci.len(), 2);
        }
    }
    for t in v["tolerances"].as_array().unwrap() {
        assert_eq!(t["distribution"]["kind"], "normal", "{t}");
        assert_eq!(t["distribution"]["cp"], 1.0);
    }
}

/// Bad statistical keys name the file, the key and the valid range.
#[test]
fn bad_statistical_keys_are_refused_with_the_key_named() {
    let good = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/default-statistical.toml"),
    )
    .unwrap();
    let first = "distribution = \"normal\"\ncp = 1.0";
    let cases = [
        (
            good.replacen(first, "distribution = \"gauss\"", 1),
            "distribution",
            "gauss",
        ),
        (
            good.replacen(first, "distribution = \"normal\"\ncp = 0.0", 1),
            "cp",
            "[0.2, 5]",
        ),
        (
            good.replacen(first, "distribution = \"normal\"\nmean_shift = 1.5", 1),
            "mean_shift",
            "(−1, 1)",
        ),
        (good.replacen(first, "cp = 1.33", 1), "cp", "normal"),
        (
            good.replacen("probability = 0.99", "probability = 1.0", 1),
            "probability",
            "[0.5, 1)",
        ),
        (
            good.replacen("probability = 0.99", "probability = 0.3", 1),
            "probability",
            "[0.5, 1)",
        ),
    ];
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("allocation_statistical-bad");
    std::fs::create_dir_all(&dir).unwrap();
    for (k, (text, key, needle)) in cases.iter().enumerate() {
        assert_ne!(*text, good, "case {k} did not change the file");
        let file = dir.join(format!("case{k}.toml"));
        std::fs::write(&file, text).unwrap();
        let err = match Study::load(&file) {
            Ok(_) => panic!("case {k} ({key}) was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(err.contains(&format!("case{k}.toml")), "{err}");
        assert!(err.contains(key) && err.contains(needle), "case {k}: {err}");
    }
}

/// The summary words each probability limit from its true-model Wilson interval, the binding
/// table shows the true model's quantile, and results.json carries the verdicts and the expected
/// out-of-limit rates.
#[test]
fn the_summary_words_probability_limits_from_the_true_model_interval() {
    let (s, o) = statistical();
    let b = geartol::study::presentation::report_build::bundle(s, None, &[], Some(o));
    let report = b.report.as_ref().unwrap();
    let summary = report.summary.as_ref().unwrap();
    let text = summary.paragraphs.join("\n");
    assert!(!text.contains("every limit holds"), "{text}");
    let json = match &b.results_json {
        Some(geartol::report::ResultsJson::Value(v)) => v.clone(),
        _ => panic!("results.json"),
    };
    let verdicts = json["allocation"]["probability_verdicts"]
        .as_array()
        .unwrap();
    let alloc = s.allocation.as_ref().unwrap();
    let statistical = alloc
        .constraints
        .iter()
        .filter(|c| c.probability.is_some())
        .count();
    assert!(statistical > 0);
    assert_eq!(
        verdicts.len(),
        statistical,
        "one verdict per probability limit"
    );
    for v in verdicts {
        let (p0, lo, hi) = (
            v["target"].as_f64().unwrap(),
            v["ci95"][0].as_f64().unwrap(),
            v["ci95"][1].as_f64().unwrap(),
        );
        let expect = if lo >= p0 {
            "meets the target"
        } else if hi < p0 {
            "below the target"
        } else {
            "consistent with the target"
        };
        assert_eq!(v["verdict"], expect, "{v}");
        let name = v["constraint"].as_str().unwrap();
        let key = format!("{name}: P = ");
        let at = text
            .find(&key)
            .unwrap_or_else(|| panic!("{name} not worded in the summary:\n{text}"));
        let sentence = text[at..].split(';').next().unwrap();
        assert!(sentence.contains(expect), "{sentence}");
        assert!(
            sentence.contains(&format!("({} parts)", v["parts"])),
            "{sentence}"
        );
    }
    // The binding table's true worst of a probability limit is the true model's quantile.
    let binding = summary
        .tables
        .iter()
        .find(|t| t.caption.starts_with("Limits that bind"))
        .unwrap();
    for row in &binding.rows {
        let name = row[0].to_plain();
        if let Some(v) = verdicts.iter().find(|v| v["constraint"] == name.as_str()) {
            let q = geartol::report::format_short(v["true_quantile"].as_f64().unwrap(), 6);
            assert!(
                row[3].to_plain().starts_with(&q),
                "{name}: {}",
                row[3].to_plain()
            );
            assert!(row[3].to_plain().contains("true-model quantile"));
        }
    }
    // The out-of-limit rate is (1 − true yield)·10⁶ with the yield interval's bounds swapped.
    let ppm = json["allocation"]["out_of_limit_ppm"].as_array().unwrap();
    assert!(!ppm.is_empty());
    for p in ppm {
        let y = o
            .yields
            .iter()
            .find(|y| {
                y.constraint == p["constraint"].as_str().unwrap()
                    && y.design == p["design"].as_str().unwrap()
            })
            .unwrap();
        let (yt, (lo, hi)) = (y.yield_true.unwrap(), y.yield_true_ci95.unwrap());
        assert!(
            (p["ppm"].as_f64().unwrap() - (1.0 - yt) * 1e6).abs() < 1e-6,
            "{p}"
        );
        assert!((p["ppm_ci95"][0].as_f64().unwrap() - (1.0 - hi) * 1e6).abs() < 1e-6);
        assert!((p["ppm_ci95"][1].as_f64().unwrap() - (1.0 - lo) * 1e6).abs() < 1e-6);
    }
}

#[test]
fn the_grid_cross_check_counts_only_designs_meeting_the_probability_targets() {
    let (s, o) = statistical();
    let alloc = s.allocation.as_ref().unwrap();
    let surrogates = fit_surrogates(
        s,
        alloc,
        &Evaluator::new(Some(cache()), &NoProgress),
        &mut Vec::new(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // A 7³ grid (the study's 5³ one is too coarse to tell the two studies apart) judged as the
    // study asks, and the same grid with every probability target dropped (the worst case).
    let fine = AllocationStudy {
        grid_points: 7,
        ..alloc.clone()
    };
    let mut worst_case = fine.clone();
    for c in &mut worst_case.constraints {
        c.probability = None;
    }
    let b = SurrogateBounds::new(&fine, &surrogates).unwrap();
    let bw = SurrogateBounds::new(&worst_case, &surrogates).unwrap();
    let g = grid_search(&fine, &b);
    let gw = grid_search(&worst_case, &bw);
    assert_eq!((g.evaluated, gw.evaluated), (343, 343));
    assert!(
        g.feasible > gw.feasible,
        "{} vs worst case {}",
        g.feasible,
        gw.feasible
    );
    let (best, best_wc) = (g.best_cost.unwrap(), gw.best_cost.unwrap());
    assert!(best < best_wc, "{best} vs worst case {best_wc}");
    // The grid's best design meets every target by the optimiser's quantile and breaks the worst
    // case of some probability limit: it was judged by the probabilities.
    let centre: Vec<f64> = o
        .verified
        .allocation
        .tolerances
        .iter()
        .map(|t| t.nominal)
        .collect();
    let t = g.best_half_widths.clone().unwrap();
    let meets = |v: &[f64]| {
        fine.constraints
            .iter()
            .zip(v)
            .map(|(c, &x)| c.bound.sign() * (x - c.limit) <= 1e-9 * c.limit.abs())
            .collect::<Vec<_>>()
    };
    assert!(meets(&b.values(&centre, &t).unwrap()).iter().all(|&m| m));
    let wc_meets = meets(&bw.values(&centre, &t).unwrap());
    assert!(
        fine.constraints
            .iter()
            .zip(&wc_meets)
            .any(|(c, &m)| c.probability.is_some() && !m),
        "{wc_meets:?}"
    );
    // The allocation is no dearer than the grid's best point.
    let cost = o.verified.allocation.total_cost.unwrap();
    assert!(cost <= best * (1.0 + 1e-9), "{cost} vs grid {best}");
}

#[test]
fn the_worst_case_companion_is_verified_costs_more_and_holds_on_its_samples() {
    let (s, o) = statistical();
    let alloc = s.allocation.as_ref().unwrap();
    let c = o
        .worst_case_companion
        .as_ref()
        .expect("a statistical study has a worst-case companion");
    assert!(c.verified.feasible, "{}", c.verified.verification.message);
    let (wc, stat) = (
        c.verified.allocation.design_cost,
        o.verified.allocation.design_cost,
    );
    assert!(wc >= stat, "worst case {wc} vs statistical {stat}");
    assert_eq!(c.statistical_cost, Some(stat));
    let share = c.saving_share.expect("both verified");
    assert!((share - (wc - stat) / wc).abs() < 1e-12, "{share}");
    // its own stage, counted apart from the statistical design's
    assert!(!c.evaluations.is_empty());
    for (label, _) in &c.evaluations {
        assert!(label.starts_with("worst-case companion, "), "{label}");
        assert!(o.evaluations.iter().any(|(l, _)| l == label), "{label}");
    }
    // every limit is a worst-case one and holds at every sample of its reported round
    let round = c.verified.verification.reported_round;
    let full: Vec<_> = c.samples.iter().filter(|x| x.round == round).collect();
    assert!(full.iter().all(|x| !x.monte_carlo_part));
    for def in &alloc.constraints {
        let rpm = s.model.speeds_rpm[def.speed];
        let (_, outputs) = o
            .speed_outputs
            .iter()
            .find(|(v, _)| *v == rpm)
            .expect("a constrained speed");
        let k = outputs.iter().position(|x| *x == def.output).unwrap();
        let values: Vec<f64> = full
            .iter()
            .filter(|x| x.speed_rpm == rpm)
            .map(|x| x.true_values[k])
            .collect();
        assert!(
            values.len() >= alloc.verification_points as usize,
            "{}: {} samples",
            def.name,
            values.len()
        );
        for v in values {
            match def.bound {
                BoundSide::Upper => assert!(v <= def.limit, "{}: {v} > {}", def.name, def.limit),
                BoundSide::Lower => assert!(v >= def.limit, "{}: {v} < {}", def.name, def.limit),
            }
        }
    }
}

/// Issue 23 item 6: what the run evaluates stays within what `check` announces, and every Monte
/// Carlo batch is the parts the job size counts at its speed
/// ([`geartol::study::job::monte_carlo_parts`]).
#[test]
fn the_run_stays_within_the_announced_job_size_monte_carlo_parts_included() {
    use geartol::study::job::{monte_carlo_parts, JobSize};
    let (s, o) = statistical();
    let a = s.allocation.as_ref().unwrap();
    let size = JobSize::of(s).unwrap();
    let points: usize = o.evaluations.iter().map(|(_, b)| b.points).sum();
    assert!(
        points as u128 <= size.total(),
        "{points} > {}",
        size.total()
    );
    let mut batches = 0;
    for (label, b) in &o.evaluations {
        if !label.ends_with("Monte Carlo parts") {
            continue;
        }
        let speed = s
            .model
            .speeds_rpm
            .iter()
            .position(|v| label.starts_with(&format!("{v} rpm:")))
            .unwrap_or_else(|| panic!("{label}: no speed"));
        assert_eq!(b.points as u128, monte_carlo_parts(a, speed), "{label}");
        batches += 1;
    }
    // the reported design's full check and the drawn design's, at both speeds
    assert!(batches >= 4, "{batches} Monte Carlo batches");
}

#[test]
fn the_method_documents_quote_the_statistical_defaults_spending_and_cost() {
    // docs/allocation-method.md §4.1: "… — N in all, at cost C (before: …". The points every stage
    // asked for are what a cold run computes (cache hits included, so a warm cache changes nothing).
    let (_, o) = statistical();
    let points: usize = o.spending.iter().map(|s| s.points).sum();
    let cost = o.verified.allocation.total_cost.unwrap();
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/allocation-method.md"),
    )
    .unwrap();
    let quoted = format!("— {points} in all, at cost {cost:.6}");
    assert!(
        doc.replace('\n', " ").contains(&quoted),
        "docs/allocation-method.md does not quote '{quoted}'"
    );
}
