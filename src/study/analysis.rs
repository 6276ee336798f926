//! The interval analyses of a study: natural-frequency bounds, mean-value intervals and response
//! envelopes versus deviation rate, the surrogate's validation against the true model, and sensitivity.
//!
//! Method (per speed):
//! 1. One Chebyshev surrogate of every requested output over the *widest* box (the paper's largest
//!    deviation rate). Outputs: f1 … f5, the requested metrics, and each requested channel at each
//!    sample time of the steady window (pointwise envelopes share the design and the factorisation).
//! 2. The box of each smaller deviation rate is a sub-box centred on the nominal; its bounds are the
//!    scan bounds of the same polynomial over that sub-box (with the sub-box inclusion bound alongside).
//! 3. Validation at the widest rate: the true model at ≥ 9 points per parameter in 1-D (a 5^m grid plus
//!    Sobol points for m ≤ 3), compared with the surrogate's bound: error relative to the true range's
//!    width plus 1 % of the nominal; above `warn_relative_error` the output is flagged.

use super::cache::Cache;
use super::evaluate::{
    evaluate_points, BatchStats, EvalContext, EvalKind, PointError, PointRecord,
};
use super::schema::{BasisKind as StudyBasis, FitKind, OnFailure};
use super::validate::Study;
use crate::interval::{
    fit, Basis, BasisKind, Design, FitMethod, FitSettings, ParamBox, ScanSettings, Surrogate,
};
use crate::simulate::metrics::metric_spec;
use serde::Serialize;
use thiserror::Error;

/// Why an analysis could not be completed.
#[derive(Debug, Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Point(#[from] PointError),
    #[error("surrogate: {0}")]
    Interval(#[from] crate::interval::IntervalError),
    #[error("{0}")]
    Setup(String),
    /// The allocator failed (a verification simulation failed, a solver error): numerical, not input.
    #[error("{0}")]
    Allocation(String),
}

/// Lower/nominal/upper of one output versus deviation rate.
#[derive(Debug, Clone, Serialize)]
pub struct BoundSeries {
    pub name: String,
    pub unit: String,
    /// True-model value at the nominal point.
    pub nominal: f64,
    /// Scan bounds of the surrogate per rate (narrowest first).
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    /// Inclusion bounds (eqs 24–25, re-expanded on each sub-box) per rate.
    pub inclusion_lower: Vec<f64>,
    pub inclusion_upper: Vec<f64>,
}

/// A pointwise envelope of one channel at the widest rate.
#[derive(Debug, Clone, Serialize)]
pub struct Envelope {
    pub channel: String,
    pub unit: String,
    pub rate: f64,
    pub t_s: Vec<f64>,
    pub nominal: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// Surrogate bound vs brute-force range of one output at the widest rate.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationRow {
    pub speed_rpm: f64,
    pub output: String,
    pub unit: String,
    pub surrogate_lower: f64,
    pub surrogate_upper: f64,
    pub true_lower: f64,
    pub true_upper: f64,
    /// max(|Δlower|, |Δupper|) / (true width + 1 % |nominal|).
    pub relative_error: f64,
    pub ok: bool,
    /// The brute-force points' true values and the surrogate's predictions there (for the plot).
    pub true_values: Vec<f64>,
    pub surrogate_values: Vec<f64>,
}

/// Sensitivity of an output at the widest rate.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityRow {
    pub speed_rpm: f64,
    pub output: String,
    pub unit: String,
    pub nominal: f64,
    /// Width of the output's bound relative to |nominal| at the widest rate.
    pub relative_width: f64,
    /// Per parameter: range with only that parameter varying (others nominal).
    pub one_at_a_time: Vec<(String, f64, f64)>,
    /// Sobol main and total effects (uniform measure), per parameter.
    pub main_effect: Vec<f64>,
    pub total_effect: Vec<f64>,
}

/// Results at one speed.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedResults {
    pub speed_rpm: f64,
    pub natural_frequencies: Vec<BoundSeries>,
    pub mean_values: Vec<BoundSeries>,
    pub envelopes: Vec<Envelope>,
    pub validation: Vec<ValidationRow>,
    pub sensitivity: Vec<SensitivityRow>,
    pub fit_warnings: Vec<String>,
    pub excluded_points: Vec<String>,
    pub evaluations: Vec<BatchStats>,
}

/// All analysis results of a study (empty when the study has no `[analyses]`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct AnalysisResults {
    /// Deviation rates (narrowest first) and, per uncertain parameter, its boxes.
    pub rates: Vec<f64>,
    pub parameters: Vec<super::validate::Uncertain>,
    pub order: u32,
    pub basis: &'static str,
    pub fit_method: String,
    pub speeds: Vec<SpeedResults>,
}

/// Progress reporting: `(stage, done, total)`.
pub type Progress<'a> = &'a (dyn Fn(&str, usize, usize) + Sync);

/// Output layout of the surrogate at one speed.
struct Layout {
    names: Vec<(String, String)>,
    n_modes: usize,
    metric_range: std::ops::Range<usize>,
    /// (channel index in study.envelope_channels, start, len)
    channels: Vec<(usize, usize, usize)>,
}

fn layout(study: &Study, series_len: usize) -> Layout {
    let mut names: Vec<(String, String)> = (1..=5)
        .map(|i| (format!("f{i}_hz"), "Hz".to_string()))
        .collect();
    let m0 = names.len();
    for m in &study.mean_value_metrics {
        let unit = metric_spec(m).map_or("", |s| s.unit);
        names.push((m.clone(), unit.to_string()));
    }
    let metric_range = m0..names.len();
    let mut channels = Vec::new();
    for (ci, c) in study.envelope_channels.iter().enumerate() {
        let start = names.len();
        for i in 0..series_len {
            names.push((format!("{}[{i}]", c.spec().name), c.spec().unit.to_string()));
        }
        channels.push((ci, start, series_len));
    }
    Layout {
        names,
        n_modes: 5,
        metric_range,
        channels,
    }
}

fn output_vector(study: &Study, rec: &PointRecord, point: &str) -> Result<Vec<f64>, AnalysisError> {
    let mut v = rec.natural_frequencies_hz.clone();
    for m in &study.mean_value_metrics {
        v.push(rec.metric(m).ok_or_else(|| {
            AnalysisError::Setup(format!(
                "metric {m} is not defined for this model at {point}"
            ))
        })?);
    }
    for c in &study.envelope_channels {
        let s = rec.series.get(c.spec().name).ok_or_else(|| {
            AnalysisError::Setup(format!("channel {} missing at {point}", c.spec().name))
        })?;
        v.extend_from_slice(s);
    }
    Ok(v)
}

/// The validation points at the widest box (physical), deterministic.
/// Points per parameter of the validation grid for 2 ≤ m ≤ 3 parameters.
const VALIDATION_GRID: usize = 5;

/// How many validation points [`validation_points`] makes for `m` parameters.
pub fn validation_point_count(study: &Study, m: usize) -> u128 {
    let random = study.random_points as u128;
    match m {
        0 => 0,
        1 => study.brute_force_points as u128,
        2 | 3 => (VALIDATION_GRID as u128).pow(m as u32) + random,
        _ => (1u128 << m.min(100)) + random,
    }
}

/// How many points the surrogate design of [`surrogate_design`] has for `m` parameters; `Err` for a
/// basis over the term limit or a collocation fit on a total-degree basis.
pub fn design_point_count(study: &Study, m: usize) -> Result<u128, String> {
    let order = study.order as usize;
    let kind = basis_kind(study);
    let terms = crate::interval::basis::term_count(kind, m, order);
    if terms > crate::interval::basis::MAX_TERMS as u128 {
        return Err(format!(
            "a {} basis of order {order} in {m} parameters has {terms} terms: at most {} (lower the order, or use basis = \"total-degree\" with fit = \"least-squares\")",
            kind.name(),
            crate::interval::basis::MAX_TERMS
        ));
    }
    match study.fit {
        FitKind::Collocation => {
            if kind != BasisKind::Tensor {
                return Err(COLLOCATION_NEEDS_TENSOR.into());
            }
            Ok((collocation_nodes(order) as u128).saturating_pow(m as u32))
        }
        FitKind::LeastSquares => Ok((study.oversampling * terms as f64).ceil() as u128),
    }
}

const COLLOCATION_NEEDS_TENSOR: &str =
    "collocation (eq 18) needs the tensor basis; use fit = \"least-squares\" with total-degree";

/// Gauss–Chebyshev nodes per parameter of a collocation fit of `order`: order + 2, so the
/// quadrature is a discrete least-squares projection and leave-one-out errors exist.
fn collocation_nodes(order: usize) -> usize {
    order + 2
}

fn basis_kind(study: &Study) -> BasisKind {
    match study.basis {
        StudyBasis::Tensor => BasisKind::Tensor,
        StudyBasis::TotalDegree => BasisKind::TotalDegree,
    }
}

fn validation_points(study: &Study, bx: &ParamBox) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let m = bx.dim();
    let lo = bx.lower();
    let hi = bx.upper();
    let mut pts = Vec::new();
    if m == 1 {
        let n = study.brute_force_points as usize;
        for i in 0..n {
            let s = i as f64 / (n - 1) as f64;
            pts.push(vec![lo[0] + s * (hi[0] - lo[0])]);
        }
        return Ok(pts);
    }
    if m <= 3 {
        let g = VALIDATION_GRID;
        let total = g.pow(m as u32);
        for idx in 0..total {
            let mut rem = idx;
            let mut p = vec![0.0; m];
            for l in 0..m {
                let i = rem % g;
                rem /= g;
                p[l] = lo[l] + (hi[l] - lo[l]) * i as f64 / (g - 1) as f64;
            }
            pts.push(p);
        }
    } else {
        for idx in 0..(1usize << m) {
            pts.push(
                (0..m)
                    .map(|l| if idx >> l & 1 == 1 { hi[l] } else { lo[l] })
                    .collect(),
            );
        }
    }
    if study.random_points > 0 {
        let d = Design::sobol(bx, study.random_points as usize)?;
        pts.extend(d.physical_points());
    }
    Ok(pts)
}

/// The true-model evaluations of one speed: nominal, surrogate design, validation.
#[derive(Debug, Clone)]
pub struct SpeedPlan {
    pub ctx: EvalContext,
    pub nominal: Vec<f64>,
    pub design: Vec<Vec<f64>>,
    pub validation: Vec<Vec<f64>>,
}

/// Everything a study will evaluate, fixed before anything runs (so that `plan`/`eval --shard` and
/// `run` agree point for point).
#[derive(Debug, Clone)]
pub struct StudyPlan {
    pub bx: ParamBox,
    pub basis: Basis,
    pub design: Design,
    pub method: FitMethod,
    pub kind: EvalKind,
    pub speeds: Vec<SpeedPlan>,
}

impl StudyPlan {
    /// Every (context, point) pair, in a fixed order.
    pub fn evaluations(&self) -> Vec<(&EvalContext, &Vec<f64>)> {
        let mut v = Vec::new();
        for sp in &self.speeds {
            for p in std::iter::once(&sp.nominal)
                .chain(&sp.design)
                .chain(&sp.validation)
            {
                v.push((&sp.ctx, p));
            }
        }
        v
    }
}

/// The surrogate's basis, design and fitting method over `bx`, from the study's `[surrogate]`.
pub fn surrogate_design(
    study: &Study,
    bx: &ParamBox,
) -> Result<(Basis, Design, FitMethod), AnalysisError> {
    let m = bx.dim();
    let basis_kind = basis_kind(study);
    let order = study.order as usize;
    let basis = Basis::new(basis_kind, m, order)?;
    let (design, method) = match study.fit {
        FitKind::Collocation => {
            if basis_kind != BasisKind::Tensor {
                return Err(AnalysisError::Setup(COLLOCATION_NEEDS_TENSOR.into()));
            }
            (
                Design::gauss_chebyshev(bx, collocation_nodes(order))?,
                FitMethod::Quadrature,
            )
        }
        FitKind::LeastSquares => {
            let n = Design::recommended_points(&basis, study.oversampling);
            (Design::sobol(bx, n)?, FitMethod::LeastSquares)
        }
    };
    Ok((basis, design, method))
}

/// Fixes the evaluations of a study's analyses.
pub fn plan(study: &Study) -> Result<StudyPlan, AnalysisError> {
    let widest = study.widest_box();
    let bx = ParamBox::new(
        study
            .keys()
            .into_iter()
            .zip(widest.iter())
            .map(|(k, (a, b))| (k, *a, *b)),
    )?;
    let (basis, design, method) = surrogate_design(study, &bx)?;
    let needs_response =
        !study.mean_value_metrics.is_empty() || !study.envelope_channels.is_empty();
    let kind = if needs_response {
        EvalKind::Response
    } else {
        EvalKind::Modes
    };
    let nominal: Vec<f64> = study.uncertain.iter().map(|u| u.nominal).collect();
    // Modes do not depend on the speed: compute them at the first speed only, unless responses run.
    let speed_list: Vec<f64> = if needs_response {
        study.speeds_rpm.clone()
    } else {
        study.speeds_rpm[..1].to_vec()
    };
    let validation = if study.validation {
        validation_points(study, &bx)?
    } else {
        Vec::new()
    };
    let speeds = speed_list
        .iter()
        .map(|&speed| SpeedPlan {
            ctx: EvalContext {
                base: study.params.clone(),
                speed_rpm: speed,
                settings: study.settings.clone(),
                keys: study.keys(),
                kind,
                channels: study.envelope_channels.clone(),
                series_stride: study.envelope_stride,
            },
            nominal: nominal.clone(),
            design: design.physical_points(),
            validation: validation.clone(),
        })
        .collect();
    Ok(StudyPlan {
        bx,
        basis,
        design,
        method,
        kind,
        speeds,
    })
}

/// Runs every analysis of `study`.
pub fn run_analyses(
    study: &Study,
    cache: Option<&Cache>,
    progress: Progress,
) -> Result<AnalysisResults, AnalysisError> {
    let StudyPlan {
        bx,
        basis,
        design,
        method,
        kind,
        speeds: plans,
    } = plan(study)?;
    let scan = ScanSettings::default();
    let fit_settings = FitSettings {
        method,
        warn_relative_error: study.warn_relative_error,
    };
    let rates = study.uncertain[0].rates.clone();
    let mut speeds = Vec::new();
    for sp_plan in &plans {
        let ctx = &sp_plan.ctx;
        let speed = ctx.speed_rpm;
        let nominal = &sp_plan.nominal;
        let label = format!("{speed} rpm");
        let mut evaluations = Vec::new();
        let mut excluded = Vec::new();
        // Nominal point.
        let (nom, st) = evaluate_points(ctx, std::slice::from_ref(nominal), cache, &|d, t| {
            progress(&format!("{label}: nominal"), d, t)
        });
        evaluations.push(st);
        let nom_rec = nom.into_iter().next().expect("one point")?;
        let series_len = nom_rec.series.values().next().map_or(0, Vec::len);
        let lay = layout(study, series_len);
        let nom_out = output_vector(study, &nom_rec, "the nominal point")?;

        // Fit design.
        let pts = &sp_plan.design;
        let (recs, st) = evaluate_points(ctx, pts, cache, &|d, t| {
            progress(&format!("{label}: surrogate design"), d, t)
        });
        evaluations.push(st);
        let mut values = Vec::with_capacity(recs.len());
        let mut kept_points = Vec::with_capacity(recs.len());
        for (p, r) in pts.iter().zip(recs) {
            match r {
                Ok(rec) => {
                    values.push(output_vector(study, &rec, &format!("{p:?}"))?);
                    kept_points.push(p.clone());
                }
                Err(e)
                    if study.on_failure == OnFailure::Exclude
                        && method == FitMethod::LeastSquares =>
                {
                    excluded.push(e.to_string());
                }
                Err(e) => return Err(e.into()),
            }
        }
        let design_used = if kept_points.len() == pts.len() {
            design.clone()
        } else {
            Design::from_physical(&bx, &kept_points)?
        };
        let sur = fit(&design_used, &basis, &values, &fit_settings)?;
        let fit_warnings = fit_warnings(&sur, &lay, &nom_out, study);

        // Bounds per rate.
        let mut per_rate = Vec::with_capacity(rates.len());
        let scalar_outputs = lay.n_modes + lay.metric_range.len();
        for bi in 0..rates.len() {
            let (lo, hi): (Vec<f64>, Vec<f64>) =
                study.uncertain.iter().map(|u| u.boxes[bi]).unzip();
            let b = sub_box_bounds_scalar(&sur, &lo, &hi, scalar_outputs, &scan)?;
            per_rate.push(b);
        }
        let series_of = |i: usize, name: &str, unit: &str| BoundSeries {
            name: name.to_string(),
            unit: unit.to_string(),
            nominal: nom_out[i],
            lower: per_rate.iter().map(|b| b[i].lo).collect(),
            upper: per_rate.iter().map(|b| b[i].hi).collect(),
            inclusion_lower: per_rate.iter().map(|b| b[i].inclusion_lo).collect(),
            inclusion_upper: per_rate.iter().map(|b| b[i].inclusion_hi).collect(),
        };
        let natural_frequencies = (0..lay.n_modes)
            .map(|i| series_of(i, &lay.names[i].0, "Hz"))
            .collect::<Vec<_>>();
        let mean_values = lay
            .metric_range
            .clone()
            .map(|i| series_of(i, &lay.names[i].0, &lay.names[i].1))
            .collect::<Vec<_>>();

        // Envelopes at the widest rate.
        let mut envelopes = Vec::new();
        if !lay.channels.is_empty() {
            let all = sur.bounds_all(&scan)?;
            for &(ci, start, len) in &lay.channels {
                let c = study.envelope_channels[ci];
                let t0 = nom_rec.series_t0_s;
                let dt = nom_rec.series_dt_s;
                envelopes.push(Envelope {
                    channel: c.spec().name.to_string(),
                    unit: c.spec().unit.to_string(),
                    rate: *rates.last().expect("rates"),
                    t_s: (0..len).map(|i| t0 + i as f64 * dt).collect(),
                    nominal: nom_out[start..start + len].to_vec(),
                    lower: all[start..start + len].iter().map(|b| b.scan.min).collect(),
                    upper: all[start..start + len].iter().map(|b| b.scan.max).collect(),
                });
            }
        }

        // Validation at the widest rate.
        let mut validation = Vec::new();
        if !sp_plan.validation.is_empty() {
            let vpts = &sp_plan.validation;
            let (vrecs, st) = evaluate_points(ctx, vpts, cache, &|d, t| {
                progress(&format!("{label}: validation"), d, t)
            });
            evaluations.push(st);
            let mut truth: Vec<Vec<f64>> = Vec::new();
            let mut vkept: Vec<Vec<f64>> = Vec::new();
            for (p, r) in vpts.iter().zip(vrecs) {
                match r {
                    Ok(rec) => {
                        let v = output_vector(study, &rec, &format!("{p:?}"))?;
                        truth.push(v[..scalar_outputs].to_vec());
                        vkept.push(p.clone());
                    }
                    Err(e) if study.on_failure == OnFailure::Exclude => {
                        excluded.push(e.to_string())
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            let widest_b = per_rate.last().expect("rates");
            let outputs: Vec<usize> = if kind == EvalKind::Modes {
                (0..lay.n_modes).collect()
            } else {
                lay.metric_range.clone().collect()
            };
            for i in outputs {
                let tv: Vec<f64> = truth.iter().map(|t| t[i]).collect();
                let sv: Vec<f64> = vkept
                    .iter()
                    .map(|p| sur.value(i, p))
                    .collect::<Result<_, _>>()?;
                let tlo = tv.iter().copied().fold(f64::INFINITY, f64::min);
                let thi = tv.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let (slo, shi) = (widest_b[i].lo, widest_b[i].hi);
                let denom = (thi - tlo) + 0.01 * nom_out[i].abs();
                let err = if denom > 0.0 {
                    (slo - tlo).abs().max((shi - thi).abs()) / denom
                } else {
                    0.0
                };
                validation.push(ValidationRow {
                    speed_rpm: speed,
                    output: lay.names[i].0.clone(),
                    unit: lay.names[i].1.clone(),
                    surrogate_lower: slo,
                    surrogate_upper: shi,
                    true_lower: tlo,
                    true_upper: thi,
                    relative_error: err,
                    ok: err <= study.warn_relative_error,
                    true_values: tv,
                    surrogate_values: sv,
                });
            }
        }

        // Sensitivity at the widest rate.
        let mut sensitivity = Vec::new();
        let widest_b = per_rate.last().expect("rates");
        for i in 0..scalar_outputs {
            let s = sur.sensitivity(i, &scan)?;
            sensitivity.push(SensitivityRow {
                speed_rpm: speed,
                output: lay.names[i].0.clone(),
                unit: lay.names[i].1.clone(),
                nominal: nom_out[i],
                relative_width: (widest_b[i].hi - widest_b[i].lo)
                    / nom_out[i].abs().max(f64::MIN_POSITIVE),
                one_at_a_time: study
                    .uncertain
                    .iter()
                    .zip(&s.one_at_a_time)
                    .map(|(u, iv)| (u.key.clone(), iv.lo, iv.hi))
                    .collect(),
                main_effect: s.main.clone(),
                total_effect: s.total.clone(),
            });
        }
        speeds.push(SpeedResults {
            speed_rpm: speed,
            natural_frequencies,
            mean_values,
            envelopes,
            validation,
            sensitivity,
            fit_warnings,
            excluded_points: excluded,
            evaluations,
        });
    }
    Ok(AnalysisResults {
        rates,
        parameters: study.uncertain.clone(),
        order: study.order,
        basis: basis.kind().name(),
        fit_method: format!("{method:?}"),
        speeds,
    })
}

/// Fit-quality warnings worth a reader's attention.
///
/// Scalar outputs: the engine's warnings, except for outputs that do not vary beyond floating-point
/// noise (estimated error ≤ 1e-6 of the nominal, the integrator's accuracy), whose bound is the nominal. Envelope channels: one
/// line per channel, raised only when the largest estimated pointwise error exceeds the threshold
/// relative to the channel's range over the steady window (what the figure shows).
fn fit_warnings(sur: &Surrogate, lay: &Layout, nominal: &[f64], study: &Study) -> Vec<String> {
    let quality = sur.quality();
    let mut out = Vec::new();
    let scalar = lay.n_modes + lay.metric_range.len();
    for w in sur.warnings() {
        let o = w.output();
        if o < scalar && quality[o].estimated_error > 1e-6 * nominal[o].abs() {
            out.push(format!("{}: {w}", lay.names[o].0));
        }
    }
    for &(ci, start, len) in &lay.channels {
        let c = study.envelope_channels[ci];
        let window = &nominal[start..start + len];
        let lo = window.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = window.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let worst = quality[start..start + len]
            .iter()
            .map(|q| q.estimated_error)
            .fold(0.0, f64::max);
        if worst > study.warn_relative_error * (hi - lo) {
            out.push(format!(
                "envelope of {}: largest estimated pointwise surrogate error {worst:.3e} {} exceeds {:.1} % of the channel's range over the window ({:.3e} {}); the shaded band may be inaccurate: raise the order or narrow the box",
                c.spec().name,
                c.spec().unit,
                study.warn_relative_error * 100.0,
                hi - lo,
                c.spec().unit
            ));
        }
    }
    out
}

/// Scan and inclusion bounds of one output over a sub-box.
struct SubBoxBound {
    lo: f64,
    hi: f64,
    inclusion_lo: f64,
    inclusion_hi: f64,
}

/// Scan and inclusion bounds of the first `n` outputs over a sub-box.
fn sub_box_bounds_scalar(
    sur: &Surrogate,
    lo: &[f64],
    hi: &[f64],
    n: usize,
    scan: &ScanSettings,
) -> Result<Vec<SubBoxBound>, AnalysisError> {
    let mut ws = sur.workspace();
    let mut ext = crate::interval::Extremes::new(sur.dim());
    let mut out = Vec::with_capacity(n);
    for o in 0..n {
        let inc = sur.sub_box_inclusion(o, lo, hi, &mut ws)?;
        sur.sub_box_extremes_into(o, lo, hi, scan, &mut ws, &mut ext)?;
        out.push(SubBoxBound {
            lo: ext.min,
            hi: ext.max,
            inclusion_lo: inc.lo,
            inclusion_hi: inc.hi,
        });
    }
    Ok(out)
}
