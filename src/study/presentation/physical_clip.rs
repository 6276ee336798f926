//! Interval bounds held to the outputs' physical ranges before anything is printed or drawn.
//!
//! An interval surrogate is a polynomial: over a rough response (a speed near a resonance, a
//! contact-loss regime) its estimate or its outer bound can leave the range the output can take by
//! definition — a peak-to-peak value below zero, a peak mesh force of −36 kN
//! ([`crate::study::spec::output::PhysicalRange`]). Such a bound says only that the output is at the
//! range's edge or beyond what the surrogate can resolve, so the report shows it at the edge: every
//! estimate, inclusion bound and outer bound of the analyses (per-speed rows and their validation
//! rows, the speed sweep and the Campbell bands) is clipped, and each clip is recorded
//! ([`RangeClip`], results.json `physical_range_clips`) and flagged in words. Nominal values are true-model values and are never
//! clipped.

use crate::report::{format_sig, Flag};
use crate::study::analysis::{AnalysisResults, BoundSeries, ValidationRow};
use crate::study::spec::output::{Output, PhysicalRange};
use crate::study::spec::validate::Study;
use serde::Serialize;

/// One bound moved to the edge of its output's physical range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeClip {
    /// The output's name.
    pub output: String,
    /// The output's unit.
    pub unit: String,
    /// Speed of the row, in rpm (`None` for a Campbell band, which spans the range's speeds).
    pub speed_rpm: Option<f64>,
    /// The deviation rate of a per-speed row (`None` for the speed sweep and the Campbell bands,
    /// which are at the widest box).
    pub rate: Option<f64>,
    /// `"lower (estimate)"`, `"outer upper"`, …
    pub bound: &'static str,
    /// The surrogate's value before clipping.
    pub value: f64,
    /// The edge of the physical range the value was moved to, in the output's unit.
    pub clipped_to: f64,
    /// Why the output cannot pass that edge (e.g. a force that cannot be negative).
    pub reason: &'static str,
}

/// The physical range of `output` in `study` (`None`: none applies). The mesh-force range needs a
/// positive mean driving torque that is not itself uncertain.
pub fn range_of(study: &Study, output: Output) -> Option<PhysicalRange> {
    let r = output.physical_range();
    if r.lower.is_none() && r.upper.is_none() {
        return None;
    }
    if r.needs_positive_torque() {
        let torque_uncertain = study.analyses.iter().any(|a| {
            a.uncertain
                .iter()
                .any(|u| u.key.starts_with("pinion_torque_mean"))
        });
        if study.model.params.pinion_torque_mean <= 0.0 || torque_uncertain {
            return None;
        }
    }
    Some(r)
}

/// Where a clipped value sits.
struct Site<'a> {
    output: &'a str,
    unit: &'a str,
    speed_rpm: Option<f64>,
    rate: Option<f64>,
}

/// Clips `x` into `range`, recording the clip.
fn clip(
    range: &PhysicalRange,
    x: &mut f64,
    bound: &'static str,
    at: &Site,
    out: &mut Vec<RangeClip>,
) {
    if range.excludes(*x) {
        let to = range.clip(*x);
        out.push(RangeClip {
            output: at.output.to_string(),
            unit: at.unit.to_string(),
            speed_rpm: at.speed_rpm,
            rate: at.rate,
            bound,
            value: *x,
            clipped_to: to,
            reason: range.reason,
        });
        *x = to;
    }
}

fn clip_series(
    study: &Study,
    speed: f64,
    rates: &[f64],
    s: &mut BoundSeries,
    out: &mut Vec<RangeClip>,
) {
    let Some(range) = Output::parse(&s.name).and_then(|o| range_of(study, o)) else {
        return;
    };
    let (name, unit) = (s.name.clone(), s.unit.clone());
    let columns: [(&'static str, &mut Vec<f64>); 6] = [
        ("lower (estimate)", &mut s.lower),
        ("upper (estimate)", &mut s.upper),
        ("inclusion lower", &mut s.inclusion_lower),
        ("inclusion upper", &mut s.inclusion_upper),
        ("outer lower", &mut s.outer_lower),
        ("outer upper", &mut s.outer_upper),
    ];
    for (bound, values) in columns {
        for (i, x) in values.iter_mut().enumerate() {
            let at = Site {
                output: &name,
                unit: &unit,
                speed_rpm: Some(speed),
                rate: rates.get(i).copied(),
            };
            clip(&range, x, bound, &at, out);
        }
    }
}

/// A validation row's estimate and outer bounds (its true values and pointwise predictions are
/// observations, not bounds, and stay as they are).
fn clip_validation(study: &Study, v: &mut ValidationRow, out: &mut Vec<RangeClip>) {
    let Some(range) = Output::parse(&v.output).and_then(|o| range_of(study, o)) else {
        return;
    };
    let (name, unit) = (v.output.clone(), v.unit.clone());
    let at = Site {
        output: &name,
        unit: &unit,
        speed_rpm: Some(v.speed_rpm),
        rate: Some(v.rate),
    };
    for (bound, x) in [
        ("validation: lower (estimate)", &mut v.surrogate_lower),
        ("validation: upper (estimate)", &mut v.surrogate_upper),
        ("validation: outer lower", &mut v.outer_lower),
        ("validation: outer upper", &mut v.outer_upper),
    ] {
        clip(&range, x, bound, &at, out);
    }
}

/// The analyses with every bound inside its output's physical range, and the clips made.
pub fn clip_analyses(study: &Study, r: &AnalysisResults) -> (AnalysisResults, Vec<RangeClip>) {
    let mut c = r.clone();
    let mut out = Vec::new();
    for sp in &mut c.speeds {
        for s in sp.natural_frequencies.iter_mut().chain(&mut sp.mean_values) {
            clip_series(study, sp.speed_rpm, &r.rates, s, &mut out);
        }
        for v in &mut sp.validation {
            clip_validation(study, v, &mut out);
        }
    }
    for row in &mut c.speed_sweep {
        let Some(range) = range_of(study, Output::Metric(row.metric)) else {
            continue;
        };
        let at = Site {
            output: row.metric.name(),
            unit: &row.unit.clone(),
            speed_rpm: Some(row.speed_rpm),
            rate: None,
        };
        for (bound, x) in [
            ("lower (estimate)", &mut row.lower),
            ("upper (estimate)", &mut row.upper),
            ("outer lower", &mut row.outer_lower),
            ("outer upper", &mut row.outer_upper),
        ] {
            clip(&range, x, bound, &at, &mut out);
        }
    }
    if let Some(camp) = &mut c.campbell {
        for b in &mut camp.bands {
            let o = Output::NaturalFrequency(b.mode);
            let Some(range) = range_of(study, o) else {
                continue;
            };
            let name = o.name();
            for (bound, values) in [
                ("lower (estimate)", &mut b.lower),
                ("upper (estimate)", &mut b.upper),
                ("outer lower", &mut b.outer_lower),
                ("outer upper", &mut b.outer_upper),
            ] {
                for x in values.iter_mut() {
                    let at = Site {
                        output: &name,
                        unit: "Hz",
                        speed_rpm: None,
                        rate: None,
                    };
                    clip(&range, x, bound, &at, &mut out);
                }
            }
        }
    }
    (c, out)
}

/// One flag per output whose bounds were clipped, in the reader's words, with up to three examples.
pub fn clip_flags(clips: &[RangeClip]) -> Vec<Flag> {
    let mut outputs: Vec<&str> = clips.iter().map(|c| c.output.as_str()).collect();
    outputs.dedup();
    outputs.sort_unstable();
    outputs.dedup();
    outputs
        .into_iter()
        .map(|name| {
            let mine: Vec<&RangeClip> = clips.iter().filter(|c| c.output == name).collect();
            let first = mine[0];
            let examples: Vec<String> = mine
                .iter()
                .take(3)
                .map(|c| {
                    format!(
                        "{}{} {} {}",
                        c.speed_rpm
                            .map_or(String::new(), |s| format!("at {} rpm ", format_sig(s, 6))),
                        c.bound,
                        format_sig(c.value, 5),
                        c.unit
                    )
                })
                .collect();
            Flag::warning(format!(
                "{} ({name}): {} surrogate bound(s) lie outside what it can physically take ({}), e.g. {}; the tables and figures show them at the edge of that range, and results.json lists each under physical_range_clips. Near such bounds the surrogate does not resolve the response: read the outer bounds there as \"at the edge or beyond\".",
                crate::study::spec::output::output_label(name),
                mine.len(),
                first.reason,
                examples.join("; "),
            ))
        })
        .collect()
}
