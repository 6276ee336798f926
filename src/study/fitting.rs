//! The one path from parameter points to a fitted surrogate, shared by the interval analyses and the
//! tolerance allocation: true-model records through the evaluation service, batch by batch
//! ([`TrueModel`]: each batch labelled with its speed and stage, with its statistics and the points
//! excluded under `on_failure = "exclude"`), output vectors ([`output_value`]), and `interval::fit`
//! on the points that answered ([`fit_answered`]); and the surrogate the study's `[surrogate]` asks
//! for over a box ([`surrogate_design`]: basis, design, fitting method) with its point count
//! ([`design_point_count`], counted without building the design).

use crate::interval::{fit, Basis, BasisKind, Design, FitMethod, FitSettings, ParamBox, Surrogate};
use crate::study::error::{AnalysisError, SurrogateSizeError};
use crate::study::evaluation::evaluate::{BatchStats, EvalContext, PointRecord};
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::spec::output::Output;
use crate::study::spec::schema::{BasisKind as StudyBasis, FitKind, OnFailure};
use crate::study::spec::validate::Study;

/// The true model, evaluated batch by batch through the run's [`Evaluator`], keeping this stage's
/// batches' statistics (the evaluator logs the whole run's).
pub struct TrueModel<'a> {
    evaluator: &'a Evaluator<'a>,
    on_failure: OnFailure,
    /// Every batch so far: its label (`"<speed> rpm: <stage>"`) and statistics.
    pub batches: Vec<(String, BatchStats)>,
    /// The failures excluded so far (`on_failure = "exclude"`).
    pub excluded: Vec<String>,
}

impl<'a> TrueModel<'a> {
    /// A stage's view of `evaluator`, excluding failed points as `on_failure` says.
    pub fn new(evaluator: &'a Evaluator<'a>, on_failure: OnFailure) -> Self {
        Self {
            evaluator,
            on_failure,
            batches: Vec::new(),
            excluded: Vec::new(),
        }
    }

    /// Records at `points` of `ctx`, in input order. `None`: the point failed and was excluded,
    /// which a batch allows when `may_exclude` and the study says `on_failure = "exclude"`; any other
    /// failure is the error.
    pub fn records(
        &mut self,
        ctx: &EvalContext,
        stage: &str,
        points: &[Vec<f64>],
        may_exclude: bool,
    ) -> Result<Vec<Option<PointRecord>>, AnalysisError> {
        let label = format!("{} rpm: {stage}", ctx.speed_rpm);
        let (recs, stats) = self.evaluator.evaluate(ctx, points, &label);
        self.batches.push((label, stats));
        let exclude = may_exclude && self.on_failure == OnFailure::Exclude;
        recs.into_iter()
            .map(|r| match r {
                Ok(rec) => Ok(Some(rec)),
                Err(e) if exclude => {
                    self.evaluator.exclude(e.to_string());
                    self.excluded.push(e.to_string());
                    Ok(None)
                }
                Err(e) => Err(e.into()),
            })
            .collect()
    }

    /// Output vectors `vector(record, point)` at `points` (`None` where [`Self::records`] excluded
    /// the point).
    pub fn outputs(
        &mut self,
        ctx: &EvalContext,
        stage: &str,
        points: &[Vec<f64>],
        may_exclude: bool,
        vector: impl Fn(&PointRecord, &str) -> Result<Vec<f64>, AnalysisError>,
    ) -> Result<Vec<Option<Vec<f64>>>, AnalysisError> {
        let recs = self.records(ctx, stage, points, may_exclude)?;
        recs.iter()
            .zip(points)
            .map(|(r, p)| {
                r.as_ref()
                    .map(|rec| vector(rec, &format!("{p:?}")))
                    .transpose()
            })
            .collect()
    }

    /// Output vectors of the given scalar outputs ([`named`]) at `points`, none excluded.
    pub fn named_outputs(
        &mut self,
        ctx: &EvalContext,
        stage: &str,
        points: &[Vec<f64>],
        outputs: &[Output],
    ) -> Result<Vec<Vec<f64>>, AnalysisError> {
        let values = self.outputs(ctx, stage, points, false, named(outputs))?;
        Ok(values.into_iter().flatten().collect())
    }
}

/// The output vector of the given scalar outputs, each an [`output_value`].
pub fn named(
    outputs: &[Output],
) -> impl Fn(&PointRecord, &str) -> Result<Vec<f64>, AnalysisError> + Copy + '_ {
    move |rec, at| outputs.iter().map(|&o| output_value(rec, o, at)).collect()
}

/// A scalar output of a record: a natural frequency or a metric; `at` names the point in the error
/// of an output the model does not define.
pub fn output_value(rec: &PointRecord, output: Output, at: &str) -> Result<f64, AnalysisError> {
    rec.output(output)
        .ok_or_else(|| AnalysisError::OutputUndefined {
            output,
            at: at.to_string(),
        })
}

/// The surrogate of `basis` fitted on the design points that answered: `design` itself when every
/// one did, else the answering points over the same box (`values[i]` is `None` for an excluded point).
pub fn fit_answered(
    design: &Design,
    basis: &Basis,
    method: FitMethod,
    warn_relative_error: f64,
    values: Vec<Option<Vec<f64>>>,
) -> Result<Surrogate, AnalysisError> {
    let points = design.physical_points();
    let (kept, values): (Vec<Vec<f64>>, Vec<Vec<f64>>) = points
        .into_iter()
        .zip(values)
        .filter_map(|(p, v)| v.map(|v| (p, v)))
        .unzip();
    let settings = FitSettings {
        method,
        warn_relative_error,
    };
    if kept.len() == design.len() {
        return Ok(fit(design, basis, &values, &settings)?);
    }
    let answered = Design::from_physical(design.param_box(), &kept)?;
    Ok(fit(&answered, basis, &values, &settings)?)
}

/// The surrogate's basis, design and fitting method over `bx`, from the study's `[surrogate]`.
pub fn surrogate_design(
    study: &Study,
    bx: &ParamBox,
) -> Result<(Basis, Design, FitMethod), AnalysisError> {
    let m = bx.dim();
    let basis_kind = basis_kind(study);
    let order = study.surrogate.order as usize;
    let basis = Basis::new(basis_kind, m, order)?;
    let (design, method) = match study.surrogate.fit {
        FitKind::Collocation => {
            if basis_kind != BasisKind::Tensor {
                return Err(AnalysisError::CollocationNeedsTensor);
            }
            (
                Design::gauss_chebyshev(bx, collocation_nodes(order))?,
                FitMethod::Quadrature,
            )
        }
        FitKind::LeastSquares => {
            let n = Design::recommended_points(&basis, study.surrogate.oversampling);
            (Design::sobol(bx, n)?, FitMethod::LeastSquares)
        }
    };
    Ok((basis, design, method))
}

/// How many points the surrogate design of [`surrogate_design`] has for `m` parameters; `Err` for a
/// basis over the term limit or a collocation fit on a total-degree basis.
pub fn design_point_count(study: &Study, m: usize) -> Result<u128, SurrogateSizeError> {
    let order = study.surrogate.order as usize;
    let kind = basis_kind(study);
    let terms = crate::interval::basis::term_count(kind, m, order);
    if terms > crate::interval::basis::MAX_TERMS as u128 {
        return Err(SurrogateSizeError::TooManyTerms {
            basis: kind.name(),
            order,
            parameters: m,
            terms,
            max: crate::interval::basis::MAX_TERMS,
        });
    }
    match study.surrogate.fit {
        FitKind::Collocation => {
            if kind != BasisKind::Tensor {
                return Err(SurrogateSizeError::CollocationNeedsTensor);
            }
            Ok((collocation_nodes(order) as u128).saturating_pow(m as u32))
        }
        FitKind::LeastSquares => Ok((study.surrogate.oversampling * terms as f64).ceil() as u128),
    }
}

/// Gauss–Chebyshev nodes per parameter of a collocation fit of `order`: order + 2, so the
/// quadrature is a discrete least-squares projection and leave-one-out errors exist.
fn collocation_nodes(order: usize) -> usize {
    order + 2
}

fn basis_kind(study: &Study) -> BasisKind {
    match study.surrogate.basis {
        StudyBasis::Tensor => BasisKind::Tensor,
        StudyBasis::TotalDegree => BasisKind::TotalDegree,
    }
}
