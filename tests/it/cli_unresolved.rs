//! Issue 23: the `unresolved` allocation status through the CLI. A search that ends without a
//! verified design while a screened design holds on the true model is neither a result nor proven
//! infeasible: `run` writes the report, says so, and exits 4 (not 3). The study
//! (tests/it/data/unresolved-search.toml) raises search-infeasible's f1 limit just above the
//! tightest clearance group's true f1 at its easiest design.

use crate::runner_support::BIN;
use std::path::Path;
use std::process::Command;

#[test]
fn a_search_without_proof_either_way_is_unresolved_and_exits_4() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-unresolved");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/it/data/unresolved-search.toml");
    let out = Command::new(BIN)
        .current_dir(&dir)
        .args(["run", "--quiet", "--json", "--cache-dir", "cache"])
        .arg(&study)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("allocation status unresolved"), "{stderr}");
    assert!(stderr.contains("infeasibility is not proven"), "{stderr}");
    // the allocator's "violated ... in all combinations" is the surrogate's claim, said as such
    assert!(
        stderr.contains("the surrogate bounds suggest (not shown on the true model): "),
        "{stderr}"
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["allocation_status"], "unresolved");
    assert!(summary["total_cost"].is_null());

    // the report is complete and its search record says why: it ran, found no verified design, and
    // a screened design holds on the true model (so no proof of infeasibility)
    let results = dir.join("reports/unresolved-search/results.json");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results).unwrap()).unwrap();
    // the report's summary says the same in words
    let html = std::fs::read_to_string(dir.join("reports/unresolved-search/report.html")).unwrap();
    assert!(
        html.contains("The surrogate bounds suggest (not shown on the true model): ")
            && !html.contains("Limits at fault"),
        "the summary states the surrogate's culprits as a verdict"
    );
    let search = &r["allocation"]["search"];
    assert_eq!(search["ran"], true);
    assert_eq!(search["proven_infeasible"], false);
    assert!(search["reported_cost"].is_null());
    let candidates = search["candidates"].as_array().unwrap();
    let holding: Vec<_> = candidates
        .iter()
        .filter(|c| c["feasible"] == true)
        .collect();
    assert!(!holding.is_empty(), "{candidates:?}");
    for c in &holding {
        assert!(c["samples"].as_u64().unwrap() > 0, "{c}");
        assert!(c["ruling_limit"].is_null(), "{c}");
    }
}
