//! Every shipped study's report (studies/*.toml, each run once: [`shipped_reports`]) read as a
//! reviewer reads it: no float noise in any table, CSV or figure label (`0.2999999999935009`,
//! `50.00000000000001`, a residue `4.5e-13` beside values of order one), and no estimate or outer
//! bound outside its output's physical range, in results.json or in any figure's data.

use crate::report_support::noisy_digits;
use crate::report_support::shipped::{
    not_scanned, shipped_reports, shipped_study_files, ShippedReport, NOT_SCANNED,
};
use geartol::report::FigureKind;
use geartol::study::presentation::physical_clip::range_of;
use geartol::study::spec::output::{Output, PhysicalRange};
use serde_json::Value;

/// Whether a number as written is a residue of float rounding in a label: an exponent of −10 or
/// below (`max |err| = 1.59e-12 Hz` on a 500 Hz frequency; no label of a figure means 10⁻¹⁰).
fn residue(text: &str) -> bool {
    text.split_once("e-")
        .and_then(|(_, e)| e.parse::<i32>().ok())
        .is_some_and(|e| e >= 10)
}

/// The numbers written in `text`: maximal runs of digits, `.`, and an exponent.
fn numbers(text: &str) -> Vec<&str> {
    text.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
        .filter(|w| w.chars().any(|c| c.is_ascii_digit()))
        .collect()
}

/// The text between `open…>` and `close` of every element `open` in `markup`.
fn element_texts<'a>(markup: &'a str, open: &str, close: &str) -> Vec<&'a str> {
    markup
        .split(open)
        .skip(1)
        .filter_map(|t| {
            let start = if open.ends_with('>') {
                0
            } else {
                t.find('>')? + 1
            };
            let end = t[start..].find(close)? + start;
            Some(&t[start..end])
        })
        .collect()
}

/// Noise in one CSV: noisy digits anywhere; a nonzero value below 1e-11 of its column's largest.
fn csv_noise(name: &str, text: &str) -> Vec<String> {
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let width = rows.iter().map(Vec::len).max().unwrap_or(0);
    let mut found = Vec::new();
    for j in 0..width {
        let col: Vec<(&str, f64)> = rows
            .iter()
            .filter_map(|r| r.get(j).and_then(|t| Some((*t, t.parse::<f64>().ok()?))))
            .collect();
        let max = col.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
        for (t, x) in col {
            if noisy_digits(t) || (x != 0.0 && x.abs() < 1e-11 * max) {
                found.push(format!("{name}: {t} (column {j}, largest {max})"));
            }
        }
    }
    found
}

/// Noise in the HTML: a noisy number cell or text, a residue ×10^−1x in a number cell.
fn html_noise(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for cell in element_texts(text, "<td class=\"num\"", "</td>") {
        if cell.contains("×10<sup>−1") {
            found.push(format!("report.html: a residue in a cell: {cell}"));
        }
    }
    let opens = [
        "<p>",
        "<p ",
        "<td>",
        "<td ",
        "<li>",
        "<th>",
        "<th ",
        "<caption>",
        "<text ",
    ];
    let prose: Vec<&str> = opens
        .iter()
        .flat_map(|open| element_texts(text, open, "</"))
        .collect();
    for n in prose.iter().flat_map(|t| numbers(t)) {
        if noisy_digits(n) {
            found.push(format!("report.html: {n}"));
        }
    }
    for label in element_texts(text, "<text ", "</text>") {
        if numbers(label).into_iter().any(residue) {
            found.push(format!("report.html: figure label {label}"));
        }
    }
    found
}

/// Every float-noise finding of one report's tables, CSVs (the time-history envelopes are raw
/// integrator output at full precision and are not tables), HTML and SVG labels.
fn noise_in(r: &ShippedReport) -> Vec<String> {
    let mut found = Vec::new();
    for (name, text) in &r.files {
        if name.ends_with(".csv") && !name.contains("envelope") {
            found.extend(csv_noise(name, text));
        } else if name.ends_with(".html") {
            found.extend(html_noise(text));
        } else if name.ends_with(".svg") {
            for label in element_texts(text, "<text", "</text>") {
                for n in numbers(label)
                    .into_iter()
                    .filter(|n| noisy_digits(n) || residue(n))
                {
                    found.push(format!("{name}: label {label} ({n})"));
                }
            }
        }
    }
    found
}

#[test]
fn every_shipped_study_is_scanned_or_named_with_a_reason() {
    let files = shipped_study_files();
    for (name, why) in NOT_SCANNED {
        assert!(
            files
                .iter()
                .any(|p| p.file_name().unwrap().to_string_lossy() == name),
            "{name} ({why}) is not in studies/"
        );
    }
    let scanned = files.iter().filter(|p| !not_scanned(p)).count();
    assert_eq!(scanned + NOT_SCANNED.len(), files.len());
    assert!(scanned >= 10, "{scanned} studies scanned");
}

#[test]
fn no_shipped_report_prints_float_noise() {
    let reports = shipped_reports();
    assert!(reports.len() >= 10, "{} studies", reports.len());
    let mut found = Vec::new();
    for r in reports {
        assert!(
            r.files.iter().filter(|(n, _)| n.ends_with(".csv")).count() >= 1,
            "{}: no CSV",
            r.file
        );
        found.extend(noise_in(r).into_iter().map(|f| format!("{}: {f}", r.file)));
    }
    assert!(found.is_empty(), "float noise:\n{}", found.join("\n"));
}

/// The bound keys of a results.json row of an output: estimates, inclusion and outer bounds.
const BOUND_KEYS: [&str; 7] = [
    "lower",
    "upper",
    "outer_lower",
    "outer_upper",
    "estimate",
    "lower_estimate",
    "upper_estimate",
];

/// Every object of `v` naming an output with a physical range (by `name`, `metric` or `output`):
/// each of its [`BOUND_KEYS`] (a number or an array of numbers) inside the range. Returns the
/// values checked; `outside` collects the violations.
fn check_json(r: &ShippedReport, v: &Value, path: &str, outside: &mut Vec<String>) -> usize {
    let mut checked = 0;
    match v {
        Value::Object(map) => {
            let range = ["name", "metric", "output"]
                .iter()
                .filter_map(|k| map.get(*k)?.as_str())
                .find_map(Output::parse)
                .and_then(|o| range_of(&r.study, o));
            for (k, x) in map {
                let at = format!("{path}.{k}");
                if let (Some(range), true) = (range, BOUND_KEYS.contains(&k.as_str())) {
                    checked += check_values(&range, x, &at, outside);
                } else {
                    checked += check_json(r, x, &at, outside);
                }
            }
        }
        Value::Array(items) => {
            for (i, x) in items.iter().enumerate() {
                checked += check_json(r, x, &format!("{path}[{i}]"), outside);
            }
        }
        _ => {}
    }
    checked
}

/// The numbers of `x` (a number or nested arrays) inside `range`.
fn check_values(range: &PhysicalRange, x: &Value, at: &str, outside: &mut Vec<String>) -> usize {
    match x {
        Value::Number(n) => {
            let v = n.as_f64().unwrap();
            if range.excludes(v) {
                outside.push(format!("{at} = {v} ({})", range.reason));
            }
            1
        }
        Value::Array(items) => items
            .iter()
            .map(|y| check_values(range, y, at, outside))
            .sum(),
        _ => 0,
    }
}

/// The output a bounds figure draws, from its name (`speed_sweep_<metric>`,
/// `mean_<output>_<speed>`, `natural_frequency_<fN>_…`).
fn figure_output(name: &str) -> Option<Output> {
    let stem = name
        .strip_prefix("speed_sweep_")
        .or_else(|| {
            name.strip_prefix("mean_")
                .and_then(|n| n.rsplit_once('_').map(|(a, _)| a))
        })
        .or_else(|| {
            name.strip_prefix("natural_frequency_")
                .and_then(|n| n.split('_').next())
        })?;
    Output::parse(stem).or_else(|| Output::parse(&format!("{stem}_hz")))
}

/// Every band value of every bounds figure whose output has a physical range, and the axis floor.
fn check_figures(r: &ShippedReport, outside: &mut Vec<String>) -> usize {
    let mut checked = 0;
    for f in &r.figures {
        let FigureKind::BoundsVsRate(d) = &f.kind else {
            continue;
        };
        let Some(range) = figure_output(&f.name).and_then(|o| range_of(&r.study, o)) else {
            continue;
        };
        for band in &d.bands {
            let values = band
                .lower
                .iter()
                .chain(&band.upper)
                .chain(&band.outer_lower)
                .chain(&band.outer_upper);
            for v in values {
                if range.excludes(*v) {
                    outside.push(format!("figure {}: {v}", f.name));
                }
                checked += 1;
            }
        }
        if let (Some((lo, _)), Some(floor)) = (d.y_range, range.lower) {
            if lo < floor {
                outside.push(format!("figure {}: axis from {lo}", f.name));
            }
        }
    }
    checked
}

/// The variance-share tables (Sobol indices in %): a share is 0, at least the reporting
/// resolution 0.01 %, or reads "< 0.01" (the catalogue study's backlash share of f1 is 4e-9 %).
#[test]
fn shipped_variance_shares_below_the_resolution_read_below_it() {
    let mut below = 0;
    for r in shipped_reports() {
        for (name, text) in r
            .files
            .iter()
            .filter(|(n, _)| n.contains("contribution_of_each"))
        {
            for cell in text.lines().skip(1).flat_map(|l| l.split(',').skip(1)) {
                if cell == "< 0.01" {
                    below += 1;
                    continue;
                }
                let v: f64 = cell.parse().unwrap_or_else(|_| panic!("{name}: {cell}"));
                assert!(v == 0.0 || v.abs() >= 0.01, "{}: {name}: {cell} %", r.file);
            }
        }
    }
    assert!(below > 0, "no share below the resolution in any study");
}

#[test]
fn no_shipped_estimate_or_outer_bound_leaves_its_physical_range() {
    let mut outside = Vec::new();
    let (mut in_json, mut in_figures) = (0, 0);
    for r in shipped_reports() {
        let mut found = Vec::new();
        in_json += check_json(r, &r.results, "results", &mut found);
        in_figures += check_figures(r, &mut found);
        outside.extend(found.into_iter().map(|f| format!("{}: {f}", r.file)));
    }
    assert!(outside.is_empty(), "outside:\n{}", outside.join("\n"));
    // the paper studies and the run-up carry many bounded outputs
    assert!(in_json > 500, "{in_json} values checked in results.json");
    assert!(in_figures > 50, "{in_figures} values checked in figures");
}
