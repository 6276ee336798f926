//! The allocation's surrogates: one per speed that carries a constraint and per grade cell, each over
//! the distinct outputs constrained there (`surrogate_layout`); the design they are fitted on, fixed
//! before anything runs ([`planned`], for `plan` / `eval --shard`); the fit ([`fit_surrogates`]); and
//! the fallback of an output a cell's surrogate cannot fit ([`SpeedSurrogate::fallback_margin`]).

use super::grade_cells::GradeCells;
use super::outcome::ConservativeBound;
use super::settings::SETTINGS;
use crate::interval::{Basis, Design, FitMethod, ParamBox, Surrogate};
use crate::study::error::AnalysisError;
use crate::study::evaluation::evaluate::{BatchStats, EvalContext, EvalKind};
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::fitting::{fit_answered, named, surrogate_design, TrueModel};
use crate::study::spec::allocation::AllocationStudy;
use crate::study::spec::output::Output;
use crate::study::spec::schema::OnFailure;
use crate::study::spec::validate::Study;
use crate::study::truth::{study_model, Batch};

/// The surrogates of one speed, one per grade cell ([`GradeCells`]).
pub struct SpeedSurrogate {
    /// The true model and the operating speed the speed's points are evaluated at.
    pub ctx: EvalContext,
    /// The outputs, in surrogate output order.
    pub outputs: Vec<Output>,
    /// Per grade cell (cell order), the surrogate over the cell's box.
    pub cells: Vec<Surrogate>,
    /// Number of true-model points the surrogates were fitted on (every cell).
    pub design_size: usize,
    /// The fits' quality warnings, as text.
    pub fit_warnings: Vec<String>,
    /// Whether an unfittable output gets a conservative bound ([`Self::fallback_margin`]); off on
    /// the search's trust boxes ([`super::search`]), where verification alone guards the answer.
    pub pad_unfittable: bool,
}

impl SpeedSurrogate {
    /// The surrogate of grade cell `cell`.
    pub fn surrogate(&self, cell: usize) -> &Surrogate {
        &self.cells[cell]
    }

    /// How far the allocator's bound of output `oi` in cell `cell` is moved to the unsafe side: 0
    /// for a fitted output, [`SETTINGS`]`.fallback_factor` × its estimated error for an unfittable one.
    pub fn fallback_margin(&self, cell: usize, oi: usize) -> f64 {
        let q = &self.cells[cell].quality()[oi];
        if self.pad_unfittable
            && q.relative_error > SETTINGS.unfittable_relative_error
            && q.estimated_error.is_finite()
        {
            SETTINGS.fallback_factor * q.estimated_error
        } else {
            0.0
        }
    }
}

impl AllocationSurrogates {
    /// Every fit warning, per speed and cell.
    pub fn fit_warnings(&self) -> Vec<String> {
        self.speeds
            .iter()
            .flat_map(|s| s.fit_warnings.clone())
            .collect()
    }

    /// Per speed, its surrogates' outputs.
    pub fn speed_outputs(&self) -> Vec<(f64, Vec<Output>)> {
        self.speeds
            .iter()
            .map(|s| (s.ctx.speed_rpm, s.outputs.clone()))
            .collect()
    }

    /// Every output that falls back to a conservative bound, per speed and cell.
    pub fn conservative_bounds(&self) -> Vec<ConservativeBound> {
        let mut out = Vec::new();
        for sp in &self.speeds {
            for cell in 0..sp.cells.len() {
                for (oi, output) in sp.outputs.iter().enumerate() {
                    let widened_by = sp.fallback_margin(cell, oi);
                    if widened_by > 0.0 {
                        let q = &sp.cells[cell].quality()[oi];
                        out.push(ConservativeBound {
                            speed_rpm: sp.ctx.speed_rpm,
                            grades: self.cells.label(cell),
                            output: output.to_string(),
                            relative_error: q.relative_error,
                            estimated_error: q.estimated_error,
                            widened_by,
                        });
                    }
                }
            }
        }
        out
    }
}

/// The allocation's surrogates: one per speed that carries a constraint (in the study's speed
/// order, natural frequencies at the first speed), each over the distinct outputs constrained there.
pub(crate) struct SurrogateLayout {
    /// Per surrogate: the index of its speed in the study's speeds, and its outputs.
    pub speeds: Vec<(usize, Vec<Output>)>,
    /// Per constraint (problem order): its surrogate and its output's index in it.
    pub sites: Vec<(usize, usize)>,
}

pub(crate) fn surrogate_layout(study: &Study, alloc: &AllocationStudy) -> SurrogateLayout {
    let mut outputs: Vec<Vec<Output>> = vec![Vec::new(); study.model.speeds_rpm.len()];
    let at_speed: Vec<(usize, usize)> = alloc
        .constraints
        .iter()
        .map(|c| {
            let here = &mut outputs[c.speed];
            let k = here.iter().position(|o| *o == c.output).unwrap_or_else(|| {
                here.push(c.output);
                here.len() - 1
            });
            (c.speed, k)
        })
        .collect();
    let mut surrogate_of_speed = vec![0; outputs.len()];
    let mut speeds = Vec::new();
    for (i, outs) in outputs.into_iter().enumerate() {
        if !outs.is_empty() {
            surrogate_of_speed[i] = speeds.len();
            speeds.push((i, outs));
        }
    }
    let sites = at_speed
        .into_iter()
        .map(|(speed, k)| (surrogate_of_speed[speed], k))
        .collect();
    SurrogateLayout { speeds, sites }
}

/// The fitted surrogates of an allocation (`SurrogateLayout`).
pub struct AllocationSurrogates {
    /// One entry per constrained speed, in speed order.
    pub speeds: Vec<SpeedSurrogate>,
    /// The grade cells every speed has a surrogate of.
    pub cells: GradeCells,
    /// Per constraint (problem order): its surrogate and its output's index in it.
    sites: Vec<(usize, usize)>,
}

impl AllocationSurrogates {
    /// The surrogate (index into `speeds`) and output index that bound constraint `j`.
    pub fn site(&self, j: usize) -> (usize, usize) {
        self.sites[j]
    }

    /// The constraints bounded by surrogate `si`, in problem order.
    pub fn constraints_at(&self, si: usize) -> Vec<usize> {
        (0..self.sites.len())
            .filter(|&j| self.sites[j].0 == si)
            .collect()
    }
}

fn context(study: &Study, alloc: &AllocationStudy, speed: f64, outputs: &[Output]) -> EvalContext {
    let modal_only = outputs.iter().all(Output::is_natural_frequency);
    let batch = Batch {
        keys: alloc.tolerances.iter().map(|t| t.key.clone()).collect(),
        kind: if modal_only {
            EvalKind::Modes
        } else {
            EvalKind::Response
        },
        channels: vec![],
        series_stride: 1,
    };
    EvalContext::new(study_model(study, batch), speed)
}

/// The allocation surrogates' fit, fixed before anything runs: the basis, the design over each grade
/// cell's box, and per constrained speed its context and outputs.
struct SurrogatePlan {
    basis: Basis,
    cells: GradeCells,
    /// Per grade cell, its design.
    designs: Vec<Design>,
    method: FitMethod,
    speeds: Vec<(EvalContext, Vec<Output>)>,
    /// Per constraint (problem order): its surrogate and its output's index in it.
    sites: Vec<(usize, usize)>,
}

fn surrogate_plan(study: &Study, alloc: &AllocationStudy) -> Result<SurrogatePlan, AnalysisError> {
    // at most `limits::MAX_GRADE_CELLS` cells (checked when the study was read)
    let cells = GradeCells::new(alloc);
    let mut designs = Vec::new();
    let mut fit = None;
    for cell in 0..cells.len() {
        let bx = ParamBox::new(
            alloc
                .tolerances
                .iter()
                .zip(cells.cell_box(cell))
                .map(|(t, (lo, hi))| (t.key.clone(), lo, hi)),
        )?;
        let (basis, design, method) = surrogate_design(study, &bx)?;
        designs.push(design);
        fit = Some((basis, method));
    }
    let (basis, method) = fit.expect("at least one cell");
    let layout = surrogate_layout(study, alloc);
    let speeds = layout
        .speeds
        .into_iter()
        .map(|(i, outputs)| {
            let ctx = context(study, alloc, study.model.speeds_rpm[i], &outputs);
            (ctx, outputs)
        })
        .collect();
    Ok(SurrogatePlan {
        basis,
        cells,
        designs,
        method,
        speeds,
        sites: layout.sites,
    })
}

/// The surrogate-design evaluations of an allocation (for `plan` / `eval --shard`).
pub fn planned(
    study: &Study,
    alloc: &AllocationStudy,
) -> Result<Vec<(EvalContext, Vec<f64>)>, AnalysisError> {
    let plan = surrogate_plan(study, alloc)?;
    let pts: Vec<Vec<f64>> = plan
        .designs
        .iter()
        .flat_map(Design::physical_points)
        .collect();
    Ok(plan
        .speeds
        .iter()
        .flat_map(|(ctx, _)| pts.iter().map(|p| (ctx.clone(), p.clone())))
        .collect())
}

/// Fits the per-speed surrogates.
pub fn fit_surrogates(
    study: &Study,
    alloc: &AllocationStudy,
    evaluator: &Evaluator,
    stats: &mut Vec<(String, BatchStats)>,
) -> Result<AllocationSurrogates, AnalysisError> {
    let plan = surrogate_plan(study, alloc)?;
    let mut true_model = TrueModel::new(evaluator, OnFailure::Fail);
    let mut out = Vec::new();
    for (ctx, outputs) in plan.speeds {
        let speed = ctx.speed_rpm;
        let (mut cells, mut fit_warnings, mut design_size) = (Vec::new(), Vec::new(), 0);
        for (cell, design) in plan.designs.iter().enumerate() {
            let pts = design.physical_points();
            let label = match plan.cells.label(cell) {
                l if l.is_empty() => String::new(),
                l => format!(", {l}"),
            };
            let stage = format!("allocation surrogate{label}");
            let values = true_model.outputs(&ctx, &stage, &pts, false, named(&outputs))?;
            let sur = fit_answered(
                design,
                &plan.basis,
                plan.method,
                study.surrogate.warn_relative_error,
                values,
            )?;
            fit_warnings.extend(
                sur.warnings()
                    .iter()
                    .map(|w| format!("{speed} rpm{label}, {}: {w}", outputs[w.output()])),
            );
            design_size += pts.len();
            cells.push(sur);
        }
        out.push(SpeedSurrogate {
            ctx,
            outputs,
            cells,
            design_size,
            fit_warnings,
            pad_unfittable: true,
        });
    }
    stats.append(&mut true_model.batches);
    Ok(AllocationSurrogates {
        speeds: out,
        cells: plan.cells,
        sites: plan.sites,
    })
}
