//! The design-review report of the default study, read as a reviewer would: the summary first, what
//! each limit costs in its own unit, every constrained output in the validation figures, the tables
//! as CSV, the input's hash and the command that reproduces it.

use crate::report_support::noisy_digits;
use crate::runner_support::*;
use serde_json::Value;
use std::sync::OnceLock;

/// The default study run once through the binary (without arguments, as `cargo run --release`),
/// in a temporary folder with its own cache.
fn run() -> &'static (TempDir, Value, String) {
    static RUN: OnceLock<(TempDir, Value, String)> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = temp_dir("review");
        ok(
            geartol_env(&dir, &["--quiet", "--cache-dir", "cache"], &[]),
            "default study",
        );
        let out = dir.join("reports/default");
        let results: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap())
                .unwrap();
        let html = std::fs::read_to_string(out.join("report.html")).unwrap();
        (dir, results, html)
    })
}

#[test]
fn every_constraint_says_what_tightening_it_costs_and_binding_lists_the_active_ones() {
    let (_, r, html) = run();
    let a = &r["allocation"];
    let mut active = Vec::new();
    for c in a["constraints"].as_array().unwrap() {
        let t = c["tightening_cost_per_unit"].as_f64().expect("a number");
        let s = c["shadow_price"].as_f64().unwrap();
        assert!(t >= 0.0, "{c}");
        if c["active"].as_bool().unwrap() {
            active.push(c["name"].as_str().unwrap().to_string());
            assert!(t > 0.0, "an active limit costs something to tighten: {c}");
            // The same magnitude as the signed shadow price, signed by the side of the limit.
            let expect = if c["bound"] == "upper" { -s } else { s };
            assert!((t - expect).abs() <= 1e-12 * expect.abs(), "{c}");
        } else {
            assert_eq!(t, 0.0, "{c}");
        }
        // The surrogate limit and the speed (or the static equilibrium) are in the report.
        assert!(c["surrogate_limit"].is_f64());
        assert!(html.contains(c["speed_label"].as_str().unwrap()));
    }
    assert!(!active.is_empty());
    let binding: Vec<String> = a["binding_constraints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(binding, active);
}

#[test]
fn the_summary_comes_first_with_callouts_binding_limits_and_the_reproducing_command() {
    let (_, r, html) = run();
    let summary = html.find("id=\"summary\"").expect("a summary section");
    let flags = html.find("id=\"flags\"").unwrap_or(usize::MAX);
    let inputs = html.find("id=\"inputs\"").expect("inputs");
    assert!(summary < flags && summary < inputs);
    let section = &html[summary..inputs.min(flags)];
    // the summary gives the design as drawn: each tolerance rounded to its drawing precision
    let callouts = r["allocation"]["drawing"]["callouts"].as_array().unwrap();
    assert_eq!(
        callouts.len(),
        r["allocation"]["tolerances"].as_array().unwrap().len()
    );
    for t in callouts {
        let callout = t["drawn"].as_str().unwrap();
        assert!(section.contains(callout), "summary lacks {callout}");
    }
    for name in r["allocation"]["binding_constraints"].as_array().unwrap() {
        assert!(section.contains(name.as_str().unwrap()));
    }
    // The embedded study says so and names the command; the hash is the embedded text's.
    assert!(section.contains("embedded default study"));
    let text = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/default.toml"),
    )
    .unwrap();
    let hash = r["input_sha256"].as_str().unwrap();
    assert_eq!(hash.len(), 64);
    assert_eq!(hash, geartol::report::sha256_hex(&text));
    assert!(section.contains(hash));
    // A date on the page only: results.json stays reproducible.
    assert!(html.contains("<time>"));
    assert!(!serde_json::to_string(r).unwrap().contains("(UTC)"));
}

#[test]
fn variable_cost_shares_sum_to_one_and_cost_models_are_formulas() {
    let (_, r, html) = run();
    let tol = r["allocation"]["tolerances"].as_array().unwrap();
    let sum: f64 = tol
        .iter()
        .map(|t| t["variable_cost_share"].as_f64().unwrap())
        .sum();
    assert!((sum - 1.0).abs() < 1e-12, "{sum}");
    for t in tol {
        let f = t["cost_formula"].as_str().unwrap();
        assert!(
            f.starts_with("C(t) = ") && f.contains(t["unit"].as_str().unwrap()),
            "{f}"
        );
        assert!(html.contains(f), "{f}");
        assert!(
            !html.contains("{\"model\""),
            "raw JSON cost model in the report"
        );
    }
}

#[test]
fn every_constrained_output_and_speed_has_a_validation_panel_with_units() {
    let (dir, r, _) = run();
    let out = dir.join("reports/default");
    let mut svg = String::new();
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name.starts_with("allocation_validation") && name.ends_with(".svg") {
            svg.push_str(&std::fs::read_to_string(out.join(&name)).unwrap());
        }
    }
    let mut seen = 0;
    for c in r["allocation"]["constraints"].as_array().unwrap() {
        let output = c["output"].as_str().unwrap();
        let unit = c["unit"].as_str().unwrap();
        let stem = output
            .rsplit_once('_')
            .map_or(output, |(s, _)| s)
            .to_string();
        let label = match c["speed_rpm"].as_f64() {
            Some(s) => format!("{stem} @ {s} rpm"),
            None => format!("{stem}, static equilibrium"),
        };
        assert!(svg.contains(&label), "no validation panel '{label}'");
        assert!(svg.contains(&format!("True model [{unit}]")));
        seen += 1;
    }
    assert!(seen >= 6);
}

#[test]
fn the_two_allocation_tables_are_written_as_csv_with_units() {
    let (dir, r, _) = run();
    let out = dir.join("reports/default");
    let tol = std::fs::read_to_string(out.join("allocation_tolerances.csv")).unwrap();
    let con = std::fs::read_to_string(out.join("allocation_constraints.csv")).unwrap();
    let header = tol.lines().next().unwrap();
    assert!(header.contains("half-width [unit]") && header.contains("[cost units]"));
    assert_eq!(
        tol.lines().count(),
        1 + r["allocation"]["tolerances"].as_array().unwrap().len()
    );
    assert!(con
        .lines()
        .next()
        .unwrap()
        .contains("tightening cost [cost units per unit]"));
    assert_eq!(
        con.lines().count(),
        1 + r["allocation"]["constraints"].as_array().unwrap().len()
    );
    // Every other results table is beside them, named by its place and caption words only.
    let tables: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("table_") && n.ends_with(".csv"))
        .collect();
    assert!(tables.len() >= 4, "{tables:?}");
    for n in &tables {
        let words = &n["table_NN_".len()..n.len() - 4];
        // Caption words, and at the end the speed of a per-speed table (an input, e.g. `_1000rpm`).
        let words = match words.rsplit_once('_') {
            Some((w, tag))
                if tag.ends_with("rpm") && tag[..tag.len() - 3].parse::<f64>().is_ok() =>
            {
                w
            }
            _ => words,
        };
        assert!(!words.chars().any(|c| c.is_ascii_digit()), "{n}");
        let text = std::fs::read_to_string(out.join(n)).unwrap();
        assert!(text.lines().count() >= 2, "{n}: {text}");
    }
    // Full precision: the CSV's half-width is the results.json one.
    let hw = r["allocation"]["tolerances"][0]["half_width"]
        .as_f64()
        .unwrap();
    assert!(tol.contains(&hw.to_string()));
}

#[test]
fn the_readme_quotes_the_cost_of_a_one_percent_stricter_limit() {
    let (_, r, _) = run();
    let readme =
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
            .unwrap();
    let active = r["allocation"]["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["active"].as_bool().unwrap())
        .count();
    let prices = r["allocation"]["stricter_limits"].as_array().unwrap();
    assert_eq!(prices.len(), active, "one price per binding limit");
    for p in prices {
        let text = match p["verdict"].as_str().unwrap() {
            "priced" => geartol::report::format_short(p["price"].as_f64().unwrap(), 3),
            "unreachable" => {
                let best = p["easiest_true_worst"].as_f64().unwrap();
                assert!(readme.contains("unreachable"), "{p}");
                geartol::report::format_short(best, 6)
            }
            v => panic!("the default study's {} is {v}: {p}", p["constraint"]),
        };
        assert!(
            readme.contains(&text),
            "README lacks {text} for {}",
            p["constraint"]
        );
    }
    // The summary's binding table says it in words, not with a linear extrapolation.
    let html = &run().2;
    assert!(
        html.contains("unreachable: every design reaches"),
        "summary"
    );
}

#[test]
fn a_tolerance_that_buys_nothing_is_flagged() {
    // yi2019 has linear supports: the bearing clearance moves no natural frequency.
    let dir = temp_dir("no-effect");
    let study = r#"schema_version = 1
name = "no-effect"
output_dir = "out"
[model]
preset = "yi2019"
[operating]
speeds_rpm = [1000]
[surrogate]
order = 2
[allocation]
verification_points = 10
compare_methods = false
grid_points = 0
[[allocation.tolerances]]
parameter = "gear_mass_kg"
t_min = 0.01
t_max = 0.5
cost = { model = "reciprocal", a = 1.0, b = 1.0 }
[[allocation.tolerances]]
parameter = "bearing_clearance_um"
t_min = 1.0
t_max = 10.0
cost = { model = "reciprocal", a = 1.0, b = 5.0 }
[[allocation.constraints]]
name = "f1_floor"
output = "f1_hz"
bound = "lower"
limit = 481.0
reason = "a test limit the gear mass decides"
"#;
    std::fs::write(dir.join("study.toml"), study).unwrap();
    ok(
        geartol_env(
            &dir,
            &["run", "study.toml", "--quiet", "--cache-dir", "cache"],
            &[],
        ),
        "no-effect study",
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/results.json")).unwrap())
            .unwrap();
    let tol = r["allocation"]["tolerances"].as_array().unwrap();
    assert_eq!(tol[0]["no_effect"], false, "{}", tol[0]);
    assert_eq!(tol[1]["no_effect"], true, "{}", tol[1]);
    // Left at its loosest choice, and named in the flags.
    assert!((tol[1]["half_width"].as_f64().unwrap() - 10.0).abs() < 1e-6 * 10.0);
    let flags = r["flags"].as_array().unwrap();
    assert!(flags.iter().any(|f| f
        .as_str()
        .unwrap()
        .starts_with("bearing_clearance_um: no constraint")));
}

#[test]
fn yields_are_reported_on_the_surrogate_and_checked_on_the_true_model() {
    let (_, r, _) = run();
    let a = &r["allocation"];
    let y = a["yield"].as_array().unwrap();
    let n = a["constraints"].as_array().unwrap().len();
    assert_eq!(y.len(), 2 * n, "allocated and loosest for every constraint");
    for e in y.iter().filter(|e| e["design"] == "allocated") {
        // A verified worst-case design meets every limit at every true-model sample.
        assert_eq!(e["yield_true"].as_f64(), Some(1.0), "{e}");
        assert!(e["true_samples"].as_u64().unwrap() >= 100, "{e}");
        let ci = e["yield_true_ci95"].as_array().unwrap();
        assert!(
            ci[0].as_f64().unwrap() > 0.95 && ci[1].as_f64().unwrap() == 1.0,
            "{e}"
        );
        assert!(e["yield_surrogate"].as_f64().unwrap() > 0.99, "{e}");
    }
    // Loosening every tolerance to t_max costs yield on some limit.
    assert!(y
        .iter()
        .filter(|e| e["design"] == "loosest")
        .any(|e| e["yield_surrogate"].as_f64().unwrap() < 0.95));
    // docs/allocation-method.md §5.3 quotes the range of the loosest design's yields.
    let loosest: Vec<f64> = y
        .iter()
        .filter(|e| e["design"] == "loosest")
        .map(|e| e["yield_surrogate"].as_f64().unwrap() * 100.0)
        .collect();
    let (lo, hi) = loosest
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/allocation-method.md"),
    )
    .unwrap();
    let range = format!("{:.0}–{:.0} %", lo.round(), hi.round());
    assert!(doc.contains(&range), "docs lack {range}");
    // The bounds' gradients agree with central differences where they are smooth.
    for g in a["gradient_check"].as_array().unwrap() {
        let e = g["worst_smooth"]["relative_error"].as_f64().unwrap();
        assert!(e < 1e-5, "{g}");
    }
    let ranking = a["priority_ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), a["tolerances"].as_array().unwrap().len());
    assert_eq!(ranking[0]["rank"], 1);
}

#[test]
fn the_report_tables_and_their_csvs_carry_no_float_noise() {
    let (dir, _, html) = run();
    let out = dir.join("reports/default");
    // HTML: every number cell; a residue like 4.547×10^−13 beside values of order one is noise too
    for cell in html.split("<td class=\"num\">").skip(1) {
        let text = &cell[..cell.find("</td>").unwrap()];
        assert!(!noisy_digits(text), "noisy cell {text}");
        assert!(!text.contains("×10<sup>−1"), "a residue in a cell: {text}");
    }
    // every table CSV: no noisy digits, and no nonzero value below 1e-11 of its column's largest
    let csvs: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .filter(|p| {
            !p.file_name()
                .unwrap()
                .to_string_lossy()
                .contains("envelope")
        })
        .collect();
    assert!(csvs.len() >= 4, "{csvs:?}");
    for p in csvs {
        let text = std::fs::read_to_string(&p).unwrap();
        let rows: Vec<Vec<&str>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        let width = rows.iter().map(Vec::len).max().unwrap_or(0);
        for j in 0..width {
            let col: Vec<(&str, f64)> = rows
                .iter()
                .filter_map(|r| r.get(j).and_then(|t| Some((*t, t.parse::<f64>().ok()?))))
                .collect();
            let max = col.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max);
            for (t, x) in col {
                assert!(!noisy_digits(t), "{}: noisy {t}", p.display());
                assert!(
                    x == 0.0 || x.abs() >= 1e-11 * max,
                    "{}: {t} is a residue beside {max}",
                    p.display()
                );
            }
        }
    }
}

#[test]
fn wide_tables_print_on_landscape_pages_and_keys_break_between_words() {
    let (_, _, html) = run();
    assert!(html.contains("@page landscape { size: A4 landscape;"));
    assert!(html.contains(".print-landscape { page: landscape; }"));
    assert!(!html.contains("overflow-wrap: anywhere"), "mid-word breaks");
    let mut wide = 0;
    for t in html.split("<table").skip(1) {
        let t = &t[..t.find("</table>").unwrap()];
        if t.starts_with(" class=\"kv\"") {
            continue; // the inputs' key/value tables (a hash may wrap anywhere)
        }
        let columns = t.matches("<th scope=\"col\">").count();
        if t.starts_with(" class=\"wide\"") {
            wide += 1;
        } else {
            assert!(
                columns <= 8,
                "{columns} columns on a portrait page: {}",
                &t[..200.min(t.len())]
            );
        }
        // a key breaks at its underscores: no unbreakable run longer than 24 characters in a cell
        for cell in t
            .split("<td>")
            .skip(1)
            .chain(t.split("<th scope=\"col\">").skip(1))
        {
            let text = &cell[..cell.find("</t").unwrap()];
            for word in text.split([' ', '/']).flat_map(|w| w.split("<wbr>")) {
                assert!(word.chars().count() <= 24, "unbreakable '{word}'");
            }
        }
    }
    assert!(wide >= 1);
    assert_eq!(
        html.matches("<div class=\"print-landscape\">").count(),
        wide
    );
}
