//! The shipped run-up study (studies/run-up.toml) as its report presents it: the answers first
//! (the crossing-speed intervals with mode and order, the speeds whose rows are not verified),
//! no bound outside its output's physical range in results.json or in any figure's data, the
//! speed-independent rows once, and every per-speed caption and table file naming its speed.

use geartol::interval::{BoundStatus, NoProgress};
use geartol::report::{format_short, FigureKind, ReportBundle};
use geartol::study::analysis::{run_analyses, AnalysisResults};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::presentation::physical_clip::range_of;
use geartol::study::presentation::report_build::bundle;
use geartol::study::spec::output::Output;
use geartol::study::Study;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The run-up study analysed once (its own cold cache) and its report bundle.
fn run_up() -> &'static (Study, AnalysisResults, ReportBundle, Value) {
    static R: OnceLock<(Study, AnalysisResults, ReportBundle, Value)> = OnceLock::new();
    R.get_or_init(|| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/run-up.toml");
        let study = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_run_up-cache");
        let _ = std::fs::remove_dir_all(&dir);
        let cache = Cache::new(dir);
        let r = run_analyses(&study, &Evaluator::new(Some(&cache), &NoProgress))
            .unwrap_or_else(|e| panic!("{e}"));
        let b = bundle(&study, Some(&r), &[], None);
        let json = match &b.results_json {
            Some(geartol::report::ResultsJson::Value(v)) => v.clone(),
            other => panic!("results.json as a value: {other:?}"),
        };
        (study, r, b, json)
    })
}

fn summary_text(b: &ReportBundle) -> String {
    b.report
        .as_ref()
        .unwrap()
        .summary
        .as_ref()
        .unwrap()
        .paragraphs
        .join("\n")
}

#[test]
fn the_summary_lists_every_crossing_interval_with_mode_and_order() {
    let (_, r, b, _) = run_up();
    let text = summary_text(b);
    let c = r.campbell.as_ref().expect("a Campbell diagram");
    assert!(!c.crossings.is_empty(), "the run-up has crossings");
    for x in &c.crossings {
        // Whole rpm, rounded outward.
        let words = format!(
            "f{} × {} at {}–{} rpm",
            x.mode,
            x.harmonic,
            x.speed_lower_rpm.floor(),
            x.speed_upper_rpm.ceil()
        );
        assert!(text.contains(&words), "{words} not in the summary:\n{text}");
    }
    // The first paragraph after the flag count is the answer: the spans to avoid.
    assert!(text.contains("avoid "), "{text}");
    // Every metric with an unverified sweep row is named with its speeds.
    for s in r
        .speed_sweep
        .iter()
        .filter(|s| s.status != BoundStatus::Verified)
    {
        let at = text
            .find(&format!("{} at ", s.metric.doc()))
            .unwrap_or_else(|| panic!("{} not in the summary:\n{text}", s.metric));
        let list = text[at..].split(';').next().unwrap();
        let speed = format_short(s.speed_rpm, 6);
        assert!(
            list.split(|c: char| !c.is_ascii_digit() && c != '.')
                .any(|w| w == speed),
            "{speed} rpm not in {list}"
        );
    }
}

/// Every lower/upper/outer value of an output with a physical range, in results.json's
/// `speed_sweep` and `analyses.speeds`, lies inside the range; every clip is listed.
#[test]
fn no_bound_leaves_its_physical_range_in_results_json() {
    let (study, r, _, json) = run_up();
    let mut checked = 0;
    for row in json["speed_sweep"].as_array().unwrap() {
        let o = Output::parse(row["metric"].as_str().unwrap()).unwrap();
        let Some(range) = range_of(study, o) else {
            continue;
        };
        for k in ["lower", "upper", "outer_lower", "outer_upper"] {
            let v = row[k].as_f64().unwrap();
            assert!(!range.excludes(v), "{k} {v} of {row}");
            checked += 1;
        }
    }
    for sp in json["analyses"]["speeds"].as_array().unwrap() {
        for s in sp["natural_frequencies"]
            .as_array()
            .unwrap()
            .iter()
            .chain(sp["mean_values"].as_array().unwrap())
        {
            let o = Output::parse(s["name"].as_str().unwrap()).unwrap();
            let Some(range) = range_of(study, o) else {
                continue;
            };
            for k in ["lower", "upper", "outer_lower", "outer_upper"] {
                for v in s[k].as_array().unwrap() {
                    assert!(
                        !range.excludes(v.as_f64().unwrap()),
                        "{k} {v} of {}",
                        s["name"]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 100, "{checked}");
    // Each clip is recorded with the value it replaced, which was outside the range.
    let raw_outside = r
        .speed_sweep
        .iter()
        .filter_map(|s| range_of(study, Output::Metric(s.metric)).map(|p| (s, p)))
        .map(|(s, p)| {
            [s.lower, s.upper, s.outer_lower, s.outer_upper]
                .iter()
                .filter(|v| p.excludes(**v))
                .count()
        })
        .sum::<usize>();
    let listed = json["physical_range_clips"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["rate"].is_null() && c["output"].as_str() != Some("f1_hz"))
        .count();
    assert!(
        listed >= raw_outside,
        "{listed} clips listed, {raw_outside} sweep values outside"
    );
}

#[test]
fn no_figure_draws_a_bound_outside_its_physical_range() {
    let (study, _, b, _) = run_up();
    let mut checked = 0;
    for f in &b.figures {
        let FigureKind::BoundsVsRate(d) = &f.kind else {
            continue;
        };
        // The y label starts with the output's name or label; find its range by the figure name.
        let name = f
            .name
            .strip_prefix("speed_sweep_")
            .or_else(|| {
                f.name
                    .strip_prefix("mean_")
                    .map(|n| n.rsplit_once('_').unwrap().0)
            })
            .or_else(|| {
                f.name
                    .strip_prefix("natural_frequency_")
                    .map(|n| n.split('_').next().unwrap())
            });
        let Some(o) =
            name.and_then(|n| Output::parse(n).or_else(|| Output::parse(&format!("{n}_hz"))))
        else {
            continue;
        };
        let Some(range) = range_of(study, o) else {
            continue;
        };
        for band in &d.bands {
            for v in band
                .lower
                .iter()
                .chain(&band.upper)
                .chain(&band.outer_lower)
                .chain(&band.outer_upper)
            {
                assert!(!range.excludes(*v), "{}: {v}", f.name);
                checked += 1;
            }
        }
        if let (Some((lo, _)), Some(floor)) = (d.y_range, range.lower) {
            assert!(lo >= floor, "{}: axis from {lo}", f.name);
        }
    }
    assert!(checked > 0);
}

#[test]
fn speed_independent_rows_once_and_every_speed_named() {
    let (_, r, b, _) = run_up();
    let report = b.report.as_ref().unwrap();
    let head = &report.summary.as_ref().unwrap().tables;
    let headline = head
        .iter()
        .find(|t| t.caption.contains("distinct rows"))
        .expect("the headline bounds table");
    // The natural frequencies do not depend on the speed in this model: one row each.
    let c = r.campbell.as_ref().unwrap();
    assert!(!c.speed_dependent);
    for m in 1..=5 {
        let name = format!("f{m}_hz");
        let n = headline
            .rows
            .iter()
            .filter(|row| row[0].to_plain() == name)
            .count();
        assert_eq!(n, 1, "{name}");
    }
    let distinct = headline.rows.len();
    assert!(headline
        .caption
        .contains(&format!("of {distinct} distinct rows")));
    // Per-speed figure captions and table files name their speed.
    for sp in &r.speeds {
        let speed = format!("{} rpm", format_short(sp.speed_rpm, 6));
        let tag = format!("_{:.0}rpm", sp.speed_rpm);
        let figs = b.figures.iter().filter(|f| f.name.ends_with(&tag));
        for f in figs {
            assert!(f.caption.contains(&speed), "{}: {}", f.name, f.caption);
        }
        assert!(
            b.csv_files
                .iter()
                .any(|c| c.name.starts_with("table_") && c.name.ends_with(&tag)),
            "no table file for {speed}"
        );
    }
    let mut names: Vec<&str> = b.csv_files.iter().map(|c| c.name.as_str()).collect();
    let n = names.len();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), n, "CSV names are distinct");
}
