//! Side-by-side with the numbers the seed paper reports (`reference/paper_values.toml`, embedded).
//!
//! Which rows a study gets follows from what it analyses, not from its name:
//! - natural frequencies with the `song2025-table2` preset → Table 2 (nominal f1 … f5) and the
//!   paper's ranking "f5 most sensitive to the pinion mass, then f3";
//! - `bearing_clearance_um` uncertain with the clearance means requested, at 1000 or 4000 rpm → the
//!   paper's mean bearing clearance (71 → 76 µm) and gear clearance (83.5 → 84.5 µm) over 0–20 %.
//!
//! The paper's post-processing of its clearance means is not described (docs/model.md §9): we compare our
//! nominal with the paper's value at 0 % and our upper bound at the widest rate with its value at 20 %.

use crate::study::analysis::{AnalysisResults, BoundSeries, SpeedResults};
use crate::study::spec::views::AnalysisView;
use serde::{Deserialize, Serialize};

const PAPER_VALUES: &str = include_str!("../../../reference/paper_values.toml");

#[derive(Deserialize)]
struct PaperValues {
    table2_natural_frequencies_hz: Table2,
    bearing_clearance_study_1000rpm: ClearanceStudy,
    bearing_clearance_study_4000rpm: ClearanceStudy,
}

#[derive(Deserialize)]
struct Table2 {
    f1: f64,
    f2: f64,
    f3: f64,
    f4: f64,
    f5: f64,
}

#[derive(Deserialize)]
struct ClearanceStudy {
    mean_bearing_clearance_um: [f64; 2],
    mean_gear_clearance_um: [f64; 2],
}

/// One comparison row: ours, theirs and why they differ.
#[derive(Debug, Clone, Serialize)]
pub struct PaperRow {
    /// What is compared, e.g. `Table 2: f1 (nominal)`.
    pub quantity: String,
    /// Unit of `ours` and `theirs`.
    pub unit: String,
    /// Our value.
    pub ours: f64,
    /// The paper's value (`None` where the paper reports no number for it).
    pub theirs: Option<f64>,
    /// Why the two differ, or what the comparison shows.
    pub why: String,
}

fn values() -> PaperValues {
    toml::from_str(PAPER_VALUES).expect("embedded paper_values.toml parses")
}

fn find<'a>(series: &'a [BoundSeries], name: &str) -> Option<&'a BoundSeries> {
    series.iter().find(|s| s.name == name)
}

/// The comparison rows for a study's results (empty when the paper reports nothing comparable).
pub fn compare(study: AnalysisView<'_>, results: &AnalysisResults) -> Vec<PaperRow> {
    let pv = values();
    let mut rows = Vec::new();
    let Some(first) = results.speeds.first() else {
        return rows;
    };
    let analyses = study.analyses;
    if analyses.natural_frequency_modes.is_some() && study.model.preset == "song2025-table2" {
        rows.extend(table2_rows(&pv, first));
        if analyses.uncertain.iter().any(|u| u.key == "pinion_mass_kg") {
            rows.push(fig4_row(first));
        }
    }
    if analyses
        .uncertain
        .iter()
        .any(|u| u.key == "bearing_clearance_um")
    {
        for sp in &results.speeds {
            rows.extend(clearance_rows(&pv, sp, results));
        }
    }
    rows
}

/// Table 2: our nominal f1–f5 against the paper's.
fn table2_rows(pv: &PaperValues, first: &SpeedResults) -> Vec<PaperRow> {
    let t2 = &pv.table2_natural_frequencies_hz;
    [t2.f1, t2.f2, t2.f3, t2.f4, t2.f5]
        .into_iter()
        .enumerate()
        .map(|(i, theirs)| {
            let ours = first.natural_frequencies[i].nominal;
            let rel = (ours - theirs).abs() / theirs;
            PaperRow {
                quantity: format!("Table 2: f{} (nominal)", i + 1),
                unit: "Hz".into(),
                ours,
                theirs: Some(theirs),
                why: if rel < 1e-4 {
                    "agrees (linear model of docs/model.md §8: k_m 5.1845e8 N/m, supports 2e9/1e8 N/m)"
                        .into()
                } else {
                    format!(
                        "differs by {:.3} %: the overrides change the Table 2 model",
                        rel * 100.0
                    )
                },
            }
        })
        .collect()
}

/// Fig. 4 shows f1, f3 and f5; the paper ranks them by how much their bounds open with the pinion
/// mass.
fn fig4_row(first: &SpeedResults) -> PaperRow {
    let width = |i: usize| {
        let s = &first.natural_frequencies[i];
        s.upper.last().copied().unwrap_or(f64::NAN) - s.lower.last().copied().unwrap_or(f64::NAN)
    };
    let mut shown: Vec<(usize, f64)> = [0usize, 2, 4].iter().map(|&i| (i + 1, width(i))).collect();
    shown.sort_by(|a, b| b.1.total_cmp(&a.1));
    let order: Vec<String> = shown
        .iter()
        .map(|(i, w)| format!("f{i} ({w:.0} Hz)"))
        .collect();
    let agrees = shown[0].0 == 5 && shown[1].0 == 3;
    let f4 = width(3);
    PaperRow {
        quantity: "Width of the f5 bound at the widest rate".into(),
        unit: "Hz".into(),
        ours: width(4),
        theirs: None,
        why: format!(
            "paper (Fig. 4, f1/f3/f5): f5 most sensitive to the pinion mass, then f3; ours: {} — {}. Not shown in the paper: f4 opens by {f4:.0} Hz, {} f5",
            order.join(" > "),
            if agrees { "agrees" } else { "DISAGREES (a finding: see the sensitivity table)" },
            if f4 > width(4) { "more than" } else { "less than" }
        ),
    }
}

/// The clearance study at 1000 or 4000 rpm: the mean bearing and gear clearances, nominal and at
/// the widest rate, against the paper's (none at other speeds).
fn clearance_rows(pv: &PaperValues, sp: &SpeedResults, results: &AnalysisResults) -> Vec<PaperRow> {
    let paper = if (sp.speed_rpm - 1000.0).abs() < 1e-9 {
        &pv.bearing_clearance_study_1000rpm
    } else if (sp.speed_rpm - 4000.0).abs() < 1e-9 {
        &pv.bearing_clearance_study_4000rpm
    } else {
        return Vec::new();
    };
    let mut rows = Vec::new();
    for (metric, label, theirs) in [
        (
            "bearing_clearance_mean_um",
            "mean bearing clearance (ball-1 gap)",
            paper.mean_bearing_clearance_um,
        ),
        (
            "half_backlash_mean_um",
            "mean gear clearance (half backlash)",
            paper.mean_gear_clearance_um,
        ),
    ] {
        let Some(s) = find(&sp.mean_values, metric) else {
            continue;
        };
        rows.push(PaperRow {
            quantity: format!("{label}, nominal (0 %), {} rpm", sp.speed_rpm),
            unit: "µm".into(),
            ours: s.nominal,
            theirs: Some(theirs[0]),
            why: "the paper's averaging of its clearance outputs is not described (docs/model.md §9); K_b = 5e9 N/m^1.5 is our calibration of Table 1's 2e8".into(),
        });
        rows.push(PaperRow {
            quantity: format!("{label}, upper bound at {:.0} %, {} rpm", results.rates.last().copied().unwrap_or(0.0) * 100.0, sp.speed_rpm),
            unit: "µm".into(),
            ours: *s.upper.last().unwrap_or(&f64::NAN),
            theirs: Some(theirs[1]),
            why: "the paper reports a rise of ~1 µm (gear) and ~5 µm (bearing) over 0–20 %; compare the rises, not only the levels".into(),
        });
    }
    rows
}
