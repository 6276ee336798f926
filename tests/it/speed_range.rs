//! The operating speed range (`[operating] speed_range_rpm`), the Campbell diagram and the speed
//! sweep: schema errors that name the key, the crossing computation against closed forms, and a
//! small brute force — at each speed of a short range, the true model at the corners of the box is
//! inside the sweep's outer enclosure, and the crossing speeds of the corner models (60 f/(k z_p))
//! are inside the crossing-speed intervals.

use geartol::interval::NoProgress;
use geartol::study::analysis::run_analyses;
use geartol::study::analysis::speed_range::{crossing_intervals, line_meets};
use geartol::study::evaluation::evaluate::{EvalContext, EvalKind};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::truth::gear::GearModel;
use geartol::study::Study;
use std::path::Path;
use std::sync::Arc;

const HEAD: &str = r#"schema_version = 1
name = "t"
[model]
preset = "song2025"
"#;

const UNCERTAIN: &str = r#"
[[uncertain]]
parameter = "bearing_clearance_um"
half_width = 5
[[uncertain]]
parameter = "pinion_mass_kg"
half_width = 0.3
"#;

fn load(text: &str) -> Result<Study, geartol::study::spec::schema::StudyError> {
    Study::from_text(Path::new("t.toml"), text)
}

fn error(text: &str) -> String {
    match load(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_range_gives_evenly_spaced_speeds_merged_with_the_list() {
    let s = load(&format!(
        "{HEAD}[operating]\nspeeds_rpm = [1234]\nspeed_range_rpm = {{ from = 500, to = 5000, points = 10 }}\n{UNCERTAIN}[analyses.campbell]\n"
    ))
    .unwrap();
    let range = s.model.speed_range_rpm.clone().unwrap();
    assert_eq!(range.len(), 10);
    assert_eq!(range[0], 500.0);
    assert_eq!(range[9], 5000.0);
    assert!((range[1] - 1000.0).abs() < 1e-9);
    assert_eq!(s.model.speeds_rpm.len(), 11);
    assert!(s.model.speeds_rpm.windows(2).all(|w| w[0] < w[1]));
    assert!(s.model.speeds_rpm.contains(&1234.0));
    let c = s.analyses.as_ref().unwrap().campbell.clone().unwrap();
    assert_eq!(c.modes, vec![1, 2, 3, 4, 5]);
    assert_eq!(c.harmonics, vec![1, 2, 3]);
    // A list is a range too.
    let s = load(&format!(
        "{HEAD}[operating]\nspeed_range_rpm = [800, 900, 1500]\n"
    ))
    .unwrap();
    assert_eq!(s.model.speeds_rpm, vec![800.0, 900.0, 1500.0]);
}

#[test]
fn bad_ranges_are_refused_naming_the_key_and_line() {
    let cases: [(&str, &str, &str); 8] = [
        (
            "speed_range_rpm = { from = 3000, to = 1000, points = 5 }",
            "operating.speed_range_rpm.from",
            "must be below",
        ),
        (
            "speed_range_rpm = { from = 1000, to = 1000, points = 5 }",
            "operating.speed_range_rpm.from",
            "must be below",
        ),
        (
            "speed_range_rpm = { from = 500, to = 5000, points = 1 }",
            "operating.speed_range_rpm.points",
            "2..=64",
        ),
        (
            "speed_range_rpm = { from = 500, to = 5000, points = 1000 }",
            "operating.speed_range_rpm.points",
            "2..=64",
        ),
        (
            "speed_range_rpm = { from = 500, to = 5000 }",
            "operating.speed_range_rpm",
            "give 'points'",
        ),
        (
            "speed_range_rpm = { from = 500, to = 5000, points = 5, step = 3 }",
            "operating.speed_range_rpm",
            "unknown key 'step'",
        ),
        (
            "speed_range_rpm = [1000, 900]",
            "operating.speed_range_rpm",
            "strictly ascending",
        ),
        (
            "speed_range_rpm = [1000]",
            "operating.speed_range_rpm",
            "at least 2",
        ),
    ];
    for (line, key, what) in cases {
        let text = format!("{HEAD}[operating]\n{line}\n");
        let e = error(&text);
        assert!(e.starts_with("t.toml:6: "), "{line}: {e}");
        assert!(e.contains(key), "{line}: expected key {key}: {e}");
        assert!(e.contains(what), "{line}: expected '{what}': {e}");
    }
    // Points closer than 1 rpm would overwrite each other's report files.
    let e = error(&format!(
        "{HEAD}[operating]\nspeed_range_rpm = {{ from = 1000, to = 1010, points = 40 }}\n"
    ));
    assert!(
        e.contains("operating.speed_range_rpm") && e.contains("round to"),
        "{e}"
    );
    let e = error(&format!("{HEAD}[operating]\n"));
    assert!(
        e.contains("speeds_rpm") && e.contains("speed_range_rpm"),
        "{e}"
    );
}

#[test]
fn the_range_analyses_and_constraints_need_a_range() {
    for section in [
        "[analyses.campbell]",
        "[analyses.speed_sweep]\nmetrics = [\"dte_rms_um\"]",
    ] {
        let e = error(&format!(
            "{HEAD}[operating]\nspeeds_rpm = [1000]\n{UNCERTAIN}{section}\n"
        ));
        assert!(e.contains("speed_range_rpm"), "{section}: {e}");
        // Named at the section's line (line 13: the header after HEAD, [operating] and UNCERTAIN).
        assert!(e.starts_with("t.toml:1"), "{section}: no line: {e}");
    }
    let e = error(&format!(
        "{HEAD}[operating]\nspeed_range_rpm = [1000, 2000]\n{UNCERTAIN}[analyses.campbell]\nharmonics = [0]\n"
    ));
    assert!(e.contains("analyses.campbell.harmonics"), "{e}");
    let e = error(&format!(
        "{HEAD}[operating]\nspeed_range_rpm = [1000, 2000]\n{UNCERTAIN}[analyses.speed_sweep]\nmetrics = [\"nope\"]\n"
    ));
    assert!(
        e.contains("analyses.speed_sweep.metrics") && e.contains("nope"),
        "{e}"
    );

    let allocation = |operating: &str, speeds: &str| {
        format!(
            r#"{HEAD}[operating]
{operating}
[allocation]
[[allocation.tolerances]]
parameter = "pinion_mass_kg"
t_min = 0.01
t_max = 0.3
cost = {{ model = "reciprocal", a = 1.0, b = 1.0 }}
[[allocation.constraints]]
output = "dte_rms_um"
bound = "upper"
limit = 100.0
{speeds}
"#
        )
    };
    let s = load(&allocation(
        "speed_range_rpm = [1000, 2000, 3000]\nspeeds_rpm = [4000]",
        "speeds = \"range\"",
    ))
    .unwrap();
    let names: Vec<String> = s
        .allocation
        .unwrap()
        .constraints
        .iter()
        .map(|c| format!("{}@{:?}", c.name, c.speed_rpm))
        .collect();
    assert_eq!(
        names,
        [
            "dte_rms_um_upper_1000rpm@Some(1000.0)",
            "dte_rms_um_upper_2000rpm@Some(2000.0)",
            "dte_rms_um_upper_3000rpm@Some(3000.0)"
        ]
    );
    let e = error(&allocation("speeds_rpm = [1000]", "speeds = \"range\""));
    assert!(
        e.contains("allocation.constraints[0].speeds") && e.contains("speed_range_rpm"),
        "{e}"
    );
    let e = error(&allocation(
        "speed_range_rpm = [1000, 2000]",
        "speeds = \"all\"",
    ));
    assert!(
        e.contains("allocation.constraints[0].speeds") && e.contains("range"),
        "{e}"
    );
}

#[test]
fn crossings_match_closed_forms() {
    let speeds: Vec<f64> = (0..7).map(|i| 500.0 + 750.0 * i as f64).collect();
    // A speed-independent band: exactly [f_lo/slope, f_hi/slope].
    let slope = 2.0 * 20.0 / 60.0;
    let (lo, hi) = (vec![1000.0; 7], vec![1100.0; 7]);
    let x = crossing_intervals(&speeds, &lo, &hi, slope);
    assert_eq!(x.len(), 1);
    assert!(
        (x[0].0 - 1500.0).abs() < 1e-9 && (x[0].1 - 1650.0).abs() < 1e-9,
        "{x:?}"
    );
    assert!((line_meets(&speeds, &[1050.0; 7], slope).unwrap() - 1575.0).abs() < 1e-9);
    // A band linear in speed (f = a + b n) is interpolated exactly: n = a / (slope − b).
    let b = 0.05;
    let lo: Vec<f64> = speeds.iter().map(|n| 900.0 + b * n).collect();
    let hi: Vec<f64> = speeds.iter().map(|n| 960.0 + b * n).collect();
    let x = crossing_intervals(&speeds, &lo, &hi, slope);
    assert_eq!(x.len(), 1);
    let (a0, a1) = (900.0 / (slope - b), 960.0 / (slope - b));
    assert!(
        (x[0].0 - a0).abs() < 1e-9 && (x[0].1 - a1).abs() < 1e-9,
        "{x:?} vs {a0} {a1}"
    );
    // Outside the range: none; across an end: clipped to the range.
    assert!(crossing_intervals(&speeds, &[5000.0; 7], &[5100.0; 7], slope).is_empty());
    let x = crossing_intervals(&speeds, &[100.0; 7], &[400.0; 7], slope);
    assert_eq!(x.len(), 1);
    assert!(
        (x[0].0 - 500.0).abs() < 1e-9 && (x[0].1 - 600.0).abs() < 1e-9,
        "{x:?}"
    );
}

/// A short range at three speeds, two uncertain parameters, one metric: the corners of the box
/// against the sweep's outer enclosure and the crossing intervals.
#[test]
fn corners_of_the_box_are_inside_the_sweep_and_the_crossings() {
    let start = std::time::Instant::now();
    let text = format!(
        r#"{HEAD}[operating]
speed_range_rpm = {{ from = 1000, to = 3000, points = 3 }}
{UNCERTAIN}
[surrogate]
order = 3
random_points = 0
refinement_budget = 30
max_pieces = 4
[analyses.campbell]
harmonics = [1, 2, 3]
[analyses.speed_sweep]
metrics = ["mesh_force_max_n"]
"#
    );
    let study = load(&text).unwrap();
    let r = run_analyses(&study, &Evaluator::new(None, &NoProgress)).unwrap();
    let campbell = r.campbell.as_ref().unwrap();
    assert!(!campbell.speed_dependent);
    assert_eq!(r.speed_sweep.len(), 3);

    let widest = study.analyses.as_ref().unwrap().widest_box();
    let corners: Vec<Vec<f64>> = (0..4)
        .map(|c| {
            widest
                .iter()
                .enumerate()
                .map(|(i, (lo, hi))| if c >> i & 1 == 0 { *lo } else { *hi })
                .collect()
        })
        .collect();
    let z = study.model.params.pinion_teeth;
    let mut corner_modes: Vec<Vec<f64>> = Vec::new();
    for row in &r.speed_sweep {
        let model = GearModel {
            base: study.model.params.clone(),
            settings: study.model.settings.clone(),
            keys: study.analyses.as_ref().unwrap().keys(),
            kind: EvalKind::Response,
            channels: vec![],
            series_stride: 1,
        };
        let ctx = EvalContext::new(Arc::new(model), row.speed_rpm);
        for p in &corners {
            let rec = ctx.compute(p).unwrap();
            let v = rec.metric(row.metric).unwrap();
            let slack = 1e-9 * v.abs();
            assert!(
                v >= row.outer_lower - slack && v <= row.outer_upper + slack,
                "{} rpm {} at {p:?}: {v} outside [{}, {}]",
                row.speed_rpm,
                row.metric,
                row.outer_lower,
                row.outer_upper
            );
            corner_modes.push(rec.natural_frequencies_hz.clone());
        }
    }
    let (from, to) = (campbell.range_rpm[0], campbell.range_rpm[1]);
    let mut checked = 0;
    for x in &campbell.crossings {
        let slope = x.harmonic as f64 * z / 60.0;
        let width = x.speed_upper_rpm - x.speed_lower_rpm;
        assert!(width > 0.0);
        for f in &corner_modes {
            let n = f[(x.mode - 1) as usize] / slope;
            let tol = 0.01 * width;
            assert!(
                n >= x.speed_lower_rpm - tol && n <= x.speed_upper_rpm + tol,
                "f{} × {}: corner crossing {n} rpm outside [{}, {}]",
                x.mode,
                x.harmonic,
                x.speed_lower_rpm,
                x.speed_upper_rpm
            );
            assert!(n >= x.outer_speed_lower_rpm && n <= x.outer_speed_upper_rpm);
        }
        checked += 1;
    }
    // Every mode and harmonic whose nominal crossing is inside the range is listed.
    for m in 1..=5usize {
        for k in [1, 2, 3] {
            let slope = k as f64 * z / 60.0;
            let n = r.speeds[0].natural_frequencies[m - 1].nominal / slope;
            if n > from && n < to {
                assert!(
                    campbell
                        .crossings
                        .iter()
                        .any(|x| x.mode as usize == m && x.harmonic == k),
                    "f{m} × {k} at {n} rpm is missing"
                );
            }
        }
    }
    assert!(checked >= 3, "{checked} crossings");
    eprintln!(
        "{checked} crossings checked in {:.1} s",
        start.elapsed().as_secs_f64()
    );
}

#[test]
fn the_campbell_figure_renders_and_names_bad_data() {
    use geartol::report::{
        render, CampbellBand, CampbellData, CrossingMark, Figure, FigureKind, HarmonicLine,
    };
    let speeds = vec![500.0, 2750.0, 5000.0];
    let band = |f: f64, label: &str| CampbellBand {
        label: label.into(),
        nominal: vec![f; 3],
        lower: vec![f - 10.0; 3],
        upper: vec![f + 10.0; 3],
        outer_lower: vec![f - 11.0; 3],
        outer_upper: vec![f + 11.0; 3],
    };
    let mut data = CampbellData {
        title: "Campbell".into(),
        x_label: "Pinion speed [rpm]".into(),
        y_label: "Frequency [Hz]".into(),
        speeds,
        operating: (500.0, 5000.0),
        // Two groups far apart: two panels.
        bands: vec![band(430.0, "f1"), band(450.0, "f2"), band(2540.0, "f5")],
        harmonics: vec![HarmonicLine {
            label: "1×".into(),
            slope: 20.0 / 60.0,
        }],
        crossings: vec![CrossingMark {
            band: 0,
            label: "f1 × 1".into(),
            speed_lower: 1260.0,
            speed_upper: 1320.0,
            nominal: Some((1290.0, 430.0)),
            frequency: 430.0,
        }],
    };
    let r = render(&Figure::new(
        "campbell",
        "",
        FigureKind::Campbell(data.clone()),
    ))
    .unwrap();
    assert!(r.svg.contains("f1 × 1") && r.svg.contains("1×"));
    assert!(r.png.len() > 1000);
    data.bands[1].upper[2] = f64::NAN;
    let e = render(&Figure::new(
        "campbell",
        "",
        FigureKind::Campbell(data.clone()),
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("f2 upper"), "{e}");
    data.bands[1].upper.pop();
    let e = render(&Figure::new("campbell", "", FigureKind::Campbell(data)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("f2 upper"), "{e}");
}
