//! Issue 23: a stricter limit that no grade combination can reach reads "unreachable: the best
//! achievable is X" in the report's summary, per combination, with X from true-model evaluations.
//! The study (tests/it/data/unreachable-grades.toml) is the ISO 5753 catalogue study with an f5
//! limit that binds at 2560 Hz; 1 % stricter (2534.4 Hz) is below f5 at the easiest design of every
//! clearance group. The oracle: f5 at the vertices of each group's easiest box (every continuous
//! tolerance at t_min), computed here from the model's modal analysis, not by the allocation.

use geartol::interval::NoProgress;
use geartol::model::modal::natural_frequencies;
use geartol::model::GearBearing;
use geartol::report::format_short;
use geartol::study::allocation::outcome::StricterVerdict;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::run::run_study;
use geartol::study::spec::allocation::{AllocationStudy, ToleranceKind};
use geartol::study::Study;
use std::path::{Path, PathBuf};

/// f5 [Hz] at every vertex of the box: continuous tolerances at nominal ± t_min, the catalogue
/// parameter over `grade`'s interval.
fn f5_at_vertices(s: &Study, a: &AllocationStudy, grade: usize) -> Vec<f64> {
    let sides: Vec<(f64, f64)> = a
        .tolerances
        .iter()
        .map(|p| match &p.kind {
            ToleranceKind::Catalogue(c) => {
                let (centre, h) = c.grades[grade].centre_half_width(p.nominal);
                (centre - h, centre + h)
            }
            k => {
                let t_min = k.half_width_span().unwrap().0;
                (p.nominal - t_min, p.nominal + t_min)
            }
        })
        .collect();
    (0..1usize << sides.len())
        .map(|v| {
            let mut params = s.model.params.clone();
            for (i, (p, (lo, hi))) in a.tolerances.iter().zip(&sides).enumerate() {
                let x = if v >> i & 1 == 1 { *hi } else { *lo };
                params.set(&p.key, x).unwrap();
            }
            let model = GearBearing::new(&params, 1000.0).unwrap();
            natural_frequencies(&model).unwrap().natural_frequencies_hz[4]
        })
        .collect()
}

#[test]
fn a_limit_out_of_reach_in_every_grade_reads_unreachable_with_the_best_achievable_per_grade() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/it/data/unreachable-grades.toml");
    let mut s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_unreachable");
    let _ = std::fs::remove_dir_all(&dir);
    s.output_dir = dir.join("report");
    let cache = Cache::new(dir.join("cache"));
    let summary =
        run_study(&s, &Evaluator::new(Some(&cache), &NoProgress)).unwrap_or_else(|e| panic!("{e}"));
    let o = summary.allocation.as_ref().unwrap();
    assert!(o.verified.feasible, "{}", o.verified.allocation.message);
    let a = s.allocation.as_ref().unwrap();
    let p = o
        .stricter_limits
        .iter()
        .find(|p| p.constraint == "f5_below_2nd_mesh_harmonic")
        .expect("the f5 limit binds and is priced");
    assert_eq!(p.verdict, StricterVerdict::Unreachable, "{}", p.statement);
    let ToleranceKind::Catalogue(c) = &a.tolerances[2].kind else {
        panic!("the bearing clearance is a catalogue")
    };
    let html = std::fs::read_to_string(s.output_dir.join("report.html")).unwrap();
    let summary_html = &html[..html.find("<section id=\"flags\"").unwrap()];
    let mut best = f64::INFINITY;
    for (g, grade) in c.grades.iter().enumerate() {
        let words = format!(
            "bearing_clearance_um {}: the best achievable is ",
            grade.name
        );
        let at = p
            .statement
            .find(&words)
            .unwrap_or_else(|| panic!("{words} in {}", p.statement));
        let x: f64 = p.statement[at + words.len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        // X is past the stricter limit, and the true model's own f5 at the easiest box's vertices
        // (a subset of the samples X is the worst of) is at most X and past the stricter limit too
        assert!(
            x > p.stricter_limit,
            "{}: {x} vs {}",
            grade.name,
            p.stricter_limit
        );
        let vertices = f5_at_vertices(&s, a, g);
        let worst = vertices.iter().cloned().fold(f64::MIN, f64::max);
        assert!(
            worst <= x * (1.0 + 1e-5),
            "{}: vertices {worst} > {x}",
            grade.name
        );
        assert!(worst > p.stricter_limit, "{}: {worst}", grade.name);
        // the summary says it per combination, in the report's numbers
        let shown = format!(
            "{}: the best achievable is {} Hz",
            grade.name,
            format_short(x, 6)
        );
        assert!(summary_html.contains(&shown), "{shown} not in the summary");
        best = best.min(x);
    }
    let head = format!(
        "unreachable: the best achievable is {} Hz",
        format_short(best, 6)
    );
    assert!(p.statement.starts_with(&head), "{}", p.statement);
    assert!(summary_html.contains(&head), "{head} not in the summary");
    assert_eq!(
        p.easiest_true_worst.map(|w| format_short(w, 6)),
        Some(format_short(best, 6))
    );
}
