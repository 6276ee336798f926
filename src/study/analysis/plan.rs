//! The plan of the analyses: every true-model evaluation they make before any row is refined —
//! per analysed speed, the nominal, the surrogate design over the widest box and each row's fixed
//! validation points (with the nominal at 100× tighter tolerances, the numerical resolution) — and
//! how many validation points that is, counted without building them.

use crate::interval::enclosure::{structured_point_count, structured_points};
use crate::interval::{Basis, Design, FitMethod, ParamBox};
use crate::study::error::AnalysisError;
use crate::study::evaluation::evaluate::{EvalContext, EvalKind};
use crate::study::fitting::surrogate_design;
use crate::study::spec::validate::Study;
use crate::study::spec::views::AnalysisView;
use crate::study::truth::{study_model, Batch};

/// The true-model evaluations of one speed: nominal, surrogate design, validation.
#[derive(Debug, Clone)]
pub struct SpeedPlan {
    /// The true model (with the study's keys, kind and channels) at this speed.
    pub ctx: EvalContext,
    /// The same context at 100× tighter tolerances (the nominal's numerical resolution).
    pub tight_ctx: EvalContext,
    /// The nominal point: each uncertain parameter at its nominal, in its key's unit.
    pub nominal: Vec<f64>,
    /// The surrogate design's points over the widest box, in the keys' units.
    pub design: Vec<Vec<f64>>,
    /// The validation points (empty without validation), in the keys' units.
    pub validation: Vec<Vec<f64>>,
}

/// Everything a study will evaluate, fixed before anything runs (so that `plan`/`eval --shard` and
/// `run` agree point for point).
#[derive(Debug, Clone)]
pub struct StudyPlan {
    /// The widest box of the uncertain parameters (the surrogate's fit box).
    pub bx: ParamBox,
    /// The Chebyshev basis of the surrogates.
    pub basis: Basis,
    /// The surrogate design over `bx` (its points are each speed's `design`).
    pub design: Design,
    /// How the surrogates are fitted (quadrature, least squares, or quadrature where the design
    /// allows).
    pub method: FitMethod,
    /// What is computed at each point: modes only, or modes and the steady response.
    pub kind: EvalKind,
    /// One plan per analysed speed, in study order.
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
            if !sp.validation.is_empty() {
                v.push((&sp.tight_ctx, &sp.nominal));
            }
        }
        v
    }
}

/// Fixes the evaluations of a study's analyses (an error for a study without `[analyses]`).
pub fn plan(study: &Study) -> Result<StudyPlan, AnalysisError> {
    plan_of(&view(study)?)
}

/// The analysis stage's view of `study`: an error for a study without `[analyses]`.
pub(crate) fn view(study: &Study) -> Result<AnalysisView<'_>, AnalysisError> {
    study.analysis_view().ok_or(AnalysisError::NoAnalyses)
}

/// Fixes the evaluations of the analyses of `study`.
pub(crate) fn plan_of(study: &AnalysisView) -> Result<StudyPlan, AnalysisError> {
    let widest = study.analyses.widest_box();
    let bx = ParamBox::new(
        study
            .analyses
            .keys()
            .into_iter()
            .zip(widest.iter())
            .map(|(k, (a, b))| (k, *a, *b)),
    )?;
    let (basis, design, method) = surrogate_design(study, &bx)?;
    let needs_response = study.analyses.needs_response();
    let kind = if needs_response {
        EvalKind::Response
    } else {
        EvalKind::Modes
    };
    let nominal: Vec<f64> = study.analyses.uncertain.iter().map(|u| u.nominal).collect();
    // Modes do not depend on the speed: computed at the first speed only, unless responses run or
    // a Campbell diagram is drawn.
    let speed_list: Vec<f64> = study
        .analyses
        .analysed_speeds(&study.model.speeds_rpm)
        .to_vec();
    let validation = if study.surrogate.validation {
        validation_points(study, &bx)?
    } else {
        Vec::new()
    };
    let speeds = speed_list
        .iter()
        .map(|&speed| {
            let batch = Batch {
                keys: study.analyses.keys(),
                kind,
                channels: study.analyses.envelope_channels.clone(),
                series_stride: study.analyses.envelope_stride,
            };
            let ctx = EvalContext::new(study_model(study, batch), speed);
            let tight_ctx = ctx.tightened().unwrap_or_else(|| ctx.clone());
            SpeedPlan {
                ctx,
                tight_ctx,
                nominal: nominal.clone(),
                design: design.physical_points(),
                validation: validation.clone(),
            }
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

/// How many fixed validation points [`plan`] makes per speed for `m` parameters: every row's
/// structured points, the random points at the widest box (m ≥ 2), and the nominal at tight
/// tolerances (the numerical resolution).
pub fn validation_point_count(study: &AnalysisView, m: usize) -> u128 {
    if m == 0 {
        return 0;
    }
    let rows = study
        .analyses
        .uncertain
        .first()
        .map_or(0, |u| u.rates.len()) as u128;
    let random = if m >= 2 {
        study.surrogate.random_points as u128
    } else {
        0
    };
    rows.saturating_mul(structured_point_count(
        m,
        study.surrogate.brute_force_points as usize,
    ))
    .saturating_add(random)
    .saturating_add(1)
}

/// The fixed validation points of every row (narrowest first), then the random points of the
/// widest box; deterministic.
fn validation_points(study: &AnalysisView, bx: &ParamBox) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let mut pts = Vec::new();
    for bi in 0..study.analyses.box_count() {
        let (lo, hi) = row_box(study, bi);
        pts.extend(structured_points(
            &lo,
            &hi,
            study.surrogate.brute_force_points as usize,
        ));
    }
    if bx.dim() >= 2 && study.surrogate.random_points > 0 {
        let d = Design::sobol(bx, study.surrogate.random_points as usize)?;
        pts.extend(d.physical_points());
    }
    Ok(pts)
}

/// The box of row `bi` (physical lower and upper corners).
pub(crate) fn row_box(study: &AnalysisView, bi: usize) -> (Vec<f64>, Vec<f64>) {
    study.analyses.uncertain.iter().map(|u| u.boxes[bi]).unzip()
}
