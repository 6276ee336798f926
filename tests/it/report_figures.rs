//! Rendering of every figure type: SVG parses and carries its series and texts, PNG decodes
//! at the intended size, degenerate data does not panic, NaN is a typed error.

use crate::report_support::*;
use geartol::report::*;

fn parse(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).expect("SVG must be well-formed XML")
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

fn count(doc: &roxmltree::Document<'_>, tags: &[&str]) -> usize {
    doc.descendants()
        .filter(|n| tags.iter().any(|t| n.has_tag_name(*t)))
        .count()
}

#[test]
fn every_figure_renders_svg_and_png() {
    for fig in all_figures() {
        let r = render(&fig).unwrap_or_else(|e| panic!("{}: {e}", fig.name));
        let doc = parse(&r.svg);
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(root.attribute("width"), Some("1200"));
        let t = texts(&doc);
        let title = fig.kind.title();
        assert!(
            t.iter().any(|s| s == title),
            "{}: title missing in {t:?}",
            fig.name
        );

        let img = image::load_from_memory(&r.png).expect("PNG decodes");
        assert_eq!((img.width(), img.height()), (1200, 800), "{}", fig.name);
        dump(&format!("{}.png", fig.name), &r.png);
        dump(&format!("{}.svg", fig.name), r.svg.as_bytes());
    }
}

#[test]
fn time_history_svg_has_envelope_nominal_reference_and_labels() {
    let d = time_history();
    let svg = render_svg(&FigureKind::TimeHistory(d.clone()), (1200, 800)).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    for want in [
        "Mesh force F_m [N]",
        "Time t [s]",
        "Interval bounds",
        "Nominal",
        "Song et al. 2025, Fig. 6 (digitised)",
    ] {
        assert!(
            t.iter().any(|s| s == want),
            "missing text {want:?} in {t:?}"
        );
    }
    // Envelope polygon + upper + lower + nominal lines.
    assert!(count(&doc, &["polygon"]) >= 1);
    assert!(
        count(&doc, &["polyline", "path"]) >= 3,
        "{}",
        count(&doc, &["polyline", "path"])
    );
    // Decimation keeps the SVG small for a 2000-point series at 1200 px.
    assert!(svg.len() < 400_000, "{}", svg.len());
}

#[test]
fn bounds_vs_rate_has_one_band_per_metric() {
    let d = bounds_vs_rate();
    let svg = render_svg(&FigureKind::BoundsVsRate(d), (1200, 800)).unwrap();
    let doc = parse(&svg);
    assert!(count(&doc, &["polygon"]) >= 3);
    let t = texts(&doc);
    for want in [
        "f1",
        "f3",
        "f5",
        "Upper / lower bound",
        "Deviation rate [%]",
        "Natural frequency [Hz]",
    ] {
        assert!(t.iter().any(|s| s == want), "missing {want:?}");
    }
}

#[test]
fn tornado_sorts_by_width() {
    let d = tornado();
    let sorted: Vec<&str> = d.sorted_bars().iter().map(|b| b.name.as_str()).collect();
    assert_eq!(sorted[0], "Mesh stiffness k_m [N/m]");
    assert_eq!(sorted[1], "Eccentricity e_p [µm]");
    let svg = render_svg(&FigureKind::Tornado(d.clone()), (1200, 800)).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    // Names appear top to bottom in width order (SVG y grows downwards).
    let y_of = |name: &str| {
        doc.descendants()
            .find(|n| n.has_tag_name("text") && n.text().map(str::trim) == Some(name))
            .and_then(|n| n.attribute("y"))
            .map(|y| y.parse::<f64>().unwrap())
            .unwrap_or_else(|| panic!("{name} not drawn: {t:?}"))
    };
    assert!(y_of(sorted[0]) < y_of(sorted[1]));
    assert!(y_of(sorted[1]) < y_of(sorted[2]));
    // Long names are shortened, not dropped.
    assert!(t
        .iter()
        .any(|s| s.starts_with("A very long") && s.ends_with('…')));
    // Two rects (low and high segment) per bar, besides the background.
    assert!(count(&doc, &["rect"]) >= 2 * d.bars.len());
}

#[test]
fn validation_has_a_panel_per_output_with_fit_stats() {
    let d = validation();
    let svg = render_svg(&FigureKind::Validation(d.clone()), (1200, 800)).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    for p in &d.panels {
        assert!(
            t.iter().any(|s| s == &p.output),
            "panel title of {} missing: {t:?}",
            p.output
        );
    }
    let stats = t
        .iter()
        .filter(|s| s.starts_with("R² = ") && s.contains("max |err| = "));
    assert_eq!(stats.count(), d.panels.len(), "{t:?}");
    assert!(t.iter().any(|s| s == "True model [µm]"));
    // One marker per sample.
    let n: usize = d.panels.iter().map(|p| p.truth.len()).sum();
    assert!(count(&doc, &["circle"]) >= n);
}

#[test]
fn range_comparison_flags_a_bound_that_misses() {
    let d = range_comparison(); // 5 %: reference min 1398 < bound 1402
    let svg = render_svg(&FigureKind::RangeComparison(d), (1200, 800)).unwrap();
    let t = texts(&parse(&svg));
    assert!(t.iter().any(|s| s == "Bound misses part of sampled range"));
    let mut ok = range_comparison();
    // A miss of 0.01 % of the sampled width is noise, not a finding.
    ok.items[2].reference = (1402.0 - 0.019, 1595.0);
    let svg = render_svg(&FigureKind::RangeComparison(ok), (1200, 800)).unwrap();
    let t = texts(&parse(&svg));
    assert!(!t.iter().any(|s| s == "Bound misses part of sampled range"));
}

#[test]
fn pareto_marks_the_chosen_design() {
    let svg = render_svg(&FigureKind::Pareto(pareto()), (1200, 800)).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    assert!(t.iter().filter(|s| *s == "Chosen: 8 µm, cost 70").count() >= 2); // annotation + legend
    assert!(count(&doc, &["polyline", "path"]) >= 1);
}

#[test]
fn allocation_prints_values() {
    let svg = render_svg(&FigureKind::Allocation(allocation()), (1200, 800)).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    for want in [
        "82.0",
        "12.5",
        "95.0",
        "33.3",
        "Allocated",
        "Allowed range",
        "Half backlash b",
    ] {
        assert!(t.iter().any(|s| s == want), "missing {want:?} in {t:?}");
    }
}

#[test]
fn png_size_follows_the_figure_spec() {
    let fig = Figure::new("small", "", FigureKind::Tornado(tornado())).with_size(640, 400);
    let r = render(&fig).unwrap();
    let img = image::load_from_memory(&r.png).unwrap();
    assert_eq!((img.width(), img.height()), (640, 400));
    dump("small_tornado.png", &r.png);
    let small = render(
        &Figure::new("s", "", FigureKind::BoundsVsRate(bounds_vs_rate())).with_size(640, 400),
    )
    .unwrap();
    dump("small_rate.png", &small.png);
    assert!(
        render(&Figure::new("x", "", FigureKind::Tornado(tornado())).with_size(0, 10)).is_err()
    );
}

fn degenerate_figures() -> Vec<FigureKind> {
    let empty_th = TimeHistoryData::new("Empty", "y [N]", vec![], vec![], vec![], vec![]);
    let flat_th = TimeHistoryData::new(
        "Flat",
        "y [N]",
        vec![0.0, 1.0],
        vec![5.0; 2],
        vec![5.0; 2],
        vec![5.0; 2],
    );
    let single_th = TimeHistoryData::new(
        "One point",
        "y [N]",
        vec![0.0],
        vec![0.0],
        vec![],
        vec![0.0],
    );
    let flat_rate = BoundsVsRateData {
        title: "Flat".into(),
        x_label: None,
        y_label: "y".into(),
        rates: vec![5.0],
        bands: vec![RateBand {
            label: "m".into(),
            lower: vec![1.0],
            nominal: vec![],
            upper: vec![1.0],
            outer_lower: vec![],
            outer_upper: vec![],
            verified: vec![],
        }],
        references: vec![],
        y_range: None,
    };
    let empty_rate = BoundsVsRateData {
        rates: vec![],
        bands: vec![],
        ..flat_rate.clone()
    };
    let empty_tornado = TornadoData {
        bars: vec![],
        ..tornado()
    };
    let zero_tornado = TornadoData {
        bars: vec![TornadoBar {
            name: "p".into(),
            low: 4.2,
            high: 4.2,
        }],
        ..tornado()
    };
    let empty_val = ValidationData {
        title: "none".into(),
        panels: vec![],
    };
    let flat_val = ValidationData {
        title: "flat".into(),
        panels: vec![
            ValidationPanel {
                output: "o".into(),
                unit: "".into(),
                truth: vec![1.0; 3],
                surrogate: vec![1.0; 3],
            },
            ValidationPanel {
                output: "e".into(),
                unit: "".into(),
                truth: vec![],
                surrogate: vec![],
            },
        ],
    };
    let empty_range = RangeComparisonData {
        items: vec![],
        ..range_comparison()
    };
    let empty_pareto = ParetoData {
        front: vec![],
        dominated: vec![],
        chosen: None,
        ..pareto()
    };
    let one_pareto = ParetoData {
        front: vec![(1.0, 1.0)],
        dominated: vec![],
        chosen: Some(ChosenDesign {
            x: 1.0,
            y: 1.0,
            label: "c".into(),
        }),
        ..pareto()
    };
    let empty_alloc = AllocationData {
        categories: vec![],
        series: vec![],
        reference: None,
        ..allocation()
    };
    let zero_alloc = AllocationData {
        categories: vec!["a".into()],
        series: vec![BarSeries {
            label: "s".into(),
            values: vec![0.0],
        }],
        reference: None,
        ..allocation()
    };
    let neg_alloc = AllocationData {
        categories: vec!["a".into(), "b".into()],
        series: vec![BarSeries {
            label: "s".into(),
            values: vec![-3.0, -1.0],
        }],
        reference: None,
        ..allocation()
    };
    vec![
        FigureKind::TimeHistory(empty_th),
        FigureKind::TimeHistory(flat_th),
        FigureKind::TimeHistory(single_th),
        FigureKind::BoundsVsRate(flat_rate),
        FigureKind::BoundsVsRate(empty_rate),
        FigureKind::Tornado(empty_tornado),
        FigureKind::Tornado(zero_tornado),
        FigureKind::Validation(empty_val),
        FigureKind::Validation(flat_val),
        FigureKind::RangeComparison(empty_range),
        FigureKind::Pareto(empty_pareto),
        FigureKind::Pareto(one_pareto),
        FigureKind::Allocation(empty_alloc),
        FigureKind::Allocation(zero_alloc),
        FigureKind::Allocation(neg_alloc),
    ]
}

#[test]
fn degenerate_data_renders_without_panicking() {
    for (i, k) in degenerate_figures().into_iter().enumerate() {
        let svg = render_svg(&k, (800, 500)).unwrap_or_else(|e| panic!("case {i}: {e}"));
        parse(&svg);
        let png = render_png(&k, (800, 500)).unwrap_or_else(|e| panic!("case {i}: {e}"));
        dump(&format!("degenerate_{i}.png"), &png);
    }
    // Empty data says so.
    let svg = render_svg(&degenerate_figures()[0], (800, 500)).unwrap();
    assert!(texts(&parse(&svg)).iter().any(|s| s == "No data"));
}

#[test]
fn nan_is_a_typed_error_naming_the_series() {
    let mut th = time_history();
    th.upper[17] = f64::NAN;
    let fig = Figure::new("th", "", FigureKind::TimeHistory(th));
    let err = render(&fig).unwrap_err();
    match &err {
        ReportError::Figure { name, source } => {
            assert_eq!(name, "th");
            match source.as_ref() {
                ReportError::NonFinite { series, index, .. } => {
                    assert_eq!(series, "upper");
                    assert_eq!(*index, 17);
                }
                other => panic!("wrong inner error {other:?}"),
            }
        }
        other => panic!("wrong error {other:?}"),
    }
    assert!(err.to_string().contains("'upper'"), "{err}");

    let mut br = bounds_vs_rate();
    br.bands[1].lower[2] = f64::INFINITY;
    let e = render_svg(&FigureKind::BoundsVsRate(br), (800, 500)).unwrap_err();
    assert!(e.to_string().contains("f3 lower"), "{e}");

    let mut tor = tornado();
    tor.bars[3].high = f64::NAN;
    let e = render_png(&FigureKind::Tornado(tor), (800, 500)).unwrap_err();
    assert!(e.to_string().contains("Eccentricity"), "{e}");

    let mut p = pareto();
    p.front[0].1 = f64::NAN;
    assert!(matches!(
        render_svg(&FigureKind::Pareto(p), (800, 500)),
        Err(ReportError::NonFinite { .. })
    ));

    let mut a = allocation();
    a.series[1].values.pop();
    assert!(matches!(
        render_svg(&FigureKind::Allocation(a), (800, 500)),
        Err(ReportError::LengthMismatch { .. })
    ));
}

#[test]
fn no_system_font_stack_is_linked() {
    // plotters is built without `ttf`, so font-kit (system font lookup) is not in the tree.
    // The same check on the command line: `cargo tree -i font-kit` must find nothing.
    let lock = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock")).unwrap();
    assert!(
        !lock.contains("name = \"font-kit\""),
        "font-kit is in Cargo.lock"
    );
    assert!(!lock.contains("name = \"yeslogic-fontconfig-sys\""));
}

#[test]
fn extreme_magnitudes_do_not_hang_or_panic() {
    let cases = [
        (vec![-1e308, 1e308], "huge"),
        (vec![1e-300, 2e-300], "tiny"),
        (vec![1e15, 1e15 + 1.0], "offset"),
        (vec![f64::MAX, f64::MAX], "max"),
        (vec![-1e250, 1e250], "beyond limit"),
        (vec![1e199, 1.5e199], "near limit"),
    ];
    for (v, what) in cases {
        let th = TimeHistoryData::new(what, "y", vec![0.0, 1.0], v.clone(), v.clone(), v.clone());
        let kind = FigureKind::TimeHistory(th);
        // Either a drawing or a typed error; never a panic or a hang.
        match render_svg(&kind, (600, 400)) {
            Ok(svg) => {
                parse(&svg);
                render_png(&kind, (600, 400)).unwrap();
            }
            Err(e) => {
                assert!(matches!(e, ReportError::InvalidData(_)), "{what}: {e}");
                assert!(
                    ["huge", "max", "beyond limit"].contains(&what),
                    "{what}: {e}"
                );
            }
        }
    }
}

#[test]
fn long_series_are_decimated_conservatively() {
    let n = 200_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-5).collect();
    let nominal: Vec<f64> = t.iter().map(|t| (t * 3000.0).sin()).collect();
    let mut upper: Vec<f64> = nominal.iter().map(|v| v + 0.2).collect();
    upper[123_457] = 5.0; // one spike must survive decimation
    let lower: Vec<f64> = nominal.iter().map(|v| v - 0.2).collect();
    let kind = FigureKind::TimeHistory(TimeHistoryData::new(
        "Long", "y [N]", t, lower, nominal, upper,
    ));
    let svg = render_svg(&kind, (1200, 800)).unwrap();
    assert!(svg.len() < 600_000, "SVG of {} bytes", svg.len());
    // The y axis reaches the spike.
    let t = texts(&parse(&svg));
    assert!(t.iter().any(|s| s == "5"), "{t:?}");
    let png = render_png(&kind, (1200, 800)).unwrap();
    dump("long_series.png", &png);
}

#[test]
fn histogram_has_titles_notes_units_bars_and_limit_lines() {
    let d = histogram();
    let kind = FigureKind::Histogram(d.clone());
    let svg = render_svg(&kind, (1200, 800)).unwrap();
    let doc = parse(&svg);
    let t = texts(&doc);
    for p in &d.panels {
        for want in [
            p.output.clone(),
            p.note.clone(),
            format!("{} [µm]", p.output),
            format!("surrogate, {} parts", p.values.len()),
            format!("true model, {} parts", p.true_values.len()),
        ] {
            assert!(t.contains(&want), "missing {want:?} in {t:?}");
        }
    }
    assert_eq!(t.iter().filter(|s| *s == "density [1/µm]").count(), 2);
    assert_eq!(t.iter().filter(|s| *s == "limit").count(), 2);
    // At least the minimum number of bars per panel, besides backgrounds and shading.
    assert!(
        count(&doc, &["rect"]) >= 2 * 10,
        "{}",
        count(&doc, &["rect"])
    );

    let png = render_png(&kind, (1200, 800)).unwrap();
    let img = image::load_from_memory(&png).expect("PNG decodes");
    assert_eq!((img.width(), img.height()), (1200, 800));
    dump("histogram.png", &png);
    if let Ok(path) = std::env::var("HISTOGRAM_PNG") {
        std::fs::write(path, &png).unwrap();
    }
}

#[test]
fn histogram_without_true_values_or_values_still_renders() {
    let mut d = histogram();
    d.panels[0].true_values.clear();
    d.panels[1].values.clear();
    let svg = render_svg(&FigureKind::Histogram(d.clone()), (800, 500)).unwrap();
    let t = texts(&parse(&svg));
    assert!(t.iter().any(|s| s == "No data"), "{t:?}");
    // The first panel has no true-model legend entry, the second none at all.
    assert!(!t.iter().any(|s| s.starts_with("true model")), "{t:?}");
    assert!(t.contains(&format!("surrogate, {} parts", d.panels[0].values.len())));
    render_png(&FigureKind::Histogram(d), (800, 500)).unwrap();
    let empty = HistogramData {
        title: "none".into(),
        panels: vec![],
    };
    render_svg(&FigureKind::Histogram(empty), (800, 500)).unwrap();
}

#[test]
fn histogram_pages_six_then_two() {
    let panels: Vec<HistogramPanel> = (0..8)
        .map(|i| histogram_panel(&format!("out_{i}"), 20.0, 25.0, true))
        .collect();
    let figs = Figure::histogram_pages("hist", "Parts.", "Distributions", panels.clone(), 6);
    let names: Vec<&str> = figs.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["hist", "hist_2"]);
    let lens: Vec<usize> = figs
        .iter()
        .map(|f| match &f.kind {
            FigureKind::Histogram(d) => d.panels.len(),
            other => panic!("not a histogram: {other:?}"),
        })
        .collect();
    assert_eq!(lens, [6, 2]);
    assert_eq!(figs[1].kind.title(), "Distributions (2/2)");
    assert_eq!(figs[1].caption, "Parts. Page 2 of 2.");
    match &figs[1].kind {
        FigureKind::Histogram(d) => assert_eq!(d.panels[..], panels[6..]),
        _ => unreachable!(),
    }
    dump("histogram_six.png", &render(&figs[0]).unwrap().png);
    // The second page renders its own panels.
    let t = texts(&parse(&render(&figs[1]).unwrap().svg));
    assert!(t.iter().any(|s| s == "out_7") && !t.iter().any(|s| s == "out_0"));
    // One page keeps the plain stem and title.
    let one = Figure::histogram_pages("hist", "Parts.", "Distributions", panels[..6].to_vec(), 6);
    assert_eq!(one.len(), 1);
    assert_eq!(
        (one[0].name.as_str(), one[0].kind.title()),
        ("hist", "Distributions")
    );
}

#[test]
fn histogram_nan_names_the_panel() {
    let mut d = histogram();
    d.panels[1].values[42] = f64::NAN;
    let e = render_svg(&FigureKind::Histogram(d), (800, 500)).unwrap_err();
    match &e {
        ReportError::NonFinite { series, index, .. } => {
            assert_eq!(series, "min_backlash_4000rpm values");
            assert_eq!(*index, 42);
        }
        other => panic!("wrong error {other:?}"),
    }
    let mut d = histogram();
    d.panels[0].true_values[3] = f64::INFINITY;
    let e = render_png(&FigureKind::Histogram(d), (800, 500)).unwrap_err();
    assert!(
        e.to_string().contains("max_dte_p2p_4000rpm true values"),
        "{e}"
    );
    let mut d = histogram();
    d.panels[0].limit = f64::NAN;
    let e = render(&Figure::new("h", "", FigureKind::Histogram(d))).unwrap_err();
    assert!(e.to_string().contains("max_dte_p2p_4000rpm limit"), "{e}");
}

#[test]
fn a_validation_panel_at_the_models_resolution_reads_constant_not_an_r2_of_noise() {
    // f1 over a box it does not depend on: true values and surrogate agree to 1e-12 Hz
    let d = ValidationData {
        title: "Surrogate vs true model".into(),
        panels: vec![ValidationPanel {
            output: "f1_hz".into(),
            unit: "Hz".into(),
            truth: vec![430.0, 430.0 + 1e-12, 430.0 - 1e-12, 430.0],
            surrogate: vec![430.0 + 1.5e-12, 430.0, 430.0, 430.0 - 1e-12],
        }],
    };
    let t = texts(&parse(
        &render_svg(&FigureKind::Validation(d), (1200, 800)).unwrap(),
    ));
    assert!(
        t.iter()
            .any(|s| s == "constant (spread < 1e-9 rel.), max |err| < 1e-9 rel."),
        "{t:?}"
    );
    assert!(
        !t.iter().any(|s| s.contains("e-12") || s.starts_with("R²")),
        "{t:?}"
    );
}
