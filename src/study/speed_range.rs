//! The operating speed range: the Campbell diagram (natural-frequency bands against the mesh
//! harmonics, and the speeds at which they cross) and the speed sweep (metric intervals at every
//! speed of the range: the run-up plot).
//!
//! Both are read off the per-speed analyses ([`super::analysis`]): a speed of the range is a speed
//! of the study, whose natural frequencies and metrics are bounded over the widest box with the
//! usual per-row evidence (validation, refit, subdivision, status). Nothing is fitted here.
//!
//! **Crossings.** The k-th mesh harmonic is the line f = k·z_p·n/60 (n: pinion speed in rpm). Where
//! the band [f_lo(n), f_hi(n)] of a mode does not depend on the speed (this model: the natural
//! frequencies are the linearisation at the static equilibrium under gravity and the mean torques,
//! neither of which depends on the speed; docs/model.md §8), the crossing speeds are exactly
//! n ∈ [60 f_lo/(k z_p), 60 f_hi/(k z_p)] (`closed_form`). Otherwise the band is interpolated
//! linearly between the speeds of the range and the crossing speeds are where the line lies inside
//! it (`interpolated`: exact at the range's speeds, with an error of order h² |f''| / (8 |slope|)
//! between them, h the spacing of the range).

use super::analysis::{AnalysisResults, BoundSeries, SpeedResults};
use super::validate::Study;
use crate::interval::BoundStatus;
use crate::report::{
    BoundsVsRateData, CampbellBand, CampbellData, Cell, CrossingMark, Figure, FigureKind,
    HarmonicLine, RateBand, Table,
};
use serde::Serialize;

/// Relative change of a band over the range below which it counts as speed-independent (the
/// static equilibrium is solved to 1e-10 of the load; `analysis::RESOLUTION_FLOOR`).
const SPEED_INDEPENDENT_REL: f64 = 1e-9;

/// One mode's band over the speeds of the range (widest box).
#[derive(Debug, Clone, Serialize)]
pub struct ModeBand {
    pub mode: u32,
    pub nominal: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub outer_lower: Vec<f64>,
    pub outer_upper: Vec<f64>,
    pub status: Vec<BoundStatus>,
}

/// The speeds at which one mode's band meets one mesh harmonic.
#[derive(Debug, Clone, Serialize)]
pub struct Crossing {
    pub mode: u32,
    pub harmonic: u32,
    /// Where the harmonic line is inside the band (the estimate) [rpm].
    pub speed_lower_rpm: f64,
    pub speed_upper_rpm: f64,
    /// Where it meets the nominal natural frequency (`None`: not inside the range) [rpm].
    pub nominal_rpm: Option<f64>,
    /// The same from the validated outer enclosure of the band [rpm].
    pub outer_speed_lower_rpm: f64,
    pub outer_speed_upper_rpm: f64,
    /// The band's status at the speeds it spans (the worst).
    pub status: BoundStatus,
    /// `closed_form` (speed-independent band) or `interpolated` (between the range's speeds).
    pub method: &'static str,
    /// Whether the whole interval lies inside the operating range (else it is clipped to it, or,
    /// in closed form, reaches beyond it).
    pub inside_range: bool,
}

/// The Campbell diagram of a study.
#[derive(Debug, Clone, Serialize)]
pub struct CampbellResults {
    pub pinion_teeth: f64,
    pub range_rpm: [f64; 2],
    pub speeds_rpm: Vec<f64>,
    pub harmonics: Vec<u32>,
    /// The deviation rate of the box the bands are over (the widest).
    pub rate: f64,
    /// Whether the natural frequencies were computed at each speed of the range (they are when the
    /// study simulates responses there) rather than once.
    pub computed_per_speed: bool,
    /// Whether any band changes over the range (beyond 1e-9 of its value).
    pub speed_dependent: bool,
    pub bands: Vec<ModeBand>,
    pub crossings: Vec<Crossing>,
    /// How the crossing speeds are found, and their resolution, in words.
    pub method_note: String,
}

/// One (speed, metric) interval of the speed sweep (widest box).
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    pub speed_rpm: f64,
    /// The deviation rate of the box (the widest; of the first uncertain parameter).
    pub rate: f64,
    pub metric: String,
    pub unit: String,
    pub nominal: f64,
    pub lower: f64,
    pub upper: f64,
    pub outer_lower: f64,
    pub outer_upper: f64,
    pub status: BoundStatus,
    pub pieces: usize,
}

/// The per-speed results at `speed`, or, for the natural frequencies computed once, the first.
fn at_speed(r: &AnalysisResults, speed: f64) -> Option<&SpeedResults> {
    r.speeds.iter().find(|s| s.speed_rpm == speed)
}

/// The widest row's (nominal, lower, upper, outer lower, outer upper, status, pieces) of a series.
fn widest(s: &BoundSeries) -> (f64, f64, f64, f64, f64, BoundStatus, usize) {
    let i = s.lower.len() - 1;
    (
        s.nominal,
        s.lower[i],
        s.upper[i],
        s.outer_lower[i],
        s.outer_upper[i],
        s.status[i],
        s.pieces[i],
    )
}

/// The speed sweep's rows, speed by speed, metric by metric.
pub fn speed_sweep(study: &Study, r: &AnalysisResults) -> Vec<SweepRow> {
    let Some(range) = &study.speed_range_rpm else {
        return Vec::new();
    };
    let mut rows = Vec::new();
    for &speed in range {
        let Some(sp) = at_speed(r, speed) else {
            continue;
        };
        for m in &study.sweep_metrics {
            let Some(s) = sp.mean_values.iter().find(|s| &s.name == m) else {
                continue;
            };
            let (nominal, lower, upper, outer_lower, outer_upper, status, pieces) = widest(s);
            rows.push(SweepRow {
                speed_rpm: speed,
                rate: r.rates.last().copied().unwrap_or(f64::NAN),
                metric: m.clone(),
                unit: s.unit.clone(),
                nominal,
                lower,
                upper,
                outer_lower,
                outer_upper,
                status,
                pieces,
            });
        }
    }
    rows
}

/// Where the line f = slope·n lies inside the piecewise-linear band [lo, hi] given at the ascending
/// `speeds`: the maximal intervals, each within [speeds[0], speeds[last]].
pub fn crossing_intervals(speeds: &[f64], lo: &[f64], hi: &[f64], slope: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for j in 0..speeds.len().saturating_sub(1) {
        let (n0, n1) = (speeds[j], speeds[j + 1]);
        // On the segment, with n = n0 + t (n1 − n0), t ∈ [0, 1]: line − lo ≥ 0 and hi − line ≥ 0,
        // each linear in t.
        let mut t = (0.0_f64, 1.0_f64);
        for (a0, a1) in [
            (slope * n0 - lo[j], slope * n1 - lo[j + 1]),
            (hi[j] - slope * n0, hi[j + 1] - slope * n1),
        ] {
            match (a0 >= 0.0, a1 >= 0.0) {
                (true, true) => {}
                (false, false) => t = (1.0, 0.0),
                (true, false) => t.1 = t.1.min(a0 / (a0 - a1)),
                (false, true) => t.0 = t.0.max(a0 / (a0 - a1)),
            }
        }
        if t.0 > t.1 {
            continue;
        }
        let (a, b) = (n0 + t.0 * (n1 - n0), n0 + t.1 * (n1 - n0));
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// Where the line f = slope·n meets the piecewise-linear curve `f` given at `speeds` (first such
/// speed), if inside the range.
pub fn line_meets(speeds: &[f64], f: &[f64], slope: f64) -> Option<f64> {
    crossing_intervals(speeds, f, f, slope)
        .first()
        .map(|(a, b)| 0.5 * (a + b))
}

/// The worst status of a band over the speeds in [a, b] (all speeds when the band is constant).
fn worst_status(speeds: &[f64], status: &[BoundStatus], a: f64, b: f64) -> BoundStatus {
    let rank = |s: BoundStatus| match s {
        BoundStatus::Verified => 0,
        BoundStatus::BelowResolution => 1,
        BoundStatus::Inflated => 2,
        BoundStatus::Unverified => 3,
    };
    // The segment ends around [a, b] carry the interpolated values.
    let first = speeds.iter().rposition(|&n| n <= a).unwrap_or(0);
    let last = speeds
        .iter()
        .position(|&n| n >= b)
        .unwrap_or(speeds.len() - 1);
    status[first..=last.max(first)]
        .iter()
        .copied()
        .max_by_key(|s| rank(*s))
        .unwrap_or(BoundStatus::Unverified)
}

/// The Campbell diagram, if the study asks for one.
pub fn campbell(study: &Study, r: &AnalysisResults) -> Option<CampbellResults> {
    let settings = study.campbell.as_ref()?;
    let speeds = study.speed_range_rpm.clone()?;
    let first = r.speeds.first()?;
    let per_speed: Vec<&SpeedResults> = speeds
        .iter()
        .map(|&n| at_speed(r, n).unwrap_or(first))
        .collect();
    let computed_per_speed = speeds.iter().all(|&n| at_speed(r, n).is_some());
    let bands: Vec<ModeBand> = settings
        .modes
        .iter()
        .map(|&m| {
            let rows: Vec<_> = per_speed
                .iter()
                .map(|sp| widest(&sp.natural_frequencies[(m - 1) as usize]))
                .collect();
            ModeBand {
                mode: m,
                nominal: rows.iter().map(|r| r.0).collect(),
                lower: rows.iter().map(|r| r.1).collect(),
                upper: rows.iter().map(|r| r.2).collect(),
                outer_lower: rows.iter().map(|r| r.3).collect(),
                outer_upper: rows.iter().map(|r| r.4).collect(),
                status: rows.iter().map(|r| r.5).collect(),
            }
        })
        .collect();
    let varies = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        hi - lo > SPEED_INDEPENDENT_REL * hi.abs()
    };
    let band_varies = |b: &ModeBand| {
        [
            &b.nominal,
            &b.lower,
            &b.upper,
            &b.outer_lower,
            &b.outer_upper,
        ]
        .iter()
        .any(|v| varies(v))
    };
    let speed_dependent = bands.iter().any(band_varies);
    let z = study.params.pinion_teeth;
    let (from, to) = (speeds[0], *speeds.last().expect("at least two speeds"));
    let mut crossings = Vec::new();
    for b in &bands {
        let constant = !band_varies(b);
        for &k in &settings.harmonics {
            let slope = k as f64 * z / 60.0;
            if constant {
                let n = |f: f64| f / slope;
                let (a, c) = (n(b.lower[0]), n(b.upper[0]));
                if c < from || a > to {
                    continue;
                }
                crossings.push(Crossing {
                    mode: b.mode,
                    harmonic: k,
                    speed_lower_rpm: a,
                    speed_upper_rpm: c,
                    nominal_rpm: Some(n(b.nominal[0])),
                    outer_speed_lower_rpm: n(b.outer_lower[0]),
                    outer_speed_upper_rpm: n(b.outer_upper[0]),
                    status: worst_status(&speeds, &b.status, from, to),
                    method: "closed_form",
                    inside_range: a >= from && c <= to,
                });
                continue;
            }
            let outer = crossing_intervals(&speeds, &b.outer_lower, &b.outer_upper, slope);
            for (a, c) in crossing_intervals(&speeds, &b.lower, &b.upper, slope) {
                let (oa, oc) = outer
                    .iter()
                    .find(|(oa, oc)| *oa <= c && *oc >= a)
                    .copied()
                    .unwrap_or((a, c));
                let nominal_rpm = line_meets(&speeds, &b.nominal, slope).filter(|n| {
                    // The nominal crossing that belongs to this interval.
                    *n >= a - 1e-9 * to && *n <= c + 1e-9 * to
                });
                crossings.push(Crossing {
                    mode: b.mode,
                    harmonic: k,
                    speed_lower_rpm: a,
                    speed_upper_rpm: c,
                    nominal_rpm,
                    outer_speed_lower_rpm: oa.min(a),
                    outer_speed_upper_rpm: oc.max(c),
                    status: worst_status(&speeds, &b.status, a, c),
                    method: "interpolated",
                    inside_range: a > from && c < to,
                });
            }
        }
    }
    crossings.sort_by(|a, b| a.speed_lower_rpm.total_cmp(&b.speed_lower_rpm));
    let step = speeds.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    let method_note = if speed_dependent {
        format!("The natural-frequency bands change over the range: each band is interpolated linearly between the {} speeds of the range (largest spacing {step:.4} rpm) and a crossing interval is where the harmonic line k·z_p·n/60 lies inside it; exact at the range's speeds, between them the error is of order h²|f''|/(8·slope).", speeds.len())
    } else {
        format!("The natural frequencies do not depend on the speed (the linearisation at the static equilibrium under gravity and the mean torques{}), so each crossing interval is exactly [60·f_lo/(k·z_p), 60·f_hi/(k·z_p)] from the band's bounds over the box (z_p = {}); it is as accurate as the frequency bounds (each row's status).", if computed_per_speed { ", checked at every speed of the range" } else { ", computed once" }, study.params.pinion_teeth)
    };
    Some(CampbellResults {
        pinion_teeth: study.params.pinion_teeth,
        range_rpm: [from, to],
        speeds_rpm: speeds,
        harmonics: settings.harmonics.clone(),
        rate: r.rates.last().copied().unwrap_or(f64::NAN),
        computed_per_speed,
        speed_dependent,
        bands,
        crossings,
        method_note,
    })
}

/// The Campbell figure and the run-up figures (one per sweep metric).
pub fn figures(study: &Study, r: &AnalysisResults) -> Vec<Figure> {
    let mut figs = Vec::new();
    if let Some(c) = &r.campbell {
        let bands = c
            .bands
            .iter()
            .map(|b| CampbellBand {
                label: format!("f{}", b.mode),
                nominal: b.nominal.clone(),
                lower: b.lower.clone(),
                upper: b.upper.clone(),
                outer_lower: b.outer_lower.clone(),
                outer_upper: b.outer_upper.clone(),
            })
            .collect();
        let crossings = c
            .crossings
            .iter()
            .filter_map(|x| {
                let band = c.bands.iter().position(|b| b.mode == x.mode)?;
                let slope = x.harmonic as f64 * c.pinion_teeth / 60.0;
                let mid = x
                    .nominal_rpm
                    .unwrap_or(0.5 * (x.speed_lower_rpm + x.speed_upper_rpm));
                Some(CrossingMark {
                    band,
                    label: format!("f{} × {}", x.mode, x.harmonic),
                    speed_lower: x.speed_lower_rpm,
                    speed_upper: x.speed_upper_rpm,
                    nominal: x.nominal_rpm.map(|n| (n, n * slope)),
                    frequency: mid * slope,
                })
            })
            .collect();
        figs.push(Figure::new(
            "campbell",
            format!(
                "Campbell diagram: natural-frequency bands over the box {} (dark: estimate; light: validated outer enclosure; line: nominal) against the mesh harmonics k·z_p·n/60 (z_p = {}); grey strip: the operating range {}–{} rpm; coloured strips and bars: the speed intervals of the crossings, dots: the nominal crossing speeds. Panels: the frequency axis is broken between groups of modes far apart. {}",
                box_text(r),
                c.pinion_teeth,
                c.range_rpm[0],
                c.range_rpm[1],
                c.method_note
            ),
            FigureKind::Campbell(CampbellData {
                title: "Campbell diagram over the tolerance box".into(),
                x_label: "Pinion speed [rpm]".into(),
                y_label: "Frequency [Hz]".into(),
                speeds: c.speeds_rpm.clone(),
                operating: (c.range_rpm[0], c.range_rpm[1]),
                bands,
                harmonics: c
                    .harmonics
                    .iter()
                    .map(|&k| HarmonicLine {
                        label: format!("{k}×"),
                        slope: k as f64 * c.pinion_teeth / 60.0,
                    })
                    .collect(),
                crossings,
            }),
        ));
    }
    for m in &study.sweep_metrics {
        let rows: Vec<&SweepRow> = r.speed_sweep.iter().filter(|s| &s.metric == m).collect();
        let Some(first) = rows.first() else {
            continue;
        };
        let get = |f: fn(&SweepRow) -> f64| rows.iter().map(|s| f(s)).collect::<Vec<f64>>();
        // An outer enclosure far wider than the estimates (a rough speed near a resonance) would
        // flatten every other speed: the axis then covers the estimates with room around them,
        // and the caption names the speeds whose outer bounds it clips.
        let (est_lo, est_hi) = rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| {
                (
                    a.0.min(s.lower).min(s.nominal),
                    a.1.max(s.upper).max(s.nominal),
                )
            });
        let (out_lo, out_hi) = rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| {
                (a.0.min(s.outer_lower), a.1.max(s.outer_upper))
            });
        let est_span = (est_hi - est_lo).max(1e-9 * est_hi.abs());
        let view = (est_lo - 0.35 * est_span, est_hi + 0.35 * est_span);
        let y_range = (out_hi - out_lo > 2.5 * est_span).then_some(view);
        let clipped: Vec<String> = rows
            .iter()
            .filter(|s| y_range.is_some() && (s.outer_lower < view.0 || s.outer_upper > view.1))
            .map(|s| {
                format!(
                    "{} rpm [{}, {}]",
                    s.speed_rpm,
                    crate::report::format_sig(s.outer_lower, 5),
                    crate::report::format_sig(s.outer_upper, 5)
                )
            })
            .collect();
        let crossing_note = r.campbell.as_ref().map_or(String::new(), |c| {
            let list: Vec<String> = c
                .crossings
                .iter()
                .map(|x| {
                    format!(
                        "f{}×{} {}–{}",
                        x.mode,
                        x.harmonic,
                        crate::report::format_sig(x.speed_lower_rpm, 4),
                        crate::report::format_sig(x.speed_upper_rpm, 4)
                    )
                })
                .collect();
            if list.is_empty() {
                String::new()
            } else {
                format!(
                    " Campbell crossing speeds [rpm]: {} (figure campbell).",
                    list.join(", ")
                )
            }
        });
        let clip_note = if clipped.is_empty() {
            String::new()
        } else {
            format!(
                " The outer enclosure leaves the axis (drawn at its edge) at {}.",
                clipped.join(", ")
            )
        };
        figs.push(Figure::new(
            format!("speed_sweep_{m}"),
            format!("Run-up: {} over the box {} at every speed of the range — estimate (dashed, from fits validated at each speed), validated outer enclosure (light band; hatched where not verified), true-model nominal.{clip_note}{crossing_note}", super::report_build::output_label(m), box_text(r)),
            FigureKind::BoundsVsRate(BoundsVsRateData {
                title: format!("Run-up: {}", super::report_build::output_label(m)),
                x_label: Some("Pinion speed [rpm]".into()),
                y_label: format!("{m} [{}]", first.unit),
                rates: get(|s| s.speed_rpm),
                bands: vec![RateBand {
                    label: format!("{m} over the box"),
                    lower: get(|s| s.lower),
                    nominal: get(|s| s.nominal),
                    upper: get(|s| s.upper),
                    outer_lower: get(|s| s.outer_lower),
                    outer_upper: get(|s| s.outer_upper),
                    verified: rows
                        .iter()
                        .map(|s| s.status == BoundStatus::Verified)
                        .collect(),
                }],
                references: vec![],
                y_range,
            }),
        ));
    }
    figs
}

/// The widest box in words: `key lo–hi unit, …`.
fn box_text(r: &AnalysisResults) -> String {
    use crate::report::format_sig;
    r.parameters
        .iter()
        .filter_map(|u| {
            let (lo, hi) = u.boxes.last()?;
            Some(format!(
                "{} {}–{} {}",
                u.key,
                format_sig(*lo, 5),
                format_sig(*hi, 5),
                u.unit
            ))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The crossing table and the sweep table.
pub fn tables(r: &AnalysisResults) -> Vec<Table> {
    let mut out = Vec::new();
    if let Some(c) = &r.campbell {
        out.push(Table {
            caption: format!(
                "Campbell crossings inside {}–{} rpm: speeds at which a mesh harmonic meets a natural-frequency band over the box {}",
                c.range_rpm[0],
                c.range_rpm[1],
                box_text(r)
            ),
            headers: [
                "mode",
                "harmonic k",
                "speed lower [rpm]",
                "nominal [rpm]",
                "speed upper [rpm]",
                "outer lower [rpm]",
                "outer upper [rpm]",
                "status",
                "method",
                "inside range",
            ]
            .map(String::from)
            .to_vec(),
            rows: c
                .crossings
                .iter()
                .map(|x| {
                    vec![
                        Cell::from(format!("f{}", x.mode)),
                        Cell::from(x.harmonic as usize),
                        Cell::from(x.speed_lower_rpm),
                        x.nominal_rpm.map_or(Cell::from("—"), Cell::from),
                        Cell::from(x.speed_upper_rpm),
                        Cell::from(x.outer_speed_lower_rpm),
                        Cell::from(x.outer_speed_upper_rpm),
                        Cell::from(x.status.name()),
                        Cell::from(x.method),
                        Cell::from(if x.inside_range { "yes" } else { "partly" }),
                    ]
                })
                .collect(),
            precision: 6,
            note: Some(c.method_note.clone()),
        });
    }
    if !r.speed_sweep.is_empty() {
        out.push(Table {
            caption: format!(
                "Speed sweep: metric intervals at every speed of the range over the box {}",
                box_text(r)
            ),
            headers: [
                "speed [rpm]",
                "metric",
                "unit",
                "lower",
                "nominal",
                "upper",
                "outer lower",
                "outer upper",
                "status",
                "pieces",
            ]
            .map(String::from)
            .to_vec(),
            rows: r
                .speed_sweep
                .iter()
                .map(|s| {
                    vec![
                        Cell::from(s.speed_rpm),
                        Cell::from(s.metric.clone()),
                        Cell::from(s.unit.clone()),
                        Cell::from(s.lower),
                        Cell::from(s.nominal),
                        Cell::from(s.upper),
                        Cell::from(s.outer_lower),
                        Cell::from(s.outer_upper),
                        Cell::from(s.status.name()),
                        Cell::from(s.pieces),
                    ]
                })
                .collect(),
            precision: 6,
            note: Some("Each speed is bounded on its own (fit, per-row validation, refit and subdivision as in every other table): near a resonance the response is rough and the rows there may need more pieces or be inflated.".into()),
        });
    }
    out
}

/// The report's method paragraphs for the range analyses (none without them).
pub fn method_paragraphs(study: &Study) -> Vec<String> {
    let Some(range) = &study.speed_range_rpm else {
        return Vec::new();
    };
    let mut out = vec![format!(
        "The operating range {} … {} rpm is {} speeds of the study; each is analysed like any other speed (its own surrogate, per-row validation, refits and subdivision within {} refinement evaluations per speed).",
        range[0],
        range[range.len() - 1],
        range.len(),
        study.refinement_budget
    )];
    if study.campbell.is_some() {
        out.push("Campbell diagram: the band of each mode is its natural-frequency row over the widest box. The k-th mesh harmonic is the line f = k·z_p·n/60 (n the pinion speed in rpm). A crossing-speed interval is where the line lies inside the band: in closed form n = 60 f/(k z_p) on the bounds when the band does not depend on the speed (in this model the natural frequencies are the linearisation at the static equilibrium under gravity and the mean torques, so they depend on the load, not on the speed; docs/model.md §8), else by linear interpolation between the range's speeds (docs/interval-method.md §11).".into());
    }
    if !study.sweep_metrics.is_empty() {
        out.push(format!("Speed sweep ({}): each metric's interval over the widest box at every speed of the range, with its validated outer enclosure and status; near a resonance the response can change abruptly across the box (contact loss), and such speeds show as inflated rows with wide outer bounds.", study.sweep_metrics.join(", ")));
    }
    out
}
