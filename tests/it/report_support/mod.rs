//! Sample data shared by the report tests (realistic shapes, made up numbers).
#![allow(dead_code)]

use geartol::report::*;

pub fn time_history() -> TimeHistoryData {
    let n = 2000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 2e-5).collect();
    let nominal: Vec<f64> = t
        .iter()
        .map(|&t| 1500.0 + 180.0 * (2.0 * std::f64::consts::PI * 1250.0 * t).sin())
        .collect();
    let lower: Vec<f64> = nominal
        .iter()
        .map(|v| v - 60.0 - 0.05 * (v - 1500.0).abs())
        .collect();
    let upper: Vec<f64> = nominal
        .iter()
        .map(|v| v + 70.0 + 0.08 * (v - 1500.0).abs())
        .collect();
    let mut d = TimeHistoryData::new(
        "Dynamic mesh force, 5 % deviation rate",
        "Mesh force F_m [N]",
        t,
        lower,
        nominal,
        upper,
    );
    d.references.push(ReferenceSeries::markers(
        "Song et al. 2025, Fig. 6 (digitised)",
        vec![
            (0.0002, 1780.0),
            (0.0006, 1260.0),
            (0.001, 1760.0),
            (0.0014, 1240.0),
        ],
    ));
    d
}

pub fn bounds_vs_rate() -> BoundsVsRateData {
    let rates = vec![1.0, 2.0, 3.0, 4.0, 5.0];
    let band = |base: f64, slope: f64, label: &str| RateBand {
        label: label.into(),
        lower: rates.iter().map(|r| base - slope * r).collect(),
        nominal: rates.iter().map(|_| base).collect(),
        upper: rates.iter().map(|r| base + 1.2 * slope * r).collect(),
        outer_lower: rates.iter().map(|r| base - 1.3 * slope * r).collect(),
        outer_upper: rates.iter().map(|r| base + 1.5 * slope * r).collect(),
        verified: vec![true, true, false, true, false],
    };
    BoundsVsRateData {
        title: "Natural frequency bounds vs deviation rate".into(),
        x_label: None,
        y_label: "Natural frequency [Hz]".into(),
        rates: rates.clone(),
        bands: vec![
            band(1250.0, 14.0, "f1"),
            band(2100.0, 22.0, "f3"),
            band(2900.0, 30.0, "f5"),
        ],
        references: vec![],
        y_range: None,
    }
}

pub fn tornado() -> TornadoData {
    TornadoData {
        title: "Sensitivity of the RMS transmission error".into(),
        x_label: "RMS transmission error [µm]".into(),
        nominal: 4.2,
        bars: vec![
            TornadoBar {
                name: "Half backlash b [µm]".into(),
                low: 4.0,
                high: 4.5,
            },
            TornadoBar {
                name: "Mesh stiffness k_m [N/m]".into(),
                low: 3.1,
                high: 5.6,
            },
            TornadoBar {
                name: "Bearing clearance c_b [µm]".into(),
                low: 4.1,
                high: 4.25,
            },
            TornadoBar {
                name: "Eccentricity e_p [µm]".into(),
                low: 3.8,
                high: 4.9,
            },
            TornadoBar {
                name: "Damping ratio ζ [-]".into(),
                low: 4.35,
                high: 4.1,
            },
            TornadoBar {
                name: "A very long parameter name that must be shortened to fit the chart".into(),
                low: 4.15,
                high: 4.27,
            },
        ],
        max_bars: None,
        low_label: None,
        high_label: None,
        origin_label: None,
    }
}

pub fn validation() -> ValidationData {
    let panel = |name: &str, unit: &str, scale: f64, noise: f64| {
        let truth: Vec<f64> = (0..60)
            .map(|i| scale * (1.0 + 0.3 * ((i as f64) * 0.7).sin()))
            .collect();
        let surrogate = truth
            .iter()
            .enumerate()
            .map(|(i, t)| t + noise * scale * ((i as f64) * 1.3).cos())
            .collect();
        ValidationPanel {
            output: name.into(),
            unit: unit.into(),
            truth,
            surrogate,
        }
    };
    ValidationData {
        title: "Chebyshev surrogate vs true model (60 Sobol points)".into(),
        panels: vec![
            panel("Mean mesh force", "N", 1500.0, 0.004),
            panel("RMS TE", "µm", 4.0, 0.02),
            panel("f1", "Hz", 1250.0, 0.001),
        ],
    }
}

pub fn range_comparison() -> RangeComparisonData {
    let item = |name: &str, b: (f64, f64), r: (f64, f64), n: f64| RangeItem {
        name: name.into(),
        bound: b,
        reference: r,
        nominal: Some(n),
    };
    RangeComparisonData {
        title: "Interval bound vs brute-force range of the mean mesh force".into(),
        x_label: "Mean mesh force [N]".into(),
        items: vec![
            item("1 % deviation", (1480.0, 1522.0), (1483.0, 1519.0), 1500.0),
            item("3 % deviation", (1440.0, 1566.0), (1447.0, 1556.0), 1500.0),
            item("5 % deviation", (1402.0, 1610.0), (1398.0, 1595.0), 1500.0),
        ],
        bound_label: None,
        reference_label: None,
    }
}

pub fn pareto() -> ParetoData {
    let front: Vec<(f64, f64)> = (0..12)
        .map(|i| {
            let x = 4.0 + i as f64 * 1.0;
            (x, 20.0 + 400.0 / x)
        })
        .collect();
    let dominated = (0..30)
        .map(|i| {
            let x = 4.5 + (i % 11) as f64;
            (x, 30.0 + 400.0 / x + (i as f64 * 3.7) % 25.0)
        })
        .collect();
    ParetoData {
        title: "Cost vs limit on the RMS transmission error".into(),
        x_label: "Limit on RMS TE [µm]".into(),
        y_label: "Relative manufacturing cost [-]".into(),
        front,
        dominated,
        chosen: Some(ChosenDesign {
            x: 8.0,
            y: 70.0,
            label: "Chosen: 8 µm, cost 70".into(),
        }),
        front_label: None,
        infeasible: vec![3.5],
    }
}

pub fn allocation() -> AllocationData {
    AllocationData {
        title: "Allocated tolerances".into(),
        x_label: "Half-width / allowed range [%]".into(),
        categories: vec![
            "Half backlash b".into(),
            "Mesh stiffness k_m".into(),
            "Bearing clearance c_b".into(),
            "Eccentricity e_p".into(),
        ],
        series: vec![
            BarSeries {
                label: "Equal split".into(),
                values: vec![50.0, 50.0, 50.0, 50.0],
            },
            BarSeries {
                label: "Allocated".into(),
                values: vec![82.0, 12.5, 95.0, 33.3],
            },
        ],
        reference: Some(ReferenceLine {
            value: 100.0,
            label: "Allowed range".into(),
        }),
        value_digits: None,
    }
}

/// One figure of each type.
pub fn all_figures() -> Vec<Figure> {
    vec![
        Figure::new(
            "time_history",
            "Mesh force envelope.",
            FigureKind::TimeHistory(time_history()),
        ),
        Figure::new(
            "bounds_vs_rate",
            "Bounds vs rate.",
            FigureKind::BoundsVsRate(bounds_vs_rate()),
        ),
        Figure::new("tornado", "Tornado.", FigureKind::Tornado(tornado())),
        Figure::new(
            "validation",
            "Surrogate validation.",
            FigureKind::Validation(validation()),
        ),
        Figure::new(
            "validation_six",
            "Six outputs.",
            FigureKind::Validation(validation_six()),
        ),
        Figure::new(
            "range_comparison",
            "Bound vs brute force.",
            FigureKind::RangeComparison(range_comparison()),
        ),
        Figure::new("pareto", "Pareto front.", FigureKind::Pareto(pareto())),
        Figure::new(
            "allocation",
            "Allocation.",
            FigureKind::Allocation(allocation()),
        ),
        Figure::new(
            "histogram",
            "Distributions over the parts.",
            FigureKind::Histogram(histogram()),
        ),
    ]
}

/// Write the PNGs to `$REPORT_DUMP_DIR` if set (for looking at them by eye).
pub fn dump(name: &str, bytes: &[u8]) {
    if let Ok(dir) = std::env::var("REPORT_DUMP_DIR") {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(std::path::Path::new(&dir).join(name), bytes).unwrap();
    }
}

/// Six outputs with long names and tiny relative spreads (as real studies give).
pub fn validation_six() -> ValidationData {
    let names = [
        ("centre_distance_mean_mm", "mm", 200.09, 0.008),
        ("pressure_angle_mean_deg", "deg", 20.076, 0.006),
        ("deflection_angle_mean_deg", "deg", 0.038, 0.003),
        ("half_backlash_mean_um", "µm", 83.3, 2.8),
        ("bearing_clearance_mean_um", "µm", 100.3, 12.0),
        ("dte_p2p_um", "µm", 26.95, 0.15),
    ];
    ValidationData {
        title: "Surrogate vs true model, 1000 rpm".into(),
        panels: names
            .iter()
            .map(|&(n, u, c, h)| {
                let truth: Vec<f64> = (0..9).map(|i| c - h + 2.0 * h * i as f64 / 8.0).collect();
                let surrogate = truth
                    .iter()
                    .enumerate()
                    .map(|(i, t)| t + h * 1e-5 * (i as f64).sin())
                    .collect();
                ValidationPanel {
                    output: n.into(),
                    unit: u.into(),
                    truth,
                    surrogate,
                }
            })
            .collect(),
    }
}

/// Deterministic stand-in for normal samples: the inverse of the logistic CDF at evenly spread
/// probabilities (bell-shaped, no random generator needed).
fn bell(n: usize, mean: f64, scale: f64) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let p = (i as f64 + 0.5) / n as f64;
            mean + scale * (p / (1.0 - p)).ln()
        })
        .collect()
}

/// One panel: `n` surrogate and `m` true-model values around `mean` against `limit`.
pub fn histogram_panel(output: &str, mean: f64, limit: f64, upper: bool) -> HistogramPanel {
    HistogramPanel {
        output: output.into(),
        unit: "µm".into(),
        values: bell(4000, mean, 1.5),
        true_values: bell(299, mean + 0.4, 1.6),
        limit,
        upper,
        note: "P = 99.02 % ± 0.11 % (surrogate), 98.3 % [96.1, 99.3] (true, 299 parts)".into(),
    }
}

/// Two panels: an upper limit on the right, a lower limit on the left.
pub fn histogram() -> HistogramData {
    HistogramData {
        title: "Outputs over the parts, chosen design".into(),
        panels: vec![
            histogram_panel("max_dte_p2p_4000rpm", 20.0, 27.0, true),
            histogram_panel("min_backlash_4000rpm", 60.0, 52.0, false),
        ],
    }
}

/// Whether a number as written carries float noise: a run of eight zeros or nines after its first
/// significant digit (`50.00000000000001`, `0.30000000000000004`, `2.9999999999`; the rule of
/// `report::numfmt::NOISE_RUN`).
pub fn noisy_digits(text: &str) -> bool {
    let digits: String = text
        .chars()
        .take_while(|c| *c != 'e' && *c != 'E' && *c != '×')
        .filter(char::is_ascii_digit)
        .skip_while(|c| *c == '0')
        .collect();
    digits.contains("00000000") || digits.contains("99999999")
}

pub mod shipped;
