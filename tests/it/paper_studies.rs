//! The paper's analyses on our model (studies/paper-*.toml): its qualitative conclusions, the
//! surrogate's validation against brute force, and the song2025 clearances against the paper.

use geartol::interval::NoProgress;
use geartol::study::analysis::{run_analyses, AnalysisResults, BoundSeries};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::Study;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The studies these tests read; each is run once per test binary, on first use, and its result is
/// shared by every test that reads it (the Figs. 7–8 study by three tests, Figs. 9–10 by two).
const STUDIES: [&str; 4] = [
    "paper-fig4-pinion-mass.toml",
    "paper-fig5-6-backlash.toml",
    "paper-fig7-8-bearing-1000.toml",
    "paper-fig9-10-bearing-4000.toml",
];

fn run(file: &str) -> &'static AnalysisResults {
    static RUNS: [OnceLock<AnalysisResults>; STUDIES.len()] =
        [const { OnceLock::new() }; STUDIES.len()];
    let i = STUDIES
        .iter()
        .position(|f| *f == file)
        .unwrap_or_else(|| panic!("{file} is not in STUDIES"));
    RUNS[i].get_or_init(|| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("studies")
            .join(file);
        let study = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
        run_analyses(&study, &Evaluator::new(None, &NoProgress))
            .unwrap_or_else(|e| panic!("{file}: {e}"))
    })
}

fn series<'a>(r: &'a AnalysisResults, name: &str) -> &'a BoundSeries {
    r.speeds[0]
        .mean_values
        .iter()
        .chain(&r.speeds[0].natural_frequencies)
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("{name} not in results"))
}

/// Width of the bound at the widest rate.
fn width(s: &BoundSeries) -> f64 {
    s.upper.last().unwrap() - s.lower.last().unwrap()
}

#[test]
fn f5_is_the_most_sensitive_frequency_to_pinion_mass_then_f3() {
    // Paper conclusion 1 (Fig. 4 shows f1, f3, f5).
    let r = run("paper-fig4-pinion-mass.toml");
    let w: Vec<f64> = [1, 3, 5]
        .iter()
        .map(|i| width(series(r, &format!("f{i}_hz"))))
        .collect();
    assert!(w[2] > w[1] && w[1] > w[0], "widths f1, f3, f5 = {w:?}");
    // Bounds grow with the deviation rate and contain the nominal.
    for i in 1..=5 {
        let s = series(r, &format!("f{i}_hz"));
        for k in 1..s.lower.len() {
            assert!(
                s.lower[k] <= s.lower[k - 1] + 1e-9 && s.upper[k] >= s.upper[k - 1] - 1e-9,
                "f{i} not nested"
            );
        }
        let tol = 1e-7 * s.nominal; // surrogate round-off for the mass-independent f2
        assert!(
            s.lower[0] <= s.nominal + tol && s.nominal <= s.upper[0] + tol,
            "f{i}: {s:?}"
        );
    }
}

#[test]
fn bearing_clearance_moves_the_meshing_parameters_more_than_backlash() {
    // Paper conclusion 2, at 1000 rpm and ±20 %. Our finding, stated in the report: it holds for the
    // meshing parameters, the bearing clearance and the vibration metrics; for the gear clearance itself
    // b0 dominates, because b = b0 + R[inv α − inv α0] moves one-for-one with b0.
    let rb = run("paper-fig5-6-backlash.toml");
    let rd = run("paper-fig7-8-bearing-1000.toml");
    for m in [
        "centre_distance_mean_mm",
        "pressure_angle_mean_deg",
        "deflection_angle_mean_deg",
        "bearing_clearance_mean_um",
        "dte_p2p_um",
        "mesh_force_max_n",
    ] {
        let (wb, wd) = (width(series(rb, m)), width(series(rd, m)));
        assert!(wd > wb, "{m}: δ0 width {wd} not above b0 width {wb}");
    }
    let (wb, wd) = (
        width(series(rb, "half_backlash_mean_um")),
        width(series(rd, "half_backlash_mean_um")),
    );
    assert!(wb > wd, "gear clearance: b0 width {wb}, δ0 width {wd}");
    // b0 ± 20 % of 50 µm moves the mean gear clearance by ±10 µm (to 1 %).
    assert!((wb - 20.0).abs() < 0.2, "{wb}");
}

#[test]
fn smooth_metric_bounds_match_brute_force_within_one_percent() {
    // Mean-value metrics are smooth in δ0 and must pass the surrogate's validation criterion:
    // |Δ| ≤ 1 % of (true width + 1 % of nominal). Non-smooth metrics (peak-to-peak, maxima) must be
    // flagged when they miss it.
    for file in [
        "paper-fig7-8-bearing-1000.toml",
        "paper-fig9-10-bearing-4000.toml",
    ] {
        let r = run(file);
        for v in &r.speeds[0].validation {
            if v.output.contains("_mean_") {
                assert!(
                    v.relative_error <= 0.01,
                    "{file} {}: {}",
                    v.output,
                    v.relative_error
                );
            }
            assert_eq!(
                v.ok,
                v.relative_error <= 0.01,
                "{file} {}: flag inconsistent",
                v.output
            );
        }
    }
}

#[test]
fn song2025_gear_clearance_matches_the_paper_and_rises_with_bearing_clearance() {
    // Paper: mean gear clearance 83.5 → 84.5 µm (1000 rpm), 83.9 → 84.9 µm (4000 rpm) as δ0 deviates
    // 0 → 20 %. K_b = 5e9 N/m^1.5 is calibrated to this level (docs/model.md §7), so the nominal must agree
    // to ~1 µm; the rise is ours to report (a finding: larger than the paper's 1 µm).
    for (file, paper_nominal) in [
        ("paper-fig7-8-bearing-1000.toml", 83.5),
        ("paper-fig9-10-bearing-4000.toml", 83.9),
    ] {
        let r = run(file);
        let b = series(r, "half_backlash_mean_um");
        assert!(
            (b.nominal - paper_nominal).abs() < 1.0,
            "{file}: nominal {} vs paper {paper_nominal}",
            b.nominal
        );
        assert!(b.upper.last().unwrap() > &(b.nominal + 0.5));
        let g = series(r, "bearing_clearance_mean_um");
        assert!(g.upper.last().unwrap() > &g.nominal);
    }
}
