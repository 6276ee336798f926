//! Every process of the shipped process-selection study priced: the chosen one at the verified
//! cost, every other one with its cheapest verified design or the reason it has none, and the
//! true-model batches counted by the function the job size uses.

use geartol::interval::NoProgress;
use geartol::study::allocation::alternative_prices::priced_choices;
use geartol::study::allocation::run_allocation;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::spec::allocation::ToleranceKind;
use geartol::study::Study;
use std::path::{Path, PathBuf};

#[test]
fn every_process_is_priced_and_the_chosen_one_wins() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/process-selection.toml");
    let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let a = s.allocation.clone().unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("allocation_prices-cache");
    let _ = std::fs::remove_dir_all(&dir);
    let o = run_allocation(&s, &a, &Evaluator::new(Some(&Cache::new(dir)), &NoProgress))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(o.verified.feasible, "{}", o.verified.allocation.message);
    let ToleranceKind::Processes(ps) = &a.tolerances[0].kind else {
        panic!("the study's tolerance has processes")
    };
    assert_eq!(o.alternative_prices.len(), ps.len());
    let total = o.verified.allocation.total_cost.unwrap();
    let chosen = o.verified.allocation.tolerances[0].process.clone().unwrap();
    let mut solved = 0;
    for p in &o.alternative_prices {
        assert_eq!(p.kind, "process");
        assert!(!p.why.is_empty(), "{p:?}");
        if p.choice == chosen {
            assert!(p.chosen);
            assert_eq!(p.verified_cost, Some(total));
            continue;
        }
        assert!(!p.chosen);
        solved += usize::from(p.surrogate_cost.is_some());
        match (p.verified_cost, &p.breaks) {
            (Some(c), None) => {
                assert_eq!(p.surrogate_cost, Some(c));
                assert_eq!(p.why.contains("more"), c >= total, "{p:?}");
            }
            (None, Some(limit)) => assert!(p.why.contains(limit.as_str()), "{p:?}"),
            (None, None) => assert!(p.surrogate_cost.is_none(), "{p:?}"),
            (Some(_), Some(_)) => panic!("a verified price that breaks a limit: {p:?}"),
        }
    }
    // one verification round per solved choice, per constrained speed; at most the job's count
    let batches = o
        .evaluations
        .iter()
        .filter(|(l, _)| l.contains("price of process"))
        .count();
    assert_eq!(batches, solved * o.speed_outputs.len());
    assert!(solved as u128 <= priced_choices(&a));
    let table = geartol::study::presentation::price_report::table(&o).unwrap();
    assert_eq!(table.rows.len(), ps.len());
}
